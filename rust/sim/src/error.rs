//! Typed errors of the simulator. Every variant names its culprit (field, index, body).

use thiserror::Error;

/// Errors of scene loading, world construction and stepping.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SimError {
    /// A scene file or string that is not valid TOML for a [`crate::Scene`]
    /// (unknown field, wrong type...). The message is the parser's, which names the key.
    #[error("scene parse error: {0}")]
    SceneParse(String),
    /// A scene value outside its domain; `field` is the dotted path, e.g. `walls[0].distance`.
    #[error("{field} {reason}")]
    SceneField { field: String, reason: String },
    /// Context: the scene file an error came from.
    #[error("{file}: {source}")]
    InFile { file: String, source: Box<SimError> },
    /// The model cannot be simulated as given (zero mass body, unsupported geometry...).
    #[error("model: {0}")]
    Model(String),
    /// Invalid simulation parameters (`SimParams`); `field` names the parameter.
    #[error("params.{field} {reason}")]
    Params { field: &'static str, reason: String },
    /// An input array of the wrong length.
    #[error("{name} has length {got}, expected {expected}")]
    Shape { name: &'static str, expected: usize, got: usize },
    /// A NaN or infinite input; nothing was applied.
    #[error("{name}[{index}] is not finite ({value})")]
    NonFinite { name: &'static str, index: usize, value: f64 },
    /// An index (body, frame...) out of range.
    #[error("{name} index {index} out of range (< {len})")]
    Index { name: &'static str, index: usize, len: usize },
    /// The simulated state became non-finite or exceeded the speed bound after a step.
    /// The world is marked diverged: call `reset` (or `set_state`) before stepping again.
    #[error("simulation diverged at t = {time} s: {what}")]
    Diverged { time: f64, what: String },
    /// `step` was called on a diverged world without `reset`.
    #[error("the world diverged at t = {time} s; call reset() before stepping again")]
    NeedsReset { time: f64 },
}

/// Result alias of the crate.
pub type Result<T> = std::result::Result<T, SimError>;
