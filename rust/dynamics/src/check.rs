//! Input validation shared by every public algorithm: lengths and finiteness.

use crate::error::{DynamicsError, Result};

/// Checks that `x` has `expected` entries, all finite.
pub(crate) fn vector(name: &str, x: &[f64], expected: usize) -> Result<()> {
    if x.len() != expected {
        return Err(DynamicsError::Shape { name: name.to_string(), expected, got: x.len() });
    }
    finite(name, x)
}

/// Checks that every entry of `x` is finite.
pub(crate) fn finite(name: &str, x: &[f64]) -> Result<()> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(DynamicsError::NonFinite { name: name.to_string(), index, value: x[index] }),
        None => Ok(()),
    }
}
