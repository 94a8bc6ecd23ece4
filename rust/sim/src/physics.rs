//! [`Physics`]: the narrow interface between the closed loop (and the renderer) and a
//! physics engine. An engine is built from the same `Model`, robot parameters
//! ([`SimParams`]) and [`Scene`]; it is written a state, applied joint torques and
//! external forces, stepped, and read back: the state in the controller's
//! (Pinocchio's) convention, link placements, and per-link contacts (points,
//! normals, forces) and touch events.
//!
//! | engine | type | name |
//! |---|---|---|
//! | rapier (default) | [`SimWorld`] | `"rapier"` |
//! | MuJoCo 3.17 (cargo feature `mujoco`) | `mujoco::MjWorld` | `"mujoco"` |

use std::sync::Arc;

use contactgym_dynamics::spatial::Se3;
use contactgym_dynamics::Model;
use nalgebra::{DVector, Vector3};

use crate::contact::{LinkContact, TouchEvent};
use crate::error::{Result, SimError};
use crate::params::SimParams;
use crate::scene::{Scene, Surface};
use crate::world::{SimWorld, StepInfo};

/// The physics engines, by name.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Engine {
    #[default]
    Rapier,
    Mujoco,
}

impl Engine {
    /// Every engine, in the order their names are listed.
    pub const ALL: [Engine; 2] = [Engine::Rapier, Engine::Mujoco];

    pub fn name(&self) -> &'static str {
        match self {
            Engine::Rapier => "rapier",
            Engine::Mujoco => "mujoco",
        }
    }

    /// The engine called `name`; an error listing the choices otherwise.
    pub fn from_name(name: &str) -> Result<Engine> {
        Engine::ALL.into_iter().find(|e| e.name() == name).ok_or_else(|| SimError::Params {
            field: "physics",
            reason: format!("unknown engine {name:?} (choices: {})", Engine::ALL.map(|e| e.name()).join(", ")),
        })
    }

    /// A world of this engine: `model` in `scene`, standing at the model's neutral
    /// configuration until reset. MuJoCo's MJCF takes the default
    /// [`crate::mujoco::MjcfOptions`]; a build without the `mujoco` feature says so.
    pub fn build(&self, model: Arc<Model>, scene: &Scene, params: SimParams) -> Result<Box<dyn Physics>> {
        match self {
            Engine::Rapier => Ok(Box::new(SimWorld::new(model, scene, params)?)),
            #[cfg(feature = "mujoco")]
            Engine::Mujoco => Ok(Box::new(crate::mujoco::MjWorld::new(model, scene, params, &Default::default())?)),
            #[cfg(not(feature = "mujoco"))]
            Engine::Mujoco => Err(SimError::Params { field: "physics", reason: "this build has no MuJoCo (cargo feature `mujoco`)".into() }),
        }
    }
}

/// A physics engine holding the robot and a scene (see the module docs).
pub trait Physics: Send + Sync {
    fn engine(&self) -> Engine;
    fn model(&self) -> &Arc<Model>;
    /// The scene as instantiated.
    fn scene(&self) -> &Scene;
    /// The static surfaces; [`crate::Contactee::Surface`] indexes this list.
    fn surfaces(&self) -> &[Surface];
    /// Index of the surface called `name` (e.g. `"wall[0]"`).
    fn surface_id(&self, name: &str) -> Option<usize> {
        self.surfaces().iter().position(|s| s.name == name)
    }
    /// Simulated time since the last reset, s.
    fn time(&self) -> f64;
    /// Configuration `q = [p, quat (x, y, z, w), joints]` of the base link frame.
    fn q(&self) -> &DVector<f64>;
    /// Velocity `v = [v_lin (base axes), omega (base axes), joint rates]`.
    fn v(&self) -> &DVector<f64>;
    /// World placement of the link frame of `body`.
    fn link_placement(&self, body: usize) -> Se3;
    /// Contact state of every link (index = model body), after the last step.
    fn contacts(&self) -> &[LinkContact];
    fn link_contact(&self, body: usize) -> &LinkContact {
        &self.contacts()[body]
    }
    fn is_touching(&self, body: usize) -> bool {
        self.contacts()[body].touching
    }
    /// Touches that started or ended during the last step.
    fn touch_events(&self) -> &[TouchEvent];
    /// A fresh world (time 0, no contact history) at `(q, v)`.
    fn reset(&mut self, q: &[f64], v: &[f64]) -> Result<()>;
    /// The same on another scene.
    fn reset_with_scene(&mut self, scene: &Scene, q: &[f64], v: &[f64]) -> Result<()>;
    /// A world `force` at `point` (link frame) of `body` for `duration` s.
    fn apply_external_force(&mut self, body: usize, point: Vector3<f64>, force: Vector3<f64>, duration: f64) -> Result<()>;
    /// One step with the joint torques `tau` (one per joint).
    fn step(&mut self, tau: &[f64]) -> Result<StepInfo>;
}

impl Physics for SimWorld {
    fn engine(&self) -> Engine {
        Engine::Rapier
    }
    fn model(&self) -> &Arc<Model> {
        SimWorld::model(self)
    }
    fn scene(&self) -> &Scene {
        SimWorld::scene(self)
    }
    fn surfaces(&self) -> &[Surface] {
        SimWorld::surfaces(self)
    }
    fn time(&self) -> f64 {
        SimWorld::time(self)
    }
    fn q(&self) -> &DVector<f64> {
        SimWorld::q(self)
    }
    fn v(&self) -> &DVector<f64> {
        SimWorld::v(self)
    }
    fn link_placement(&self, body: usize) -> Se3 {
        SimWorld::link_placement(self, body)
    }
    fn contacts(&self) -> &[LinkContact] {
        SimWorld::contacts(self)
    }
    fn touch_events(&self) -> &[TouchEvent] {
        SimWorld::touch_events(self)
    }
    fn reset(&mut self, q: &[f64], v: &[f64]) -> Result<()> {
        SimWorld::reset(self, q, v)
    }
    fn reset_with_scene(&mut self, scene: &Scene, q: &[f64], v: &[f64]) -> Result<()> {
        SimWorld::reset_with_scene(self, scene, q, v)
    }
    fn apply_external_force(&mut self, body: usize, point: Vector3<f64>, force: Vector3<f64>, duration: f64) -> Result<()> {
        SimWorld::apply_external_force(self, body, point, force, duration)
    }
    fn step(&mut self, tau: &[f64]) -> Result<StepInfo> {
        SimWorld::step(self, tau)
    }
}
