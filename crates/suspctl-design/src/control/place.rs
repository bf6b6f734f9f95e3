//! Single-input pole placement.

use super::linalg::{complex, null_vector, shifted, Domain, C64};
use super::structure::uncontrollable_mode;
use crate::{check, DesignError, Result};
use nalgebra::{DMatrix, DVector};

/// Single-input pole placement: `K` (1 x n) with `eig(A - B K) = poles`.
///
/// Method: for each requested pole `lambda` the closed-loop eigenvector is
/// `(lambda I - A)^-1 B` (the null vector of `u1' (A - lambda I)` when
/// `lambda` is an eigenvalue of `A`; `u1` spans the complement of `B`); with
/// `X` these eigenvectors (real and imaginary parts for a complex pair) and
/// `L` the poles in real block form, `A - B K = X L X^-1`, whose row along
/// `B` gives `K` (the formula of scipy's `place_poles`). Errors for a `B` with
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
    // u0 = b / |b| and an orthonormal complement u1 (one Householder reflector).
    let bnorm = b.norm();
    let mut h = b.column(0) / bnorm;
    h[0] += if h[0] >= 0.0 { 1.0 } else { -1.0 };
    let reflector = DMatrix::<f64>::identity(n, n) - &h * h.transpose() * (2.0 / h.norm_squared());
    let (u0, u1t) = (reflector.column(0), reflector.columns(1, n - 1).transpose());
    let mut x = DMatrix::<f64>::zeros(n, n);
    let mut lam = DMatrix::<f64>::zeros(n, n);
    let mut col = 0;
    for p in poles {
        if p.im < 0.0 {
            continue; // its partner with positive imaginary part fills both columns
        }
        let v = closed_loop_eigenvector(a, b, &u1t, *p)?;
        if p.im == 0.0 {
            // A real pole's eigenvector is real up to a phase (the null-vector path's); take it off.
            let big = v
                .iter()
                .copied()
                .max_by(|x, y| x.norm().total_cmp(&y.norm()))
                .unwrap_or(C64::new(1.0, 0.0));
            x.set_column(col, &v.map(|z| (z * big.norm() / big).re));
            lam[(col, col)] = p.re;
            col += 1;
        } else {
            x.set_column(col, &v.map(|z| z.re));
            x.set_column(col + 1, &v.map(|z| z.im));
            lam[(col, col)] = p.re;
            lam[(col + 1, col + 1)] = p.re;
            lam[(col, col + 1)] = p.im;
            lam[(col + 1, col)] = -p.im;
            col += 2;
        }
    }
    // The closed loop A - b K = X Lambda X^-1 (scipy's place_poles formula): its
    // u0 row gives K, the rows u1 are A's unchanged.
    let closed_t = x
        .transpose()
        .full_piv_lu()
        .solve(&(&x * &lam).transpose())
        .ok_or_else(|| {
            DesignError::Singular("place: closed-loop eigenvectors are linearly dependent".into())
        })?;
    let k = (u0.transpose() * (a - closed_t.transpose())) / u0.dot(&b.column(0));
    Ok(DMatrix::from_row_slice(1, n, k.as_slice()))
}

/// The eigenvector of `A - b K` at `p`, unit length: `(p I - A)^-1 b`, which
/// `(A - b K) v = p v` forces whatever `K` is (solved directly, it is
/// accurate as inverse iteration is); at an eigenvalue of `A` itself, the
/// null vector of the rows the input cannot touch, `u1' (A - p I)`.
fn closed_loop_eigenvector(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    u1t: &DMatrix<f64>,
    p: C64,
) -> Result<DVector<C64>> {
    let n = a.nrows();
    let v = match (-shifted(a, p)).lu().solve(&complex(b)) {
        Some(v) if v.iter().all(|z| z.re.is_finite() && z.im.is_finite()) => {
            v.column(0).into_owned()
        }
        _ => {
            // (n-1) x n with a zero last row, so the SVD's V holds the null vector.
            let mut m = DMatrix::<C64>::zeros(n, n);
            m.rows_mut(0, n - 1)
                .copy_from(&(complex(u1t) * shifted(a, p)));
            null_vector(m)?
        }
    };
    let norm = v.norm();
    Ok(v.map(|z| z / norm))
}
