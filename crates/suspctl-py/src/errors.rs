//! The one map from Rust errors to Python exceptions.
//!
//! Bad input subclasses `ValueError`; numerical failure subclasses `RuntimeError`.

use pyo3::create_exception;
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::sync::{Arc, Mutex};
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

/// How often a long call looks for Python's signals: within about a second of Ctrl-C.
const SIGNAL_CHECK: std::time::Duration = std::time::Duration::from_millis(50);

/// Runs `work` with the GIL released and Python's signals checked about
/// every [`SIGNAL_CHECK`] at its checkpoints (`suspctl_design::Interrupt`);
/// a signal handler's exception (``KeyboardInterrupt`` for Ctrl-C) is what
/// the call raises, any other error is mapped by [`py_err`].
pub fn interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce() -> suspctl_design::Result<T> + Send,
) -> PyResult<T> {
    let raised: Arc<Mutex<Option<PyErr>>> = Arc::default();
    let seen = Arc::clone(&raised);
    let last = Mutex::new(std::time::Instant::now());
    let interrupt = suspctl_design::Interrupt::new(move || {
        let Ok(mut last) = last.lock() else {
            return false;
        };
        if last.elapsed() < SIGNAL_CHECK {
            return false;
        }
        *last = std::time::Instant::now();
        Python::attach(|py| match py.check_signals() {
            Ok(()) => false,
            Err(e) => {
                if let Ok(mut slot) = seen.lock() {
                    *slot = Some(e);
                }
                true
            }
        })
    });
    match py.detach(|| interrupt.during(work)) {
        Err(DesignError::Interrupted) => Err(raised
            .lock()
            .ok()
            .and_then(|mut e| e.take())
            .unwrap_or_else(|| PyKeyboardInterrupt::new_err("interrupted"))),
        out => out.map_err(py_err),
    }
}

/// A `TypeError` naming the argument `name` and what it must be.
pub fn wrong_type(name: &str, must_be: &str) -> PyErr {
    pyo3::exceptions::PyTypeError::new_err(format!("{name} must be {must_be}"))
}

/// The error of a call that needs the optional `sdp` feature.
pub fn needs_sdp(call: &str) -> PyErr {
    pyo3::exceptions::PyNotImplementedError::new_err(format!(
        "{call} needs suspctl built with the 'sdp' feature (system OpenBLAS): \
         MATURIN_PEP517_ARGS='--features sdp' pip install ."
    ))
}

/// Converts an on-line core error to the matching Python exception.
pub fn core_err(e: suspctl_core::Error) -> PyErr {
    match e {
        suspctl_core::Error::NonFinite(_)
        | suspctl_core::Error::Entry(_, _, suspctl_core::Fault::NonFinite) => {
            NonFiniteError::new_err(e.to_string())
        }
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
