//! Automatic `R_1` for dVSC (the paper's "most burdensome step", §3): a
//! sequence of semidefinite programs solved with Clarabel's PSD cone.
//!
//! `R_p` depends linearly on `R_1` (through `Q_1` and the Lyapunov
//! equations) and the levels `c_p` are homogeneous, so with the levels of
//! the current iterate held fixed every requirement is a linear matrix
//! inequality in `R_1`:
//! - `Q_1(R_1) >= s I` (scaled),
//! - `R_{p+1}/c_{p+1} - R_p/c_p >= s I` (nesting, eq. 22),
//! - `[R_p, k_p'; k_p, u_max^2 / c_p] >= 0` (the new level is at least `c_p`),
//! - `x' R_1 x <= c_1` for every state to cover, and `trace R_1` fixed.
//!
//! Each round maximises the margin `s`, then recomputes the levels by eq.
//! (20) and re-checks every condition exactly; it stops when they hold, when
//! the best margin is not positive (no `R_1` near the iterate exists), or at
//! the round cap.

use super::{nesting, DvscSettings, Subcontrollers};
use crate::control::linalg::min_eig;
use crate::control::lyap;
use crate::solver::{csc, solve, Cone, Outcome};
use crate::{DesignError, Model, Result};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{NonnegativeConeT, PSDTriangleConeT, ZeroConeT};
use nalgebra::{DMatrix, DVector};

/// Settings of [`search_r1`].
#[derive(Debug, Clone, PartialEq)]
pub struct R1Search {
    /// States that `G_1` must contain (m, m/s).
    pub cover: Vec<Vec<f64>>,
    /// Largest number of SDP rounds. Default [`super::R1_MAX_ROUNDS`].
    pub max_rounds: usize,
}

impl R1Search {
    /// A search for `cover` in `max_rounds` rounds (`None`: the default).
    pub fn new(cover: Vec<Vec<f64>>, max_rounds: Option<usize>) -> Self {
        Self {
            cover,
            max_rounds: max_rounds.unwrap_or(super::R1_MAX_ROUNDS),
        }
    }
}

/// The outcome of [`search_r1`].
#[derive(Debug, Clone, PartialEq)]
pub enum R1Outcome {
    /// A valid `R_1`: `Q_1 > 0`, the cover inside `G_1`, every nesting matrix (22) > 0.
    Found {
        /// The shape matrix.
        r1: DMatrix<f64>,
        /// SDP rounds used (0: the starting point was already valid).
        rounds: usize,
    },
    /// No valid `R_1` found; why.
    NotFound(String),
}

/// Upper-triangle coordinates `(i, j)`, `i <= j`, in Clarabel's svec order.
fn triangle(n: usize) -> Vec<(usize, usize)> {
    (0..n).flat_map(|j| (0..=j).map(move |i| (i, j))).collect()
}

fn basis(n: usize, (i, j): (usize, usize)) -> DMatrix<f64> {
    let mut e = DMatrix::zeros(n, n);
    e[(i, j)] = 1.0;
    e[(j, i)] = 1.0;
    e
}

/// `svec` of a symmetric matrix: upper triangle by columns, off-diagonals times sqrt 2.
fn svec(m: &DMatrix<f64>) -> Vec<f64> {
    triangle(m.nrows())
        .into_iter()
        .map(|(i, j)| {
            if i == j {
                m[(i, j)]
            } else {
                m[(i, j)] * std::f64::consts::SQRT_2
            }
        })
        .collect()
}

/// One linear matrix inequality `F0 + sum y_i F_i >= 0` in the variables `y`.
struct Lmi {
    f0: DMatrix<f64>,
    fi: Vec<DMatrix<f64>>,
}

/// Checks the three conditions exactly for the ellipsoids of one `R_1`;
/// `None` if they hold, else the first failure.
fn violation(
    q1: &DMatrix<f64>,
    shapes: &[DMatrix<f64>],
    levels: &[f64],
    cover: &[Vec<f64>],
) -> Result<Option<String>> {
    if min_eig(q1)? <= 0.0 {
        return Ok(Some("Q_1 is not positive definite".into()));
    }
    for x in cover {
        let x = DVector::from_column_slice(x);
        if (x.transpose() * &shapes[0] * &x)[0] > levels[0] {
            return Ok(Some("a cover state is outside G_1".into()));
        }
    }
    if let Some((p, e)) = nesting(shapes, levels)?
        .into_iter()
        .enumerate()
        .find(|(_, e)| *e <= 0.0)
    {
        return Ok(Some(format!(
            "nesting (22) fails at p = {} (min eigenvalue {e:.3e})",
            p + 1
        )));
    }
    Ok(None)
}

/// Searches an `R_1` for the dVSC of `settings` (its `r1` is ignored) that
/// makes `Q_1 > 0`, puts every `cover` state inside `G_1` and nests every
/// `G_{p+1}` in `G_p`, starting from the `R_1` whose `Q_1` is the identity.
pub fn search_r1(
    model: &dyn Model,
    settings: &DvscSettings,
    search: &R1Search,
) -> Result<R1Outcome> {
    let n = model.order();
    if search
        .cover
        .iter()
        .any(|x| x.len() != n || x.iter().any(|v| !v.is_finite()))
    {
        return Err(DesignError::Invalid {
            name: "cover",
            reason: format!("every state needs {n} finite entries"),
        });
    }
    let subs = Subcontrollers::new(model, settings)?;
    let m = subs.gains.len();
    let tri = triangle(n);
    // Linear maps of each basis matrix of R_1: Q_1(E) and R_p(E).
    let q1_basis: Vec<DMatrix<f64>> = tri.iter().map(|&ij| subs.q1(&basis(n, ij))).collect();
    let r_basis: Vec<Vec<DMatrix<f64>>> = (0..m)
        .map(|p| {
            q1_basis
                .iter()
                .map(|q| subs.shape(p, q))
                .collect::<Result<_>>()
        })
        .collect::<Result<_>>()?;
    // Start: Q_1 = I (continuous A_1 is stable, so this R_1 exists).
    let mut r1 = lyap(&subs.a1.transpose(), &DMatrix::identity(n, n))?;
    for round in 0..=search.max_rounds {
        let (q1, shapes, levels) = subs.ellipsoids(&r1)?;
        let why = match violation(&q1, &shapes, &levels, &search.cover)? {
            None => return Ok(R1Outcome::Found { r1, rounds: round }),
            Some(why) => why,
        };
        if round == search.max_rounds {
            return Ok(R1Outcome::NotFound(format!(
                "no valid R_1 after {round} SDP rounds: {why}"
            )));
        }
        let mut lmis = Vec::new();
        let q_scale = q1.norm();
        lmis.push(Lmi {
            f0: DMatrix::zeros(n, n),
            fi: q1_basis.iter().map(|q| q / q_scale).collect(),
        });
        for p in 0..m.saturating_sub(1) {
            let scale = (&shapes[p + 1] / levels[p + 1]).norm();
            let fi = (0..tri.len())
                .map(|i| (&r_basis[p + 1][i] / levels[p + 1] - &r_basis[p][i] / levels[p]) / scale)
                .collect();
            lmis.push(Lmi {
                f0: DMatrix::zeros(n, n),
                fi,
            });
        }
        let mut slab = Vec::new();
        for p in 0..m {
            let mut f0 = DMatrix::zeros(n + 1, n + 1);
            f0.view_mut((n, 0), (1, n)).copy_from(&subs.gains[p]);
            f0.view_mut((0, n), (n, 1))
                .copy_from(&subs.gains[p].transpose());
            f0[(n, n)] = subs.u_max * subs.u_max / levels[p];
            let fi = (0..tri.len())
                .map(|i| {
                    let mut f = DMatrix::zeros(n + 1, n + 1);
                    f.view_mut((0, 0), (n, n)).copy_from(&r_basis[p][i]);
                    f
                })
                .collect();
            slab.push(Lmi { f0, fi });
        }
        match solve_round(n, &tri, &lmis, &slab, &search.cover, levels[0], r1.trace())? {
            Some((y, s)) if s > 0.0 => {
                r1 = tri
                    .iter()
                    .zip(&y)
                    .fold(DMatrix::zeros(n, n), |acc, (&ij, v)| {
                        acc + basis(n, ij) * *v
                    });
            }
            Some((_, s)) => {
                return Ok(R1Outcome::NotFound(format!(
                    "round {}: best margin {s:.3e} <= 0: {why}",
                    round + 1
                )))
            }
            None => {
                return Ok(R1Outcome::NotFound(format!(
                    "round {}: the SDP is infeasible: {why}",
                    round + 1
                )))
            }
        }
    }
    unreachable!("the loop returns at max_rounds")
}

/// One SDP: maximise `s` over `(y, s)`; `None` if infeasible.
fn solve_round(
    n: usize,
    tri: &[(usize, usize)],
    margin: &[Lmi],
    slab: &[Lmi],
    cover: &[Vec<f64>],
    c1: f64,
    trace: f64,
) -> Result<Option<(Vec<f64>, f64)>> {
    let nv = tri.len();
    let nvar = nv + 1;
    let mut rows: Vec<Vec<f64>> = Vec::new();
    let mut b: Vec<f64> = Vec::new();
    let mut cones: Vec<Cone> = Vec::new();
    // trace(R_1) = trace of the iterate (fixes the scale).
    rows.push(
        (0..nvar)
            .map(|i| {
                if i < nv && tri[i].0 == tri[i].1 {
                    1.0
                } else {
                    0.0
                }
            })
            .collect(),
    );
    b.push(trace);
    cones.push(ZeroConeT(1));
    // Cover states: x' R_1 x <= c_1; and s <= 1.
    for x in cover {
        let x = DVector::from_column_slice(x);
        let mut row: Vec<f64> = tri
            .iter()
            .map(|&ij| (x.transpose() * basis(n, ij) * &x)[0])
            .collect();
        row.push(0.0);
        rows.push(row);
        b.push(c1);
    }
    let mut srow = vec![0.0; nvar];
    srow[nv] = 1.0;
    rows.push(srow);
    b.push(1.0);
    cones.push(NonnegativeConeT(cover.len() + 1));
    // LMIs: slack = svec(F0 + sum y_i F_i - s I) = b - A y  ->  A = -svec(F_i), -svec(-I) for s.
    for (lmi, with_margin) in margin
        .iter()
        .map(|l| (l, true))
        .chain(slab.iter().map(|l| (l, false)))
    {
        let k = lmi.f0.nrows();
        let cols: Vec<Vec<f64>> = lmi.fi.iter().map(svec).collect();
        let eye = svec(&DMatrix::identity(k, k));
        for (r, b0) in svec(&lmi.f0).into_iter().enumerate() {
            let mut row: Vec<f64> = cols.iter().map(|c| -c[r]).collect();
            row.push(if with_margin { eye[r] } else { 0.0 });
            rows.push(row);
            b.push(b0);
        }
        cones.push(PSDTriangleConeT(k));
    }
    let a = csc(&DMatrix::from_row_iterator(
        rows.len(),
        nvar,
        rows.iter().flatten().copied(),
    ));
    let p = CscMatrix::<f64>::zeros((nvar, nvar));
    let mut q = vec![0.0; nvar];
    q[nv] = -1.0;
    match solve(&p, &q, &a, &b, &cones, 300, "R_1 search SDP")? {
        Outcome::Solved { x, .. } => Ok(Some((x[..nv].to_vec(), x[nv]))),
        Outcome::Infeasible => Ok(None),
        Outcome::Unbounded => Err(DesignError::NoConvergence(
            "R_1 search SDP unbounded despite s <= 1".into(),
        )),
    }
}
