//! The simulated world (rapier): the humanoid as a reduced-coordinate multibody
//! built from the same `Model` as the controller, scenes, torque actuation,
//! contact sensing.
//!
//! See `README.md` in this crate for the API tour, conventions and defaults.
#![doc = include_str!("../README.md")]

mod checks;
mod convert;
pub mod contact;
pub mod episode;
pub mod error;
mod mesh;
#[cfg(feature = "mujoco")]
pub mod mujoco;
pub mod params;
pub mod physics;
pub mod render;
pub mod robot;
pub mod scene;
pub mod world;

#[cfg(test)]
mod tests;

pub use contact::{ContactPoint, Contactee, LinkContact, TouchEvent, TouchKind};
pub use episode::{
    standing_stack, Consistency, Episode, EpisodeParams, EpisodeRecords, EpisodeStatus, Formulation, ResetOptions, StackBuilder, StepReport,
};
pub use error::{Result, SimError};
pub use params::{FrictionModel, SimParams};
pub use physics::{Engine, Physics};
pub use render::{Camera, Overlay, RenderSettings, Renderer};
pub use scene::{Param, Scene, Surface, SurfaceShape};
pub use world::{ExternalForce, SimWorld, StepInfo};
