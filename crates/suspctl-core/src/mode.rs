//! How the target force reaches the plant: one enum for tables, the
//! simulator, the command line and Python.

/// How a controller's target force is realised.
///
/// The default is [`Mode::Semiactive`], everywhere a mode can be left out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mode {
    /// Ideal actuator: the target force, saturated at `u_max`, is applied
    /// and held over the sample.
    Active = 0,
    /// Semiactive damper: the damper rule sets the coefficient, held over
    /// the sample; the simulated plant integrates spring and damper exactly,
    /// so the force varies within the sample as a real damper's does.
    #[default]
    Semiactive = 1,
    /// Semiactive, simplified plant: the controller commands as in
    /// `Semiactive`; the simulated plant holds the damper force of the
    /// sample start (as an active actuator would).
    SemiactiveForceHeld = 2,
}

impl Mode {
    /// Every mode, in code order.
    pub const ALL: [Mode; 3] = [Mode::Active, Mode::Semiactive, Mode::SemiactiveForceHeld];

    /// The mode's name in Python and on the command line.
    pub const fn name(self) -> &'static str {
        match self {
            Mode::Active => "active",
            Mode::Semiactive => "semiactive",
            Mode::SemiactiveForceHeld => "semiactive_force_held",
        }
    }

    /// The mode of a name given by [`Mode::name`].
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }

    /// The mode of a table code (the enum's discriminant).
    pub const fn from_code(code: u8) -> Option<Self> {
        match code {
            0 => Some(Mode::Active),
            1 => Some(Mode::Semiactive),
            2 => Some(Mode::SemiactiveForceHeld),
            _ => None,
        }
    }

    /// Whether a damper coefficient (not a force) is commanded.
    pub const fn is_semiactive(self) -> bool {
        !matches!(self, Mode::Active)
    }
}

#[cfg(test)]
mod tests {
    use super::Mode;

    #[test]
    fn names_and_codes_round_trip() {
        for m in Mode::ALL {
            assert_eq!(Mode::from_name(m.name()), Some(m));
            assert_eq!(Mode::from_code(m as u8), Some(m));
        }
        assert_eq!(Mode::from_name("Active"), None);
        assert_eq!(Mode::from_code(3), None);
        assert_eq!(Mode::default(), Mode::Semiactive);
    }
}
