//! Steady-state Kalman filter gain.

use super::riccati::dare;
use crate::{check, DesignError, Result};
use nalgebra::DMatrix;

/// Steady-state Kalman gain in filter form, `L = P C' (C P C' + V)^-1`
/// (n x p), with `P` the stabilising solution of the filter DARE for
/// `(G', C', W, V)`: the correction `x_c = x + L (y - C x)` of the predicted
/// estimate `x`. `W` (n x n, PSD) and `V` (p x p, PD) are the process and
/// measurement noise covariances, in the squared units of the state and of `y`.
pub fn kalman_gain(
    g: &DMatrix<f64>,
    c: &DMatrix<f64>,
    w: &DMatrix<f64>,
    v: &DMatrix<f64>,
) -> Result<DMatrix<f64>> {
    let n = check::square("G", g)?;
    if c.ncols() != n || c.nrows() == 0 {
        return Err(DesignError::Shape {
            name: "C",
            expected: format!("px{n} (columns like G)"),
            found: c.shape(),
        });
    }
    check::finite("C", c)?;
    check::shape("W", w, n, n, "like G")?;
    check::shape(
        "V",
        v,
        c.nrows(),
        c.nrows(),
        "one row and column per measurement",
    )?;
    let p = dare(&g.transpose(), &c.transpose(), w, v).map_err(|e| {
        e.renamed("Q", "W")
            .renamed("R", "V")
            .renamed("A", "G")
            .renamed("B", "C")
    })?;
    let s = c * &p * c.transpose() + v;
    let sinv = s
        .try_inverse()
        .ok_or_else(|| DesignError::Singular("C P C' + V is singular".into()))?;
    Ok(&p * c.transpose() * sinv)
}
