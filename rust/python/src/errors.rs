//! Typed Rust errors -> Python exceptions.

use contactgym_dynamics::DynamicsError;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::PyErr;

/// `ValueError` for bad input, `RuntimeError` for numerical failure.
pub fn dynamics(e: DynamicsError) -> PyErr {
    let inner = match &e {
        DynamicsError::InFile { source, .. } => source.as_ref(),
        other => other,
    };
    match inner {
        DynamicsError::Numerical(_) => PyRuntimeError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}
