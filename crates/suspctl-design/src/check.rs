//! Argument checks shared by every design function: shapes, finiteness, symmetry.

use crate::{DesignError, Result};
use nalgebra::DMatrix;

/// Errors unless every entry of `m` is finite.
pub fn finite(name: &'static str, m: &DMatrix<f64>) -> Result<()> {
    if m.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(DesignError::NonFinite { name })
    }
}

/// Errors unless `m` is finite, square and non-empty; returns its order.
pub fn square(name: &'static str, m: &DMatrix<f64>) -> Result<usize> {
    if m.nrows() != m.ncols() || m.nrows() == 0 {
        return Err(DesignError::Shape {
            name,
            expected: "a non-empty square matrix".into(),
            found: m.shape(),
        });
    }
    finite(name, m)?;
    Ok(m.nrows())
}

/// Errors unless `m` is finite with exactly `rows` x `cols`.
pub fn shape(
    name: &'static str,
    m: &DMatrix<f64>,
    rows: usize,
    cols: usize,
    like: &str,
) -> Result<()> {
    if m.shape() != (rows, cols) {
        return Err(DesignError::Shape {
            name,
            expected: format!("{rows}x{cols} ({like})"),
            found: m.shape(),
        });
    }
    finite(name, m)
}

/// Errors unless `m` is finite with `rows` rows and at least one column; returns the column count.
pub fn rows(name: &'static str, m: &DMatrix<f64>, rows: usize, like: &str) -> Result<usize> {
    if m.nrows() != rows || m.ncols() == 0 {
        return Err(DesignError::Shape {
            name,
            expected: format!("{rows}xm with m >= 1 ({like})"),
            found: m.shape(),
        });
    }
    finite(name, m)?;
    Ok(m.ncols())
}

/// Errors unless `m` is symmetric to 1e-10 relative (in the max norm).
pub fn symmetric(name: &'static str, m: &DMatrix<f64>) -> Result<()> {
    let scale = m.amax().max(f64::MIN_POSITIVE);
    if (m - m.transpose()).amax() > 1e-10 * scale {
        return Err(DesignError::Invalid {
            name,
            reason: "must be symmetric".into(),
        });
    }
    Ok(())
}

/// Errors unless the symmetric `m` is positive semidefinite (`strict`: definite).
pub fn definite(name: &'static str, m: &DMatrix<f64>, strict: bool) -> Result<()> {
    symmetric(name, m)?;
    let min = crate::control::linalg::min_eig(m)?;
    let tol = 1e-12 * m.amax();
    let ok = if strict { min > tol } else { min >= -tol * 1e3 };
    if ok {
        Ok(())
    } else {
        let kind = if strict {
            "positive definite"
        } else {
            "positive semidefinite"
        };
        Err(DesignError::Invalid {
            name,
            reason: format!("must be {kind} (smallest eigenvalue {min:.3e})"),
        })
    }
}

/// Errors unless `v` is a finite number > 0.
pub fn positive(name: &'static str, v: f64) -> Result<()> {
    if !v.is_finite() {
        return Err(DesignError::NonFinite { name });
    }
    if v <= 0.0 {
        return Err(DesignError::Invalid {
            name,
            reason: format!("must be > 0, got {v}"),
        });
    }
    Ok(())
}

/// The option of `all` whose `name` is `given`, or an error on `arg` listing the names.
pub fn named<T: Copy>(
    arg: &'static str,
    all: &[T],
    name: impl Fn(T) -> &'static str,
    given: &str,
) -> Result<T> {
    all.iter()
        .copied()
        .find(|&t| name(t) == given)
        .ok_or_else(|| {
            let names: Vec<String> = all.iter().map(|&t| format!("'{}'", name(t))).collect();
            DesignError::Invalid {
                name: arg,
                reason: format!("must be one of {}, got {given:?}", names.join(", ")),
            }
        })
}
