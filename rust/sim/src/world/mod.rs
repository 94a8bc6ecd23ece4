//! [`SimWorld`]: the rapier world holding the robot multibody and a scene, stepped
//! with joint torques, read out in the controller's (Pinocchio's) convention.
//!
//! Split by concept: `state.rs` (set, reset, read-out), `actuation.rs` (joint
//! torques, pushes, the step), `sensing.rs` (contact reports and touch events)
//! and `build.rs` (a fresh rapier world from the model and the scene).

mod actuation;
mod build;
mod sensing;
mod state;

use std::sync::Arc;

use contactgym_dynamics::spatial::Se3;
use contactgym_dynamics::{Data, Model};
use ::nalgebra::{DVector, Vector3};
use rapier3d_f64::prelude::*;

use crate::contact::{ContactBook, LinkContact, TouchEvent};
use crate::convert::{rot_from_r, vec_from_r};
use crate::error::{Result, SimError};
use crate::params::SimParams;
use crate::robot::RobotLayout;
use crate::scene::{Scene, Surface};
use build::build_world;

/// A push: a world force applied at a point of a link for some steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExternalForce {
    pub body: usize,
    /// Application point in the link frame.
    pub point: Vector3<f64>,
    /// Force in world axes, N.
    pub force: Vector3<f64>,
    /// Steps left.
    pub steps_left: u64,
}

/// Summary of one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepInfo {
    /// Simulated time after the step, s.
    pub time: f64,
    /// Steps taken since the last reset.
    pub steps: u64,
    /// Links touching something.
    pub touching_links: usize,
    /// Touching contact points over all links.
    pub contact_points: usize,
    /// Touch events (started + ended) of this step.
    pub touch_events: usize,
    /// Largest |v_i| (m/s or rad/s).
    pub max_speed: f64,
}

/// The simulated world. See the crate docs for conventions.
pub struct SimWorld {
    model: Arc<Model>,
    scene: Scene,
    surfaces: Vec<Surface>,
    params: SimParams,
    gravity: Vector3<f64>,
    world: PhysicsWorld,
    layout: RobotLayout,
    /// Multibody DoF index of each model joint's rate (`assembly_id`), per body (0 for the root).
    dof_index: Vec<usize>,
    ndofs: usize,
    disp: Vec<f64>,
    data: Data,
    zeros_nv: DVector<f64>,
    q: DVector<f64>,
    v: DVector<f64>,
    v_prev: DVector<f64>,
    acc: DVector<f64>,
    time: f64,
    steps: u64,
    pushes: Vec<ExternalForce>,
    book: ContactBook,
    diverged: Option<f64>,
}

impl SimWorld {
    /// Builds the world: `scene` is instantiated as given (ranges at their mid-points;
    /// pass `scene.sample(seed)` for a random instance); the robot starts at the neutral
    /// configuration with the base at the origin, at rest.
    pub fn new(model: Arc<Model>, scene: &Scene, params: SimParams) -> Result<SimWorld> {
        params.validate()?;
        scene.validate()?;
        let g = params.gravity.map(|g| Vector3::new(g[0], g[1], g[2])).unwrap_or(model.gravity);
        let (world, layout, surfaces) = build_world(&model, scene, &params, &g)?;
        let nb = model.nbodies();
        let (ndofs, dof_index) = match layout.multibody {
            Some(i) => {
                let mb = &world.multibody_joints[i];
                (mb.ndofs(), (0..nb).map(|b| mb.link(layout.link_ids[b]).map(|l| l.assembly_id()).unwrap_or(0)).collect())
            }
            None => (6, vec![0]),
        };
        if ndofs != model.nv {
            return Err(SimError::Model(format!("rapier multibody has {ndofs} DoFs, the model {}", model.nv)));
        }
        let nv = model.nv;
        let mut w = SimWorld {
            data: Data::new(&model),
            zeros_nv: DVector::zeros(nv),
            q: model.neutral(),
            v: DVector::zeros(nv),
            v_prev: DVector::zeros(nv),
            acc: DVector::zeros(nv),
            disp: vec![0.0; ndofs],
            book: ContactBook::new(nb),
            pushes: Vec::with_capacity(8),
            scene: scene.clone(),
            surfaces,
            params,
            gravity: g,
            world,
            layout,
            dof_index,
            ndofs,
            time: 0.0,
            steps: 0,
            diverged: None,
            model,
        };
        w.read_state();
        Ok(w)
    }

    // ---------------------------------------------------------------- accessors

    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }
    pub fn params(&self) -> &SimParams {
        &self.params
    }
    /// The scene as instantiated.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }
    /// The static surfaces; [`Contactee::Surface`] indexes this list.
    pub fn surfaces(&self) -> &[Surface] {
        &self.surfaces
    }
    /// Index of the surface called `name` (e.g. `"wall[0]"`).
    pub fn surface_id(&self, name: &str) -> Option<usize> {
        self.surfaces.iter().position(|s| s.name == name)
    }
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }
    pub fn dt(&self) -> f64 {
        self.params.dt
    }
    /// Simulated time since the last reset, s.
    pub fn time(&self) -> f64 {
        self.time
    }
    pub fn steps(&self) -> u64 {
        self.steps
    }
    /// Number of robot colliders.
    pub fn ncolliders(&self) -> usize {
        self.layout.colliders.len()
    }
    /// Degrees of freedom of the rapier multibody (= `model.nv`).
    pub fn ndofs(&self) -> usize {
        self.ndofs
    }
    /// Where the robot lives in the rapier sets (handles, frame offsets, filtered pairs).
    pub fn layout(&self) -> &RobotLayout {
        &self.layout
    }
    /// The underlying rapier world (read-only).
    pub fn rapier(&self) -> &PhysicsWorld {
        &self.world
    }
    /// `true` after a step diverged, until `reset`/`set_state`.
    pub fn is_diverged(&self) -> bool {
        self.diverged.is_some()
    }

    /// Configuration `q = [p, quat (x, y, z, w), joints]` of the URDF base link frame.
    pub fn q(&self) -> &DVector<f64> {
        &self.q
    }
    /// Velocity `v = [v_lin (base axes, of the base frame origin), omega (base axes), joint rates]`.
    pub fn v(&self) -> &DVector<f64> {
        &self.v
    }
    /// `(q, v)`.
    pub fn state(&self) -> (&DVector<f64>, &DVector<f64>) {
        (&self.q, &self.v)
    }
    /// Finite-difference acceleration of the last step, `(v_{k+1} - v_k) / dt` (zero before
    /// the first step). Its base rows are the rates of the base-axes components (the
    /// spatial acceleration in Pinocchio's convention), to first order in `dt`.
    pub fn acceleration(&self) -> &DVector<f64> {
        &self.acc
    }

    /// Contact state of every link (index = model body), after the last step.
    pub fn contacts(&self) -> &[LinkContact] {
        &self.book.contacts
    }
    pub fn link_contact(&self, body: usize) -> &LinkContact {
        &self.book.contacts[body]
    }
    pub fn is_touching(&self, body: usize) -> bool {
        self.book.contacts[body].touching
    }
    /// Touches that started or ended during the last step.
    pub fn touch_events(&self) -> &[TouchEvent] {
        &self.book.events
    }

    /// World placement of the URDF link frame of `body`, read from rapier.
    pub fn link_placement(&self, body: usize) -> Se3 {
        let rb = &self.world.bodies[self.layout.bodies[body]];
        let pose = rb.position();
        let r = rot_from_r(pose.rotation);
        Se3::new(r, vec_from_r(pose.translation) - r * self.layout.frame_offset[body])
    }
}
