//! Actuation: joint torques applied as equal and opposite link wrenches,
//! external pushes, and the physics step with its divergence checks.

use contactgym_dynamics::JointKind;
use ::nalgebra::Vector3;

use super::{ExternalForce, SimWorld, StepInfo};
use crate::convert::vec_to_r;
use crate::checks::{joint_effort, joint_effort_offset, scan_state};
use crate::error::{Result, SimError};
use crate::robot::RobotFilter;

impl SimWorld {
    /// Applies a world `force` at `point` (link frame) of `body` for `duration` seconds
    /// (rounded to whole steps, at least one), starting with the next step. Pushes add up.
    pub fn apply_external_force(&mut self, body: usize, point: Vector3<f64>, force: Vector3<f64>, duration: f64) -> Result<()> {
        let push = ExternalForce::new(&self.model, body, point, force, duration, self.params.dt)?;
        self.pushes.push(push);
        Ok(())
    }

    /// Cancels every pending push.
    pub fn clear_external_forces(&mut self) {
        self.pushes.clear();
    }

    /// Pushes still pending.
    pub fn external_forces(&self) -> &[ExternalForce] {
        &self.pushes
    }

    /// One physics step with joint efforts `tau`: either of length `nv` (generalized
    /// forces; the 6 base rows of a floating base are ignored) or of length `njoints`
    /// (joint order = `model.joint_names()`). Non-finite or mis-sized input is rejected
    /// before anything is applied; a non-finite or too fast state after the step returns
    /// [`SimError::Diverged`] and the world needs `reset`.
    pub fn step(&mut self, tau: &[f64]) -> Result<StepInfo> {
        if let Some(t) = self.diverged {
            return Err(SimError::NeedsReset { time: t });
        }
        let model = self.model.clone();
        let off = joint_effort_offset(&model, tau)?;

        // Clear last step's user forces, then apply the joint efforts as equal and
        // opposite torques (forces) on child and parent about (along) the world joint axis.
        for &h in &self.layout.bodies {
            let rb = &mut self.world.bodies[h];
            rb.reset_forces(false);
            rb.reset_torques(false);
        }
        for b in 1..model.nbodies() {
            let body = &model.bodies[b];
            let t = joint_effort(&model, &self.params, tau, off, b);
            if t == 0.0 {
                continue;
            }
            let p = body.parent.expect("non-root body has a parent");
            let (hc, hp) = (self.layout.bodies[b], self.layout.bodies[p]);
            let child_pose = *self.world.bodies[hc].position();
            let axis = child_pose.rotation * vec_to_r(&body.axis);
            match body.kind {
                JointKind::Revolute => {
                    self.world.bodies[hc].add_torque(axis * t, true);
                    self.world.bodies[hp].add_torque(axis * (-t), true);
                }
                JointKind::Prismatic => {
                    // Same application point on both bodies: a pure force pair on the DoF.
                    let point = child_pose.translation;
                    self.world.bodies[hc].add_force_at_point(axis * t, point, true);
                    self.world.bodies[hp].add_force_at_point(axis * (-t), point, true);
                }
                JointKind::Root => {}
            }
        }
        for push in &mut self.pushes {
            let h = self.layout.bodies[push.body];
            let rb = &mut self.world.bodies[h];
            let pose = *rb.position();
            let point = pose * vec_to_r(&(push.point - self.layout.frame_offset[push.body]));
            rb.add_force_at_point(vec_to_r(&push.force), point, true);
            push.steps_left -= 1;
        }
        self.pushes.retain(|p| p.steps_left > 0);

        self.v_prev.copy_from(&self.v);
        {
            let filter = RobotFilter { layout: &self.layout };
            self.world.step_with_events(&filter, &());
        }
        self.time += self.params.dt;
        self.steps += 1;
        self.read_state();

        // Divergence checks.
        let mut scan = scan_state(&self.q, &self.v, self.params.max_speed);
        if scan.is_ok() && !self.world.quarantine().is_empty() {
            scan = Err("rapier quarantined a body or collider with a non-finite state".into());
        }
        let max_speed = match scan {
            Ok(s) => s,
            Err(what) => {
                self.diverged = Some(self.time);
                return Err(SimError::Diverged { time: self.time, what });
            }
        };
        let inv_dt = 1.0 / self.params.dt;
        for k in 0..self.v.len() {
            self.acc[k] = (self.v[k] - self.v_prev[k]) * inv_dt;
        }

        self.gather_contacts();
        let (touching_links, contact_points, touch_events) = self.book.counts();
        Ok(StepInfo { time: self.time, steps: self.steps, touching_links, contact_points, touch_events, max_speed })
    }
}
