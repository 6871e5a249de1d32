//! corral's errors as Python exceptions, and the guard that keeps a Rust panic from
//! crossing into Python as anything but a [`CorralError`].

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::PyErr;
use std::panic::{catch_unwind, AssertUnwindSafe};

create_exception!(
    corral,
    CorralError,
    PyException,
    "Base class of the errors corral raises; the message is corral's own."
);
create_exception!(
    corral,
    TaskError,
    CorralError,
    "A task file or catalog name that cannot be used (unreadable, malformed, impossible task, unknown name)."
);
create_exception!(
    corral,
    PlannerError,
    CorralError,
    "An unknown planner, a bad planner or run parameter, or a bad planning budget."
);
create_exception!(
    corral,
    ActionError,
    CorralError,
    "An environment action that is not a push: unknown object, non-finite angles, a distance out of range, or a step before reset()."
);

/// A task error with corral's message.
pub fn task_error(e: impl std::fmt::Display) -> PyErr {
    TaskError::new_err(e.to_string())
}

/// A planner or parameter error with corral's message.
pub fn planner_error(e: impl std::fmt::Display) -> PyErr {
    PlannerError::new_err(e.to_string())
}

/// An action error.
pub fn action_error(msg: impl Into<String>) -> PyErr {
    ActionError::new_err(msg.into())
}

/// Runs `f`, turning a panic (a bug in corral) into a message instead of unwinding into
/// Python. Inputs are checked before the libraries are called; this is the last resort.
pub fn guarded<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|payload| {
        payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".to_string())
    })
}

/// The exception for a caught panic.
pub fn internal_error(message: String) -> PyErr {
    CorralError::new_err(format!(
        "internal error in corral (please report it): {message}"
    ))
}
