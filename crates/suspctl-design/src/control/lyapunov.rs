//! Continuous and discrete Lyapunov equations (Kronecker form, full-pivot LU).

use super::linalg::{eigenvalues, symmetrise, C64};
use crate::{check, DesignError, Result};
use nalgebra::{DMatrix, DVector};

/// Solves the continuous Lyapunov equation `A X + X A' + Q = 0`.
///
/// Method: the Kronecker form `(I (x) A + A (x) I) vec X = -vec Q` solved by
/// LU with full pivoting: backward stable and exact in structure, O(n^6),
/// meant for n <= ~10. Errors when `lambda_i + lambda_j = 0` for some pair of
/// eigenvalues of `A` (no unique solution).
pub fn lyap(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let n = check::square("A", a)?;
    check::shape("Q", q, n, n, "like A")?;
    let eig = eigenvalues(a)?;
    let scale = a.norm().max(1.0);
    for (i, li) in eig.iter().enumerate() {
        for lj in &eig[i..] {
            if (li + lj).norm() <= 1e-10 * scale {
                return Err(DesignError::Singular(format!(
                    "lyap: A has eigenvalues {li:.6} and {lj:.6} summing to 0, so A X + X A' + Q = 0 has no unique solution"
                )));
            }
        }
    }
    let mut op = DMatrix::zeros(n * n, n * n);
    for j in 0..n {
        for i in 0..n {
            for k in 0..n {
                op[(i + j * n, k + j * n)] += a[(i, k)];
                op[(i + j * n, i + k * n)] += a[(j, k)];
            }
        }
    }
    solve_vec(op, q, n, "lyap")
}

/// Solves the discrete Lyapunov equation `A X A' - X + Q = 0`.
///
/// Method: the Kronecker form `(A (x) A - I) vec X = -vec Q` by LU with full
/// pivoting (as [`lyap`]). Errors when `lambda_i lambda_j = 1` for some pair
/// of eigenvalues of `A`.
pub fn dlyap(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let n = check::square("A", a)?;
    check::shape("Q", q, n, n, "like A")?;
    let eig = eigenvalues(a)?;
    for (i, li) in eig.iter().enumerate() {
        for lj in &eig[i..] {
            if (C64::new(1.0, 0.0) - li * lj).norm() <= 1e-10 {
                return Err(DesignError::Singular(format!(
                    "dlyap: A has eigenvalues {li:.6} and {lj:.6} with product 1, so A X A' - X + Q = 0 has no unique solution"
                )));
            }
        }
    }
    let mut op = -DMatrix::<f64>::identity(n * n, n * n);
    for j in 0..n {
        for i in 0..n {
            for l in 0..n {
                for k in 0..n {
                    op[(i + j * n, k + l * n)] += a[(j, l)] * a[(i, k)];
                }
            }
        }
    }
    solve_vec(op, q, n, "dlyap")
}

/// Solves `op vec X = -vec Q` and reshapes; symmetric `Q` gives symmetric `X`.
fn solve_vec(op: DMatrix<f64>, q: &DMatrix<f64>, n: usize, what: &str) -> Result<DMatrix<f64>> {
    let rhs = DVector::from_iterator(n * n, q.iter().map(|v| -v));
    let x = op.full_piv_lu().solve(&rhs).ok_or_else(|| {
        DesignError::Singular(format!("{what}: the Kronecker operator is singular"))
    })?;
    let x = DMatrix::from_column_slice(n, n, x.as_slice());
    check::finite("Lyapunov solution (operator nearly singular)", &x)?;
    let sym = (q - q.transpose()).amax() <= 1e-14 * q.amax();
    Ok(if sym { symmetrise(&x) } else { x })
}
