//! Explicit MPC (paper §4, after Bemporad et al.): the finite-horizon
//! constrained LQ problem of a model, condensed into a multi-parametric QP
//! in the state and solved exactly by [`crate::mpqp`].
//!
//! Conventions (MPT's, `shared/benchmarks/README.md`): cost
//! `sum_{k<N} (x_k' Q x_k + u_k' R u_k) + x_N' P x_N` with `P` from the DARE
//! of `(G, H, Q, R)`; `|u_k| <= u_max` for `k < N`; the state box on
//! `x_1 .. x_N`; stage constraints `E x_k + L u_k <= M` (eq. 1) for `k < N`;
//! the parameter `x_0` ranges over the same box. Terminal `None` is MPT's
//! `Tconstraint=0`; `LqrInvariant` puts `x_N` in the maximal admissible set
//! of the LQR loop under the input bound and the state box (`Tconstraint=1`).

//!
//! The pieces: `settings` holds what a design is asked for, `condense`
//! turns it into the mpQP, `itoc` grows the horizon until the law is the
//! infinite-horizon one, and `online` builds the form a lookup runs.

use crate::mpqp::{self, MergeReport, Progress, Pwa, Solution};

mod condense;
mod itoc;
mod online;
mod settings;
use crate::{check, DesignError, Model, Result};
use condense::check_state_box;
pub use condense::{condense, terminal_set, Condensed, MIN_HALF_WIDTH};
pub use itoc::{design_itoc, ItocReport};
use nalgebra::{DMatrix, DVector};
pub use online::{EmpcTables, OnlineSettings, TableOptions};
pub use settings::{
    EmpcOptions, EmpcSettings, ItocOptions, StageConstraints, Terminal, BENCHMARKS,
    ITOC_MAX_HORIZON, ITOC_N0,
};
use suspctl_core::{Evaluation, Status, OUTSIDE};

/// Relative tolerance (of `u_max`, over the state box) within which two
/// regions' first moves count as one law for merging: the merged law is
/// then within 1e-10 u_max of the exact one everywhere.
pub const MERGE_TOL: f64 = 1e-10;

/// A designed explicit MPC controller: the exact partition of the feasible
/// states and, per region, the affine first move `u_0 = c - k' x` (N); it
/// keeps its merged law and the on-line forms it was asked for.
#[derive(Debug, Clone)]
pub struct Empc {
    solution: Solution,
    condensed: Condensed,
    settings: EmpcSettings,
    u_max: f64,
    /// LQR gain `k_f` of the fallback `u = -k_f' x` outside the feasible set.
    fallback: DVector<f64>,
    seconds: f64,
    /// The merged first-move law, made on first use ([`Empc::merged`]).
    merged: std::sync::OnceLock<(Pwa, MergeReport)>,
    /// The on-line forms made so far ([`Empc::online`]).
    forms: online::Forms,
    /// How [`design_itoc`] reached this horizon; `None` for [`design_empc`].
    itoc: Option<ItocReport>,
}

/// Designs the explicit MPC of `model`: condenses and solves the mpQP;
/// `progress` sees the search (about every 0.2 s).
pub fn design_empc(
    model: &dyn Model,
    settings: &EmpcSettings,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Empc> {
    let t0 = std::time::Instant::now();
    let condensed = condense(model, settings)?;
    let solution = mpqp::solve_mpqp(&condensed.problem, &settings.mpqp, progress)?;
    if solution.regions.is_empty() {
        // A bound hit before the first region is named, not taken for a failed search.
        let why = solution
            .report
            .partial
            .as_deref()
            .map_or(String::new(), |p| format!(" ({p})"));
        return Err(DesignError::NoConvergence(format!(
            "explicit MPC: no critical region found{why}"
        )));
    }
    let (g, h) = model.discretize()?;
    let fallback = settings.lqr(&g, &h)?.k.row(0).transpose();
    Ok(Empc {
        solution,
        condensed,
        settings: settings.clone(),
        u_max: model.params().u_max,
        fallback,
        seconds: t0.elapsed().as_secs_f64(),
        merged: std::sync::OnceLock::new(),
        forms: online::Forms::default(),
        itoc: None,
    })
}

/// States [`Empc::verify`] draws by default.
pub const VERIFY_SAMPLES: usize = 10_000;

/// What [`Empc::verify`] found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verification {
    /// Feasible states drawn.
    pub samples: usize,
    /// Largest `|u_explicit - u_QP|` over them, N.
    pub max_error: f64,
    /// Drawn feasible states in no region.
    pub uncovered: usize,
    /// Drawn states in two regions whose first moves differ by more than
    /// [`mpqp::LAW_TOL`] u_max.
    pub conflicts: usize,
}

impl Empc {
    /// The mpQP solution (every region, its active set and full optimiser).
    pub fn solution(&self) -> &Solution {
        &self.solution
    }

    /// The condensed problem.
    pub fn condensed(&self) -> &Condensed {
        &self.condensed
    }

    /// The design settings.
    pub fn settings(&self) -> &EmpcSettings {
        &self.settings
    }

    /// The region (1-based) holding the mirror image `-c` of region
    /// `region`'s centre `c`: for an odd problem ([`mpqp::Mpqp::is_odd`])
    /// its mirror, where the law is `u(-x) = -u(x)`. `None` past the last
    /// region, or when no region holds `-c` (the problem is not odd).
    pub fn mirror(&self, region: usize) -> Option<usize> {
        let r = self.solution.regions.get(region.checked_sub(1)?)?;
        let c: Vec<f64> = r.centre.iter().map(|v| -v).collect();
        self.solution
            .regions
            .iter()
            .position(|q| q.contains(&c, 1e-9))
            .map(|i| i + 1)
    }

    /// How [`design_itoc`] reached this horizon (`None` from [`design_empc`]).
    pub fn itoc(&self) -> Option<&ItocReport> {
        self.itoc.as_ref()
    }

    /// Why the design is partial, if it is: the ITOC search's reason when
    /// it stopped short ([`ItocReport::partial`]), else the mpQP's
    /// ([`mpqp::Report::partial`]).
    pub fn partial(&self) -> Option<&str> {
        self.itoc
            .as_ref()
            .and_then(|i| i.partial.as_deref())
            .or(self.solution.report.partial.as_deref())
    }

    /// Errors, naming `allow_partial`, when the design is partial
    /// ([`Empc::partial`]) and the caller has not allowed it: a table of a
    /// partial partition leaves feasible states to the fallback, unmarked.
    pub fn check_complete(&self, allow_partial: bool) -> Result<()> {
        match self.partial() {
            Some(why) if !allow_partial => Err(DesignError::Invalid {
                name: "allow_partial",
                reason: format!(
                    "the design is partial ({why}), so its table would leave feasible states uncovered; allow it to write the table anyway"
                ),
            }),
            _ => Ok(()),
        }
    }

    /// This design with how ITOC reached it.
    fn with_itoc(mut self, report: ItocReport) -> Self {
        self.itoc = Some(report);
        self
    }

    /// Offline time, s (condensing, terminal set and mpQP).
    pub fn seconds(&self) -> f64 {
        self.seconds
    }

    /// Force bound, N.
    pub fn u_max(&self) -> f64 {
        self.u_max
    }

    /// The gain `k_f` (N per state unit) of the fallback `u = -k_f' x`
    /// used outside the feasible set (by default the unconstrained optimum
    /// of the same `Q`, `R`: the terminal law).
    pub fn fallback(&self) -> &DVector<f64> {
        &self.fallback
    }

    /// Replaces the fallback gain (n entries; a ride design damps hard there).
    pub(crate) fn set_fallback(&mut self, k: DVector<f64>) {
        self.fallback = k;
        // The on-line forms carry the fallback.
        self.forms = online::Forms::default();
    }

    /// The first move as a piecewise-affine law, `u_0 = c_i - k_i' x` (N).
    pub fn law(&self) -> Pwa {
        Pwa::from_solution(&self.solution, 0).expect("an MPC optimiser has at least one move")
    }

    /// The first-move law with neighbouring regions of the same law merged
    /// where their union is convex: laws equal to [`MERGE_TOL`] u_max over
    /// the state box. Made on the first call, then kept.
    pub fn merged(&self) -> Result<&(Pwa, MergeReport)> {
        if let Some(m) = self.merged.get() {
            return Ok(m);
        }
        let m = self
            .law()
            .merge(MERGE_TOL * self.u_max, &self.settings.state_box)?;
        Ok(self.merged.get_or_init(|| m))
    }

    /// First move `(k, c)` of region `i` (0-based): `u_0 = c - k' x`, N
    /// (the tables' convention, [`suspctl_core::PwaLaw`]).
    pub fn first_move(&self, i: usize) -> (DVector<f64>, f64) {
        let r = &self.solution.regions[i];
        (-r.k_th.row(0).transpose(), r.k_0[0])
    }

    /// `u` (N) and region at state `x` by sequential search, under the
    /// project's region rule: inside, the first region holding `x` (1-based);
    /// outside the feasible set, the core's fallback for explicit MPC, the
    /// LQR law `u = -k_f' x` ([`Empc::fallback`]) saturated at `u_max`,
    /// region [`OUTSIDE`] and `Status::Outside`.
    pub fn evaluate(&self, x: &[f64]) -> Result<Evaluation<f64>> {
        let n = self.condensed.problem.parameters();
        if x.len() != n {
            return Err(DesignError::Shape {
                name: "x",
                expected: format!("{n} states"),
                found: (x.len(), 1),
            });
        }
        check::finite("x", &DMatrix::from_column_slice(n, 1, x))?;
        let regions = &self.solution.regions;
        Ok(match regions.iter().position(|r| r.contains(x, 1e-9)) {
            Some(i) => Evaluation {
                u: regions[i].optimiser(x)[0].clamp(-self.u_max, self.u_max),
                region: i + 1,
                status: Status::Inside,
            },
            None => Evaluation {
                u: (-self.fallback.dot(&DVector::from_column_slice(x)))
                    .clamp(-self.u_max, self.u_max),
                region: OUTSIDE,
                status: Status::Outside,
            },
        })
    }

    /// Checks the partition at `samples` seeded states drawn uniformly in the
    /// feasible set (hit-and-run in the joint state-input polytope): each is
    /// solved directly as a QP (dense active set, independent of the
    /// regions) and compared with the explicit law. `None`: [`VERIFY_SAMPLES`].
    pub fn verify(&self, samples: Option<usize>, seed: u64) -> Result<Verification> {
        let samples = samples.unwrap_or(VERIFY_SAMPLES);
        let p = &self.condensed.problem;
        let direct = p.direct()?;
        let mut out = Verification {
            samples: 0,
            max_error: 0.0,
            uncovered: 0,
            conflicts: 0,
        };
        for x in
            mpqp::sample_feasible(p, samples, seed).map_err(|e| e.renamed("count", "samples"))?
        {
            crate::interrupt::checkpoint()?;
            out.samples += 1;
            let Some(z) = direct.solve(x.as_slice())? else {
                continue;
            };
            let found = self.solution.locate_all(x.as_slice(), 1e-9);
            let Some(&first) = found.first() else {
                out.uncovered += 1;
                continue;
            };
            let u0 = |i: usize| self.solution.regions[i].optimiser(x.as_slice())[0];
            out.max_error = out.max_error.max((u0(first) - z[0]).abs());
            if found
                .iter()
                .any(|&i| (u0(i) - u0(first)).abs() > mpqp::LAW_TOL * self.u_max)
            {
                out.conflicts += 1;
            }
        }
        Ok(out)
    }
}
