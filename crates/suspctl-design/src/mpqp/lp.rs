//! Small dense LPs, `max c'x s.t. G x <= g`, from a feasible point: the
//! workhorse of the mpQP solver, which asks tens of thousands of them with
//! at most a few dozen rows in at most ~20 variables. A primal active-set
//! (simplex-like) method: ascend along the projected gradient, block at the
//! first row, drop the row of the most negative multiplier at a vertex.
//! Each call costs microseconds where an interior-point solve costs a
//! millisecond (see the benchmark note of `mpqp`).

/// Dense rows, row-major: `rows x cols`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Rows {
    pub(crate) cols: usize,
    pub(crate) data: Vec<f64>,
}

impl Rows {
    pub(crate) fn new(cols: usize) -> Self {
        Self {
            cols,
            data: Vec::new(),
        }
    }

    pub(crate) fn row(&self, i: usize) -> &[f64] {
        &self.data[i * self.cols..(i + 1) * self.cols]
    }

    pub(crate) fn push(&mut self, row: &[f64]) {
        debug_assert_eq!(row.len(), self.cols);
        self.data.extend_from_slice(row);
    }

    /// Whether rows `i` and `k` with offsets `g` state one half-space: every
    /// entry and the offsets within `tol` (unit-norm rows, units of `th`).
    pub(crate) fn same(&self, g: &[f64], i: usize, k: usize, tol: f64) -> bool {
        (g[i] - g[k]).abs() <= tol
            && self
                .row(i)
                .iter()
                .zip(self.row(k))
                .all(|(a, b)| (a - b).abs() <= tol)
    }

    /// Appends the rows of `p` here and its offsets to `rhs`.
    pub(crate) fn append(&mut self, p: &crate::geometry::Polytope, rhs: &mut Vec<f64>) {
        for r in 0..p.rows() {
            self.data.extend(p.a().row(r).iter());
            rhs.push(p.b()[r]);
        }
    }
}

pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The end of an LP.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Lp {
    /// Optimal point and value.
    Optimal(Vec<f64>, f64),
    /// The objective grows without bound.
    Unbounded,
    /// The iteration cap was hit (cycling on a degenerate vertex).
    Stalled,
}

/// Relative size below which a projected gradient or a step counts as zero.
const EPS: f64 = 1e-12;

/// The working rows and an orthonormal basis of their span, kept by
/// Gram-Schmidt: `q_j` (rows of `q`) and `r[j][k] = q_j . G_{work[k]}`.
struct Basis {
    n: usize,
    work: Vec<usize>,
    spare: Vec<usize>,
    q: Vec<f64>,
    r: Vec<f64>,
}

impl Basis {
    fn new(n: usize) -> Self {
        Self {
            n,
            work: Vec::with_capacity(n),
            spare: Vec::with_capacity(n),
            q: vec![0.0; n * n],
            r: vec![0.0; n * n],
        }
    }

    /// Empties the basis for `n` columns, keeping the buffers.
    fn reset(&mut self, n: usize) {
        self.n = n;
        self.work.clear();
        self.q.resize(n * n, 0.0);
        self.r.resize(n * n, 0.0);
    }

    /// Appends row `k`; `false` if it depends on the working rows.
    fn push(&mut self, gm: &Rows, k: usize) -> bool {
        let (n, b) = (self.n, self.work.len());
        if b == n {
            return false;
        }
        let a = gm.row(k);
        let (done, rest) = self.q.split_at_mut(b * n);
        let v = &mut rest[..n];
        v.copy_from_slice(a);
        // Gram-Schmidt twice ("twice is enough", Giraud et al. 2005): one pass
        // leaves the new direction off by eps / |residual| for a nearly
        // dependent row, and a step along it then crosses that row.
        for j in 0..b {
            self.r[j * n + b] = 0.0;
        }
        for _ in 0..2 {
            for j in 0..b {
                let qj = &done[j * n..(j + 1) * n];
                let s = dot(qj, v);
                self.r[j * n + b] += s;
                v.iter_mut().zip(qj).for_each(|(vi, qi)| *vi -= s * qi);
            }
        }
        let nv = dot(v, v).sqrt();
        if nv <= 1e-10 {
            return false;
        }
        v.iter_mut().for_each(|x| *x /= nv);
        self.r[b * n + b] = nv;
        self.work.push(k);
        true
    }

    /// Removes the `i`-th working row and rebuilds the basis.
    fn remove(&mut self, gm: &Rows, i: usize) {
        let mut rows = std::mem::take(&mut self.spare);
        rows.clear();
        rows.extend(
            self.work
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, &k)| k),
        );
        self.work.clear();
        for &k in &rows {
            self.push(gm, k);
        }
        self.spare = rows;
    }

    /// `d = c - sum_j (q_j . c) q_j`, and `qc_j = q_j . c`.
    fn project(&self, c: &[f64], d: &mut [f64], qc: &mut [f64]) {
        let n = self.n;
        d.copy_from_slice(c);
        qc.iter_mut().for_each(|v| *v = 0.0);
        // Twice, as in `push`, so `d` is orthogonal to the working rows to rounding.
        for _ in 0..2 {
            for j in 0..self.work.len() {
                let qj = &self.q[j * n..(j + 1) * n];
                let s = dot(qj, d);
                qc[j] += s;
                d.iter_mut().zip(qj).for_each(|(di, qi)| *di -= s * qi);
            }
        }
    }

    /// Multipliers `mu` with `sum_k mu_k G_{work[k]} = c` for `c` in the span:
    /// back substitution in `r mu = qc`.
    fn multipliers(&self, qc: &[f64], mu: &mut [f64]) {
        let (n, b) = (self.n, self.work.len());
        for j in (0..b).rev() {
            let s = qc[j] - (j + 1..b).map(|k| self.r[j * n + k] * mu[k]).sum::<f64>();
            mu[j] = s / self.r[j * n + j];
        }
    }
}

/// Maximises `c'x` subject to `G x <= g` over the rows in `rows` (indices
/// into `g`/`gm`; all rows when `None`), starting from `x0`, which must
/// satisfy them (a small violation is clipped in the ratio test).
pub(crate) fn maximize(c: &[f64], gm: &Rows, g: &[f64], rows: Option<&[usize]>, x0: &[f64]) -> Lp {
    maximize_with(c, gm, g, rows, x0, &mut Vec::new())
}

/// [`maximize`], also giving the rows of the final working set in `work`
/// (at an optimal vertex: the rows that define it).
pub(crate) fn maximize_with(
    c: &[f64],
    gm: &Rows,
    g: &[f64],
    rows: Option<&[usize]>,
    x0: &[f64],
    work: &mut Vec<usize>,
) -> Lp {
    // Hundreds of thousands of calls: the buffers are kept per thread
    // (profiled: allocation was ~15 % of the search).
    SPACE.with_borrow_mut(|space| {
        let n = c.len();
        space.0.reset(n);
        for v in [&mut space.1, &mut space.2, &mut space.3] {
            v.clear();
            v.resize(n, 0.0);
        }
        let (basis, d, qc, mu) = space;
        let lp = solve(c, gm, g, rows, x0, basis, d, qc, mu);
        work.clear();
        work.extend_from_slice(&basis.work);
        lp
    })
}

type Space = (Basis, Vec<f64>, Vec<f64>, Vec<f64>);

thread_local! {
    static SPACE: std::cell::RefCell<Space> = std::cell::RefCell::new((Basis::new(0), Vec::new(), Vec::new(), Vec::new()));
}

#[allow(clippy::too_many_arguments)]
fn solve(
    c: &[f64],
    gm: &Rows,
    g: &[f64],
    rows: Option<&[usize]>,
    x0: &[f64],
    basis: &mut Basis,
    d: &mut [f64],
    qc: &mut [f64],
    mu: &mut [f64],
) -> Lp {
    let n = c.len();
    let count = rows.map_or(g.len(), <[usize]>::len);
    let row_at = |i: usize| rows.map_or(i, |r| r[i]);
    let mut x = x0.to_vec();
    let cnorm = dot(c, c).sqrt().max(f64::MIN_POSITIVE);
    for _ in 0..20 * (count + n) + 50 {
        basis.project(c, d, qc);
        let dn = dot(d, d).sqrt();
        if dn <= EPS * cnorm || basis.work.len() == n {
            // c lies in the span of the working rows: optimal iff every
            // multiplier is >= 0; else leave the row of the most negative.
            let b = basis.work.len();
            basis.multipliers(&qc[..b], &mut mu[..b]);
            match mu[..b]
                .iter()
                .enumerate()
                .filter(|(_, &m)| m < -EPS * cnorm)
                .min_by(|a, b| a.1.total_cmp(b.1))
            {
                None => {
                    let v = dot(c, &x);
                    return Lp::Optimal(x, v);
                }
                Some((k, _)) => {
                    basis.remove(gm, k);
                    continue;
                }
            }
        }
        // Ratio test over the rows not in the working set.
        let mut step = f64::INFINITY;
        let mut block = None;
        for i in 0..count {
            let k = row_at(i);
            if basis.work.contains(&k) {
                continue;
            }
            let a = gm.row(k);
            let ad = dot(a, d);
            if ad > EPS * dn {
                let t = (g[k] - dot(a, &x)).max(0.0) / ad;
                if t < step {
                    step = t;
                    block = Some(k);
                }
            }
        }
        let Some(k) = block else { return Lp::Unbounded };
        x.iter_mut()
            .zip(d.iter())
            .for_each(|(xi, di)| *xi += step * di);
        if !basis.push(gm, k) {
            return Lp::Stalled;
        }
    }
    Lp::Stalled
}
