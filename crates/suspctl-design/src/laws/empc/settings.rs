//! What an explicit MPC design is asked for: the weights, horizon, state
//! box and terminal option, the caller's overrides of the benchmark
//! conventions, ITOC's horizons and the benchmark problems.

use crate::control::{dlqr, dlqr_cross, Lqr};
use crate::mpqp;
use crate::{check, DesignError, Model, Result};
use nalgebra::{DMatrix, DVector};

/// The terminal constraint of the finite-horizon problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Terminal {
    /// No terminal constraint (MPT's `Tconstraint=0`).
    None,
    /// `x_N` in the maximal admissible set of the LQR loop (`Tconstraint=1`),
    /// the default: the loop then stays feasible.
    #[default]
    LqrInvariant,
}

impl Terminal {
    /// The name in Python: `none` or `lqr_invariant`.
    pub const fn name(self) -> &'static str {
        match self {
            Terminal::None => "none",
            Terminal::LqrInvariant => "lqr_invariant",
        }
    }

    /// The terminal option of a name given by [`Terminal::name`].
    pub fn from_name(name: &str) -> Result<Self> {
        check::named(
            "terminal",
            &[Terminal::None, Terminal::LqrInvariant],
            Terminal::name,
            name,
        )
    }
}

/// Stage constraints `E x_k + L u_k <= M`, `k = 0..N-1` (eq. 1).
#[derive(Debug, Clone, PartialEq)]
pub struct StageConstraints {
    /// `E` (r x n).
    pub e: DMatrix<f64>,
    /// `L` (r x 1), per N.
    pub l: DMatrix<f64>,
    /// `M` (r).
    pub m: DVector<f64>,
}

/// Settings of an explicit MPC design.
#[derive(Debug, Clone, PartialEq)]
pub struct EmpcSettings {
    /// Horizon N (>= 1).
    pub horizon: usize,
    /// State weight `Q` (n x n, PSD).
    pub q: DMatrix<f64>,
    /// Input weight `R` (> 0), 1/N^2.
    pub r: f64,
    /// State-force cross weight `N` (n x 1) of the stage cost
    /// `x' Q x + 2 x' N u + R u^2` (`None`: 0), as the exact sampled ride
    /// cost has ([`crate::laws::ride::ride_cost`]).
    pub cross: Option<DMatrix<f64>>,
    /// Terminal constraint.
    pub terminal: Terminal,
    /// Half widths of the state box `|x_i| <= box_i` (model units, > 0).
    pub state_box: Vec<f64>,
    /// Optional stage constraints.
    pub stage: Option<StageConstraints>,
    /// Settings of the mpQP solver (bounds, coverage check).
    pub mpqp: mpqp::Settings,
}

impl EmpcSettings {
    /// The benchmark problems' conventions (`shared/benchmarks`): `Q` the
    /// OGS default shape (`diag(1, 0.01)` or `diag(1, 1, 0.01, 0.01)`),
    /// `R = 1e-10` (the OGS `R = 1` over `rho_max = 1e10`, §6), the box
    /// `|x_i| <= 1`.
    pub fn benchmark(model: &dyn Model, horizon: usize, terminal: Terminal) -> Self {
        let n = model.order();
        let q = crate::laws::OgsSettings::defaults(model).q;
        Self {
            horizon,
            q,
            r: 1e-10,
            cross: None,
            terminal,
            state_box: vec![1.0; n],
            stage: None,
            mpqp: mpqp::Settings::default(),
        }
    }

    /// The LQR of the stage cost on `(G, H)`: its Riccati solution is the
    /// terminal cost, its gain the terminal set's law and the fallback.
    pub fn lqr(&self, g: &DMatrix<f64>, h: &DMatrix<f64>) -> Result<Lqr> {
        let r = DMatrix::from_element(1, 1, self.r);
        match &self.cross {
            Some(n) => dlqr_cross(g, h, &self.q, &r, n),
            None => dlqr(g, h, &self.q, &r),
        }
    }
}

/// A caller's explicit-MPC request: the horizon and terminal option, and
/// overrides of the benchmark conventions ([`EmpcSettings::benchmark`]);
/// [`EmpcOptions::settings`] resolves them for a model, so Rust and Python
/// give the same controller for the same call.
#[derive(Debug, Clone, PartialEq)]
pub struct EmpcOptions {
    /// Horizon N (>= 1); for ITOC the starting horizon `N0`, default [`ITOC_N0`].
    pub horizon: usize,
    /// Terminal constraint (default [`Terminal::default`]).
    pub terminal: Option<Terminal>,
    /// State weight `Q` (n x n).
    pub q: Option<DMatrix<f64>>,
    /// Input weight `R`, 1/N^2.
    pub r: Option<f64>,
    /// Half widths of the state box, model units: one for every state, or n.
    pub state_box: Option<Vec<f64>>,
    /// Settings of the mpQP solver (bounds, threads).
    pub mpqp: mpqp::Settings,
}

/// ITOC's default starting horizon `N0`, samples (it also defines `X0`).
pub const ITOC_N0: usize = 10;
/// ITOC's default largest horizon, samples.
pub const ITOC_MAX_HORIZON: usize = 30;

/// ITOC's horizons as a caller gives them; `None` takes [`ITOC_N0`] and
/// [`ITOC_MAX_HORIZON`] ([`design_itoc`](super::design_itoc) checks them).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ItocOptions {
    /// Starting horizon `N0`, samples.
    pub n0: Option<usize>,
    /// Largest horizon, samples.
    pub max_horizon: Option<usize>,
}

impl ItocOptions {
    /// The starting horizon, samples.
    pub fn n0(&self) -> usize {
        self.n0.unwrap_or(ITOC_N0)
    }

    /// The largest horizon, samples.
    pub fn max_horizon(&self) -> usize {
        self.max_horizon.unwrap_or(ITOC_MAX_HORIZON)
    }
}

impl EmpcOptions {
    /// The benchmark settings with every given option applied; a state box
    /// of one value holds for every state, of another length than 1 or n it
    /// is an error naming `state_box`.
    pub fn settings(&self, model: &dyn Model) -> Result<EmpcSettings> {
        let n = model.order();
        let mut s = EmpcSettings::benchmark(model, self.horizon, self.terminal.unwrap_or_default());
        if let Some(q) = &self.q {
            s.q = q.clone();
        }
        if let Some(r) = self.r {
            s.r = r;
        }
        match self.state_box.as_deref() {
            None => {}
            Some(&[b]) => s.state_box = vec![b; n],
            Some(b) if b.len() == n => s.state_box = b.to_vec(),
            Some(b) => {
                return Err(DesignError::Shape {
                    name: "state_box",
                    expected: format!("1 or {n} values"),
                    found: (b.len(), 1),
                })
            }
        }
        s.mpqp = self.mpqp.clone();
        Ok(s)
    }
}

/// The explicit-MPC benchmark problems of `shared/benchmarks/empc.json`:
/// name, model order (2 or 4), horizon N, terminal option; all with
/// [`EmpcSettings::benchmark`].
pub const BENCHMARKS: [(&str, usize, usize, Terminal); 9] = [
    ("B2-N5-T1", 2, 5, Terminal::LqrInvariant),
    ("B2-N10-T1", 2, 10, Terminal::LqrInvariant),
    ("B4-N3-T0", 4, 3, Terminal::None),
    ("B4-N5-T0", 4, 5, Terminal::None),
    ("B4-N5-T1", 4, 5, Terminal::LqrInvariant),
    ("B4-N10-T0", 4, 10, Terminal::None),
    ("B4-N10-T1", 4, 10, Terminal::LqrInvariant),
    ("B4-N15-T0", 4, 15, Terminal::None),
    ("B4-N15-T1", 4, 15, Terminal::LqrInvariant),
];
