//! The OGS weights: eq. (9) spacing and the automatic choice of `rho_1`
//! and `rho_m` from the states the regions must hold.

use super::{lqr_loop, Loop, OgsSettings};
use crate::control::dlyap;
use crate::{DesignError, Result};
use nalgebra::{DMatrix, DVector};

/// Bracket of the automatic `rho` search.
pub(super) const RHO_RANGE: (f64, f64) = (1e-3, 1e15);

/// Whether the points of a cover lie in a loop's maximal admissible set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Admissible {
    /// Every point is in the set (exact).
    Yes,
    /// A point violates a constraint (exact).
    No,
    /// No violation within the sample cap, but a point has not yet entered
    /// the invariant ellipsoid: the loop is too slow to decide.
    Undecided,
}

/// Decides whether every point of `pts` (scaled by `scale`) lies in the
/// maximal admissible set of the loop, without building the set: simulate
/// until a point enters the invariant ellipsoid `{x' P x <= gamma}` inside
/// every constraint (`P` from the loop's discrete Lyapunov equation,
/// solved once), failing at the first violated constraint. Bounded by
/// `max_steps` samples per point.
pub(super) fn admissible(
    l: &Loop,
    pts: &[Vec<f64>],
    scale: f64,
    max_steps: usize,
) -> Result<Admissible> {
    let n = l.acl.nrows();
    let p = dlyap(&l.acl.transpose(), &DMatrix::identity(n, n))?;
    let pinv = p
        .clone()
        .try_inverse()
        .ok_or_else(|| DesignError::Singular("Lyapunov matrix of the loop is singular".into()))?;
    let gamma = (0..l.c.nrows())
        .map(|i| {
            let ci = l.c.row(i);
            l.d[i] * l.d[i] / (ci * &pinv * ci.transpose())[0]
        })
        .fold(f64::INFINITY, f64::min);
    let mut verdict = Admissible::Yes;
    'points: for x in pts {
        let mut x = DVector::from_iterator(n, x.iter().map(|v| v * scale));
        for _ in 0..=max_steps {
            if (&l.c * &x - &l.d).iter().any(|&s| s > 1e-12 * l.d.amax()) {
                return Ok(Admissible::No);
            }
            if (x.transpose() * &p * &x)[0] <= gamma {
                continue 'points;
            }
            x = &l.acl * x;
        }
        verdict = Admissible::Undecided;
    }
    Ok(verdict)
}

/// Largest `rho` in `[lo, hi]` (log-bisection to 1e-4 in `ln rho`) for
/// which `ok(rho)` holds, assuming `ok` holds below some threshold and
/// fails above it.
fn largest_rho(
    lo: f64,
    hi: f64,
    mut ok: impl FnMut(f64) -> Result<bool>,
    name: &'static str,
    what: &str,
) -> Result<f64> {
    if !ok(lo)? {
        return Err(DesignError::Invalid {
            name,
            reason: format!("{what}: not possible even with rho = {lo:e}"),
        });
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

/// The largest weight whose region holds `pts` scaled by `scale`. The
/// bisection takes an undecided test (a slow loop) as a pass; the weight it
/// ends at must then be decided exactly, or the cover is reported as too
/// large to decide within the sample cap.
fn largest_covering(
    g: &DMatrix<f64>,
    h: &DMatrix<f64>,
    s: &OgsSettings,
    pts: &[Vec<f64>],
    scale: f64,
    u_max: f64,
    name: &'static str,
) -> Result<f64> {
    let cap = s.moas.max_steps;
    let test = |rho: f64| admissible(&lqr_loop(g, h, s, rho, u_max)?, pts, scale, cap);
    // The cover is scaled by 1 + margin: say so, the margin may be what is too large.
    let scaled = if scale > 1.0 {
        format!(" scaled by 1 + margin = {scale:e}")
    } else {
        String::new()
    };
    let what = format!(
        "no weight rho in [{:e}, {:e}] gives a region that holds every {name} point{scaled}",
        RHO_RANGE.0, RHO_RANGE.1
    );
    let rho = largest_rho(
        RHO_RANGE.0,
        RHO_RANGE.1,
        |r| Ok(test(r)? != Admissible::No),
        name,
        &what,
    )?;
    if test(rho)? == Admissible::Undecided {
        return Err(DesignError::Invalid {
            name,
            reason: format!(
                "at rho = {rho:e} the loop takes more than {cap} samples (moas.max_steps) to bring these states into its invariant set, \
                 so their admissibility cannot be decided: use smaller states, or raise max_steps"
            ),
        });
    }
    Ok(rho)
}

/// `(rho_1, rho_m)` chosen from the cover sets (see [`super::RhoSpec::Auto`]).
pub(super) fn automatic(
    g: &DMatrix<f64>,
    h: &DMatrix<f64>,
    s: &OgsSettings,
    cover: &[Vec<f64>],
    last_cover: &[Vec<f64>],
    margin: f64,
    u_max: f64,
) -> Result<(f64, f64)> {
    let n = g.nrows();
    for p in cover.iter().chain(last_cover) {
        if p.len() != n || p.iter().any(|v| !v.is_finite()) {
            return Err(DesignError::Invalid {
                name: "cover",
                reason: format!("every point needs {n} finite entries"),
            });
        }
    }
    if !(margin.is_finite() && margin >= 0.0) {
        return Err(DesignError::Invalid {
            name: "margin",
            reason: format!("must be finite and >= 0, got {margin}"),
        });
    }
    let norm_k = |rho: f64| -> Result<f64> { Ok(lqr_loop(g, h, s, rho, u_max)?.k.norm()) };
    let rho_1 = largest_covering(g, h, s, cover, 1.0 + margin, u_max, "cover")?;
    let mut rho_m = largest_covering(g, h, s, last_cover, 1.0, u_max, "last_cover")?;
    if rho_m >= RHO_RANGE.1 {
        // Discrete LQR gains converge as rho grows (cheap-control limit):
        // stop where a larger weight no longer changes the gain by 0.1 %.
        let limit = norm_k(RHO_RANGE.1)?;
        if norm_k(rho_1)? < 0.999 * limit {
            rho_m = largest_rho(
                rho_1,
                RHO_RANGE.1,
                |r| Ok(norm_k(r)? < 0.999 * limit),
                "rho",
                "gain limit",
            )?;
        }
    }
    if s.m > 1 && rho_m <= rho_1 * (1.0 + 1e-3) {
        return Err(DesignError::Invalid {
            name: "last_cover",
            reason: format!("the last cover set needs rho <= {rho_m:e}, not above rho_1 = {rho_1:e}: make it smaller than the cover set"),
        });
    }
    Ok((rho_1, rho_m))
}

/// `m` weights from `rho_1` to `rho_m` whose gain norms grow by a constant
/// ratio (eq. 9 with exponent `1/(m-1)`), each found by log-bisection.
pub(super) fn spaced(
    rho_1: f64,
    rho_m: f64,
    m: usize,
    norm_k: &dyn Fn(f64) -> Result<f64>,
) -> Result<Vec<f64>> {
    if !(rho_1 > 0.0 && rho_m.is_finite() && rho_m >= rho_1) {
        return Err(DesignError::Invalid {
            name: "rho",
            reason: format!("need 0 < rho_1 <= rho_m, got {rho_1:e}, {rho_m:e}"),
        });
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
