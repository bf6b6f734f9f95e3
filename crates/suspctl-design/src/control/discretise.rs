//! Exact zero-order-hold discretisation.

use crate::{check, Result};
use nalgebra::DMatrix;

/// Exact zero-order-hold discretisation (paper eq. 27):
/// `G = exp(A T)`, `H = int_0^T exp(A s) ds B`, from one matrix exponential
/// of the augmented matrix `[[A, B], [0, 0]] T` (Van Loan), computed by
/// nalgebra's scaling-and-squaring Pade approximant.
///
/// `dt` is the sample period in s.
pub fn c2d(a: &DMatrix<f64>, b: &DMatrix<f64>, dt: f64) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
    let n = check::square("A", a)?;
    let m = check::rows("B", b, n, "rows like A")?;
    check::positive("dt", dt)?;
    let mut aug = DMatrix::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(&(a * dt));
    aug.view_mut((0, n), (n, m)).copy_from(&(b * dt));
    let e = aug.exp();
    check::finite("exp([A B; 0 0] dt) (A*dt too large)", &e)?;
    Ok((e.view((0, 0), (n, n)).into_owned(), e.view((0, n), (n, m)).into_owned()))
}
