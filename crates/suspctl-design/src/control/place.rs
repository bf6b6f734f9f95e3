//! Single-input pole placement.

use super::linalg::{complex, eigenvalues, null_vector, shifted, Domain, C64, MAX_QR_ITER};
use super::structure::uncontrollable_mode;
use crate::{check, DesignError, Result};
use nalgebra::{DMatrix, DVector};

/// Single-input pole placement: `K` (1 x n) with `eig(A - B K) = poles`.
///
/// Method: for each requested pole `lambda` the closed-loop eigenvector `v`
/// and `s = K v` span the null space of `[A - lambda I, -B]`, taken from its
/// SVD (so poles at eigenvalues of `A` are fine); then `K V = S` is solved by
/// LU with real and imaginary parts for complex pairs, and refined by up to
/// three Newton steps on the eigenvalue sensitivities. Errors for a `B` with
/// more than one column, a pole count other than n, non-conjugate or
/// repeated poles, and uncontrollable `(A, B)`.
pub fn place(a: &DMatrix<f64>, b: &DMatrix<f64>, poles: &[C64]) -> Result<DMatrix<f64>> {
    let n = check::square("A", a)?;
    check::shape("B", b, n, 1, "single input: one column, rows like A")?;
    if poles.len() != n {
        return Err(DesignError::PoleRequest(format!(
            "{} poles requested for a system of order {n}",
            poles.len()
        )));
    }
    if poles.iter().any(|p| !p.re.is_finite() || !p.im.is_finite()) {
        return Err(DesignError::NonFinite { name: "poles" });
    }
    let scale = poles
        .iter()
        .map(|p| p.norm())
        .fold(a.norm(), f64::max)
        .max(1.0);
    for (i, p) in poles.iter().enumerate() {
        if poles[i + 1..]
            .iter()
            .any(|q| (p - q).norm() <= 1e-8 * scale)
        {
            return Err(DesignError::PoleRequest(format!(
                "pole {p:.6} is repeated; a single input can only place distinct poles with this method"
            )));
        }
        if p.im != 0.0 && !poles.iter().any(|q| (q - p.conj()).norm() <= 1e-12 * scale) {
            return Err(DesignError::PoleRequest(format!(
                "pole {p:.6} has no complex-conjugate partner"
            )));
        }
    }
    if let Some(l) = uncontrollable_mode(a, b, Domain::Continuous, false)? {
        return Err(DesignError::PoleRequest(format!(
            "(A, B) is not controllable: the mode at {l:.6} cannot be moved"
        )));
    }
    let mut v = DMatrix::<f64>::zeros(n, n);
    let mut s = DMatrix::<f64>::zeros(1, n);
    let mut col = 0;
    for p in poles {
        if p.im < 0.0 {
            continue; // its partner with positive imaginary part fills both columns
        }
        let (vec, sk) = closed_loop_eigenvector(a, b, *p)?;
        if p.im == 0.0 {
            v.set_column(col, &vec.map(|z| z.re));
            s[col] = sk.re;
            col += 1;
        } else {
            v.set_column(col, &vec.map(|z| z.re));
            v.set_column(col + 1, &vec.map(|z| z.im));
            s[col] = sk.re;
            s[col + 1] = sk.im;
            col += 2;
        }
    }
    let kt = v
        .transpose()
        .full_piv_lu()
        .solve(&s.transpose())
        .ok_or_else(|| {
            DesignError::Singular("place: closed-loop eigenvectors are linearly dependent".into())
        })?;
    refine_placement(a, b, kt.transpose(), poles)
}

/// Newton steps on `eig(A - b K) = poles` with the first-order eigenvalue
/// sensitivity `d lambda_i = -(w_i' b)(dK v_i) / (w_i' v_i)`; a step is kept
/// only if it lowers the largest pole error, so this never makes `K` worse.
fn refine_placement(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    k: DMatrix<f64>,
    poles: &[C64],
) -> Result<DMatrix<f64>> {
    let n = a.nrows();
    let mut best = (pole_error(&(a - b * &k), poles)?, k);
    for _ in 0..3 {
        let acl = a - b * &best.1;
        let mut jac = DMatrix::<f64>::zeros(2 * n, n);
        let mut rhs = DVector::<f64>::zeros(2 * n);
        for (i, (&target, mu)) in poles
            .iter()
            .zip(matched_eigenvalues(&acl, poles)?)
            .enumerate()
        {
            let v = null_vector(shifted(&acl, mu))?;
            let w = null_vector(shifted(&acl, mu).adjoint())?;
            let wb: C64 = w.iter().zip(b.iter()).map(|(wi, bi)| wi.conj() * bi).sum();
            let wv: C64 = w.iter().zip(v.iter()).map(|(wi, vi)| wi.conj() * vi).sum();
            let coef = -wb / wv;
            for j in 0..n {
                let d = coef * v[j];
                jac[(2 * i, j)] = d.re;
                jac[(2 * i + 1, j)] = d.im;
            }
            rhs[2 * i] = (target - mu).re;
            rhs[2 * i + 1] = (target - mu).im;
        }
        let Some(svd) = jac.try_svd(true, true, f64::EPSILON, MAX_QR_ITER) else {
            break;
        };
        let Ok(dk) = svd.solve(&rhs, 1e-14) else {
            break;
        };
        let k_new = &best.1 + DMatrix::from_row_slice(1, n, dk.as_slice());
        let err_new = pole_error(&(a - b * &k_new), poles)?;
        // Also stops on NaN: a step is kept only when it is a strict improvement.
        if err_new.partial_cmp(&best.0) != Some(std::cmp::Ordering::Less) {
            break;
        }
        best = (err_new, k_new);
    }
    Ok(best.1)
}

/// Eigenvalues of `m` in the order of `targets`, each matched greedily to the nearest target.
fn matched_eigenvalues(m: &DMatrix<f64>, targets: &[C64]) -> Result<Vec<C64>> {
    let mut got = eigenvalues(m)?;
    Ok(targets
        .iter()
        .map(|t| {
            let i = (0..got.len())
                .min_by(|&x, &y| (got[x] - t).norm().total_cmp(&(got[y] - t).norm()))
                .unwrap_or(0);
            got.swap_remove(i)
        })
        .collect())
}

/// Largest relative distance between the eigenvalues of `m` and `targets`.
fn pole_error(m: &DMatrix<f64>, targets: &[C64]) -> Result<f64> {
    Ok(matched_eigenvalues(m, targets)?
        .iter()
        .zip(targets)
        .map(|(g, t)| (g - t).norm() / t.norm().max(1.0))
        .fold(0.0, f64::max))
}

/// Null vector `(v, s)` of `[A - p I, -b]`, phase-normalised so a real `p`
/// gives a real `v`.
fn closed_loop_eigenvector(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    p: C64,
) -> Result<(DVector<C64>, C64)> {
    let n = a.nrows();
    // Square (n+1) x (n+1) with a zero last row, so the thin SVD holds the null vector.
    let mut m = DMatrix::<C64>::zeros(n + 1, n + 1);
    m.view_mut((0, 0), (n, n)).copy_from(&shifted(a, p));
    m.view_mut((0, n), (n, 1)).copy_from(&complex(&-b));
    let null = null_vector(m)?;
    let big = null
        .iter()
        .copied()
        .max_by(|x, y| x.norm().total_cmp(&y.norm()))
        .unwrap_or(C64::new(1.0, 0.0));
    let null = null.map(|z| z * big.norm() / big);
    Ok((null.rows(0, n).into_owned(), null[n]))
}
