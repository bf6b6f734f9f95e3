//! One active set: its critical region (rows in the parameter), its
//! interior (Chebyshev ball), its facets, and its affine optimiser.

use super::lp::{dot, maximize, maximize_with, Lp, Rows};
use super::Scaled;

/// What a row of a critical region stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) enum Origin {
    /// Constraint `i` (inactive) would be violated beyond the row.
    Primal(usize),
    /// The multiplier of active constraint `i` would turn negative.
    Dual(usize),
    /// A row of the parameter set.
    Theta(usize),
}

/// The rows `G th <= g` (unit norm) of the critical region of an active set.
#[derive(Debug, Clone)]
pub(crate) struct Candidate {
    /// Region rows.
    pub(crate) g_mat: Rows,
    /// Region offsets.
    pub(crate) g: Vec<f64>,
    /// What each row stands for.
    pub(crate) origin: Vec<Origin>,
    /// Multipliers `lambda(th) = l_th th + l_0` of the active set (k x n, k).
    pub(crate) l_th: Vec<f64>,
    /// Constant part of the multipliers.
    pub(crate) l_0: Vec<f64>,
}

/// Rows whose norm is below this are constant: kept out, or the region is empty.
const ZERO_ROW: f64 = 1e-12;

/// Linear independence threshold: the active rows' Gram matrix (of the
/// scaled problem, where `H` has unit diagonal and rows unit norm) must
/// have Cholesky pivots above this fraction of its largest diagonal entry.
pub(crate) const LICQ_TOL: f64 = 1e-10;

/// `M^-1 v` for `M = L L'` (row-major lower factor of order k).
fn chol_solve(l: &[f64], k: usize, v: &mut [f64]) {
    for i in 0..k {
        let s = v[i] - (0..i).map(|j| l[i * k + j] * v[j]).sum::<f64>();
        v[i] = s / l[i * k + i];
    }
    for i in (0..k).rev() {
        let s = v[i] - (i + 1..k).map(|j| l[j * k + i] * v[j]).sum::<f64>();
        v[i] = s / l[i * k + i];
    }
}

/// Cholesky factor of the Gram matrix of `active`, or `None` when the rows
/// are linearly dependent (LICQ fails).
pub(crate) fn factor(p: &Scaled, active: &[usize]) -> Option<Vec<f64>> {
    let k = active.len();
    let mut l = vec![0.0; k * k];
    let scale = active
        .iter()
        .map(|&i| p.gram[i * p.m + i])
        .fold(0.0, f64::max);
    for i in 0..k {
        for j in 0..=i {
            let mut s = p.gram[active[i] * p.m + active[j]];
            for t in 0..j {
                s -= l[i * k + t] * l[j * k + t];
            }
            if i == j {
                if s <= LICQ_TOL * scale {
                    return None;
                }
                l[i * k + i] = s.sqrt();
            } else {
                l[i * k + j] = s / l[j * k + j];
            }
        }
    }
    Some(l)
}

/// The coefficients `alpha` of row `i` on the rows of `active` (`l` their
/// factor) in the metric of the Gram matrix: `a_i = sum_j alpha_j a_j`
/// when `i` depends on them.
pub(crate) fn dependence(p: &Scaled, active: &[usize], l: &[f64], i: usize) -> Vec<f64> {
    let mut alpha: Vec<f64> = active.iter().map(|&j| p.gram[j * p.m + i]).collect();
    chol_solve(l, active.len(), &mut alpha);
    alpha
}

impl Candidate {
    /// The critical region of `active` (LICQ holds: `l` is its factor).
    /// `None` if a constant row is violated (the region is empty).
    pub(crate) fn new(p: &Scaled, active: &[usize], l: &[f64]) -> Option<Self> {
        let (n, m, k) = (p.n, p.m, active.len());
        // lambda = -M^-1 (W_A th + w_A), column by column.
        let mut l_th = vec![0.0; k * n];
        for c in 0..n {
            let mut v: Vec<f64> = active.iter().map(|&i| -p.w_th[i * n + c]).collect();
            chol_solve(l, k, &mut v);
            for r in 0..k {
                l_th[r * n + c] = v[r];
            }
        }
        let mut l_0: Vec<f64> = active.iter().map(|&i| -p.w_0[i]).collect();
        chol_solve(l, k, &mut l_0);
        let rows = m + p.theta_b.len();
        let g_mat = Rows {
            cols: n,
            data: Vec::with_capacity(rows * n),
        };
        let mut out = Self {
            g_mat,
            g: Vec::with_capacity(rows),
            origin: Vec::with_capacity(rows),
            l_th,
            l_0,
        };
        let mut row = vec![0.0; n];
        // Inactive constraints: slack_i = w_i + W_i th + Gram[i, A] lambda >= 0.
        let mut is_active = vec![false; m];
        active.iter().for_each(|&i| is_active[i] = true);
        for i in 0..m {
            if is_active[i] {
                continue;
            }
            let mut off = p.w_0[i];
            for c in 0..n {
                row[c] = p.w_th[i * n + c];
            }
            for (r, &j) in active.iter().enumerate() {
                let gij = p.gram[i * m + j];
                off += gij * out.l_0[r];
                for c in 0..n {
                    row[c] += gij * out.l_th[r * n + c];
                }
            }
            // -slack <= 0  <=>  -(row) th <= off
            row.iter_mut().for_each(|v| *v = -*v);
            if !out.push(&row, off, Origin::Primal(i)) {
                return None;
            }
        }
        for (r, &j) in active.iter().enumerate() {
            for c in 0..n {
                row[c] = -out.l_th[r * n + c];
            }
            if !out.push(&row, out.l_0[r], Origin::Dual(j)) {
                return None;
            }
        }
        for t in 0..p.theta_b.len() {
            if !out.push(p.theta_a.row(t), p.theta_b[t], Origin::Theta(t)) {
                return None;
            }
        }
        Some(out)
    }

    /// Appends `a th <= b` normalised; `false` if it is a violated constant row.
    fn push(&mut self, a: &[f64], b: f64, origin: Origin) -> bool {
        let nrm = dot(a, a).sqrt();
        if nrm <= ZERO_ROW * (1.0 + b.abs()) {
            return b >= -1e-9;
        }
        self.g_mat.data.extend(a.iter().map(|v| v / nrm));
        self.g.push(b / nrm);
        self.origin.push(origin);
        true
    }
}

/// The centre and radius of the largest ball in `{G th <= g}` (rows of unit
/// norm), radius capped at `cap`, from the feasible start `(th0, min slack)`.
pub(crate) fn chebyshev(gm: &Rows, g: &[f64], th0: &[f64], cap: f64) -> Option<(Vec<f64>, f64)> {
    let n = gm.cols;
    let mut aug = Rows {
        cols: n + 1,
        data: Vec::with_capacity((g.len() + 1) * (n + 1)),
    };
    let mut rhs = Vec::with_capacity(g.len() + 1);
    let mut row = vec![0.0; n + 1];
    for (i, &gi) in g.iter().enumerate() {
        row[..n].copy_from_slice(gm.row(i));
        row[n] = 1.0;
        aug.push(&row);
        rhs.push(gi);
    }
    row.iter_mut().for_each(|v| *v = 0.0);
    row[n] = 1.0;
    aug.push(&row);
    rhs.push(cap);
    let r0 = g
        .iter()
        .enumerate()
        .map(|(i, gi)| gi - dot(gm.row(i), th0))
        .fold(cap, f64::min);
    let mut x0 = th0.to_vec();
    x0.push(r0);
    let mut c = vec![0.0; n + 1];
    c[n] = 1.0;
    match maximize(&c, &aug, &rhs, None, &x0) {
        Lp::Optimal(x, r) => Some((x[..n].to_vec(), r)),
        Lp::Unbounded | Lp::Stalled => None,
    }
}

/// Vertices of the polytope of the facets found so far (ends of earlier
/// LPs), each with `B^-T` of its defining rows `B`: a direction `a` with
/// `B^-T a >= 0` lies in the vertex's normal cone, so the vertex maximises
/// it (the LP optimality condition) and no LP is needed.
struct Vertices {
    n: usize,
    list: Vec<(Vec<f64>, Vec<f64>)>,
}

impl Vertices {
    /// The maximum of `a` and where, if a stored vertex is optimal for it.
    fn max_of(&self, a: &[f64]) -> Option<(f64, &[f64])> {
        let n = self.n;
        let optimal = |binv: &[f64]| (0..n).all(|j| dot(&binv[j * n..(j + 1) * n], a) >= -CONE_TOL);
        self.list
            .iter()
            .find(|(_, binv)| optimal(binv))
            .map(|(x, _)| (dot(a, x), x.as_slice()))
    }

    /// Stores the end `x` of an LP if its working rows `work` (all facets
    /// found) define a vertex.
    fn add(&mut self, gm: &Rows, work: &[usize], x: &[f64]) {
        let n = self.n;
        if work.len() != n {
            return;
        }
        let b = nalgebra::DMatrix::from_fn(n, n, |r, c| gm.row(work[r])[c]);
        if let Some(inv) = b.try_inverse() {
            // Row-major B^-T = column-major B^-1.
            self.list.push((x.to_vec(), inv.as_slice().to_vec()));
        }
    }

    /// Drops the vertices beyond a new facet `a th <= b`.
    fn cut(&mut self, a: &[f64], b: f64, tol: f64) {
        self.list.retain(|(x, _)| dot(a, x) <= b + tol);
    }
}

/// A multiplier above `-CONE_TOL` (unit rows and directions) counts as
/// non-negative in [`Vertices::max_of`].
const CONE_TOL: f64 = 1e-12;

/// The rows of `{G th <= g}` that are facets, by Clarkson's output-sensitive
/// method from the interior point `c`: each row is tested by an LP over the
/// facets found so far; a row that is not implied sends a ray from `c`
/// that exits through a facet, which is added. A row whose direction lies
/// in the normal cone of a vertex that an earlier LP ended at is tested at
/// that vertex instead, which saves LPs (`benches/RESULTS.md`).
/// Rows equal to a facet row (within 1e-9) are reported with it: they are
/// the same facet.
pub(crate) fn facets(gm: &Rows, g: &[f64], c: &[f64], tol: f64) -> Vec<usize> {
    facets_by(gm, g, c, tol, None).unwrap_or_else(|| (0..g.len()).collect())
}

/// [`facets`], or `None` once `deadline` has passed.
pub(crate) fn facets_by(
    gm: &Rows,
    g: &[f64],
    c: &[f64],
    tol: f64,
    deadline: Option<std::time::Instant>,
) -> Option<Vec<usize>> {
    let m = g.len();
    let n = gm.cols;
    let slack: Vec<f64> = (0..m).map(|i| g[i] - dot(gm.row(i), c)).collect();
    let mut found: Vec<usize> = Vec::new();
    let mut rows_lp: Vec<usize> = Vec::new();
    let mut g_relaxed = g.to_vec();
    let mut order: Vec<usize> = (0..m).collect();
    // Near rows first: they are the likely facets, so later LPs are small and tight.
    order.sort_by(|&a, &b| slack[a].total_cmp(&slack[b]).then(a.cmp(&b)));
    // A bounding box of the polytope of the facets found so far (it holds the
    // region): a row that cannot be reached within it is redundant, no LP needed.
    let mut bbox: Option<(Vec<f64>, Vec<f64>)> = None;
    let mut box_for = usize::MAX;
    let mut verts = Vertices {
        n,
        list: Vec::new(),
    };
    let mut work = Vec::new();
    for &k in &order {
        // Past the deadline or interrupted (the search's next checkpoint then stops).
        if deadline.is_some_and(|d| std::time::Instant::now() >= d)
            || crate::interrupt::checkpoint().is_err()
        {
            return None;
        }
        if found.contains(&k) {
            continue;
        }
        // Boxes again only when the facets found have grown by a third (each box is 2n LPs).
        if found.len() > n && (box_for == usize::MAX || 3 * found.len() >= 4 * box_for) {
            bbox = box_from(gm, g, &found, c, &mut verts);
            box_for = found.len();
        }
        if let Some((lo, hi)) = &bbox {
            let reach: f64 = gm
                .row(k)
                .iter()
                .zip(lo.iter().zip(hi))
                .map(|(a, (l, h))| (a * l).max(a * h))
                .sum();
            if reach <= g[k] + tol {
                continue;
            }
        }
        loop {
            let lp = match verts.max_of(gm.row(k)) {
                Some((v, x)) => Lp::Optimal(x.to_vec(), v),
                None => {
                    g_relaxed[k] = g[k] + 1.0;
                    rows_lp.clear();
                    rows_lp.extend(found.iter().copied());
                    rows_lp.push(k);
                    let lp = maximize_with(gm.row(k), gm, &g_relaxed, Some(&rows_lp), c, &mut work);
                    g_relaxed[k] = g[k];
                    if let Lp::Optimal(x, _) = &lp {
                        if !work.contains(&k) {
                            verts.add(gm, &work, x);
                        }
                    }
                    lp
                }
            };
            let x = match lp {
                Lp::Optimal(_, v) if v <= g[k] + tol => break,
                Lp::Optimal(x, _) => x,
                // Unbounded over the found rows: shoot along the row's normal.
                Lp::Unbounded | Lp::Stalled => c
                    .iter()
                    .zip(gm.row(k))
                    .map(|(ci, ai)| ci + ai * (slack[k] + 1.0))
                    .collect(),
            };
            let d: Vec<f64> = x.iter().zip(c).map(|(xi, ci)| xi - ci).collect();
            let mut best = (f64::INFINITY, usize::MAX);
            for j in 0..m {
                let ad = dot(gm.row(j), &d);
                if ad > 1e-14 {
                    let t = slack[j] / ad;
                    if t < best.0 - 1e-12 || (t <= best.0 + 1e-12 && j < best.1) {
                        best = (t.min(best.0), j);
                    }
                }
            }
            let j = best.1;
            if j == usize::MAX || found.contains(&j) {
                // Numerically stuck: keep k itself as a facet (safe: an extra row).
                found.push(k);
                verts.cut(gm.row(k), g[k], tol);
                break;
            }
            found.push(j);
            verts.cut(gm.row(j), g[j], tol);
            if j == k {
                break;
            }
        }
    }
    // Rows identical to a facet row are the same facet.
    let mut out = found.clone();
    for i in 0..m {
        if out.contains(&i) {
            continue;
        }
        if found.iter().any(|&f| gm.same(g, f, i, 1e-9)) {
            out.push(i);
        }
    }
    out.sort_unstable();
    Some(out)
}

/// The box `[lo, hi]` of `{G_S th <= g_S}` by 2n LPs from the interior
/// point `c`; `None` if it is unbounded.
pub(crate) fn bounding_box(
    gm: &Rows,
    g: &[f64],
    rows: &[usize],
    c: &[f64],
) -> Option<(Vec<f64>, Vec<f64>)> {
    box_from(
        gm,
        g,
        rows,
        c,
        &mut Vertices {
            n: gm.cols,
            list: Vec::new(),
        },
    )
}

/// [`bounding_box`], skipping the LPs that stored vertices answer and
/// storing the vertices of the others.
fn box_from(
    gm: &Rows,
    g: &[f64],
    rows: &[usize],
    c: &[f64],
    verts: &mut Vertices,
) -> Option<(Vec<f64>, Vec<f64>)> {
    let n = gm.cols;
    let (mut lo, mut hi) = (vec![0.0; n], vec![0.0; n]);
    let mut e = vec![0.0; n];
    let mut work = Vec::new();
    for i in 0..n {
        for (sign, out) in [(1.0, &mut hi), (-1.0, &mut lo)] {
            e[i] = sign;
            let v = match verts.max_of(&e) {
                Some((v, _)) => v,
                None => match maximize_with(&e, gm, g, Some(rows), c, &mut work) {
                    Lp::Optimal(x, v) => {
                        verts.add(gm, &work, &x);
                        v
                    }
                    Lp::Unbounded | Lp::Stalled => return None,
                },
            };
            out[i] = sign * v;
            e[i] = 0.0;
        }
    }
    Some((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Polytope;
    use crate::solver::LpMax;
    use crate::Rng;
    use nalgebra::{DMatrix, DVector};

    #[test]
    fn facets_match_clarabel_redundancy_lps_on_random_polytopes() {
        // Random unit rows in 4-D (some far out, so redundant) and a box; a
        // row is a facet iff, without it, Clarabel can pass its hyperplane.
        let n = 4;
        for seed in 1..=20 {
            let mut r = Rng::new(seed);
            let mut gm = Rows::new(n);
            let mut g = Vec::new();
            for i in 0..40 {
                let a: Vec<f64> = (0..n).map(|_| r.normal()).collect();
                let nrm = dot(&a, &a).sqrt();
                gm.push(&a.iter().map(|v| v / nrm).collect::<Vec<_>>());
                g.push(if i % 3 == 0 {
                    r.range(1.5, 3.0)
                } else {
                    r.range(0.8, 1.2)
                });
            }
            for i in 0..n {
                for s in [1.0, -1.0] {
                    let mut e = vec![0.0; n];
                    e[i] = s;
                    gm.push(&e);
                    g.push(2.5);
                }
            }
            let m = g.len();
            let found = facets(&gm, &g, &vec![0.0; n], 1e-9);
            let mut decided = 0;
            for i in 0..m {
                let others: Vec<usize> = (0..m).filter(|&j| j != i).collect();
                let a = DMatrix::from_fn(m, n, |q, c| {
                    if q < m - 1 {
                        gm.row(others[q])[c]
                    } else {
                        gm.row(i)[c]
                    }
                });
                let b =
                    DVector::from_fn(m, |q, _| if q < m - 1 { g[others[q]] } else { g[i] + 1.0 });
                let LpMax::Optimal(v, _) = Polytope::new(a, b)
                    .unwrap()
                    .maximize(&DVector::from_column_slice(gm.row(i)))
                    .unwrap()
                else {
                    panic!("bounded")
                };
                if v > g[i] + 1e-6 {
                    assert!(
                        found.contains(&i),
                        "seed {seed}: row {i} is a facet (reach {v} > {})",
                        g[i]
                    );
                    decided += 1;
                } else if v < g[i] - 1e-6 {
                    assert!(
                        !found.contains(&i),
                        "seed {seed}: row {i} is redundant (reach {v} < {})",
                        g[i]
                    );
                    decided += 1;
                }
            }
            assert!(
                decided >= m - 2,
                "seed {seed}: only {decided} of {m} rows decided"
            );
        }
    }
}
