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

use crate::control::{dlqr, dlqr_cross, Lqr};
use crate::geometry::{max_output_admissible, MoasSettings, Polytope};
use crate::mpqp::{self, MergeReport, Mpqp, Progress, Pwa, Solution};

mod itoc;
mod online;
use crate::{check, DesignError, Model, Result};
pub use itoc::{design_itoc, ItocReport};
use nalgebra::{DMatrix, DVector};
pub use online::{EmpcTables, OnlineSettings, TableOptions};
use suspctl_core::{Evaluation, Status, OUTSIDE};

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
        let q = super::OgsSettings::defaults(model).q;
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
/// [`ITOC_MAX_HORIZON`] ([`design_itoc`] checks them).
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

/// The condensed problem and what is needed to read its solution.
#[derive(Debug, Clone)]
pub struct Condensed {
    /// The mpQP in `th = x_0`, `z = (u_0, .., u_{N-1})` in N.
    pub problem: Mpqp,
    /// Terminal cost `P` (DARE solution).
    pub p: DMatrix<f64>,
    /// Rows of the terminal set `T x_N <= t` (empty for `Terminal::None`).
    pub terminal_rows: usize,
}

/// Smallest half width of the state box, model units: below it the
/// parameter set has no interior the mpQP's tolerances (1e-9) resolve.
pub const MIN_HALF_WIDTH: f64 = 1e-6;

/// Errors, naming `state_box`, unless it has `n` finite half widths of at
/// least [`MIN_HALF_WIDTH`].
fn check_state_box(state_box: &[f64], n: usize) -> Result<()> {
    if state_box.len() == n
        && state_box
            .iter()
            .all(|v| v.is_finite() && *v >= MIN_HALF_WIDTH)
    {
        return Ok(());
    }
    Err(DesignError::Invalid {
        name: "state_box",
        reason: format!(
            "need {n} finite half widths of at least {MIN_HALF_WIDTH}, got {state_box:?}"
        ),
    })
}

/// Condenses the MPC problem of `model` into an mpQP (`x_k = G^k x_0 +
/// sum_j G^(k-1-j) H u_j`): `H = 2 (S_u' Qbar S_u + Rbar)`, `F = 2 S_u'
/// Qbar S_x`, `f = 0`, with the constraints stacked as `A U <= b + B x_0`.
pub fn condense(model: &dyn Model, s: &EmpcSettings) -> Result<Condensed> {
    let n = model.order();
    let nn = s.horizon;
    if nn == 0 || nn > 100 {
        return Err(DesignError::Invalid {
            name: "horizon",
            reason: format!("must be in 1..=100 samples, got {nn}"),
        });
    }
    check::shape("Q", &s.q, n, n, "like the model's state")?;
    check::definite("Q", &s.q, false)?;
    check::positive("R", s.r)?;
    check_state_box(&s.state_box, n)?;
    if let Some(c) = &s.cross {
        check::shape("N (cross weight)", c, n, 1, "n x 1, like the model's state")?;
    }
    let (g, h) = model.discretize()?;
    let u_max = model.params().u_max;
    let lqr = s.lqr(&g, &h)?;
    let p = lqr.s.clone();
    // Powers G^k and the prediction blocks.
    let mut gk = vec![DMatrix::identity(n, n)];
    for k in 1..=nn {
        gk.push(&g * &gk[k - 1]);
    }
    let sx = |k: usize| gk[k].clone();
    let su = |k: usize| {
        let mut m = DMatrix::zeros(n, nn);
        for j in 0..k {
            m.set_column(j, &(&gk[k - 1 - j] * &h).column(0));
        }
        m
    };
    let mut hq = DMatrix::from_diagonal_element(nn, nn, s.r);
    let mut fq = DMatrix::zeros(nn, n);
    for k in 1..=nn {
        let w = if k == nn { &p } else { &s.q };
        let (a, b) = (su(k), sx(k));
        hq += a.transpose() * w * &a;
        fq += a.transpose() * w * &b;
    }
    // The cross terms x_k' N u_k (k < N; x_0 = th): half of U' H U / 2 and of U' F th.
    if let Some(c) = &s.cross {
        for k in 0..nn {
            let (a, b) = (su(k), sx(k));
            let ak = a.transpose() * c; // nn x 1: the row e_k' scaled by x_k's U part
            for j in 0..nn {
                hq[(j, k)] += ak[j];
                hq[(k, j)] += ak[j];
            }
            let bk = c.transpose() * &b; // 1 x n
            for i in 0..n {
                fq[(k, i)] += bk[i];
            }
        }
    }
    // H = 2 (Su' Qbar Su + Rbar), symmetrised against rounding.
    let hq = &hq + hq.transpose();
    let fq = fq * 2.0;
    // Constraints, as rows of A U <= b + B x0.
    let (mut a_rows, mut b_rows, mut bth_rows): (Vec<Vec<f64>>, Vec<f64>, Vec<Vec<f64>>) =
        (vec![], vec![], vec![]);
    let mut add = |a: Vec<f64>, b: f64, bt: Vec<f64>| {
        a_rows.push(a);
        b_rows.push(b);
        bth_rows.push(bt);
    };
    for k in 0..nn {
        for sign in [1.0, -1.0] {
            let mut a = vec![0.0; nn];
            a[k] = sign;
            add(a, u_max, vec![0.0; n]);
        }
    }
    for k in 1..=nn {
        let (a, b) = (su(k), sx(k));
        for i in 0..n {
            for sign in [1.0, -1.0] {
                add(
                    a.row(i).iter().map(|v| sign * v).collect(),
                    s.state_box[i],
                    b.row(i).iter().map(|v| -sign * v).collect(),
                );
            }
        }
    }
    if let Some(st) = &s.stage {
        let rows = st.e.nrows();
        check::shape(
            "E",
            &st.e,
            rows,
            n,
            "stage constraints, one column per state",
        )?;
        check::shape(
            "L",
            &st.l,
            rows,
            1,
            "stage constraints, one column (the force)",
        )?;
        check::shape(
            "M",
            &DMatrix::from_column_slice(st.m.len(), 1, st.m.as_slice()),
            rows,
            1,
            "one bound per row of E",
        )?;
        for k in 0..nn {
            let (a, b) = (su(k), sx(k));
            for i in 0..rows {
                // E (Sx_k x0 + Su_k U) + L u_k <= M.
                let mut row: Vec<f64> = (st.e.row(i) * &a).iter().copied().collect();
                row[k] += st.l[(i, 0)];
                add(
                    row,
                    st.m[i],
                    (-(st.e.row(i) * &b)).iter().copied().collect(),
                );
            }
        }
    }
    let mut terminal_rows = 0;
    if s.terminal == Terminal::LqrInvariant {
        let set = terminal_set(&g, &h, &lqr.k, u_max, &s.state_box)?;
        terminal_rows = set.rows();
        let (a, b) = (su(nn), sx(nn));
        for i in 0..set.rows() {
            let t = set.a().row(i);
            add(
                (t * &a).iter().copied().collect(),
                set.b()[i],
                (-(t * &b)).iter().copied().collect(),
            );
        }
    }
    let m = b_rows.len();
    let a = DMatrix::from_row_iterator(m, nn, a_rows.into_iter().flatten());
    let b_th = DMatrix::from_row_iterator(m, n, bth_rows.into_iter().flatten());
    let hi: Vec<f64> = s.state_box.clone();
    let lo: Vec<f64> = hi.iter().map(|v| -v).collect();
    let problem = Mpqp::new(
        hq,
        DVector::zeros(nn),
        fq,
        a,
        DVector::from_vec(b_rows),
        b_th,
        Polytope::from_box(&lo, &hi)?,
    )?;
    Ok(Condensed {
        problem,
        p,
        terminal_rows,
    })
}

/// The maximal admissible set of `x+ = (G - H K) x` under `|K x| <= u_max`
/// and the state box, `K` (1 x n) the LQR gain of the stage cost ([`EmpcSettings::lqr`]).
pub fn terminal_set(
    g: &DMatrix<f64>,
    h: &DMatrix<f64>,
    k: &DMatrix<f64>,
    u_max: f64,
    state_box: &[f64],
) -> Result<Polytope> {
    let n = g.nrows();
    let acl = g - h * k;
    let mut c = DMatrix::zeros(2 + 2 * n, n);
    let mut d = DVector::zeros(2 + 2 * n);
    c.row_mut(0).copy_from(&k.row(0));
    c.row_mut(1).copy_from(&(-k.row(0)));
    d[0] = u_max;
    d[1] = u_max;
    for i in 0..n {
        c[(2 + 2 * i, i)] = 1.0;
        c[(3 + 2 * i, i)] = -1.0;
        d[2 + 2 * i] = state_box[i];
        d[3 + 2 * i] = state_box[i];
    }
    Ok(max_output_admissible(&acl, &c, &d, MoasSettings::default())?.0)
}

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
