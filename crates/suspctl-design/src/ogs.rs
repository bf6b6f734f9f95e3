//! Optimal gain switching (paper §2): a family of saturation-free LQR gains
//! on nested-or-not exact admissible regions.

use crate::model::QuarterCar;
use crate::polytope::{max_output_admissible, MoasSettings, Polytope};
use crate::sim::{Action, ControlLaw, Demand};
use crate::{check, linalg, DesignError, Result};
use nalgebra::{DMatrix, DVector};
use suspctl_core::{Evaluation, PolytopeLaw};

/// How the weights `rho_1 < ... < rho_m` are chosen.
#[derive(Debug, Clone, PartialEq)]
pub enum RhoSpec {
    /// All `m` weights given, increasing.
    Explicit(Vec<f64>),
    /// First and last given; the rest spaced by eq. (9).
    Ends {
        /// Weight of the outermost (softest) gain.
        rho_1: f64,
        /// Weight of the innermost (hardest) gain.
        rho_m: f64,
    },
    /// `rho_1`: the largest weight whose region holds every `cover` point
    /// scaled by `1 + margin`; `rho_m`: the largest whose region holds every
    /// `last_cover` point (e.g. the vertices of a small box), or, if every
    /// weight up to 1e15 does, the weight beyond which the gain norm changes
    /// by less than 0.1 % (discrete LQR gains converge as rho grows).
    Auto {
        /// States that region 1 must hold (m, m/s).
        cover: Vec<Vec<f64>>,
        /// States that region m must hold.
        last_cover: Vec<Vec<f64>>,
        /// Relative margin on `cover` (e.g. 0.02).
        margin: f64,
    },
}

/// OGS design settings.
#[derive(Debug, Clone, PartialEq)]
pub struct OgsSettings {
    /// State weight shape `Q` (n x n, PSD); the family uses `rho Q`.
    pub q: DMatrix<f64>,
    /// Input weight `R` (> 0), 1/N^2.
    pub r: f64,
    /// Number of gains `m` (>= 1).
    pub m: usize,
    /// Choice of the weights.
    pub rho: RhoSpec,
    /// Optional state constraints `S x <= s` added to every region.
    pub state_constraints: Option<Polytope>,
    /// Settings of the admissible-set computation.
    pub moas: MoasSettings,
}

impl OgsSettings {
    /// The documented defaults for the paper's models: `Q2 = diag(1, 0.01)`,
    /// `Q4 = diag(1, 1, 0.01, 0.01)`, `R = 1`, `m = 5` (2nd order) or 10
    /// (4th), automatic `rho`: region 1 holds the paper's `x0` with a 2 %
    /// margin, region m holds the box `|x_i| <= max(0.1 |x0_i|, floor_i)`
    /// with floors 1 mm and 0.01 m/s.
    pub fn paper(model: &dyn QuarterCar) -> Self {
        let n = model.order();
        let (q, m) = if n == 2 { (vec![1.0, 0.01], 5) } else { (vec![1.0, 1.0, 0.01, 0.01], 10) };
        let x0 = model.paper_x0();
        let half: Vec<f64> = x0.iter().enumerate().map(|(i, v)| (0.1 * v.abs()).max(if i < n / 2 { 1e-3 } else { 1e-2 })).collect();
        Self {
            q: DMatrix::from_diagonal(&DVector::from_vec(q)),
            r: 1.0,
            m,
            rho: RhoSpec::Auto { cover: vec![x0], last_cover: box_vertices(&half), margin: 0.0 },
            state_constraints: None,
            moas: MoasSettings::default(),
        }
    }
}

/// The `2^n` vertices of the box `|x_i| <= half_i`.
pub fn box_vertices(half: &[f64]) -> Vec<Vec<f64>> {
    let n = half.len();
    (0..1usize << n).map(|mask| (0..n).map(|i| if mask >> i & 1 == 1 { half[i] } else { -half[i] }).collect()).collect()
}

/// A designed OGS controller.
#[derive(Debug, Clone)]
pub struct Ogs {
    /// Weights `rho_i`, increasing.
    pub rhos: Vec<f64>,
    /// Gains `k_i` (n each, N per state unit), `u = -k_i x`.
    pub gains: Vec<DVector<f64>>,
    /// Regions `Gamma_i`, irredundant.
    pub regions: Vec<Polytope>,
    /// Horizon at which each `Gamma_i` was finitely determined.
    pub horizons: Vec<usize>,
    /// `nested[i]`: whether `Gamma_{i+2} ⊆ Gamma_{i+1}` (1-based), i.e. each consecutive pair.
    pub nested: Vec<bool>,
    /// Force bound, N.
    pub u_max: f64,
    /// Whether every region is symmetric about the origin, so that the
    /// tables below keep one row of each pair `+-a x <= b`.
    pub symmetric: bool,
    /// All regions' facet rows, row-major (the core's `PolytopeLaw` layout).
    pub facets: Vec<f64>,
    /// All regions' facet offsets.
    pub offsets: Vec<f64>,
    /// Region `i` owns facets `starts[i]..starts[i+1]`.
    pub starts: Vec<u32>,
    /// Gains, `n` per region, concatenated.
    pub gains_flat: Vec<f64>,
}

/// Loop data for one weight.
struct Loop {
    k: DVector<f64>,
    acl: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DVector<f64>,
}

fn lqr_loop(g: &DMatrix<f64>, h: &DMatrix<f64>, s: &OgsSettings, rho: f64, u_max: f64) -> Result<Loop> {
    let lqr = linalg::dlqr(g, h, &(&s.q * rho), &DMatrix::from_element(1, 1, s.r))?;
    let k = lqr.k.row(0).transpose();
    let acl = g - h * lqr.k;
    let n = g.nrows();
    let extra = s.state_constraints.as_ref().map_or(0, Polytope::rows);
    let mut c = DMatrix::zeros(2 + extra, n);
    c.row_mut(0).copy_from(&k.transpose());
    c.row_mut(1).copy_from(&(-k.transpose()));
    let mut d = DVector::from_element(2 + extra, u_max);
    if let Some(sc) = &s.state_constraints {
        c.view_mut((2, 0), (extra, n)).copy_from(&sc.a);
        d.rows_mut(2, extra).copy_from(&sc.b);
    }
    Ok(Loop { k, acl, c, d })
}

/// Exact membership of every point of `pts` in the maximal admissible set
/// of a loop, without building it: simulate until a point enters the
/// invariant ellipsoid `{x' P x <= gamma}` inside every constraint (`P`
/// from the discrete Lyapunov equation of the loop, solved once), failing
/// at the first violated constraint.
fn admissible(l: &Loop, pts: impl IntoIterator<Item = Vec<f64>>) -> Result<bool> {
    let n = l.acl.nrows();
    let p = linalg::dlyap(&l.acl.transpose(), &DMatrix::identity(n, n))?;
    let pinv = p.clone().try_inverse().ok_or_else(|| DesignError::Singular("Lyapunov matrix of the loop is singular".into()))?;
    let gamma = (0..l.c.nrows())
        .map(|i| {
            let ci = l.c.row(i);
            l.d[i] * l.d[i] / (ci * &pinv * ci.transpose())[0]
        })
        .fold(f64::INFINITY, f64::min);
    'points: for x in pts {
        let mut x = DVector::from_vec(x);
        for _ in 0..1_000_000 {
            if (&l.c * &x - &l.d).iter().any(|&s| s > 1e-12 * l.d.amax()) {
                return Ok(false);
            }
            if (x.transpose() * &p * &x)[0] <= gamma {
                continue 'points;
            }
            x = &l.acl * x;
        }
        return Err(DesignError::NoConvergence("admissibility test: the loop did not converge in 1e6 steps".into()));
    }
    Ok(true)
}

/// Largest `rho` in `[lo, hi]` (log-bisection) for which `ok(rho)` holds,
/// assuming `ok` holds below some threshold and fails above it.
fn largest_rho(lo: f64, hi: f64, mut ok: impl FnMut(f64) -> Result<bool>, what: &str) -> Result<f64> {
    if !ok(lo)? {
        return Err(DesignError::Invalid { name: "rho", reason: format!("{what}: not possible even with rho = {lo:e}") });
    }
    if ok(hi)? {
        return Ok(hi);
    }
    let (mut a, mut b) = (lo.ln(), hi.ln());
    while b - a > 1e-4 {
        let mid = 0.5 * (a + b);
        if ok(mid.exp())? {
            a = mid;
        } else {
            b = mid;
        }
    }
    Ok(a.exp())
}

/// Bracket of the automatic `rho` search.
const RHO_RANGE: (f64, f64) = (1e-3, 1e15);

/// Designs OGS for `model` (its ZOH discretisation, `u_max`).
pub fn design_ogs(model: &dyn QuarterCar, s: &OgsSettings) -> Result<Ogs> {
    let n = model.order();
    check::shape("Q", &s.q, n, n, "like the model's state")?;
    check::positive("R", s.r)?;
    if s.m == 0 {
        return Err(DesignError::Invalid { name: "m", reason: "need at least one gain".into() });
    }
    let (g, h) = model.discretize()?;
    let u_max = model.params().u_max;
    let norm_k = |rho: f64| -> Result<f64> { Ok(lqr_loop(&g, &h, s, rho, u_max)?.k.norm()) };
    let rhos = match &s.rho {
        RhoSpec::Explicit(r) => {
            if r.len() != s.m || r.iter().any(|v| !(v.is_finite() && *v > 0.0)) || r.windows(2).any(|w| w[1] <= w[0]) {
                return Err(DesignError::Invalid { name: "rho", reason: format!("need {} finite, positive, increasing weights", s.m) });
            }
            r.clone()
        }
        RhoSpec::Ends { rho_1, rho_m } => spaced(*rho_1, *rho_m, s.m, &norm_k)?,
        RhoSpec::Auto { cover, last_cover, margin } => {
            for p in cover.iter().chain(last_cover) {
                if p.len() != n || p.iter().any(|v| !v.is_finite()) {
                    return Err(DesignError::Invalid { name: "cover", reason: format!("every point needs {n} finite entries") });
                }
            }
            let covers = |pts: &[Vec<f64>], scale: f64, rho: f64| -> Result<bool> {
                let l = lqr_loop(&g, &h, s, rho, u_max)?;
                admissible(&l, pts.iter().map(|p| p.iter().map(|v| v * scale).collect()))
            };
            let rho_1 = largest_rho(RHO_RANGE.0, RHO_RANGE.1, |r| covers(cover, 1.0 + margin, r), "region 1 must hold the cover set")?;
            let mut rho_m = largest_rho(RHO_RANGE.0, RHO_RANGE.1, |r| covers(last_cover, 1.0, r), "region m must hold the last cover set")?;
            if rho_m >= RHO_RANGE.1 {
                // Discrete LQR gains converge as rho grows (cheap-control limit):
                // stop where a larger weight no longer changes the gain by 0.1 %.
                let limit = norm_k(RHO_RANGE.1)?;
                if norm_k(rho_1)? < 0.999 * limit {
                    rho_m = largest_rho(rho_1, RHO_RANGE.1, |r| Ok(norm_k(r)? < 0.999 * limit), "gain limit")?;
                }
            }
            if s.m > 1 && rho_m <= rho_1 * (1.0 + 1e-3) {
                return Err(DesignError::Invalid {
                    name: "last_cover",
                    reason: format!("the last cover set needs rho <= {rho_m:e}, not above rho_1 = {rho_1:e}: make it smaller than the cover set"),
                });
            }
            spaced(rho_1, rho_m, s.m, &norm_k)?
        }
    };
    let mut gains = Vec::new();
    let mut regions = Vec::new();
    let mut horizons = Vec::new();
    for &rho in &rhos {
        let l = lqr_loop(&g, &h, s, rho, u_max)?;
        let (set, t) = max_output_admissible(&l.acl, &l.c, &l.d, s.moas)?;
        gains.push(l.k);
        regions.push(set);
        horizons.push(t);
    }
    let mut nested = Vec::new();
    for w in regions.windows(2) {
        nested.push(w[0].contains(&w[1])?);
    }
    let halves: Vec<Option<Vec<usize>>> = regions.iter().map(symmetric_half).collect();
    let symmetric = halves.iter().all(Option::is_some);
    let mut facets = Vec::new();
    let mut offsets = Vec::new();
    let mut starts = vec![0u32];
    for (r, half) in regions.iter().zip(halves) {
        let rows = if symmetric { half.unwrap_or_default() } else { (0..r.rows()).collect() };
        for i in rows {
            facets.extend(r.a.row(i).iter());
            offsets.push(r.b[i]);
        }
        starts.push(offsets.len() as u32);
    }
    let gains_flat = gains.iter().flat_map(|k| k.iter().copied()).collect();
    Ok(Ogs { rhos, gains, regions, horizons, nested, u_max, symmetric, facets, offsets, starts, gains_flat })
}

/// One row of each pair `a x <= b`, `-a x <= b` if every row of `p` has its
/// mirror (to 1e-9), else `None`.
fn symmetric_half(p: &Polytope) -> Option<Vec<usize>> {
    let mut paired = vec![false; p.rows()];
    let mut half = Vec::new();
    for j in 0..p.rows() {
        if paired[j] {
            continue;
        }
        let mirror = (j + 1..p.rows()).find(|&k| {
            !paired[k] && (p.a.row(j) + p.a.row(k)).amax() <= 1e-9 && (p.b[j] - p.b[k]).abs() <= 1e-9 * p.b[j].abs().max(1.0)
        })?;
        paired[j] = true;
        paired[mirror] = true;
        half.push(j);
    }
    Some(half)
}

/// `m` weights from `rho_1` to `rho_m` whose gain norms grow by a constant
/// ratio (eq. 9 with exponent `1/(m-1)`), each found by log-bisection.
fn spaced(rho_1: f64, rho_m: f64, m: usize, norm_k: &dyn Fn(f64) -> Result<f64>) -> Result<Vec<f64>> {
    if !(rho_1 > 0.0 && rho_m.is_finite() && rho_m >= rho_1) {
        return Err(DesignError::Invalid { name: "rho", reason: format!("need 0 < rho_1 <= rho_m, got {rho_1:e}, {rho_m:e}") });
    }
    if m == 1 {
        return Ok(vec![rho_1]);
    }
    let (k1, km) = (norm_k(rho_1)?, norm_k(rho_m)?);
    let mut out = vec![rho_1];
    for i in 1..m - 1 {
        let target = k1 * (km / k1).powf(i as f64 / (m - 1) as f64);
        let (mut a, mut b) = (rho_1.ln(), rho_m.ln());
        for _ in 0..200 {
            let mid = 0.5 * (a + b);
            if norm_k(mid.exp())? < target {
                a = mid;
            } else {
                b = mid;
            }
            if b - a < 1e-12 {
                break;
            }
        }
        out.push((0.5 * (a + b)).exp());
    }
    out.push(rho_m);
    Ok(out)
}

impl Ogs {
    /// The on-line law over this controller's tables (no copy).
    pub fn law(&self) -> Result<PolytopeLaw<'_, f64>> {
        let n = self.gains[0].len();
        Ok(PolytopeLaw::new(n, self.u_max, &self.facets, &self.offsets, &self.starts, &self.gains_flat)?.symmetric(self.symmetric))
    }

    /// `u` (N) and region at state `x`, as the on-line core computes them.
    pub fn evaluate(&self, x: &[f64]) -> Result<Evaluation<f64>> {
        Ok(self.law()?.evaluate(x)?)
    }
}

impl ControlLaw for Ogs {
    fn demand(&self, x: &[f64]) -> Result<Demand> {
        let e = self.evaluate(x)?;
        Ok(Demand { action: Action::Force(e.u), region: Some(crate::sim::region_index(&e)) })
    }
}

