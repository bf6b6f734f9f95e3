//! Optimal gain switching (paper §2, after Yoshida): a family of
//! saturation-free LQR gains on exact admissible regions, nested or not.

mod rho;

use crate::control::{dlqr, dlqr_cross};
use crate::export::LawTables;
use crate::geometry::{max_output_admissible, MoasSettings, Polytope};
use crate::{check, DesignError, Model, Result};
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
    /// by less than a thousandth of itself (discrete LQR gains converge as rho grows).
    /// Each test is exact and bounded by `moas.max_steps` samples per point.
    Auto {
        /// States that region 1 must hold (m, m/s).
        cover: Vec<Vec<f64>>,
        /// States that region m must hold.
        last_cover: Vec<Vec<f64>>,
        /// Relative margin on `cover` (>= 0, e.g. 0.02).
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
    /// Optional state-force cross weight `N` (n x 1): the family's cost is
    /// `rho (x' Q x + 2 x' N u) + R u^2`, which needs `[rho Q, rho N; rho N', R] >= 0`
    /// (every `rho <= 1` when `[Q N; N' R] >= 0`, as for a ride cost).
    pub cross: Option<DMatrix<f64>>,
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
    /// The documented defaults: `Q = diag(1, 0.01)` (2 states) or
    /// `diag(1, .., 1, 0.01, .., 0.01)` (positions, then velocities), `R = 1`,
    /// `m = 5` (2 states) or 10, automatic `rho`: region 1 holds the model's
    /// initial state `x0`, region m holds the box
    /// `|x_i| <= max(0.1 |x0_i|, floor_i)` with floors 1 mm and 0.01 m/s.
    pub fn defaults(model: &dyn Model) -> Self {
        let n = model.order();
        let half = n / 2;
        let q: Vec<f64> = (0..n)
            .map(|i| if i < half.max(1) { 1.0 } else { 0.01 })
            .collect();
        let m = if n == 2 { 5 } else { 10 };
        let x0 = model.x0();
        let small: Vec<f64> = x0
            .iter()
            .enumerate()
            .map(|(i, v)| (0.1 * v.abs()).max(if i < half { 1e-3 } else { 1e-2 }))
            .collect();
        Self {
            q: DMatrix::from_diagonal(&DVector::from_vec(q)),
            r: 1.0,
            cross: None,
            m,
            rho: RhoSpec::Auto {
                cover: vec![x0],
                last_cover: box_vertices(&small),
                margin: 0.0,
            },
            state_constraints: None,
            moas: MoasSettings::default(),
        }
    }
}

/// The user-facing choices of an OGS design, each `None` for its default
/// (the Python `design_ogs` arguments): resolved by [`OgsOptions::settings`],
/// so Rust and Python give the same controller for the same call.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OgsOptions {
    /// State weight shape `Q` (n x n).
    pub q: Option<DMatrix<f64>>,
    /// Input weight `R`, 1/N^2.
    pub r: Option<f64>,
    /// Number of gains `m`.
    pub m: Option<usize>,
    /// All `m` weights.
    pub rho: Option<Vec<f64>>,
    /// `(rho_1, rho_m)`, the rest spaced by eq. (9).
    pub rho_range: Option<(f64, f64)>,
    /// States region 1 must hold (automatic weights only).
    pub cover: Option<Vec<Vec<f64>>>,
    /// States region m must hold (automatic weights only).
    pub last_cover: Option<Vec<Vec<f64>>>,
    /// Relative margin on `cover` (automatic weights only).
    pub margin: Option<f64>,
    /// Extra constraints `S x <= s` on every region.
    pub state_constraints: Option<Polytope>,
}

impl OgsOptions {
    /// The settings: [`OgsSettings::defaults`] with every given option
    /// applied. `rho` and `rho_range` exclude each other and the cover
    /// options, which only steer the automatic choice.
    pub fn settings(&self, model: &dyn Model) -> Result<OgsSettings> {
        let mut s = OgsSettings::defaults(model);
        if let Some(q) = &self.q {
            s.q = q.clone();
        }
        if let Some(r) = self.r {
            s.r = r;
        }
        if let Some(m) = self.m {
            s.m = m;
        }
        s.state_constraints.clone_from(&self.state_constraints);
        let automatic = self.cover.is_some() || self.last_cover.is_some() || self.margin.is_some();
        match (&self.rho, self.rho_range) {
            (Some(_), Some(_)) => return Err(DesignError::Invalid { name: "rho", reason: "give either rho (all weights) or rho_range, not both".into() }),
            (Some(_), None) | (None, Some(_)) if automatic => {
                return Err(DesignError::Invalid { name: "cover", reason: "cover, last_cover and margin steer the automatic weights; they cannot be combined with rho or rho_range".into() })
            }
            (Some(r), None) => {
                if self.m.is_some_and(|m| m != r.len()) {
                    return Err(DesignError::Invalid { name: "rho", reason: format!("{} weights given for m = {}", r.len(), s.m) });
                }
                s.m = r.len();
                s.rho = RhoSpec::Explicit(r.clone());
            }
            (None, Some((rho_1, rho_m))) => s.rho = RhoSpec::Ends { rho_1, rho_m },
            (None, None) => {
                if let RhoSpec::Auto { cover, last_cover, margin } = &mut s.rho {
                    if let Some(c) = &self.cover {
                        cover.clone_from(c);
                    }
                    if let Some(c) = &self.last_cover {
                        last_cover.clone_from(c);
                    }
                    if let Some(v) = self.margin {
                        *margin = v;
                    }
                }
            }
        }
        Ok(s)
    }
}

/// The `2^n` vertices of the box `|x_i| <= half_i`.
pub fn box_vertices(half: &[f64]) -> Vec<Vec<f64>> {
    let n = half.len();
    (0..1usize << n)
        .map(|mask| {
            (0..n)
                .map(|i| {
                    if mask >> i & 1 == 1 {
                        half[i]
                    } else {
                        -half[i]
                    }
                })
                .collect()
        })
        .collect()
}

/// A designed OGS controller. Read-only: every view is derived from the
/// design, so the regions, the gains and the on-line tables cannot drift.
#[derive(Debug, Clone)]
pub struct Ogs {
    rhos: Vec<f64>,
    gains: Vec<DVector<f64>>,
    regions: Vec<Polytope>,
    horizons: Vec<usize>,
    nested: Vec<bool>,
    u_max: f64,
    symmetric: bool,
    /// The on-line tables (the core's `PolytopeLaw` layout), built once from
    /// `regions` and `gains` so that [`Ogs::law`] borrows without copying.
    facets: Vec<f64>,
    offsets: Vec<f64>,
    starts: Vec<u32>,
    gain_table: Vec<f64>,
}

/// Loop data for one weight: gain, closed loop, output constraints `C x <= d`.
pub(super) struct Loop {
    k: DVector<f64>,
    acl: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DVector<f64>,
}

fn lqr_loop(
    g: &DMatrix<f64>,
    h: &DMatrix<f64>,
    s: &OgsSettings,
    rho: f64,
    u_max: f64,
) -> Result<Loop> {
    let r = DMatrix::from_element(1, 1, s.r);
    let lqr = match &s.cross {
        Some(n) => dlqr_cross(g, h, &(&s.q * rho), &r, &(n * rho))?,
        None => dlqr(g, h, &(&s.q * rho), &r)?,
    };
    let k = lqr.k.row(0).transpose();
    let acl = g - h * lqr.k;
    let n = g.nrows();
    let extra = s.state_constraints.as_ref().map_or(0, Polytope::rows);
    let mut c = DMatrix::zeros(2 + extra, n);
    c.row_mut(0).copy_from(&k.transpose());
    c.row_mut(1).copy_from(&(-k.transpose()));
    let mut d = DVector::from_element(2 + extra, u_max);
    if let Some(sc) = &s.state_constraints {
        c.view_mut((2, 0), (extra, n)).copy_from(sc.a());
        d.rows_mut(2, extra).copy_from(sc.b());
    }
    Ok(Loop { k, acl, c, d })
}

/// Designs OGS for `model` (its ZOH discretisation, `u_max`).
pub fn design_ogs(model: &dyn Model, s: &OgsSettings) -> Result<Ogs> {
    let n = model.order();
    check::shape("Q", &s.q, n, n, "like the model's state")?;
    check::definite("Q", &s.q, false)?;
    check::positive("R", s.r)?;
    if let Some(n) = &s.cross {
        check::shape("N", n, model.order(), 1, "n x 1 (the cross weight)")?;
    }
    if s.m == 0 {
        return Err(DesignError::Invalid {
            name: "m",
            reason: "need at least one gain".into(),
        });
    }
    if let Some(sc) = &s.state_constraints {
        if sc.dim() != n {
            return Err(DesignError::Shape {
                name: "state_constraints",
                expected: format!("{n} columns (like the state)"),
                found: (sc.rows(), sc.dim()),
            });
        }
    }
    let (g, h) = model.discretize()?;
    let u_max = model.params().u_max;
    let norm_k = |rho: f64| -> Result<f64> { Ok(lqr_loop(&g, &h, s, rho, u_max)?.k.norm()) };
    let rhos = match &s.rho {
        RhoSpec::Explicit(r) => {
            if r.len() != s.m
                || r.iter().any(|v| !(v.is_finite() && *v > 0.0))
                || r.windows(2).any(|w| w[1] <= w[0])
            {
                return Err(DesignError::Invalid {
                    name: "rho",
                    reason: format!("need {} finite, positive, increasing weights", s.m),
                });
            }
            r.clone()
        }
        RhoSpec::Ends { rho_1, rho_m } => rho::spaced(*rho_1, *rho_m, s.m, &norm_k)?,
        RhoSpec::Auto {
            cover,
            last_cover,
            margin,
        } => {
            let (rho_1, rho_m) = rho::automatic(&g, &h, s, cover, last_cover, *margin, u_max)?;
            rho::spaced(rho_1, rho_m, s.m, &norm_k)?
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
    let nested = regions
        .windows(2)
        .map(|w| w[0].contains(&w[1]))
        .collect::<Result<Vec<_>>>()?;
    let halves: Vec<Option<Vec<usize>>> = regions.iter().map(symmetric_half).collect();
    let symmetric = halves.iter().all(Option::is_some);
    let (mut facets, mut offsets, mut starts) = (Vec::new(), Vec::new(), vec![0u32]);
    for (r, half) in regions.iter().zip(halves) {
        let rows = if symmetric {
            half.unwrap_or_default()
        } else {
            (0..r.rows()).collect()
        };
        for i in rows {
            facets.extend(r.a().row(i).iter());
            offsets.push(r.b()[i]);
        }
        starts.push(offsets.len() as u32);
    }
    let gain_table = gains.iter().flat_map(|k| k.iter().copied()).collect();
    Ok(Ogs {
        rhos,
        gains,
        regions,
        horizons,
        nested,
        u_max,
        symmetric,
        facets,
        offsets,
        starts,
        gain_table,
    })
}

/// One row of each pair `a x <= b`, `-a x <= b` if every row of `p` has its
/// mirror (to 1e-9), else `None`.
fn symmetric_half(p: &Polytope) -> Option<Vec<usize>> {
    let (a, b) = (p.a(), p.b());
    let mut paired = vec![false; p.rows()];
    let mut half = Vec::new();
    for j in 0..p.rows() {
        if paired[j] {
            continue;
        }
        let mirror = (j + 1..p.rows()).find(|&k| {
            !paired[k]
                && (a.row(j) + a.row(k)).amax() <= 1e-9
                && (b[j] - b[k]).abs() <= 1e-9 * b[j].abs().max(1.0)
        })?;
        paired[j] = true;
        paired[mirror] = true;
        half.push(j);
    }
    Some(half)
}

impl Ogs {
    /// Weights `rho_i`, increasing.
    pub fn rhos(&self) -> &[f64] {
        &self.rhos
    }

    /// Gains `k_i` (n each, N per state unit), `u = -k_i x`.
    pub fn gains(&self) -> &[DVector<f64>] {
        &self.gains
    }

    /// Regions `Gamma_i`, irredundant.
    pub fn regions(&self) -> &[Polytope] {
        &self.regions
    }

    /// Horizon at which each `Gamma_i` was finitely determined.
    pub fn horizons(&self) -> &[usize] {
        &self.horizons
    }

    /// `nested()[i]`: whether `Gamma_{i+2}` lies in `Gamma_{i+1}` (1-based), per consecutive pair.
    pub fn nested(&self) -> &[bool] {
        &self.nested
    }

    /// Force bound, N.
    pub fn u_max(&self) -> f64 {
        self.u_max
    }

    /// Whether every region is symmetric about the origin, so that the
    /// on-line tables keep one row of each pair `+-a x <= b`.
    pub fn symmetric(&self) -> bool {
        self.symmetric
    }

    /// The on-line law over this controller's tables (no copy).
    pub fn law(&self) -> Result<PolytopeLaw<'_, f64>> {
        let n = self.gains[0].len();
        Ok(PolytopeLaw::new(
            n,
            self.u_max,
            &self.facets,
            &self.offsets,
            &self.starts,
            &self.gain_table,
        )?
        .symmetric(self.symmetric))
    }

    /// `u` (N) and region at state `x`, as the on-line core computes them.
    pub fn evaluate(&self, x: &[f64]) -> Result<Evaluation<f64>> {
        Ok(self.law()?.evaluate(x)?)
    }

    /// The law's arrays in the core's layout, for export.
    pub fn tables(&self) -> LawTables<'_> {
        LawTables::Polytopes {
            starts: &self.starts,
            facets: &self.facets,
            offsets: &self.offsets,
            gains: &self.gain_table,
            nested: self.nested.iter().all(|&b| b),
            symmetric: self.symmetric,
        }
    }
}
