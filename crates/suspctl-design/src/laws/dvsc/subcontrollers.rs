//! The subcontrollers of a dVSC design and the linear maps from `R_1` to
//! the ellipsoids, shared by the design and the automatic `R_1` search.

use super::{DvscSettings, DvscTime};
use crate::control::{c2d, dlyap, lyap, place, C64};
use crate::{DesignError, Model, Result};
use nalgebra::DMatrix;

/// `(Q_1, [R_p], [c_p])` of one `R_1`.
pub(crate) type Ellipsoids = (DMatrix<f64>, Vec<DMatrix<f64>>, Vec<f64>);

/// The subcontrollers of a dVSC design, before any `R_1` is chosen: gains,
/// loop matrices, and the linear maps `R_1 -> Q_1 -> R_p` of the Lyapunov
/// equations (used by the design and by the automatic `R_1` search).
pub(crate) struct Subcontrollers {
    pub(crate) time: DvscTime,
    pub(crate) poles: Vec<Vec<C64>>,
    /// `k_p` as 1 x n rows.
    pub(crate) gains: Vec<DMatrix<f64>>,
    /// Continuous loop `A_1 = A - B k_1` (defines `Q_1` in both domains).
    pub(crate) a1: DMatrix<f64>,
    /// `A_p` (continuous) or `Phi_p` (discrete).
    pub(crate) loops: Vec<DMatrix<f64>>,
    /// Sampled loops `G - H k_p`.
    pub(crate) sampled: Vec<DMatrix<f64>>,
    pub(crate) sample_time: f64,
    pub(crate) u_max: f64,
}

impl Subcontrollers {
    pub(crate) fn new(model: &dyn Model, s: &DvscSettings) -> Result<Self> {
        if let Some(p) = s.poles.iter().find(|p| !(p.re < 0.0 && p.im.is_finite())) {
            return Err(DesignError::PoleRequest(format!(
                "{p} is not in the open left half-plane: dVSC poles are continuous-time (1/s) and need Re < 0 \
                 (the discrete design maps them by z = exp(lambda T))"
            )));
        }
        if !(s.h.is_finite() && s.h > 1.0) {
            return Err(DesignError::Invalid {
                name: "h",
                reason: format!("pole ratio must be > 1, got {}", s.h),
            });
        }
        if s.m == 0 {
            return Err(DesignError::Invalid {
                name: "m",
                reason: "need at least one subcontroller".into(),
            });
        }
        let (a, b) = (model.a(), model.b());
        let (g, hd) = c2d(&a, &b, model.params().sample_time)?;
        let t = model.params().sample_time;
        let a1 = &a - &b * place(&a, &b, &s.poles)?;
        let (mut poles, mut gains, mut loops, mut sampled) = (vec![], vec![], vec![], vec![]);
        for p in 0..s.m {
            let lam: Vec<C64> = s.poles.iter().map(|l| l * s.h.powi(p as i32)).collect();
            let (k, pl, lp) = match s.time {
                DvscTime::Continuous => {
                    let k = place(&a, &b, &lam)?;
                    let ap = &a - &b * &k;
                    (k, lam, ap)
                }
                DvscTime::Discrete => {
                    let z: Vec<C64> = lam.iter().map(|l| (l * t).exp()).collect();
                    let k = place(&g, &hd, &z)?;
                    let phi = &g - &hd * &k;
                    (k, z, phi)
                }
            };
            sampled.push(&g - &hd * &k);
            poles.push(pl);
            gains.push(k);
            loops.push(lp);
        }
        Ok(Self {
            time: s.time,
            poles,
            gains,
            a1,
            loops,
            sampled,
            sample_time: t,
            u_max: model.params().u_max,
        })
    }

    /// `Q_1` for a given `R_1`: `-(A_1' R_1 + R_1 A_1)`, times `T` in discrete time.
    pub(crate) fn q1(&self, r1: &DMatrix<f64>) -> DMatrix<f64> {
        let q = -(self.a1.transpose() * r1 + r1 * &self.a1);
        match self.time {
            DvscTime::Continuous => q,
            DvscTime::Discrete => q * self.sample_time,
        }
    }

    /// `R_p` (0-based `p`) from `Q_1`: `A_p' R + R A_p + Q_1 = 0` or `Phi_p' R Phi_p - R + Q_1 = 0`.
    pub(crate) fn shape(&self, p: usize, q1: &DMatrix<f64>) -> Result<DMatrix<f64>> {
        match self.time {
            DvscTime::Continuous => lyap(&self.loops[p].transpose(), q1),
            DvscTime::Discrete => dlyap(&self.loops[p].transpose(), q1),
        }
    }

    /// `Q_1`, every `R_p` and every level `c_p` for a given `R_1`.
    pub(crate) fn ellipsoids(&self, r1: &DMatrix<f64>) -> Result<Ellipsoids> {
        let q1 = self.q1(r1);
        let shapes: Vec<DMatrix<f64>> = (0..self.gains.len())
            .map(|p| self.shape(p, &q1))
            .collect::<Result<_>>()?;
        let levels = shapes
            .iter()
            .enumerate()
            .map(|(p, r)| self.level(p, r))
            .collect::<Result<_>>()?;
        Ok((q1, shapes, levels))
    }

    /// Level `c_p = u_max^2 / (k_p R_p^-1 k_p')` (eq. 20).
    pub(crate) fn level(&self, p: usize, r: &DMatrix<f64>) -> Result<f64> {
        let k = self.gains[p].transpose();
        let chol = r.clone().cholesky().ok_or_else(|| {
            DesignError::Singular(format!("R_{} is not positive definite", p + 1))
        })?;
        Ok(self.u_max * self.u_max / (k.transpose() * chol.solve(&k))[0])
    }
}
