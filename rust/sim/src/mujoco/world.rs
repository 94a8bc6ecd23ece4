//! [`MjWorld`]: the [`Physics`] engine on MuJoCo. The same `Model`, [`SimParams`] and
//! [`Scene`] as the rapier world, compiled to MJCF ([`super::mjcf`]); the state is
//! read and written in the controller's (Pinocchio's) convention ([`super::state`]).
//!
//! One step, `mj_step` at `params.dt`:
//! 1. joint efforts into `qfrc_applied` (clamped to the effort limits with
//!    `clamp_effort`; the free joint's rows stay zero);
//! 2. pushes into `xfrc_applied`: MuJoCo applies a body's entry at its CoM (`xipos`),
//!    so a force `f` at the world point `p` is `(f, (p - xipos) x f)`;
//! 3. `mj_step`, then `mj_kinematics` so that the link placements (and the next
//!    step's push arms) are those of the new state;
//! 4. divergence: MuJoCo's `mjWARN_BADQACC` (it then resets its data to `qpos0` on
//!    its own), a non-finite state or a speed above `max_speed` mark the world
//!    diverged ([`SimError::Diverged`]) until `reset`;
//! 5. contacts: every contact MuJoCo reports within the touch margin, with its force
//!    from `mj_contactForce` (the force on `geom2`, rotated from the contact frame
//!    `(n, t1, t2)` to world axes; `geom1` gets its opposite), as [`LinkContact`]
//!    points and touch events, by the same rules as rapier's.

use std::sync::Arc;

use contactgym_dynamics::spatial::Se3;
use contactgym_dynamics::Model;
use mujoco_rs::mujoco_c::mjtWarning;
use mujoco_rs::prelude::{MjData, MjModel, MjtObjBase};
use nalgebra::{DVector, Matrix3, Vector3};

use super::{compile, compile_exact, Compiled, MjLayout, MjcfOptions};
use crate::checks::{check_state, joint_effort, joint_effort_offset, scan_state};
use crate::contact::{ContactBook, ContactPoint, Contactee, LinkContact, TouchEvent};
use crate::error::{Result, SimError};
use crate::params::SimParams;
use crate::physics::{Engine, Physics};
use crate::scene::{Scene, Surface};
use crate::world::{ExternalForce, StepInfo};

/// The MuJoCo world (see the module docs).
pub struct MjWorld {
    model: Arc<Model>,
    scene: Scene,
    surfaces: Vec<Surface>,
    params: SimParams,
    /// The MJCF options the world was compiled with, self-collision exclusions included.
    options: MjcfOptions,
    data: MjData<Box<MjModel>>,
    layout: MjLayout,
    /// What each MuJoCo geom belongs to (`None`: neither a link nor a surface).
    owner: Vec<Option<Contactee>>,
    q: DVector<f64>,
    v: DVector<f64>,
    /// Scratch `qpos`, `qvel` for writing a state.
    qpos: Vec<f64>,
    qvel: Vec<f64>,
    time: f64,
    steps: u64,
    pushes: Vec<ExternalForce>,
    book: ContactBook,
    diverged: Option<f64>,
}

/// What each geom of `c` belongs to: robot geoms are named `collision{k}` after
/// `model.collisions[k]`, surface geoms after the surface.
fn geom_owners(model: &Model, surfaces: &[Surface], mj: &MjModel) -> Vec<Option<Contactee>> {
    (0..mj.ngeom() as usize)
        .map(|g| {
            let name = mj.id_to_name(MjtObjBase::mjOBJ_GEOM, g)?;
            if let Some(k) = name.strip_prefix("collision").and_then(|k| k.parse::<usize>().ok()) {
                return model.collisions.get(k).map(|c| Contactee::Link(c.body));
            }
            surfaces.iter().position(|s| s.name == name).map(Contactee::Surface)
        })
        .collect()
}

impl MjWorld {
    /// Builds the world: `scene` as given (ranges at their mid-points), the robot at the
    /// neutral configuration with the base at the origin, at rest. `options` holds the
    /// MJCF choices beyond `params` (contact softness, package directories).
    pub fn new(model: Arc<Model>, scene: &Scene, params: SimParams, options: &MjcfOptions) -> Result<MjWorld> {
        params.validate()?;
        scene.validate()?;
        let Compiled { mj, layout, options, .. } = compile(&model, scene, &params, options)?;
        let surfaces = scene.surfaces();
        let owner = geom_owners(&model, &surfaces, &mj);
        let data = MjData::try_new(Box::new(mj)).map_err(|e| SimError::Model(format!("MuJoCo could not allocate its data: {e}")))?;
        let nb = model.nbodies();
        let mut w = MjWorld {
            q: model.neutral(),
            v: DVector::zeros(model.nv),
            qpos: vec![0.0; model.nq],
            qvel: vec![0.0; model.nv],
            book: ContactBook::new(nb),
            pushes: Vec::with_capacity(8),
            scene: scene.clone(),
            surfaces,
            params,
            options,
            data,
            layout,
            owner,
            time: 0.0,
            steps: 0,
            diverged: None,
            model,
        };
        let (q, v) = (w.q.clone(), w.v.clone());
        w.reset(q.as_slice(), v.as_slice())?;
        Ok(w)
    }

    /// The compiled MuJoCo model.
    pub fn mj_model(&self) -> &MjModel {
        self.data.model()
    }

    /// MuJoCo's data (read-only), after the last step.
    pub fn mj_data(&self) -> &MjData<Box<MjModel>> {
        &self.data
    }

    /// Where the model's bodies and joints live in MuJoCo.
    pub fn layout(&self) -> &MjLayout {
        &self.layout
    }

    pub fn params(&self) -> &SimParams {
        &self.params
    }

    /// `true` after a step diverged, until `reset`.
    pub fn is_diverged(&self) -> bool {
        self.diverged.is_some()
    }

    fn bad_qacc_count(&self) -> i32 {
        self.data.warning()[mjtWarning::mjWARN_BADQACC as usize].number
    }

    /// `(q, v)` into MuJoCo, then its kinematics and contacts at that state.
    fn write_state(&mut self, q: &[f64], v: &[f64]) -> Result<()> {
        self.layout.state_to_mujoco(q, v, &mut self.qpos, &mut self.qvel)?;
        self.data.qpos_mut().copy_from_slice(&self.qpos);
        self.data.qvel_mut().copy_from_slice(&self.qvel);
        self.data.forward();
        self.read_state();
        Ok(())
    }

    fn read_state(&mut self) {
        let (q, v) = (self.q.as_mut_slice(), self.v.as_mut_slice());
        self.layout.state_from_mujoco(self.data.qpos(), self.data.qvel(), q, v).expect("MuJoCo's sizes match the layout");
    }

    /// The per-link contact reports and touch events of the last step.
    fn gather_contacts(&mut self) {
        let mut book = std::mem::take(&mut self.book);
        book.begin();
        let touch = self.params.touch_distance;
        for (i, c) in self.data.contact().iter().enumerate() {
            let (Some(who1), Some(who2)) = (self.owner[c.geom1 as usize], self.owner[c.geom2 as usize]) else { continue };
            let f = if c.efc_address >= 0 { self.data.contact_force(i) } else { [0.0; 6] };
            let nf = f[0].max(0.0);
            if !(nf > 0.0 || c.dist <= touch) {
                continue;
            }
            let fr = &c.frame;
            let n = Vector3::new(fr[0], fr[1], fr[2]);
            let on2 = n * f[0] + Vector3::new(fr[3], fr[4], fr[5]) * f[1] + Vector3::new(fr[6], fr[7], fr[8]) * f[2];
            let point = Vector3::new(c.pos[0], c.pos[1], c.pos[2]);
            for (who, other, sign) in [(who1, who2, -1.0), (who2, who1, 1.0)] {
                let Contactee::Link(b) = who else { continue };
                book.add(b, ContactPoint { point, normal: n * sign, force: on2 * sign, normal_force: nf, distance: c.dist, other });
            }
        }
        book.finish(|b| Physics::link_placement(self, b).trans);
        self.book = book;
    }

    /// Joint efforts and pushes into `qfrc_applied` and `xfrc_applied`.
    fn apply_inputs(&mut self, tau: &[f64], off: usize) {
        let model = self.model.clone();
        let qfrc = self.data.qfrc_applied_mut();
        qfrc.fill(0.0);
        for b in 1..model.nbodies() {
            qfrc[self.layout.joint_dof[b - 1]] = joint_effort(&model, &self.params, tau, off, b);
        }
        for x in self.data.xfrc_applied_mut() {
            *x = [0.0; 6];
        }
        for k in 0..self.pushes.len() {
            let push = self.pushes[k];
            let id = self.layout.body[push.body];
            let (xpos, xmat, xipos) = (self.data.xpos()[id], self.data.xmat()[id], self.data.xipos()[id]);
            let r = Matrix3::from_row_slice(&xmat);
            let p = Vector3::from(xpos) + r * push.point;
            let arm = p - Vector3::from(xipos);
            let torque = arm.cross(&push.force);
            let x = &mut self.data.xfrc_applied_mut()[id];
            for j in 0..3 {
                x[j] += push.force[j];
                x[3 + j] += torque[j];
            }
            self.pushes[k].steps_left -= 1;
        }
        self.pushes.retain(|p| p.steps_left > 0);
    }
}

impl Physics for MjWorld {
    fn engine(&self) -> Engine {
        Engine::Mujoco
    }
    fn model(&self) -> &Arc<Model> {
        &self.model
    }
    fn scene(&self) -> &Scene {
        &self.scene
    }
    fn surfaces(&self) -> &[Surface] {
        &self.surfaces
    }
    fn time(&self) -> f64 {
        self.time
    }
    fn q(&self) -> &DVector<f64> {
        &self.q
    }
    fn v(&self) -> &DVector<f64> {
        &self.v
    }
    fn link_placement(&self, body: usize) -> Se3 {
        let id = self.layout.body[body];
        Se3::new(Matrix3::from_row_slice(&self.data.xmat()[id]), Vector3::from(self.data.xpos()[id]))
    }
    fn contacts(&self) -> &[LinkContact] {
        &self.book.contacts
    }
    fn touch_events(&self) -> &[TouchEvent] {
        &self.book.events
    }

    /// `mj_resetData`, then `(q, v)`: time 0, no pushes, no contact history, no solver
    /// warm start. Bitwise reproducible.
    fn reset(&mut self, q: &[f64], v: &[f64]) -> Result<()> {
        check_state(&self.model, q, v)?;
        self.data.reset();
        self.time = 0.0;
        self.steps = 0;
        self.pushes.clear();
        self.diverged = None;
        self.book.clear();
        self.write_state(q, v)
    }

    /// Recompiles the MJCF on `scene` (the self-collision exclusions are kept) and resets.
    fn reset_with_scene(&mut self, scene: &Scene, q: &[f64], v: &[f64]) -> Result<()> {
        scene.validate()?;
        check_state(&self.model, q, v)?;
        let Compiled { mj, layout, .. } = compile_exact(&self.model, scene, &self.params, self.options.clone())?;
        let surfaces = scene.surfaces();
        self.owner = geom_owners(&self.model, &surfaces, &mj);
        self.data = MjData::try_new(Box::new(mj)).map_err(|e| SimError::Model(format!("MuJoCo could not allocate its data: {e}")))?;
        self.layout = layout;
        self.surfaces = surfaces;
        self.scene = scene.clone();
        self.reset(q, v)
    }

    fn apply_external_force(&mut self, body: usize, point: Vector3<f64>, force: Vector3<f64>, duration: f64) -> Result<()> {
        let push = ExternalForce::new(&self.model, body, point, force, duration, self.params.dt)?;
        self.pushes.push(push);
        Ok(())
    }

    fn step(&mut self, tau: &[f64]) -> Result<StepInfo> {
        if let Some(t) = self.diverged {
            return Err(SimError::NeedsReset { time: t });
        }
        let off = joint_effort_offset(&self.model, tau)?;
        self.apply_inputs(tau, off);
        let bad_before = self.bad_qacc_count();
        self.data.step();
        self.data.kinematics();
        self.time += self.params.dt;
        self.steps += 1;
        self.read_state();
        let scan = if self.bad_qacc_count() != bad_before {
            Err("MuJoCo: NaN, Inf or huge value in qacc (mjWARN_BADQACC)".to_string())
        } else {
            scan_state(&self.q, &self.v, self.params.max_speed)
        };
        let max_speed = match scan {
            Ok(s) => s,
            Err(what) => {
                self.diverged = Some(self.time);
                return Err(SimError::Diverged { time: self.time, what });
            }
        };
        self.gather_contacts();
        let (touching_links, contact_points, touch_events) = self.book.counts();
        Ok(StepInfo { time: self.time, steps: self.steps, touching_links, contact_points, touch_events, max_speed })
    }
}
