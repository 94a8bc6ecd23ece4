//! Typed errors of the controller. Each names its culprit.

use thiserror::Error;

#[derive(Debug, Error, Clone, PartialEq)]
pub enum ControlError {
    #[error(transparent)]
    Dynamics(#[from] contactgym_dynamics::DynamicsError),
    #[error("unknown task '{0}'")]
    UnknownTask(String),
    #[error("unknown contact '{0}'")]
    UnknownContact(String),
    #[error("a {what} named '{name}' already exists")]
    Duplicate { what: &'static str, name: String },
    #[error("{name}: {reason}")]
    InvalidValue { name: String, reason: String },
    #[error("hierarchical QP rejected the stack: {0}")]
    Hqp(#[from] contactgym_hqp::HqpError),
}

pub type Result<T> = std::result::Result<T, ControlError>;

/// Checks that every value is finite, naming the argument.
pub(crate) fn finite(name: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(ControlError::InvalidValue { name: format!("{name}[{i}]"), reason: format!("{} is not finite", values[i]) }),
        None => Ok(()),
    }
}
