//! The one map from Rust errors to Python exceptions.
//!
//! Bad input subclasses `ValueError`; numerical failure subclasses `RuntimeError`.

use pyo3::create_exception;
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use suspctl_design::DesignError;

create_exception!(
    suspctl,
    DimensionError,
    PyValueError,
    "An array argument has the wrong shape."
);
create_exception!(
    suspctl,
    NonFiniteError,
    PyValueError,
    "An argument contains NaN or an infinity."
);
create_exception!(
    suspctl,
    InvalidInputError,
    PyValueError,
    "An argument has a value outside its domain."
);
create_exception!(
    suspctl,
    NotStabilisableError,
    PyValueError,
    "(A, B) is not stabilisable or (Q, A) not detectable."
);
create_exception!(
    suspctl,
    PoleRequestError,
    PyValueError,
    "Requested poles cannot be placed (repeated, unpaired, wrong count, or uncontrollable mode)."
);
create_exception!(
    suspctl,
    NumericalError,
    PyRuntimeError,
    "A computation failed numerically (singular operator, no convergence, divergence)."
);

/// Converts a design error to the matching Python exception.
pub fn py_err(e: DesignError) -> PyErr {
    let msg = e.to_string();
    match e {
        DesignError::Shape { .. } => DimensionError::new_err(msg),
        DesignError::NonFinite { .. } => NonFiniteError::new_err(msg),
        DesignError::Invalid { .. } => InvalidInputError::new_err(msg),
        DesignError::NotStabilisable(_) => NotStabilisableError::new_err(msg),
        DesignError::PoleRequest(_) => PoleRequestError::new_err(msg),
        DesignError::Singular(_) | DesignError::NoConvergence(_) | DesignError::SolverSetup(_) => {
            NumericalError::new_err(msg)
        }
        DesignError::Core(c) => core_err(c),
        DesignError::Table(_) => InvalidInputError::new_err(msg),
        DesignError::Interrupted => PyKeyboardInterrupt::new_err(msg),
    }
}

/// Converts an on-line core error to the matching Python exception.
pub fn core_err(e: suspctl_core::Error) -> PyErr {
    match e {
        suspctl_core::Error::NonFinite(_) => NonFiniteError::new_err(e.to_string()),
        _ => InvalidInputError::new_err(e.to_string()),
    }
}

/// Registers the exception classes on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("DimensionError", py.get_type::<DimensionError>())?;
    m.add("NonFiniteError", py.get_type::<NonFiniteError>())?;
    m.add("InvalidInputError", py.get_type::<InvalidInputError>())?;
    m.add(
        "NotStabilisableError",
        py.get_type::<NotStabilisableError>(),
    )?;
    m.add("PoleRequestError", py.get_type::<PoleRequestError>())?;
    m.add("NumericalError", py.get_type::<NumericalError>())?;
    Ok(())
}
