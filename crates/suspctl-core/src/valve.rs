//! A valve damper's static force map `F(v, i)` and its inverse, the step
//! from a target force to the valve current an ECU commands.
//!
//! The map is a grid: rod velocities `v_r` (m/s, increasing, both signs),
//! valve currents `i_c` (A, increasing) and the force the damper resists
//! with, `F(v_r, i_c)` (N, the sign of `v`: positive in rebound, when the
//! damper extends), bilinear in between. Its force on the body is `-F`, as
//! an ideal damper's is `-f v`. The force is monotone in the current at
//! every velocity, harder with more current (an MR damper) or with less (a
//! CDC valve), so at a fixed velocity it can be inverted exactly: the
//! bilinear map is piecewise linear in `i` there.

use crate::{Error, Fault, Input, Real};

/// A valve damper's force map on a grid, borrowed (no heap).
///
/// Validated once by [`ValveMap::new`]; every lookup is bounded by the
/// grid's size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValveMap<'a, T> {
    velocities: &'a [T],
    currents: &'a [T],
    forces: &'a [T],
    fail_safe: T,
    harder_up: bool,
}

impl<'a, T: Real> ValveMap<'a, T> {
    /// A map from its grid: `velocities` (m/s, strictly increasing, at least
    /// 2), `currents` (A, strictly increasing, at least 2), `forces` (N,
    /// row-major, `forces[r * currents.len() + c] = F(velocities[r],
    /// currents[c])`) and the `fail_safe` current (A, in the current range)
    /// the valve is set to when the controller cannot choose.
    ///
    /// Refused, naming the entry ([`Error::Entry`]): a non-finite value, an
    /// axis out of order, a force against the motion (`F v < 0`: a damper
    /// only dissipates), or a row not monotone in the current the way the
    /// map's other rows are; a map flat in the current everywhere cannot
    /// command anything and is refused as [`Input::ValveForces`].
    pub fn new(
        velocities: &'a [T],
        currents: &'a [T],
        forces: &'a [T],
        fail_safe: T,
    ) -> Result<Self, Error> {
        let (nv, nc) = (velocities.len(), currents.len());
        if nv < 2 {
            return Err(Error::Length(Input::ValveVelocities));
        }
        if nc < 2 {
            return Err(Error::Length(Input::ValveCurrents));
        }
        if forces.len() != nv * nc {
            return Err(Error::Length(Input::ValveForces));
        }
        increasing(velocities, Input::ValveVelocities)?;
        increasing(currents, Input::ValveCurrents)?;
        let mut harder_up = None;
        for (r, &v) in velocities.iter().enumerate() {
            let row = &forces[r * nc..(r + 1) * nc];
            for (c, &f) in row.iter().enumerate() {
                let fault = if !f.is_finite() {
                    Some(Fault::NonFinite)
                } else if f * v < T::zero() {
                    Some(Fault::AgainstMotion)
                } else {
                    None
                };
                if let Some(why) = fault {
                    return Err(Error::Entry(Input::ValveForces, r * nc + c, why));
                }
            }
            // Hardness is |F|: the force's sign is the velocity's.
            let hard = |c: usize| row[c].abs();
            for c in 1..nc {
                let (a, b) = (hard(c - 1), hard(c));
                if a == b {
                    continue;
                }
                match harder_up {
                    None => harder_up = Some(b > a),
                    Some(up) if up != (b > a) => {
                        return Err(Error::Entry(
                            Input::ValveForces,
                            r * nc + c,
                            Fault::NotMonotone,
                        ));
                    }
                    Some(_) => {}
                }
            }
        }
        let Some(harder_up) = harder_up else {
            return Err(Error::Inconsistent(Input::ValveForces));
        };
        if !fail_safe.is_finite() || fail_safe < currents[0] || fail_safe > currents[nc - 1] {
            return Err(Error::Inconsistent(Input::FailSafeCurrent));
        }
        Ok(Self {
            velocities,
            currents,
            forces,
            fail_safe,
            harder_up,
        })
    }

    /// Rod velocities of the grid, m/s.
    pub fn velocities(&self) -> &'a [T] {
        self.velocities
    }
    /// Valve currents of the grid, A.
    pub fn currents(&self) -> &'a [T] {
        self.currents
    }
    /// Forces of the grid, N, row-major (a row per velocity).
    pub fn forces(&self) -> &'a [T] {
        self.forces
    }
    /// The fail-safe current, A.
    pub fn fail_safe(&self) -> T {
        self.fail_safe
    }
    /// The current range `(lowest, highest)`, A.
    pub fn current_range(&self) -> (T, T) {
        (self.currents[0], self.currents[self.currents.len() - 1])
    }
    /// The hardest current, A: the highest for a map that hardens with
    /// current (an MR damper), the lowest for one that softens (a CDC valve).
    pub fn hardest(&self) -> T {
        let (lo, hi) = self.current_range();
        if self.harder_up {
            hi
        } else {
            lo
        }
    }
    /// The softest current, A.
    pub fn softest(&self) -> T {
        let (lo, hi) = self.current_range();
        if self.harder_up {
            lo
        } else {
            hi
        }
    }

    /// The force the damper resists with at rod velocity `v` (m/s) and
    /// current `i` (A), N: bilinear on the grid, the current clipped to its
    /// range, the velocity extrapolated linearly beyond the grid's ends.
    #[inline]
    pub fn force(&self, v: T, i: T) -> T {
        let (r, s) = cell(self.velocities, v);
        let (c, t) = cell(
            self.currents,
            i.clamped(self.currents[0], self.currents[self.currents.len() - 1]),
        );
        let at = |c: usize| self.row_force(r, s, c);
        at(c) + t * (at(c + 1) - at(c))
    }

    /// The smallest and largest force (N) the damper can give at rod
    /// velocity `v` (m/s): the map at the two ends of the current range.
    #[inline]
    pub fn envelope(&self, v: T) -> (T, T) {
        let (r, s) = cell(self.velocities, v);
        let (a, b) = (
            self.row_force(r, s, 0),
            self.row_force(r, s, self.currents.len() - 1),
        );
        if a < b {
            (a, b)
        } else {
            (b, a)
        }
    }

    /// The current (A) that makes the damper resist with `force` (N) at rod
    /// velocity `v` (m/s): the map inverted at `v` (exact for the bilinear
    /// map), clipped to the current range (a force outside the envelope
    /// gets the nearer end). At `|v| <= rate_tolerance` (m/s) the force
    /// cannot be chosen, and the rule is the ideal damper's `f(0) = f_max`:
    /// the hardest current. One pass over the current axis.
    #[inline]
    pub fn current(&self, force: T, v: T, rate_tolerance: T) -> T {
        if !v.is_finite() || v.abs() <= rate_tolerance || !force.is_finite() {
            return self.hardest();
        }
        let (r, s) = cell(self.velocities, v);
        let nc = self.currents.len();
        let (first, last) = (self.row_force(r, s, 0), self.row_force(r, s, nc - 1));
        // The force rises with the current when the map hardens with it at v > 0, or softens at v < 0.
        let rising = last > first;
        let below = |f: T| if rising { force <= f } else { force >= f };
        if below(first) {
            return self.currents[0];
        }
        let mut lo = first;
        for c in 1..nc {
            let hi = self.row_force(r, s, c);
            if below(hi) {
                let t = if hi == lo {
                    T::zero()
                } else {
                    (force - lo) / (hi - lo)
                };
                let (a, b) = (self.currents[c - 1], self.currents[c]);
                return (a + t * (b - a)).clamped(a, b);
            }
            lo = hi;
        }
        self.currents[nc - 1]
    }

    /// The force at current index `c` and velocity `v_r + s (v_{r+1} - v_r)`, N.
    #[inline(always)]
    fn row_force(&self, r: usize, s: T, c: usize) -> T {
        let nc = self.currents.len();
        let (a, b) = (self.forces[r * nc + c], self.forces[(r + 1) * nc + c]);
        a + s * (b - a)
    }
}

/// The grid cell `[axis[j], axis[j+1]]` that holds `x` (the first or last
/// cell beyond the ends) and `x`'s position in it (0 to 1 inside; below 0
/// or above 1 beyond the ends): a binary search, at most log2 of the axis.
#[inline]
fn cell<T: Real>(axis: &[T], x: T) -> (usize, T) {
    let n = axis.len();
    // Index of the first grid point above x, kept to an inner cell.
    let j = axis.partition_point(|&a| a <= x).clamp(1, n - 1) - 1;
    let (a, b) = (axis[j], axis[j + 1]);
    (j, (x - a) / (b - a))
}

/// `Ok` if `axis` is finite and strictly increasing; else the first bad entry.
fn increasing<T: Real>(axis: &[T], input: Input) -> Result<(), Error> {
    for (k, &a) in axis.iter().enumerate() {
        if !a.is_finite() {
            return Err(Error::Entry(input, k, Fault::NonFinite));
        }
        if k > 0 && a <= axis[k - 1] {
            return Err(Error::Entry(input, k, Fault::OutOfOrder));
        }
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::float_cmp)] // exact ends of a clipped range
mod tests {
    use super::*;

    /// A linear damper `F = i v` over currents 800 to 3000 "A" (a coefficient).
    const V: [f64; 3] = [-1.0, 0.0, 1.0];
    const I: [f64; 2] = [800.0, 3000.0];
    const F: [f64; 6] = [-800.0, -3000.0, 0.0, 0.0, 800.0, 3000.0];

    #[test]
    fn a_linear_map_is_the_ideal_damper() {
        let m = ValveMap::new(&V, &I, &F, 3000.0).unwrap();
        for (v, i) in [(0.3, 1000.0), (-0.7, 2500.0), (2.0, 800.0), (-1.5, 3000.0)] {
            assert!((m.force(v, i) - i * v).abs() < 1e-9 * i, "{v} {i}");
            assert!((m.current(i * v, v, 1e-6) - i).abs() < 1e-9 * i, "{v} {i}");
        }
        assert_eq!(m.envelope(0.5), (400.0, 1500.0));
        assert_eq!(m.current(0.0, 0.0, 1e-6), 3000.0);
        assert_eq!(m.current(1e9, 0.5, 1e-6), 3000.0);
        assert_eq!(m.current(-1e9, 0.5, 1e-6), 800.0);
    }

    #[test]
    fn a_bad_map_names_its_entry() {
        let mut f = F;
        f[4] = f64::NAN;
        assert_eq!(
            ValveMap::new(&V, &I, &f, 800.0),
            Err(Error::Entry(Input::ValveForces, 4, Fault::NonFinite))
        );
        // A row that softens with current where the others harden.
        let f = [-3000.0, -800.0, 0.0, 0.0, 800.0, 3000.0];
        assert_eq!(
            ValveMap::new(&V, &I, &f, 800.0),
            Err(Error::Entry(Input::ValveForces, 5, Fault::NotMonotone))
        );
        assert_eq!(
            ValveMap::new(&[0.0, 0.0], &I, &[0.0; 4], 800.0),
            Err(Error::Entry(Input::ValveVelocities, 1, Fault::OutOfOrder))
        );
        assert_eq!(
            ValveMap::new(&V, &[1.0], &F[..3], 1.0),
            Err(Error::Length(Input::ValveCurrents))
        );
        assert_eq!(
            ValveMap::new(&V, &I, &F, 100.0),
            Err(Error::Inconsistent(Input::FailSafeCurrent))
        );
    }
}
