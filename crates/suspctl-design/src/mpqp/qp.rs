//! The QP at one parameter, solved directly by the dual active-set method
//! of Goldfarb & Idnani (Math. Programming 27, 1983). It is independent of
//! the explicit solution (no region is used), so it serves as the reference
//! that verifies it, and it seeds the search.
//!
//! Why this method: it starts from the unconstrained optimum (no phase 1),
//! it only ever adds a constraint that is independent of the active ones (a
//! dependent one is made room for by dropping, the "partial step"), so the
//! active set stays linearly independent however degenerate the problem, and
//! the dual objective rises at every step, so it cannot cycle. A primal
//! active-set method failed on a degenerate state of B4-N10-T0.

use super::lp::dot;
use super::region::LICQ_TOL;
use super::Scaled;

/// The direct solution at one parameter.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Direct {
    /// The optimiser `y` (scaled) and an optimal, linearly independent active set.
    Solved(Vec<f64>, Vec<usize>),
    /// No `y` satisfies the constraints at this parameter.
    Infeasible,
    /// The iteration cap was hit (rounding; not met on any benchmark problem).
    Failed,
}

/// Violation (scaled rows, units of the joint space) that counts as infeasible.
const FEAS_TOL: f64 = 1e-10;

/// The factors of the method: `J` (nz x nz, row-major, `J J' = H^-1` with
/// its first `q` columns spanning `H^-1` times the active normals) and the
/// upper triangular `R` (q x q, column `k` in `r[k]`), `J' N_A = [R; 0]`.
struct Factors {
    nz: usize,
    j: Vec<f64>,
    r: Vec<Vec<f64>>,
}

impl Factors {
    /// `J = L^-T` from `H = L L'`.
    fn new(s: &Scaled) -> Option<Self> {
        let nz = s.nz;
        let h = nalgebra::DMatrix::from_row_slice(nz, nz, &s.h);
        let l = h.cholesky()?.l();
        let j = l.transpose().try_inverse()?;
        Some(Self {
            nz,
            j: j.transpose().iter().copied().collect(),
            r: Vec::new(),
        })
    }

    /// `J' v`.
    fn jt(&self, v: &[f64]) -> Vec<f64> {
        let nz = self.nz;
        (0..nz)
            .map(|c| (0..nz).map(|i| self.j[i * nz + c] * v[i]).sum())
            .collect()
    }

    /// Rotates columns `c` and `c + 1` of `J` so that `(d[c], d[c+1])`
    /// becomes `(hypot, 0)`.
    fn rotate(&mut self, d: &mut [f64], c: usize) {
        let (a, b) = (d[c], d[c + 1]);
        let h = a.hypot(b);
        if h == 0.0 {
            return;
        }
        let (cs, sn) = (a / h, b / h);
        (d[c], d[c + 1]) = (h, 0.0);
        let nz = self.nz;
        for i in 0..nz {
            let (x, y) = (self.j[i * nz + c], self.j[i * nz + c + 1]);
            self.j[i * nz + c] = cs * x + sn * y;
            self.j[i * nz + c + 1] = -sn * x + cs * y;
        }
    }

    /// Adds the normal with `d = J' n`: rotates `d[q..]` into `d[q]`.
    fn add(&mut self, mut d: Vec<f64>) {
        let q = self.r.len();
        for c in (q..self.nz - 1).rev() {
            self.rotate(&mut d, c);
        }
        d.truncate(q + 1);
        self.r.push(d);
    }

    /// Drops active constraint `k` and restores `R` to triangular form.
    fn drop(&mut self, k: usize) {
        self.r.remove(k);
        for c in k..self.r.len() {
            // Column c has entries down to row c + 1: rotate rows c, c + 1.
            let (a, b) = (self.r[c][c], self.r[c][c + 1]);
            let h = a.hypot(b);
            let (cs, sn) = if h == 0.0 { (1.0, 0.0) } else { (a / h, b / h) };
            for col in &mut self.r[c..] {
                let (x, y) = (col[c], col[c + 1]);
                col[c] = cs * x + sn * y;
                col[c + 1] = -sn * x + cs * y;
            }
            self.r[c].truncate(c + 1);
            let nz = self.nz;
            for i in 0..nz {
                let (x, y) = (self.j[i * nz + c], self.j[i * nz + c + 1]);
                self.j[i * nz + c] = cs * x + sn * y;
                self.j[i * nz + c + 1] = -sn * x + cs * y;
            }
        }
    }

    /// The primal step `z = J_2 d_2` and the dual step `R^-1 d_1`.
    fn steps(&self, d: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let (nz, q) = (self.nz, self.r.len());
        let z: Vec<f64> = (0..nz)
            .map(|i| (q..nz).map(|c| self.j[i * nz + c] * d[c]).sum())
            .collect();
        let mut r = d[..q].to_vec();
        for k in (0..q).rev() {
            r[k] = (r[k] - (k + 1..q).map(|c| self.r[c][k] * r[c]).sum::<f64>()) / self.r[k][k];
        }
        (z, r)
    }
}

/// Solves the scaled QP `min 1/2 y'Hy + q'y s.t. A y <= rhs` at `th`.
pub(crate) fn solve(s: &Scaled, th: &[f64]) -> Direct {
    let (nz, m, n) = (s.nz, s.m, s.n);
    let rhs: Vec<f64> = (0..m)
        .map(|i| s.b[i] + dot(&s.b_th[i * n..(i + 1) * n], th))
        .collect();
    let q: Vec<f64> = (0..nz)
        .map(|i| s.f[i] + dot(&s.f_th[i * n..(i + 1) * n], th))
        .collect();
    let Some(mut fac) = Factors::new(s) else {
        return Direct::Failed;
    };
    // The unconstrained optimum; constraints are `n_i' y >= -rhs_i` with `n_i = -a_i`.
    let mut y: Vec<f64> = (0..nz)
        .map(|i| -dot(&s.h_inv[i * nz..(i + 1) * nz], &q))
        .collect();
    let (mut act, mut u): (Vec<usize>, Vec<f64>) = (Vec::new(), Vec::new());
    let slack = |y: &[f64], i: usize| rhs[i] - dot(s.a.row(i), y);
    for _ in 0..10 * (m + nz) + 50 {
        // Step 1: the most violated constraint, or optimal.
        let Some((p, _)) = (0..m)
            .map(|i| (i, slack(&y, i)))
            .filter(|&(i, v)| v < -FEAS_TOL && !act.contains(&i))
            .min_by(|a, b| a.1.total_cmp(&b.1))
        else {
            return Direct::Solved(y, act);
        };
        let normal: Vec<f64> = s.a.row(p).iter().map(|v| -v).collect();
        let mut u_p = 0.0;
        // Step 2: move toward satisfying p, dropping what blocks.
        loop {
            let d = fac.jt(&normal);
            let (z, r) = fac.steps(&d);
            let q = act.len();
            // Partial step: the largest before an active multiplier reaches 0.
            let (mut t1, mut drop) = (f64::INFINITY, None);
            for (k, &rk) in r.iter().enumerate() {
                if rk > 0.0 && u[k] / rk < t1 {
                    (t1, drop) = (u[k] / rk, Some(k));
                }
            }
            // Full step: the one that makes p active; none if `n_p` depends on the active normals.
            let t2 = if dot(&d[q..], &d[q..]).sqrt() > LICQ_TOL * dot(&d, &d).sqrt() {
                slack(&y, p).abs() / dot(&z, &normal)
            } else {
                f64::INFINITY
            };
            let t = t1.min(t2);
            if t.is_infinite() {
                return Direct::Infeasible;
            }
            if t2.is_finite() {
                y.iter_mut().zip(&z).for_each(|(yi, zi)| *yi += t * zi);
            }
            u.iter_mut().zip(&r).for_each(|(uk, rk)| *uk -= t * rk);
            u_p += t;
            if t2 <= t1 {
                fac.add(d);
                act.push(p);
                u.push(u_p);
                break;
            }
            let k = drop.expect("a finite partial step names its constraint");
            act.remove(k);
            u.remove(k);
            fac.drop(k);
        }
    }
    Direct::Failed
}
