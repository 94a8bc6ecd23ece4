//! The robot's state in the controller's convention: checked, written into
//! rapier (teleport, reset) and read back after every step.

use contactgym_dynamics::kinematics::forward_kinematics_acc;
use contactgym_dynamics::JointKind;
use ::nalgebra::Vector3;
use rapier3d_f64::math::Pose;

use super::build::build_world;
use super::SimWorld;
use crate::convert::{quat_to_r, rot_from_r, vec_from_r, vec_to_r};
use crate::checks::check_state;
use crate::error::{Result, SimError};
use crate::scene::Scene;

impl SimWorld {
    /// Teleports the robot to `(q, v)` (controller convention), keeping the contact
    /// caches and pending pushes. Clears a divergence. For a reproducible restart use [`SimWorld::reset`].
    pub fn set_state(&mut self, q: &[f64], v: &[f64]) -> Result<()> {
        check_state(&self.model, q, v)?;
        if self.diverged.is_some() {
            return self.reset(q, v);
        }
        self.write_state(q, v)?;
        self.read_state();
        self.v_prev.copy_from(&self.v);
        self.acc.fill(0.0);
        Ok(())
    }

    /// Rebuilds the world from scratch (same model, scene and parameters), sets `(q, v)`,
    /// time 0, no pushes, no contacts. Bitwise reproducible: the same `reset` and the
    /// same torques give the same trajectory.
    pub fn reset(&mut self, q: &[f64], v: &[f64]) -> Result<()> {
        check_state(&self.model, q, v)?;
        let (world, layout, surfaces) = build_world(&self.model, &self.scene, &self.params, &self.gravity)?;
        self.world = world;
        self.layout = layout;
        self.surfaces = surfaces;
        self.time = 0.0;
        self.steps = 0;
        self.pushes.clear();
        self.diverged = None;
        self.book.clear();
        self.write_state(q, v)?;
        self.read_state();
        self.v_prev.copy_from(&self.v);
        self.acc.fill(0.0);
        Ok(())
    }

    /// Replaces the scene (e.g. a new sample) and resets to `(q, v)`.
    pub fn reset_with_scene(&mut self, scene: &Scene, q: &[f64], v: &[f64]) -> Result<()> {
        scene.validate()?;
        self.scene = scene.clone();
        self.reset(q, v)
    }

    fn write_state(&mut self, q: &[f64], v: &[f64]) -> Result<()> {
        let model = self.model.clone();
        let fb = model.floating_base;
        let mb_index = self.layout.multibody;

        // Root pose on its rigid body (the multibody reads it back in forward_kinematics).
        if fb {
            let rot = quat_to_r(q[3], q[4], q[5], q[6]);
            let r = rot_from_r(rot);
            let p = Vector3::new(q[0], q[1], q[2]);
            let t = p + r * self.layout.frame_offset[0];
            let rb = &mut self.world.bodies[self.layout.bodies[0]];
            rb.set_position(Pose::from_parts(vec_to_r(&t), rot), true);
        }

        // Joint coordinates: two exact displacement passes (to 0, then to the target).
        if let Some(mb_index) = mb_index {
            let mb = self.world.multibody_joints.get_multibody_mut(mb_index).expect("robot multibody");
            for pass in 0..2 {
                self.disp.iter_mut().for_each(|d| *d = 0.0);
                for b in 1..model.nbodies() {
                    let body = &model.bodies[b];
                    let link = mb.link(self.layout.link_ids[b]).expect("link");
                    let k = coord_index(body.kind);
                    let cur = link.joint().coords()[k];
                    self.disp[self.dof_index[b]] = if pass == 0 { -cur } else { q[body.idx_q] };
                }
                mb.apply_displacements(&self.disp);
            }
            mb.forward_kinematics(&self.world.bodies, true);
            mb.update_rigid_bodies(&mut self.world.bodies, true);
        }

        // Velocities: generalized (root CoM velocity and omega in world axes, joint rates),
        // and every link's rigid-body velocity for consistency before the first solve.
        forward_kinematics_acc(&model, &mut self.data, q, v, self.zeros_nv.as_slice())
            .map_err(|e| SimError::Model(e.to_string()))?;
        if let Some(mb_index) = mb_index {
            let mb = self.world.multibody_joints.get_multibody_mut(mb_index).expect("robot multibody");
            let mut gv = mb.generalized_velocity_mut();
            if fb {
                let c = self.data.omi[0].act_point(&self.layout.frame_offset[0]);
                let ov = &self.data.ov[0];
                let vc = ov.lin + ov.ang.cross(&c);
                for k in 0..3 {
                    gv[k] = vc[k];
                    gv[3 + k] = ov.ang[k];
                }
            }
            for b in 1..model.nbodies() {
                gv[self.dof_index[b]] = v[model.bodies[b].idx_v];
            }
        }
        for b in 0..model.nbodies() {
            let c = self.data.omi[b].act_point(&model.bodies[b].inertia.com());
            let ov = self.data.ov[b];
            let vc = ov.lin + ov.ang.cross(&c);
            let rb = &mut self.world.bodies[self.layout.bodies[b]];
            if rb.is_dynamic() {
                rb.set_linvel(vec_to_r(&vc), true);
                rb.set_angvel(vec_to_r(&ov.ang), true);
            }
            rb.reset_forces(true);
            rb.reset_torques(true);
        }
        Ok(())
    }

    /// Reads `(q, v)` from rapier into the caches.
    pub(super) fn read_state(&mut self) {
        let model = &self.model;
        let mb = self.layout.multibody.map(|i| &self.world.multibody_joints[i]);
        if model.floating_base {
            let rb = &self.world.bodies[self.layout.bodies[0]];
            let pose = rb.position();
            let rot = pose.rotation;
            let r = rot_from_r(rot);
            let oc = r * self.layout.frame_offset[0];
            let p = vec_from_r(pose.translation) - oc;
            self.q[0] = p.x;
            self.q[1] = p.y;
            self.q[2] = p.z;
            self.q[3] = rot.x;
            self.q[4] = rot.y;
            self.q[5] = rot.z;
            self.q[6] = rot.w;
            // Root CoM velocity and angular velocity, world axes.
            let (vc, w) = match mb {
                Some(mb) => {
                    let gv = mb.generalized_velocity();
                    (Vector3::new(gv[0], gv[1], gv[2]), Vector3::new(gv[3], gv[4], gv[5]))
                }
                None => (vec_from_r(rb.linvel()), vec_from_r(rb.angvel())),
            };
            let vo = vc - w.cross(&oc);
            let vl = r.tr_mul(&vo);
            let wl = r.tr_mul(&w);
            for k in 0..3 {
                self.v[k] = vl[k];
                self.v[3 + k] = wl[k];
            }
        }
        if let Some(mb) = mb {
            let gv = mb.generalized_velocity();
            for b in 1..model.nbodies() {
                let body = &model.bodies[b];
                let link = mb.link(self.layout.link_ids[b]).expect("link");
                self.q[body.idx_q] = link.joint().coords()[coord_index(body.kind)];
                self.v[body.idx_v] = gv[self.dof_index[b]];
            }
        }
    }
}

fn coord_index(kind: JointKind) -> usize {
    match kind {
        JointKind::Prismatic => 0,
        _ => 3,
    }
}
