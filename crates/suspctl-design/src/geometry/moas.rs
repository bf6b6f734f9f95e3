//! The maximal output admissible set of Gilbert & Tan (1991).

use super::polytope::{Polytope, LP_TOL};
use crate::solver::LpMax;
use crate::{DesignError, Result};
use nalgebra::{DMatrix, DVector};

/// Settings of [`max_output_admissible`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MoasSettings {
    /// Slack (after row normalisation) within which a new constraint counts
    /// as implied. Default [`LP_TOL`].
    pub tol: f64,
    /// Largest horizon `t` tried before giving up with an error. Default 2000.
    pub max_steps: usize,
}

impl Default for MoasSettings {
    fn default() -> Self {
        Self {
            tol: LP_TOL,
            max_steps: 2000,
        }
    }
}

/// The maximal output admissible set `O = {x : C A^t x <= d for all t >= 0}`
/// of `x+ = A x` (Gilbert & Tan 1991), irredundant, with the horizon `t*` at
/// which it was finitely determined: constraints up to `t*` are added until
/// every row of `C A^(t*+1)` is implied (one LP per row).
///
/// Needs `d > 0` (the origin strictly admissible) and a Schur-stable `A`
/// (both checked), which make the set finitely determined; if the horizon
/// still exceeds `max_steps` a `NoConvergence` error says so.
pub fn max_output_admissible(
    a: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: &DVector<f64>,
    settings: MoasSettings,
) -> Result<(Polytope, usize)> {
    let n = crate::check::square("A", a)?;
    if c.ncols() != n || c.nrows() != d.len() || c.nrows() == 0 {
        return Err(DesignError::Shape {
            name: "C",
            expected: format!("px{n} with p = len(d)"),
            found: c.shape(),
        });
    }
    if d.iter().any(|&v| !(v > 0.0 && v.is_finite())) {
        return Err(DesignError::Invalid {
            name: "d",
            reason: "every bound must be finite and > 0 (origin strictly admissible)".into(),
        });
    }
    let rho = crate::control::spectral_radius(a)?;
    if rho >= 1.0 {
        return Err(DesignError::Invalid {
            name: "A",
            reason: format!(
                "must be Schur stable for a finitely determined set (spectral radius {rho:.6})"
            ),
        });
    }
    let mut set = Polytope::new(c.clone(), d.clone())?;
    let mut cat = c * a;
    for t in 1..=settings.max_steps {
        crate::interrupt::checkpoint()?;
        let next = Polytope::new(cat.clone(), d.clone())?;
        let mut implied = true;
        for i in 0..next.rows() {
            match set.maximize(&next.a().row(i).transpose())? {
                LpMax::Optimal(v, _) if v <= next.b()[i] + settings.tol => {}
                LpMax::Infeasible => {
                    return Err(DesignError::Invalid {
                        name: "d",
                        reason: "the constraint set is empty".into(),
                    })
                }
                _ => {
                    implied = false;
                    break;
                }
            }
        }
        if implied {
            return Ok((set.minimal()?, t - 1));
        }
        set = set.intersect(&next)?;
        if t % 25 == 0 {
            set = set.minimal()?; // keep the LPs small on long horizons
        }
        cat = &cat * a;
    }
    Err(DesignError::NoConvergence(format!(
        "maximal output admissible set not finitely determined within {} steps (is the loop stable?)",
        settings.max_steps
    )))
}
