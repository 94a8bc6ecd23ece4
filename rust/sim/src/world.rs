//! [`SimWorld`]: the rapier world holding the robot multibody and a scene, stepped
//! with joint torques, read out in the controller's (Pinocchio's) convention.

use std::sync::Arc;

use contactgym_dynamics::kinematics::forward_kinematics_acc;
use contactgym_dynamics::spatial::Se3;
use contactgym_dynamics::{Data, JointKind, Model};
use ::nalgebra::{DVector, Vector3};
use rapier3d_f64::math::Pose;
use rapier3d_f64::prelude::*;
use rapier3d_f64::utils::OrthonormalBasis;

use crate::contact::{ContactPoint, Contactee, LinkContact, TouchEvent, TouchKind};
use crate::convert::{quat_to_r, rot_from_r, se3_to_r, vec_from_r, vec_to_r};
use crate::error::{Result, SimError};
use crate::params::{FrictionModel as OurFriction, SimParams};
use crate::robot::{self, RobotFilter, RobotLayout, ROBOT_TAG, SCENE_TAG};
use crate::scene::{Scene, Surface, SurfaceShape};

const INDEX_MASK: u128 = (1u128 << 64) - 1;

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
    contacts: Vec<LinkContact>,
    touching: Vec<(usize, Contactee)>,
    touching_prev: Vec<(usize, Contactee)>,
    events: Vec<TouchEvent>,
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
            contacts: (0..nb).map(LinkContact::new).collect(),
            touching: Vec::with_capacity(64),
            touching_prev: Vec::with_capacity(64),
            events: Vec::with_capacity(64),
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
        &self.contacts
    }
    pub fn link_contact(&self, body: usize) -> &LinkContact {
        &self.contacts[body]
    }
    pub fn is_touching(&self, body: usize) -> bool {
        self.contacts[body].touching
    }
    /// Touches that started or ended during the last step.
    pub fn touch_events(&self) -> &[TouchEvent] {
        &self.events
    }

    /// World placement of the URDF link frame of `body`, read from rapier.
    pub fn link_placement(&self, body: usize) -> Se3 {
        let rb = &self.world.bodies[self.layout.bodies[body]];
        let pose = rb.position();
        let r = rot_from_r(pose.rotation);
        Se3::new(r, vec_from_r(pose.translation) - r * self.layout.frame_offset[body])
    }

    // ---------------------------------------------------------------- state

    fn check_state(&self, q: &[f64], v: &[f64]) -> Result<()> {
        let m = &self.model;
        if q.len() != m.nq {
            return Err(SimError::Shape { name: "q", expected: m.nq, got: q.len() });
        }
        if v.len() != m.nv {
            return Err(SimError::Shape { name: "v", expected: m.nv, got: v.len() });
        }
        if let Some((i, &x)) = q.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(SimError::NonFinite { name: "q", index: i, value: x });
        }
        if let Some((i, &x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(SimError::NonFinite { name: "v", index: i, value: x });
        }
        if m.floating_base {
            let n = (q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6]).sqrt();
            if !(n > 1e-9) {
                return Err(SimError::NonFinite { name: "q (base quaternion norm)", index: 3, value: n });
            }
        }
        Ok(())
    }

    /// Teleports the robot to `(q, v)` (controller convention), keeping the contact
    /// caches and pending pushes. Clears a divergence. For a reproducible restart use [`SimWorld::reset`].
    pub fn set_state(&mut self, q: &[f64], v: &[f64]) -> Result<()> {
        self.check_state(q, v)?;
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
        self.check_state(q, v)?;
        let (world, layout, surfaces) = build_world(&self.model, &self.scene, &self.params, &self.gravity)?;
        self.world = world;
        self.layout = layout;
        self.surfaces = surfaces;
        self.time = 0.0;
        self.steps = 0;
        self.pushes.clear();
        self.diverged = None;
        for c in &mut self.contacts {
            c.clear();
        }
        self.touching.clear();
        self.touching_prev.clear();
        self.events.clear();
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
    fn read_state(&mut self) {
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

    // ---------------------------------------------------------------- actuation

    /// Applies a world `force` at `point` (link frame) of `body` for `duration` seconds
    /// (rounded to whole steps, at least one), starting with the next step. Pushes add up.
    pub fn apply_external_force(&mut self, body: usize, point: Vector3<f64>, force: Vector3<f64>, duration: f64) -> Result<()> {
        let nb = self.model.nbodies();
        if body >= nb {
            return Err(SimError::Index { name: "body", index: body, len: nb });
        }
        for k in 0..3 {
            if !point[k].is_finite() {
                return Err(SimError::NonFinite { name: "point", index: k, value: point[k] });
            }
            if !force[k].is_finite() {
                return Err(SimError::NonFinite { name: "force", index: k, value: force[k] });
            }
        }
        if !(duration.is_finite() && duration >= 0.0) {
            return Err(SimError::NonFinite { name: "duration", index: 0, value: duration });
        }
        let steps_left = ((duration / self.params.dt).round() as u64).max(1);
        self.pushes.push(ExternalForce { body, point, force, steps_left });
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
        let nj = model.njoints();
        let off = if tau.len() == model.nv {
            model.joint_v_offset()
        } else if tau.len() == nj {
            0
        } else {
            return Err(SimError::Shape { name: "tau", expected: model.nv, got: tau.len() });
        };
        if let Some((i, &x)) = tau.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(SimError::NonFinite { name: "tau", index: i, value: x });
        }

        // Clear last step's user forces, then apply the joint efforts as equal and
        // opposite torques (forces) on child and parent about (along) the world joint axis.
        for &h in &self.layout.bodies {
            let rb = &mut self.world.bodies[h];
            rb.reset_forces(false);
            rb.reset_torques(false);
        }
        for b in 1..model.nbodies() {
            let body = &model.bodies[b];
            let mut t = tau[off + b - 1];
            if self.params.clamp_effort && body.effort_limit.is_finite() && body.effort_limit > 0.0 {
                t = t.clamp(-body.effort_limit, body.effort_limit);
            }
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
        let mut max_speed: f64 = 0.0;
        let mut bad: Option<String> = None;
        for (i, &x) in self.q.iter().enumerate() {
            if !x.is_finite() {
                bad = Some(format!("q[{i}] = {x}"));
                break;
            }
        }
        if bad.is_none() {
            for (i, &x) in self.v.iter().enumerate() {
                if !x.is_finite() {
                    bad = Some(format!("v[{i}] = {x}"));
                    break;
                }
                if x.abs() > max_speed {
                    max_speed = x.abs();
                }
                if x.abs() > self.params.max_speed {
                    bad = Some(format!("|v[{i}]| = {} > max_speed = {}", x.abs(), self.params.max_speed));
                    break;
                }
            }
        }
        if bad.is_none() && !self.world.quarantine().is_empty() {
            bad = Some("rapier quarantined a body or collider with a non-finite state".into());
        }
        if let Some(what) = bad {
            self.diverged = Some(self.time);
            return Err(SimError::Diverged { time: self.time, what });
        }
        let inv_dt = 1.0 / self.params.dt;
        for k in 0..self.v.len() {
            self.acc[k] = (self.v[k] - self.v_prev[k]) * inv_dt;
        }

        self.gather_contacts();
        Ok(StepInfo {
            time: self.time,
            steps: self.steps,
            touching_links: self.contacts.iter().filter(|c| c.touching).count(),
            contact_points: self.contacts.iter().map(|c| c.points.len()).sum(),
            touch_events: self.events.len(),
            max_speed,
        })
    }

    /// Rebuilds the per-link contact reports and the touch events from rapier's manifolds.
    fn gather_contacts(&mut self) {
        for c in &mut self.contacts {
            c.clear();
        }
        std::mem::swap(&mut self.touching, &mut self.touching_prev);
        self.touching.clear();
        self.events.clear();
        let inv_dt = 1.0 / self.params.dt;
        let touch = self.params.touch_distance;
        for pair in self.world.narrow_phase.contact_pairs() {
            let (c1, c2) = (&self.world.colliders[pair.collider1], &self.world.colliders[pair.collider2]);
            let (who1, who2) = (decode(c1.user_data), decode(c2.user_data));
            let (r1, r2) = (matches!(who1, Some(Contactee::Link(_))), matches!(who2, Some(Contactee::Link(_))));
            if !r1 && !r2 {
                continue;
            }
            let (pose1, pose2) = (*c1.position(), *c2.position());
            for m in pair.solver_manifolds() {
                let n = m.data.normal; // world, from collider 1 towards collider 2
                let dir1 = -n;
                let t1 = dir1.orthonormal_vector();
                let t2 = dir1.cross(t1);
                for pt in &m.points {
                    let imp = pt.data.impulse;
                    if !(imp > 0.0 || pt.dist <= touch) {
                        continue;
                    }
                    let ti = pt.data.tangent_impulse;
                    // Impulse on collider 1's body: normal along -n, friction in (t1, t2).
                    let j1 = dir1 * imp + t1 * ti[0] + t2 * ti[1];
                    let f1 = vec_from_r(j1) * inv_dt;
                    let p1 = pose1 * pt.local_p1;
                    let p2 = pose2 * pt.local_p2;
                    let point = vec_from_r((p1 + p2) * 0.5);
                    let nn = vec_from_r(n);
                    for (side, who, other, sign) in [(r1, who1, who2, 1.0), (r2, who2, who1, -1.0)] {
                        if !side {
                            continue;
                        }
                        let (Some(Contactee::Link(b)), Some(other)) = (who, other) else { continue };
                        let force = f1 * sign;
                        let normal = -nn * sign;
                        let lc = &mut self.contacts[b];
                        lc.touching = true;
                        let nf = imp * inv_dt;
                        lc.points.push(ContactPoint { point, normal, force, normal_force: nf, distance: pt.dist, other });
                        lc.normal_force += nf;
                        if !self.touching.contains(&(b, other)) {
                            self.touching.push((b, other));
                        }
                    }
                }
            }
        }
        // Wrenches about each link origin (world axes).
        for b in 0..self.contacts.len() {
            if !self.contacts[b].touching {
                continue;
            }
            let o = self.link_placement(b).trans;
            let lc = &mut self.contacts[b];
            let mut f = Vector3::zeros();
            let mut mo = Vector3::zeros();
            for p in &lc.points {
                f += p.force;
                mo += (p.point - o).cross(&p.force);
            }
            lc.wrench.fixed_rows_mut::<3>(0).copy_from(&f);
            lc.wrench.fixed_rows_mut::<3>(3).copy_from(&mo);
        }
        self.touching.sort_unstable();
        for &(b, o) in &self.touching {
            if self.touching_prev.binary_search(&(b, o)).is_err() {
                self.events.push(TouchEvent { body: b, other: o, kind: TouchKind::Started });
            }
        }
        for &(b, o) in &self.touching_prev {
            if self.touching.binary_search(&(b, o)).is_err() {
                self.events.push(TouchEvent { body: b, other: o, kind: TouchKind::Ended });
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

fn decode(user_data: u128) -> Option<Contactee> {
    let idx = (user_data & INDEX_MASK) as usize;
    if user_data & ROBOT_TAG != 0 {
        Some(Contactee::Link(idx))
    } else if user_data & SCENE_TAG != 0 {
        Some(Contactee::Surface(idx))
    } else {
        None
    }
}

/// A fresh rapier world with the scene's static surfaces and the robot at the neutral configuration.
fn build_world(model: &Arc<Model>, scene: &Scene, params: &SimParams, g: &Vector3<f64>) -> Result<(PhysicsWorld, RobotLayout, Vec<Surface>)> {
    let mut world = PhysicsWorld::new();
    world.gravity = vec_to_r(g);
    let ip = &mut world.integration_parameters;
    ip.dt = params.dt;
    ip.num_solver_iterations = params.substeps;
    ip.num_internal_pgs_iterations = params.pgs_iterations;
    ip.friction_model = match params.friction_model {
        OurFriction::Coulomb => rapier3d_f64::dynamics::FrictionModel::Coulomb,
        OurFriction::Simplified => rapier3d_f64::dynamics::FrictionModel::Simplified,
    };
    ip.max_ccd_substeps = 0;

    let surfaces = scene.surfaces();
    for (i, s) in surfaces.iter().enumerate() {
        let b = match s.shape {
            SurfaceShape::Box { half_extents: h } => ColliderBuilder::cuboid(h.x, h.y, h.z),
            SurfaceShape::Cylinder { radius, half_length } => ColliderBuilder::cylinder(half_length, radius),
        };
        let c = b
            .position(se3_to_r(&s.pose))
            .friction(s.friction)
            .friction_combine_rule(CoefficientCombineRule::Multiply)
            .restitution(0.0)
            .restitution_combine_rule(CoefficientCombineRule::Min)
            .user_data(SCENE_TAG | i as u128);
        world.colliders.insert(c);
    }
    let layout = robot::build(model, params, &mut world.bodies, &mut world.colliders, &mut world.multibody_joints)?;
    Ok((world, layout, surfaces))
}
