//! Simulation parameters and their defaults.
//!
//! | parameter | default | why |
//! |---|---|---|
//! | `dt` | 1 ms | the papers' 1 kHz control rate: one physics step per control tick; stiff foot contacts of a 58 kg robot are stable with one substep at 1 ms |
//! | `substeps` | 1 | rapier's `num_solver_iterations` (TGS-soft substeps): 1 is ~4x cheaper than rapier's default 4 and enough at 1 ms (see the bench and the tests) |
//! | `pgs_iterations` | 1 | rapier's `num_internal_pgs_iterations` per substep |
//! | `friction_model` | Coulomb | one friction cone per contact point, so per-point friction impulses are exact (rapier's `Simplified` model pools friction per manifold) |
//! | `robot_friction` | 1.0, combined by product | the scene's per-surface friction is then exactly the robot-surface friction |
//! | `self_collisions` | true | links that are parent/child, or whose colliders already overlap at the neutral configuration, never collide |
//! | `joint_limits` | true | URDF position limits become rapier multibody limit constraints |
//! | `max_speed` | 100 (m/s or rad/s) | any generalized speed above this after a step is reported as divergence |
//! | `touch_distance` | 1 mm | a contact point counts as touching when its gap is below this or it carries a normal impulse |
//! | `gravity` | the model's (0, 0, -9.81) | |
//! | `armature` | empty (none) | per-joint reflected rotor inertia (kg m^2), added to the diagonal of the joint-space mass matrix (MuJoCo's `armature`); the controller must model the same values (`ControllerParams::armature`; [`crate::Episode`] copies them) |

use crate::error::{Result, SimError};

/// rapier's friction models, re-exported as a plain enum so scenes and bindings need no rapier types.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrictionModel {
    /// One Coulomb cone per contact point (default).
    Coulomb,
    /// rapier's pooled friction per manifold plus a twist constraint (faster, less exact).
    Simplified,
}

/// Parameters of a [`crate::SimWorld`]. See the module docs for the defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct SimParams {
    /// Physics step, s.
    pub dt: f64,
    /// Solver substeps per step (rapier `num_solver_iterations`).
    pub substeps: usize,
    /// PGS iterations per substep (rapier `num_internal_pgs_iterations`).
    pub pgs_iterations: usize,
    pub friction_model: FrictionModel,
    /// Friction coefficient of the robot's colliders, combined with the surface's by product.
    pub robot_friction: f64,
    /// Contacts between non-adjacent links of the robot.
    pub self_collisions: bool,
    /// Enforce the URDF joint position limits.
    pub joint_limits: bool,
    /// Clamp joint torques to the URDF effort limits before applying them.
    pub clamp_effort: bool,
    /// Divergence bound on every generalized speed (m/s, rad/s).
    pub max_speed: f64,
    /// Gap under which a contact point counts as touching, m.
    pub touch_distance: f64,
    /// Gravity in world axes; `None` takes the model's.
    pub gravity: Option<[f64; 3]>,
    /// Reflected rotor inertia per joint (model joint order, kg m^2 or kg), added to the
    /// diagonal of the multibody's generalized mass matrix; empty = none. A geared
    /// actuator's rotor inertia times the squared gear ratio; it keeps the light distal
    /// links (wrists, grippers) from reaching rates a held torque cannot follow at
    /// large steps. See `contactgym_control::effort_scaled_armature`.
    pub armature: Vec<f64>,
}

impl Default for SimParams {
    fn default() -> Self {
        SimParams {
            dt: 1e-3,
            substeps: 1,
            pgs_iterations: 1,
            friction_model: FrictionModel::Coulomb,
            robot_friction: 1.0,
            self_collisions: true,
            joint_limits: true,
            clamp_effort: false,
            max_speed: 100.0,
            touch_distance: 1e-3,
            gravity: None,
            armature: Vec::new(),
        }
    }
}

impl SimParams {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: &'static str, reason: &str| Err(SimError::Params { field, reason: reason.to_string() });
        if !(self.dt.is_finite() && self.dt > 0.0 && self.dt <= 0.05) {
            return bad("dt", "must be in (0, 0.05] s");
        }
        if self.substeps == 0 || self.substeps > 64 {
            return bad("substeps", "must be in 1..=64");
        }
        if self.pgs_iterations == 0 || self.pgs_iterations > 64 {
            return bad("pgs_iterations", "must be in 1..=64");
        }
        if !(self.robot_friction.is_finite() && self.robot_friction >= 0.0) {
            return bad("robot_friction", "must be finite and >= 0");
        }
        if !(self.max_speed > 0.0) {
            return bad("max_speed", "must be > 0");
        }
        if !(self.touch_distance.is_finite() && self.touch_distance >= 0.0) {
            return bad("touch_distance", "must be finite and >= 0");
        }
        if self.armature.iter().any(|a| !(a.is_finite() && *a >= 0.0)) {
            return bad("armature", "must be finite and >= 0");
        }
        if let Some(g) = self.gravity {
            if g.iter().any(|x| !x.is_finite()) {
                return bad("gravity", "must be finite");
            }
        }
        Ok(())
    }
}
