//! The QP at one parameter, solved directly: a dense primal active-set
//! method on the scaled problem from a feasible point found by LP. It is
//! independent of the explicit solution (no region is used), so it serves
//! as the reference that verifies it, and it seeds the search.

use super::lp::{dot, maximize, Lp, Rows};
use super::Scaled;

/// The direct solution at one parameter.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Direct {
    /// The optimiser `y` (scaled) and an optimal, linearly independent active set.
    Solved(Vec<f64>, Vec<usize>),
    /// No `y` satisfies the constraints at this parameter.
    Infeasible,
    /// The iteration cap was hit or the end point is not feasible (rounding).
    Failed,
}

/// Solves the scaled QP at `th`.
pub(crate) fn solve(s: &Scaled, th: &[f64]) -> Direct {
    let (nz, m, n) = (s.nz, s.m, s.n);
    let rhs: Vec<f64> = (0..m).map(|i| s.b[i] + dot(&s.b_th[i * n..(i + 1) * n], th)).collect();
    // Phase 1: max -t s.t. A y - t <= rhs, t >= 0, from y = 0 and a large t.
    let mut rows = Rows::new(nz + 1);
    let mut g = Vec::with_capacity(m + 1);
    for (i, r) in rhs.iter().enumerate() {
        let mut row = s.a.row(i).to_vec();
        row.push(-1.0);
        rows.push(&row);
        g.push(*r);
    }
    let mut row = vec![0.0; nz + 1];
    row[nz] = -1.0;
    rows.push(&row);
    g.push(0.0);
    let mut x0 = vec![0.0; nz];
    x0.push(rhs.iter().fold(0.0_f64, |a, &v| a.max(-v)) + 1.0);
    let mut c = vec![0.0; nz + 1];
    c[nz] = -1.0;
    let y = match maximize(&c, &rows, &g, None, &x0) {
        Lp::Optimal(x, v) if -v <= 1e-9 => x[..nz].to_vec(),
        Lp::Optimal(..) => return Direct::Infeasible,
        Lp::Unbounded | Lp::Stalled => return Direct::Failed,
    };
    let q: Vec<f64> = (0..nz).map(|i| s.f[i] + dot(&s.f_th[i * n..(i + 1) * n], th)).collect();
    let Some((y, act)) = active_set(s, y, &rhs, &q) else { return Direct::Failed };
    // The end point must be feasible (unit-norm rows), else rounding failed it.
    let viol = (0..m).map(|i| dot(s.a.row(i), &y) - rhs[i]).fold(0.0, f64::max);
    if viol > 1e-8 {
        return Direct::Failed;
    }
    Direct::Solved(y, act)
}

/// `H^-1 v` (scaled).
fn h_inv(s: &Scaled, v: &[f64]) -> Vec<f64> {
    (0..s.nz).map(|i| dot(&s.h_inv[i * s.nz..(i + 1) * s.nz], v)).collect()
}

/// Primal active set from the feasible `y` (Nocedal & Wright, alg. 16.3).
fn active_set(s: &Scaled, mut y: Vec<f64>, rhs: &[f64], q: &[f64]) -> Option<(Vec<f64>, Vec<usize>)> {
    let (nz, m) = (s.nz, s.m);
    let h = &s.h;
    let mut work: Vec<usize> = Vec::new();
    for _ in 0..20 * (m + nz) + 50 {
        // Gradient H y + q, and the step p of the equality-constrained QP on `work`.
        let grad: Vec<f64> = (0..nz).map(|i| dot(&h[i * nz..(i + 1) * nz], &y) + q[i]).collect();
        let hg = h_inv(s, &grad);
        let k = work.len();
        let mut mu = vec![0.0; k];
        if k > 0 {
            let mut gm = nalgebra::DMatrix::zeros(k, k);
            let mut r = nalgebra::DVector::zeros(k);
            for (i, &a) in work.iter().enumerate() {
                r[i] = -dot(s.a.row(a), &hg);
                for (j, &b) in work.iter().enumerate() {
                    gm[(i, j)] = s.gram[a * m + b];
                }
            }
            if let Some(sol) = gm.lu().solve(&r) {
                mu = sol.iter().copied().collect();
            }
        }
        let mut full = grad.clone();
        for (i, &a) in work.iter().enumerate() {
            full.iter_mut().zip(s.a.row(a)).for_each(|(f, ai)| *f += mu[i] * ai);
        }
        let p: Vec<f64> = h_inv(s, &full).iter().map(|v| -v).collect();
        let pn = dot(&p, &p).sqrt();
        if pn <= 1e-13 * (1.0 + dot(&y, &y).sqrt()) {
            match mu.iter().enumerate().filter(|(_, &v)| v < -1e-13).min_by(|a, b| a.1.total_cmp(b.1)) {
                None => return Some((y, work)),
                Some((i, _)) => {
                    work.remove(i);
                    continue;
                }
            }
        }
        let mut step = 1.0;
        let mut block = None;
        for i in 0..m {
            if work.contains(&i) {
                continue;
            }
            let ap = dot(s.a.row(i), &p);
            // A row dependent on the working rows has A_i p = 0 up to rounding;
            // only a clear angle blocks, so the working rows stay independent.
            if ap > 1e-10 * pn {
                let t = (rhs[i] - dot(s.a.row(i), &y)).max(0.0) / ap;
                if t < step {
                    step = t;
                    block = Some(i);
                }
            }
        }
        y.iter_mut().zip(&p).for_each(|(yi, pi)| *yi += step * pi);
        if let Some(i) = block {
            work.push(i);
        }
    }
    None
}
