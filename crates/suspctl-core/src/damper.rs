//! The semiactive damper rule of the paper, §5.1.2 and §5.2.2.
//!
//! A semiactive suspension cannot apply an arbitrary force: it sets the
//! damping coefficient `f` of a damper in parallel with the spring, so the
//! force on the body is `u_sem = -(lambda_s * d + f * v)`, with `d` the
//! suspension deflection (m) and `v` its rate (m/s). Given a target (active)
//! force `u`, the coefficient that would realise it is
//! `f* = -(u + lambda_s * d) / v` (eq. 28; eq. 30 of the paper has a sign
//! error), clipped to `[f_min, f_max]` (eq. 29).

use crate::{Error, Input, Real};

/// A controllable damper in parallel with a linear spring.
///
/// Immutable configuration; validated once by [`Damper::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Damper<T> {
    spring_stiffness: T,
    f_min: T,
    f_max: T,
    rate_tolerance: T,
}

impl<T: Real> Damper<T> {
    /// Default zero-rate tolerance, m/s: below it the rate counts as zero and
    /// the damper is set to `f_max` (the paper's `f(0) = f_max`). At 1e-6 m/s
    /// the unclipped coefficient would already be far outside any real
    /// damper's range, so the tolerance only guards the division.
    pub const DEFAULT_RATE_TOLERANCE: f64 = 1e-6;

    /// A damper with spring stiffness `lambda_s` (N/m) and coefficient range
    /// `[f_min, f_max]` (N s/m), with the default rate tolerance.
    ///
    /// ```
    /// use suspctl_core::Damper;
    /// let d = Damper::new(14345.0_f64, 800.0, 3000.0).unwrap();
    /// // u = -500 N with the suspension at rest deflection 0 and opening at
    /// // 1 m/s asks for f* = 500 N s/m, clipped up to f_min = 800 N s/m.
    /// assert_eq!(d.coefficient(-500.0, 0.0, 1.0), Ok(800.0));
    /// ```
    pub fn new(spring_stiffness: T, f_min: T, f_max: T) -> Result<Self, Error> {
        Self::with_rate_tolerance(
            spring_stiffness,
            f_min,
            f_max,
            T::of(Self::DEFAULT_RATE_TOLERANCE),
        )
    }

    /// As [`Damper::new`] with an explicit zero-rate tolerance (m/s, >= 0).
    pub fn with_rate_tolerance(
        spring_stiffness: T,
        f_min: T,
        f_max: T,
        rate_tolerance: T,
    ) -> Result<Self, Error> {
        for (v, i) in [
            (spring_stiffness, Input::SpringStiffness),
            (f_min, Input::FMin),
            (f_max, Input::FMax),
            (rate_tolerance, Input::RateTolerance),
        ] {
            finite(v, i)?;
            if v < T::zero() {
                return Err(Error::Negative(i));
            }
        }
        if f_min > f_max {
            return Err(Error::BoundsReversed);
        }
        Ok(Self {
            spring_stiffness,
            f_min,
            f_max,
            rate_tolerance,
        })
    }

    /// Spring stiffness `lambda_s`, N/m.
    pub fn spring_stiffness(&self) -> T {
        self.spring_stiffness
    }
    /// Lower coefficient bound, N s/m.
    pub fn f_min(&self) -> T {
        self.f_min
    }
    /// Upper coefficient bound, N s/m.
    pub fn f_max(&self) -> T {
        self.f_max
    }
    /// Zero-rate tolerance, m/s.
    pub fn rate_tolerance(&self) -> T {
        self.rate_tolerance
    }

    /// The damping coefficient (N s/m) that best realises target force `u`
    /// (N) at deflection `d` (m) and rate `v` (m/s): eq. 28 clipped to
    /// `[f_min, f_max]` (eq. 29), and `f_max` when `|v| <= rate_tolerance`.
    #[inline]
    pub fn coefficient(&self, u: T, d: T, v: T) -> Result<T, Error> {
        finite(u, Input::TargetForce)?;
        finite(d, Input::Deflection)?;
        finite(v, Input::DeflectionRate)?;
        Ok(self.coefficient_of_finite(u, d, v))
    }

    /// [`Damper::coefficient`] for finite `u`, `d`, `v` (the controller
    /// step checks them once for both the coefficient and the force).
    #[inline]
    pub(crate) fn coefficient_of_finite(&self, u: T, d: T, v: T) -> T {
        if v.abs() <= self.rate_tolerance {
            return self.f_max;
        }
        let f_star = -(u + self.spring_stiffness * d) / v;
        // f_star is finite unless u + lambda_s d overflowed; clipping an
        // infinity still gives the right bound.
        f_star.clamped(self.f_min, self.f_max)
    }

    /// The force (N) the spring and a damper set to `f` (N s/m) apply on the
    /// body at deflection `d` (m) and rate `v` (m/s): `-(lambda_s d + f v)`.
    #[inline]
    pub fn force(&self, f: T, d: T, v: T) -> Result<T, Error> {
        spring_damper_force(self.spring_stiffness, f, d, v)
    }

    /// [`Damper::force`] for finite `f`, `d`, `v`.
    #[inline]
    pub(crate) fn force_of_finite(&self, f: T, d: T, v: T) -> T {
        -(self.spring_stiffness * d + f * v)
    }
}

/// The force (N) a spring of stiffness `spring_stiffness` (N/m) and a damper
/// set to `f` (N s/m) apply on the body at deflection `d` (m) and rate `v`
/// (m/s): `u_sem = -(lambda_s d + f v)`, for any coefficient (no range);
/// the stiffness must be finite and >= 0.
#[inline]
pub fn spring_damper_force<T: Real>(spring_stiffness: T, f: T, d: T, v: T) -> Result<T, Error> {
    finite(spring_stiffness, Input::SpringStiffness)?;
    if spring_stiffness < T::zero() {
        return Err(Error::Negative(Input::SpringStiffness));
    }
    finite(f, Input::Coefficient)?;
    finite(d, Input::Deflection)?;
    finite(v, Input::DeflectionRate)?;
    Ok(-(spring_stiffness * d + f * v))
}

#[inline]
fn finite<T: Real>(v: T, i: Input) -> Result<(), Error> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(Error::NonFinite(i))
    }
}
