//! Whole-body controller: the stack of tasks and contacts turned into a
//! hierarchical QP of inverse dynamics (Saab et al., T-RO 2013), its balance
//! indicators (ZMP, robustness VI-C), the options (behaviours) that edit the
//! stack over time, and the robot profile the stacks are built from.

pub mod cone;
pub mod contact;
pub mod controller;
pub mod error;
pub mod gauss_formulation;
pub mod indicators;
pub mod options;
pub mod profile;
pub mod reference;
pub mod stacks;
pub mod supervisor;
pub mod task;
pub mod wrench_cone;

pub use contact::{Contact, ContactPhase, ContactSpec};
pub use controller::{effort_scaled_armature, ControlOutput, ControlStatus, Controller, ControllerParams, LevelKind};
pub use error::{ControlError, Result};
pub use options::{Behaviour, OptionEvent, OptionKind, OptionParams, OptionPhase, OptionRunner};
pub use profile::RobotProfile;
pub use reference::TaskReference;
pub use supervisor::Supervisor;
pub use task::{Gain, Task, TaskKind};
