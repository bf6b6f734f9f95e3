//! Discrete variable structure control after Kiendl (paper §3): pole-placed
//! gains on nested Lyapunov ellipsoids, designed in continuous or discrete time.

use crate::model::QuarterCar;
use crate::sim::{Action, ControlLaw, Demand};
use crate::linalg::min_eig;
use crate::{check, linalg, DesignError, Result, C64};
use nalgebra::{DMatrix, DVector};
use suspctl_core::{EllipsoidLaw, Evaluation};

/// Which time domain the subcontrollers are designed in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DvscTime {
    /// The paper's design: continuous poles, `A_p' R_p + R_p A_p + Q_1 = 0`.
    Continuous,
    /// Poles mapped by `z = exp(lambda T)` and placed on the ZOH model;
    /// `Phi_p' R_p Phi_p - R_p + Q_1 = 0`, with `Q_1 = T Q_1^c` taken from
    /// the continuous `R_1` (so the same `R_1` data drives both designs).
    Discrete,
}

/// dVSC design settings.
#[derive(Debug, Clone, PartialEq)]
pub struct DvscSettings {
    /// Poles of subcontroller 1 (continuous time, 1/s).
    pub poles: Vec<C64>,
    /// Pole ratio `h > 1`: `lambda_{p+1} = h lambda_p`.
    pub h: f64,
    /// Number of subcontrollers `m`.
    pub m: usize,
    /// `R_1` (n x n, symmetric): ellipsoid shape of subcontroller 1.
    pub r1: DMatrix<f64>,
    /// Design domain.
    pub time: DvscTime,
}

impl DvscSettings {
    /// The paper's §6 data for the given model order (4 or 2).
    pub fn paper(order: usize, time: DvscTime) -> Result<Self> {
        let c = |re: f64, im: f64| [C64::new(re, im), C64::new(re, -im)];
        match order {
            4 => Ok(Self {
                poles: [c(-4.5893, 73.7067), c(-2.9243, 2.2560)].concat(),
                h: 1.1,
                m: 10,
                r1: DMatrix::from_row_slice(
                    4,
                    4,
                    &[
                        352.0693, -1.4, 0.0246, -1.6864, -1.4, 11.9693, -0.0216, 4.1430, 0.0246, -0.0216, 0.0667, -0.0071, -1.6864,
                        4.1430, -0.0071, 1.8548,
                    ],
                ),
                time,
            }),
            2 => Ok(Self {
                poles: c(-7.8224, 7.8224).to_vec(),
                h: 1.5,
                m: 5,
                r1: DMatrix::from_row_slice(2, 2, &[0.566, 0.0617, 0.0617, 0.0079]),
                time,
            }),
            _ => Err(DesignError::Invalid { name: "order", reason: format!("the paper has dVSC data for orders 2 and 4, not {order}") }),
        }
    }
}

/// How subcontroller `p` behaves under the sampled loop at the controller period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampledCheck {
    /// Spectral radius of `G - H k_p` (stable iff < 1).
    pub spectral_radius: f64,
    /// Largest eigenvalue of `Phi_p' R_p Phi_p - R_p` (G_p invariant under
    /// the sampled loop iff < 0).
    pub lyapunov_increase: f64,
}

impl SampledCheck {
    /// Whether the sampled loop is stable and keeps `G_p` invariant.
    pub fn ok(&self) -> bool {
        self.spectral_radius < 1.0 && self.lyapunov_increase < 0.0
    }
}

/// A designed dVSC controller.
#[derive(Debug, Clone)]
pub struct Dvsc {
    /// Design domain used.
    pub time: DvscTime,
    /// Poles of each subcontroller (continuous-time values, 1/s, in `Continuous`;
    /// z-plane values in `Discrete`).
    pub poles: Vec<Vec<C64>>,
    /// Gains `k_p`, `u = -k_p x` (N per state unit).
    pub gains: Vec<DVector<f64>>,
    /// Ellipsoid shapes `R_p`.
    pub shapes: Vec<DMatrix<f64>>,
    /// Levels `c_p = u_max^2 / (k_p' R_p^-1 k_p)` (eq. 20).
    pub levels: Vec<f64>,
    /// `Q_1` of the Lyapunov equations (positive definite).
    pub q1: DMatrix<f64>,
    /// Smallest eigenvalue of `R_{p+1}/c_{p+1} - R_p/c_p` (eq. 22): nested iff > 0.
    pub nesting: Vec<f64>,
    /// Sampled-loop check per subcontroller.
    pub sampled: Vec<SampledCheck>,
    /// Force bound, N.
    pub u_max: f64,
    /// Shapes `R_p`, row-major, concatenated (the core's `EllipsoidLaw` layout).
    pub shapes_flat: Vec<f64>,
    /// Gains, `n` per subcontroller, concatenated.
    pub gains_flat: Vec<f64>,
}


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
    pub(crate) fn new(model: &dyn QuarterCar, s: &DvscSettings) -> Result<Self> {
        if !(s.h.is_finite() && s.h > 1.0) {
            return Err(DesignError::Invalid { name: "h", reason: format!("pole ratio must be > 1, got {}", s.h) });
        }
        if s.m == 0 {
            return Err(DesignError::Invalid { name: "m", reason: "need at least one subcontroller".into() });
        }
        let (a, b) = (model.a(), model.b());
        let (g, hd) = model.discretize()?;
        let t = model.params().sample_time;
        let a1 = &a - &b * linalg::place(&a, &b, &s.poles)?;
        let (mut poles, mut gains, mut loops, mut sampled) = (vec![], vec![], vec![], vec![]);
        for p in 0..s.m {
            let lam: Vec<C64> = s.poles.iter().map(|l| l * s.h.powi(p as i32)).collect();
            let (k, pl, lp) = match s.time {
                DvscTime::Continuous => {
                    let k = linalg::place(&a, &b, &lam)?;
                    let ap = &a - &b * &k;
                    (k, lam, ap)
                }
                DvscTime::Discrete => {
                    let z: Vec<C64> = lam.iter().map(|l| (l * t).exp()).collect();
                    let k = linalg::place(&g, &hd, &z)?;
                    let phi = &g - &hd * &k;
                    (k, z, phi)
                }
            };
            sampled.push(&g - &hd * &k);
            poles.push(pl);
            gains.push(k);
            loops.push(lp);
        }
        Ok(Self { time: s.time, poles, gains, a1, loops, sampled, sample_time: t, u_max: model.params().u_max })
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
            DvscTime::Continuous => linalg::lyap(&self.loops[p].transpose(), q1),
            DvscTime::Discrete => linalg::dlyap(&self.loops[p].transpose(), q1),
        }
    }

    /// `Q_1`, every `R_p` and every level `c_p` for a given `R_1`.
    pub(crate) fn ellipsoids(&self, r1: &DMatrix<f64>) -> Result<Ellipsoids> {
        let q1 = self.q1(r1);
        let shapes: Vec<DMatrix<f64>> = (0..self.gains.len()).map(|p| self.shape(p, &q1)).collect::<Result<_>>()?;
        let levels = shapes.iter().enumerate().map(|(p, r)| self.level(p, r)).collect::<Result<_>>()?;
        Ok((q1, shapes, levels))
    }

    /// Level `c_p = u_max^2 / (k_p R_p^-1 k_p')` (eq. 20).
    pub(crate) fn level(&self, p: usize, r: &DMatrix<f64>) -> Result<f64> {
        let k = self.gains[p].transpose();
        let chol = r.clone().cholesky().ok_or_else(|| DesignError::Singular(format!("R_{} is not positive definite", p + 1)))?;
        Ok(self.u_max * self.u_max / (k.transpose() * chol.solve(&k))[0])
    }
}

/// Designs dVSC for `model` from `settings`.
pub fn design_dvsc(model: &dyn QuarterCar, s: &DvscSettings) -> Result<Dvsc> {
    let n = model.order();
    check::shape("R1", &s.r1, n, n, "like the model's state")?;
    check::symmetric("R1", &s.r1)?;
    let subs = Subcontrollers::new(model, s)?;
    check_q1(&subs.q1(&s.r1))?;
    let (q1, shapes, levels) = subs.ellipsoids(&s.r1)?;
    let sampled = shapes
        .iter()
        .zip(&subs.sampled)
        .map(|(r, phi)| {
            Ok(SampledCheck {
                spectral_radius: linalg::spectral_radius(phi)?,
                lyapunov_increase: -min_eig(&-(phi.transpose() * r * phi - r))?,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let nesting = nesting(&shapes, &levels)?;
    let gains: Vec<DVector<f64>> = subs.gains.iter().map(|k| k.row(0).transpose()).collect();
    let shapes_flat = shapes.iter().flat_map(|r| r.transpose().iter().copied().collect::<Vec<_>>()).collect();
    let gains_flat = gains.iter().flat_map(|k| k.iter().copied()).collect();
    Ok(Dvsc { time: s.time, poles: subs.poles, gains, shapes, levels, q1, nesting, sampled, u_max: subs.u_max, shapes_flat, gains_flat })
}

/// Smallest eigenvalue of each nesting matrix `R_{p+1}/c_{p+1} - R_p/c_p` (eq. 22).
pub(crate) fn nesting(shapes: &[DMatrix<f64>], levels: &[f64]) -> Result<Vec<f64>> {
    (0..shapes.len().saturating_sub(1)).map(|p| min_eig(&(&shapes[p + 1] / levels[p + 1] - &shapes[p] / levels[p]))).collect()
}

pub(crate) fn check_q1(q1: &DMatrix<f64>) -> Result<()> {
    let e = min_eig(q1)?;
    if e <= 0.0 {
        return Err(DesignError::Invalid {
            name: "R1",
            reason: format!("Q_1 = -(A_1' R_1 + R_1 A_1) must be positive definite; its smallest eigenvalue is {e:.4e}"),
        });
    }
    Ok(())
}

impl Dvsc {
    /// The on-line law over this controller's tables (no copy).
    pub fn law(&self) -> Result<EllipsoidLaw<'_, f64>> {
        Ok(EllipsoidLaw::new(self.gains[0].len(), self.u_max, &self.shapes_flat, &self.levels, &self.gains_flat)?.assume_nested(self.nested()))
    }

    /// `u` (N) and region at state `x`, as the on-line core computes them.
    pub fn evaluate(&self, x: &[f64]) -> Result<Evaluation<f64>> {
        Ok(self.law()?.evaluate(x)?)
    }

    /// Whether every nesting matrix (22) is positive definite.
    pub fn nested(&self) -> bool {
        self.nesting.iter().all(|&e| e > 0.0)
    }
}

impl ControlLaw for Dvsc {
    fn demand(&self, x: &[f64]) -> Result<Demand> {
        let e = self.evaluate(x)?;
        Ok(Demand { action: Action::Force(e.u), region: Some(crate::sim::region_index(&e)) })
    }
}
