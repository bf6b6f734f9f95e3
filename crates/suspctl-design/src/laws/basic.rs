//! The reference laws: a passive damper and clipped LQR.

use super::{Action, ControlLaw, Demand, OUTSIDE};
use crate::control::dlqr;
use crate::{check, DesignError, Model, Result};
use nalgebra::DMatrix;

/// A passive damper of constant coefficient `f` (N s/m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Passive {
    f: f64,
}

impl Passive {
    /// A passive damper; `f` (N s/m) must be finite and >= 0 (the simulator
    /// also checks it against the model's `[f_min, f_max]`).
    pub fn new(f: f64) -> Result<Self> {
        if !f.is_finite() {
            return Err(DesignError::NonFinite {
                name: "f (passive damping, N s/m)",
            });
        }
        if f < 0.0 {
            return Err(DesignError::Invalid {
                name: "f (passive damping, N s/m)",
                reason: format!("must be >= 0, got {f}"),
            });
        }
        Ok(Self { f })
    }

    /// Damping coefficient, N s/m.
    pub fn f(&self) -> f64 {
        self.f
    }
}

impl ControlLaw for Passive {
    fn demand(&self, _x: &[f64]) -> Result<Demand> {
        Ok(Demand {
            action: Action::Coefficient(self.f),
            region: OUTSIDE,
        })
    }
}

/// Linear state feedback `u = -K x` (N); the simulator clips it at `u_max`.
#[derive(Debug, Clone, PartialEq)]
pub struct ClippedLqr {
    k: DMatrix<f64>,
}

impl ClippedLqr {
    /// The law of a gain row `K` (1 x n, finite), N per state unit.
    pub fn new(k: DMatrix<f64>) -> Result<Self> {
        if k.nrows() != 1 || k.ncols() == 0 {
            return Err(DesignError::Shape {
                name: "K",
                expected: "1xn (one input)".into(),
                found: k.shape(),
            });
        }
        check::finite("K", &k)?;
        Ok(Self { k })
    }

    /// Discrete LQR on the model's ZOH discretisation with weights `Q` (n x n) and `R` (1 x 1).
    pub fn design(model: &dyn Model, q: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<Self> {
        let (g, h) = model.discretize()?;
        Self::new(dlqr(&g, &h, q, r)?.k)
    }

    /// Gain row `K` (1 x n), N per state unit.
    pub fn k(&self) -> &DMatrix<f64> {
        &self.k
    }

    /// The unsaturated force `-K x` (N) at state `x` (n entries).
    pub fn force(&self, x: &[f64]) -> Result<f64> {
        if x.len() != self.k.ncols() {
            return Err(DesignError::Shape {
                name: "x",
                expected: format!("{} states (like K)", self.k.ncols()),
                found: (x.len(), 1),
            });
        }
        Ok(-self.k.row(0).iter().zip(x).map(|(k, x)| k * x).sum::<f64>())
    }
}

impl ControlLaw for ClippedLqr {
    fn demand(&self, x: &[f64]) -> Result<Demand> {
        Ok(Demand {
            action: Action::Force(self.force(x)?),
            region: OUTSIDE,
        })
    }
}
