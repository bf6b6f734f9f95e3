//! Discrete variable structure control after Kiendl (paper §3): pole-placed
//! gains on nested Lyapunov ellipsoids, designed in continuous or discrete time.

#[cfg(feature = "sdp")]
mod r1_search;
mod subcontrollers;

#[cfg(feature = "sdp")]
pub use r1_search::{search_r1, R1Outcome, R1Search};
use subcontrollers::Subcontrollers;

use crate::control::linalg::min_eig;
use crate::control::{spectral_radius, C64};
use crate::export::LawTables;
use crate::{check, DesignError, Model, Result};
use nalgebra::{DMatrix, DVector};
use suspctl_core::{EllipsoidLaw, Evaluation};

/// Default largest number of SDP rounds of the automatic `R_1` search (`search_r1`, feature `sdp`).
pub const R1_MAX_ROUNDS: usize = 30;

/// Which time domain the subcontrollers are designed in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DvscTime {
    /// The paper's design (the default): continuous poles, `A_p' R_p + R_p A_p + Q_1 = 0`.
    #[default]
    Continuous,
    /// Poles mapped by `z = exp(lambda T)` and placed on the ZOH model;
    /// `Phi_p' R_p Phi_p - R_p + Q_1 = 0`, with `Q_1 = T Q_1^c` taken from
    /// the continuous `R_1` (so the same `R_1` data drives both designs).
    Discrete,
}

impl DvscTime {
    /// The domain's name in Python: `continuous` or `discrete`.
    pub const fn name(self) -> &'static str {
        match self {
            DvscTime::Continuous => "continuous",
            DvscTime::Discrete => "discrete",
        }
    }

    /// The domain of a name given by [`DvscTime::name`].
    pub fn from_name(name: &str) -> Result<Self> {
        check::named(
            "time",
            &[DvscTime::Continuous, DvscTime::Discrete],
            DvscTime::name,
            name,
        )
    }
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
    /// The paper's §6 data for a model of the paper's orders (4 or 2).
    pub fn paper(model: &dyn Model, time: DvscTime) -> Result<Self> {
        let order = model.order();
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
            _ => Err(DesignError::Invalid {
                name: "model",
                reason: format!("the paper has dVSC data for 2 and 4 states, not {order}: give poles, h, m and R1"),
            }),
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

/// The user-facing choices of a dVSC design, each `None` for the paper's
/// data (the Python `design_dvsc` arguments), resolved by
/// [`DvscOptions::settings`] so Rust and Python agree.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DvscOptions {
    /// Poles of subcontroller 1 (continuous time, 1/s).
    pub poles: Option<Vec<C64>>,
    /// Pole ratio `h > 1`.
    pub h: Option<f64>,
    /// Number of subcontrollers `m`.
    pub m: Option<usize>,
    /// `R_1` (n x n, symmetric).
    pub r1: Option<DMatrix<f64>>,
    /// Design domain (default continuous, the paper's).
    pub time: Option<DvscTime>,
}

impl DvscOptions {
    /// The settings: the paper's data for the model with every given option
    /// applied; for models without paper data every option must be given.
    pub fn settings(&self, model: &dyn Model) -> Result<DvscSettings> {
        let time = self.time.unwrap_or_default();
        let mut s = match (&self.poles, self.h, self.m, &self.r1) {
            (Some(poles), Some(h), Some(m), Some(r1)) => {
                return Ok(DvscSettings {
                    poles: poles.clone(),
                    h,
                    m,
                    r1: r1.clone(),
                    time,
                })
            }
            _ => DvscSettings::paper(model, time)?,
        };
        if let Some(p) = &self.poles {
            s.poles.clone_from(p);
        }
        if let Some(h) = self.h {
            s.h = h;
        }
        if let Some(m) = self.m {
            s.m = m;
        }
        if let Some(r) = &self.r1 {
            s.r1.clone_from(r);
        }
        Ok(s)
    }
}

/// A designed dVSC controller. Read-only: every view is derived from the design.
#[derive(Debug, Clone)]
pub struct Dvsc {
    time: DvscTime,
    poles: Vec<Vec<C64>>,
    gains: Vec<DVector<f64>>,
    shapes: Vec<DMatrix<f64>>,
    levels: Vec<f64>,
    q1: DMatrix<f64>,
    nesting: Vec<f64>,
    sampled: Vec<SampledCheck>,
    u_max: f64,
    /// The on-line tables (the core's `EllipsoidLaw` layout), built once so
    /// that [`Dvsc::law`] borrows without copying.
    shape_table: Vec<f64>,
    gain_table: Vec<f64>,
}

/// Designs dVSC for `model` from `settings`.
pub fn design_dvsc(model: &dyn Model, s: &DvscSettings) -> Result<Dvsc> {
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
                spectral_radius: spectral_radius(phi)?,
                lyapunov_increase: -min_eig(&-(phi.transpose() * r * phi - r))?,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let nesting = nesting(&shapes, &levels)?;
    let gains: Vec<DVector<f64>> = subs.gains.iter().map(|k| k.row(0).transpose()).collect();
    let shape_table = shapes
        .iter()
        .flat_map(|r| r.transpose().iter().copied().collect::<Vec<_>>())
        .collect();
    let gain_table = gains.iter().flat_map(|k| k.iter().copied()).collect();
    Ok(Dvsc {
        time: s.time,
        poles: subs.poles,
        gains,
        shapes,
        levels,
        q1,
        nesting,
        sampled,
        u_max: subs.u_max,
        shape_table,
        gain_table,
    })
}

/// Smallest eigenvalue of each nesting matrix `R_{p+1}/c_{p+1} - R_p/c_p` (eq. 22).
pub(crate) fn nesting(shapes: &[DMatrix<f64>], levels: &[f64]) -> Result<Vec<f64>> {
    (0..shapes.len().saturating_sub(1))
        .map(|p| min_eig(&(&shapes[p + 1] / levels[p + 1] - &shapes[p] / levels[p])))
        .collect()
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
    /// Design domain used.
    pub fn time(&self) -> DvscTime {
        self.time
    }

    /// Poles of each subcontroller (s-plane, 1/s, in `Continuous`; z-plane in `Discrete`).
    pub fn poles(&self) -> &[Vec<C64>] {
        &self.poles
    }

    /// Gains `k_p`, `u = -k_p x` (N per state unit).
    pub fn gains(&self) -> &[DVector<f64>] {
        &self.gains
    }

    /// Ellipsoid shapes `R_p`.
    pub fn shapes(&self) -> &[DMatrix<f64>] {
        &self.shapes
    }

    /// Levels `c_p = u_max^2 / (k_p' R_p^-1 k_p)` (eq. 20).
    pub fn levels(&self) -> &[f64] {
        &self.levels
    }

    /// `Q_1` of the Lyapunov equations (positive definite).
    pub fn q1(&self) -> &DMatrix<f64> {
        &self.q1
    }

    /// Smallest eigenvalue of `R_{p+1}/c_{p+1} - R_p/c_p` (eq. 22): nested iff > 0.
    pub fn nesting(&self) -> &[f64] {
        &self.nesting
    }

    /// Sampled-loop check per subcontroller.
    pub fn sampled(&self) -> &[SampledCheck] {
        &self.sampled
    }

    /// Force bound, N.
    pub fn u_max(&self) -> f64 {
        self.u_max
    }

    /// The on-line law over this controller's tables (no copy).
    pub fn law(&self) -> Result<EllipsoidLaw<'_, f64>> {
        Ok(EllipsoidLaw::new(
            self.gains[0].len(),
            self.u_max,
            &self.shape_table,
            &self.levels,
            &self.gain_table,
        )?
        .assume_nested(self.nested()))
    }

    /// `u` (N) and region at state `x`, as the on-line core computes them.
    pub fn evaluate(&self, x: &[f64]) -> Result<Evaluation<f64>> {
        Ok(self.law()?.evaluate(x)?)
    }

    /// Whether every nesting matrix (22) is positive definite.
    pub fn nested(&self) -> bool {
        self.nesting.iter().all(|&e| e > 0.0)
    }

    /// The law's arrays in the core's layout, for export.
    pub fn tables(&self) -> LawTables<'_> {
        LawTables::Ellipsoids {
            shapes: &self.shape_table,
            levels: &self.levels,
            gains: &self.gain_table,
            nested: self.nested(),
        }
    }
}
