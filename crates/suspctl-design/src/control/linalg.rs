//! Dense eigenvalue and singular-value helpers shared by the control
//! primitives: bounded iterations, errors instead of hangs.

use crate::{DesignError, Result};
use nalgebra::{Complex, DMatrix, DVector};

/// Complex number type of eigenvalues and poles.
pub type C64 = Complex<f64>;

/// Which stability region a check refers to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Domain {
    /// Continuous time: stable means Re(lambda) < 0.
    Continuous,
    /// Discrete time: stable means |lambda| < 1.
    Discrete,
}

impl Domain {
    pub(crate) fn unstable(self, l: C64) -> bool {
        match self {
            Domain::Continuous => l.re >= 0.0,
            Domain::Discrete => l.norm() >= 1.0,
        }
    }
}

/// Iteration cap of nalgebra's SVD and symmetric QR, whose defaults
/// iterate without bound; these matrices converge in far fewer.
pub(crate) const MAX_QR_ITER: usize = 10_000;

/// Eigenvalues of a square matrix: faer's Hessenberg-QR (LAPACK-grade
/// accuracy, bounded iterations).
pub fn eigenvalues(a: &DMatrix<f64>) -> Result<Vec<C64>> {
    let m = faer::Mat::<f64>::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)]);
    m.eigenvalues()
        .map_err(|e| DesignError::NoConvergence(format!("eigenvalues did not converge: {e:?}")))
}

/// Smallest eigenvalue of the symmetric part of `m` (symmetric QR, capped).
pub(crate) fn min_eig(m: &DMatrix<f64>) -> Result<f64> {
    let s = (m + m.transpose()) * 0.5;
    nalgebra::SymmetricEigen::try_new(s, f64::EPSILON, MAX_QR_ITER)
        .map(|e| e.eigenvalues.min())
        .ok_or_else(|| DesignError::NoConvergence("symmetric eigenvalues did not converge".into()))
}

/// Unit right null vector of a (nearly) singular square complex matrix:
/// the right singular vector of its smallest singular value.
pub(crate) fn null_vector(m: DMatrix<C64>) -> Result<DVector<C64>> {
    let svd = m
        .try_svd(false, true, f64::EPSILON, MAX_QR_ITER)
        .ok_or_else(|| DesignError::NoConvergence("SVD did not converge".into()))?;
    let imin = svd.singular_values.imin();
    let vt = svd
        .v_t
        .ok_or_else(|| DesignError::NoConvergence("SVD returned no V".into()))?;
    Ok(vt.row(imin).transpose().map(|z| z.conj()))
}

/// Smallest singular value of a complex matrix.
pub(crate) fn min_singular_value(m: DMatrix<C64>) -> Result<f64> {
    m.try_svd(false, false, f64::EPSILON, MAX_QR_ITER)
        .map(|s| s.singular_values.min())
        .ok_or_else(|| DesignError::NoConvergence("SVD did not converge".into()))
}

pub(crate) fn complex(a: &DMatrix<f64>) -> DMatrix<C64> {
    a.map(|v| C64::new(v, 0.0))
}

pub(crate) fn shifted(a: &DMatrix<f64>, l: C64) -> DMatrix<C64> {
    let mut m = complex(a);
    for i in 0..a.nrows() {
        m[(i, i)] -= l;
    }
    m
}

pub(crate) fn symmetrise(m: &DMatrix<f64>) -> DMatrix<f64> {
    (m + m.transpose()) * 0.5
}

/// Largest eigenvalue modulus.
pub fn spectral_radius(a: &DMatrix<f64>) -> Result<f64> {
    Ok(eigenvalues(a)?.iter().map(|l| l.norm()).fold(0.0, f64::max))
}
