//! Errors of the design side: bad input, or a numerical problem the input causes.

use thiserror::Error;

/// What went wrong in a design computation.
///
/// `Shape`, `NonFinite` and `Invalid` are bad input (Python: `ValueError`);
/// the rest are numerical outcomes of valid-looking input (Python:
/// `RuntimeError`, except `NotStabilisable`/`PoleRequest`, which are input
/// the caller can fix and map to `ValueError`).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DesignError {
    /// A matrix has the wrong dimensions.
    #[error("{name} has shape {found:?}, expected {expected}")]
    Shape {
        /// The argument's name.
        name: &'static str,
        /// What was expected, in words (e.g. "3x3 (square, like A)").
        expected: String,
        /// (rows, columns) found.
        found: (usize, usize),
    },
    /// An argument holds NaN or an infinity.
    #[error("{name} contains a non-finite entry (NaN or inf)")]
    NonFinite {
        /// The argument's name.
        name: &'static str,
    },
    /// An argument has a value outside its domain.
    #[error("{name}: {reason}")]
    Invalid {
        /// The argument's name.
        name: &'static str,
        /// Why it is rejected and what is allowed.
        reason: String,
    },
    /// (A, B) is not stabilisable (or (A, Q) not detectable) so no
    /// stabilising Riccati solution exists.
    #[error("{0}")]
    NotStabilisable(String),
    /// A pole-placement request that cannot be met.
    #[error("poles: {0}")]
    PoleRequest(String),
    /// A linear system that has no unique solution (e.g. a Lyapunov
    /// equation whose operator is singular).
    #[error("{0}")]
    Singular(String),
    /// An iteration did not converge within its cap.
    #[error("{0}")]
    NoConvergence(String),
    /// The solver rejected the problem data it was built from: a bug in
    /// suspctl, not in the input (please report it).
    #[error("{0} (a bug in suspctl; please report it)")]
    SolverSetup(String),
    /// An error from the on-line core (damper rule).
    #[error(transparent)]
    Core(#[from] suspctl_core::Error),
    /// A table's bytes were rejected (truncated, corrupt or inconsistent).
    #[error("table rejected: {0}")]
    Table(#[from] suspctl_core::table::TableError),
    /// The caller's interrupt check asked the work to stop (Python: the
    /// exception its signal handler raised, `KeyboardInterrupt` for Ctrl-C).
    #[error("interrupted")]
    Interrupted,
}

impl DesignError {
    /// The same error with argument name `from` reported as `to` (for
    /// wrappers whose arguments have other names than the function they call).
    pub fn renamed(self, from: &str, to: &'static str) -> Self {
        match self {
            DesignError::Shape {
                name,
                expected,
                found,
            } if name == from => DesignError::Shape {
                name: to,
                expected,
                found,
            },
            DesignError::NonFinite { name } if name == from => DesignError::NonFinite { name: to },
            DesignError::Invalid { name, reason } if name == from => {
                DesignError::Invalid { name: to, reason }
            }
            e => e,
        }
    }
}

/// Result alias of the design crate.
pub type Result<T> = std::result::Result<T, DesignError>;
