//! A region's vertices, by solving every subset of n rows: the ranges
//! that score a candidate hyperplane.

use crate::mpqp::lp::{dot, Rows};

/// Row subsets tried for vertices at most (beyond: boxes score splits).
const SUBSETS: usize = 5_000;

/// The vertices of `rows x <= rhs` (bounded), flattened, by solving every
/// subset of n rows; `None` past [`SUBSETS`] subsets.
pub(super) fn vertices_of(rows: &Rows, rhs: &[f64]) -> Option<Vec<f64>> {
    let (n, m) = (rows.cols, rhs.len());
    let mut subsets = 1usize;
    for k in 0..n.min(m) {
        subsets = subsets.saturating_mul(m - k) / (k + 1);
    }
    if subsets > SUBSETS || m < n {
        return None;
    }
    let mut out = Vec::new();
    let mut pick: Vec<usize> = (0..n).collect();
    let mut a = vec![0.0; n * (n + 1)];
    loop {
        for (r, &i) in pick.iter().enumerate() {
            a[r * (n + 1)..r * (n + 1) + n].copy_from_slice(rows.row(i));
            a[r * (n + 1) + n] = rhs[i];
        }
        if let Some(x) = solve_square(&mut a, n) {
            if (0..m).all(|i| dot(rows.row(i), &x) <= rhs[i] + 1e-9 * (1.0 + rhs[i].abs())) {
                out.extend_from_slice(&x);
            }
        }
        // The next subset in lexicographic order.
        let Some(t) = (0..n).rev().find(|&t| pick[t] < m - n + t) else {
            break;
        };
        pick[t] += 1;
        for u in t + 1..n {
            pick[u] = pick[u - 1] + 1;
        }
    }
    Some(out)
}

/// Solves the n x (n + 1) augmented system `a` by partial pivoting; `None`
/// when nearly singular.
fn solve_square(a: &mut [f64], n: usize) -> Option<Vec<f64>> {
    let w = n + 1;
    for c in 0..n {
        let p = (c..n).max_by(|&i, &j| a[i * w + c].abs().total_cmp(&a[j * w + c].abs()))?;
        if a[p * w + c].abs() < 1e-10 {
            return None;
        }
        for k in 0..w {
            a.swap(c * w + k, p * w + k);
        }
        for r in c + 1..n {
            let f = a[r * w + c] / a[c * w + c];
            for k in c..w {
                a[r * w + k] -= f * a[c * w + k];
            }
        }
    }
    let mut x = vec![0.0; n];
    for c in (0..n).rev() {
        let s: f64 = (c + 1..n).map(|k| a[c * w + k] * x[k]).sum();
        x[c] = (a[c * w + n] - s) / a[c * w + c];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Polytope;
    use crate::solver::LpMax;
    use crate::Rng;
    use nalgebra::{DMatrix, DVector};

    #[test]
    fn vertex_ranges_equal_clarabel_lp_maxima_on_random_polytopes() {
        // Random unit rows around the origin (some redundant) and a box: the
        // range of a' x over the enumerated vertices is the LP's optimum.
        let n = 4;
        for seed in 1..=20 {
            let mut r = Rng::new(seed);
            let (mut rows, mut rhs) = (Rows::new(n), Vec::new());
            for _ in 0..8 {
                let a: Vec<f64> = (0..n).map(|_| r.normal()).collect();
                let nrm = dot(&a, &a).sqrt();
                rows.push(&a.iter().map(|v| v / nrm).collect::<Vec<_>>());
                rhs.push(r.range(0.5, 2.0));
            }
            for i in 0..2 * n {
                let mut e = vec![0.0; n];
                e[i / 2] = if i % 2 == 0 { 1.0 } else { -1.0 };
                rows.push(&e);
                rhs.push(1.5);
            }
            let v = vertices_of(&rows, &rhs).expect("few subsets");
            let m = rhs.len();
            let p = Polytope::new(
                DMatrix::from_fn(m, n, |q, c| rows.row(q)[c]),
                DVector::from_column_slice(&rhs),
            )
            .unwrap();
            for _ in 0..10 {
                let a: Vec<f64> = (0..n).map(|_| r.normal()).collect();
                let LpMax::Optimal(hi, _) = p.maximize(&DVector::from_column_slice(&a)).unwrap()
                else {
                    panic!("bounded")
                };
                let top = v
                    .chunks_exact(n)
                    .map(|x| dot(&a, x))
                    .fold(f64::NEG_INFINITY, f64::max);
                assert!(
                    (top - hi).abs() <= 1e-6 * (1.0 + hi.abs()),
                    "seed {seed}: {top} vs {hi}"
                );
            }
        }
    }

    #[test]
    fn the_box_has_its_corners_and_too_many_rows_give_none() {
        let n = 4;
        let (mut rows, mut rhs) = (Rows::new(n), Vec::new());
        for i in 0..2 * n {
            let mut e = vec![0.0; n];
            e[i / 2] = if i % 2 == 0 { 1.0 } else { -1.0 };
            rows.push(&e);
            rhs.push(1.0);
        }
        let v = vertices_of(&rows, &rhs).unwrap();
        assert_eq!(v.len(), 16 * n);
        assert!(v.iter().all(|x| (x.abs() - 1.0).abs() <= 1e-12));
        // C(40, 4) = 91,390 subsets: past SUBSETS, the box scores.
        for k in 0..32 {
            rows.push(&[1.0, 0.0, 0.0, 0.0]);
            rhs.push(2.0 + f64::from(k));
        }
        assert!(vertices_of(&rows, &rhs).is_none());
    }
}
