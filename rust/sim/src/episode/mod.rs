//! [`Episode`]: the closed loop. A physics world ([`Physics`]: rapier's [`crate::SimWorld`] by
//! default, [`EpisodeParams::physics`]) and a [`Supervisor`] (controller and
//! option runner) built from the same `Arc<Model>` and robot profile; each control
//! tick reads `(q, v)` from the world, runs the controller, plays its torques for the
//! tick's physics steps, feeds the touches the simulator detected back to the
//! options, and records how well the controller's prediction matched what the
//! simulator did (the validation of Saab et al., Sec. VII: the controller computes
//! torques, an independent dynamics simulator plays them).
//!
//! # A tick
//!
//! 1. `(q_k, v_k)` from the world (Pinocchio's convention);
//! 2. the controller's tick at `(q_k, v_k)` -> `tau`, predicted `qdd`, contact wrenches,
//!    ZMP (with [`Formulation::Gauss`], the same stack solved on the paper coordinates
//!    of Bouyarmane & Kheddar, eq. (37), quaternion chart), then the options' update;
//! 3. `tau` (+ the optional torque bias) is checked finite, then applied for
//!    `control_dt / physics_dt` physics steps (zero-order hold);
//! 4. every touch that *started* between a robot link and a scene surface during
//!    those steps is signalled to the option runner (`signal_touch(link name)`), which
//!    turns a running `Reach` option on that link into a contact;
//! 5. the record of the tick (see [`EpisodeRecords`]).
//!
//! # Consistency (what is recorded, and the relative measures)
//!
//! * accelerations: predicted `qdd` (the HQP's) vs the simulator's
//!   `(v_{k+1} - v_k) / control_dt`; per tick the Euclidean norms `|pred - sim|`,
//!   `|sim|`, `|pred|` over all `nv` rows. The relative error of a run is
//!   `mean_t |pred - sim| / mean_t |sim|` (a ratio of means, so that quiet ticks
//!   with `|sim| ~ 0` do not blow up a mean of ratios); also its per-tick median
//!   `median_t |pred - sim|_t / |sim|_t`, and their mean over ticks
//!   (`qdd_rel_tick_mean`). They differ where a few ticks carry most of the
//!   error: an HQP re-solve, a push, the impact of a touch. The four windows
//!   (standing, forward push, sideways push, reaching) are asserted in
//!   `tests/closed_loop.rs` and printed by `examples/consistency_probe.rs`;
//! * contact normal forces: for every controller contact, the sum of its vertex
//!   normal forces vs the simulator's normal force on the link carrying the
//!   contact frame (averaged over the tick's physics steps); relative error
//!   `sum |pred - sim| / sum |sim|` over (tick, contact) rows;
//! * ZMP: the controller's ZMP (coplanar contacts) vs the centre of pressure of
//!   the simulator's contact points on the same links (normal-force weighted,
//!   averaged over the tick's physics steps); the distance is recorded.
//!
//! # Status
//!
//! The episode runs until the controller fails for `failed_ticks` consecutive
//! ticks ([`EpisodeStatus::ControllerFailed`], naming the level), a torque is not
//! finite ([`EpisodeStatus::NonFinite`], nothing is applied), or the simulator
//! diverges ([`EpisodeStatus::Diverged`]). After that `step` does nothing until
//! [`Episode::reset`]; the last finite state stays readable; no NaN reaches rapier
//! or the records.
//!
//! # Defaults ([`EpisodeParams`])
//!
//! Control 2 ms, physics 1 ms (two physics steps per tick, the torques held), one
//! rapier solver substep (`SimParams`' defaults): the simulator stays at its
//! validated 1 ms step, and the controller runs at half the physics rate. rapier's
//! step cost is dominated by the multibody factorisation, nearly independent of
//! `dt`. See the crate README for the benchmark figures.

use std::sync::Arc;

use contactgym_control::gauss_formulation::GaussFormulation;
use contactgym_control::{stacks, ControlOutput, Controller, ControllerParams, RobotProfile, Supervisor};
use contactgym_dynamics::gauss::Chart;
use contactgym_dynamics::{Data, Model};
use nalgebra::{DVector, Vector3};

use crate::error::{Result, SimError};
use crate::scene::Scene;
use crate::physics::Physics;

mod params;
mod records;
mod tick;

pub use params::{EpisodeParams, EpisodeStatus, Formulation};

/// What [`Episode::reset_with`] resets to; `None` fields take their defaults.
#[derive(Clone, Debug, Default)]
pub struct ResetOptions {
    pub seed: Option<u64>,
    pub q: Option<Vec<f64>>,
    pub v: Option<Vec<f64>>,
    pub scene: Option<Scene>,
}

/// What an [`Episode::run`] did: the option events and the consistency of its ticks.
#[derive(Clone, Debug)]
pub struct StepReport {
    pub events: Vec<(usize, contactgym_control::OptionEvent)>,
    pub consistency: Consistency,
}
pub use records::{status_code, Consistency, EpisodeRecords};

/// Builds the controller's stack for an episode start at `q` (called by `new` and every `reset`).
pub type StackBuilder =
    Arc<dyn Fn(&Arc<Model>, &RobotProfile, &DVector<f64>, &ControllerParams) -> contactgym_control::Result<Controller> + Send + Sync>;


/// The standing stack used by default: [`stacks::standing`] with the profile's
/// sole friction (its feet, CoM, upright frame and posture tasks).
pub fn standing_stack(model: &Arc<Model>, profile: &RobotProfile, q: &DVector<f64>, params: &ControllerParams) -> contactgym_control::Result<Controller> {
    stacks::standing(model, profile, q, params.clone(), profile.standing.mu)
}

/// The closed loop: a world, a controller on the same model, records.
pub struct Episode {
    model: Arc<Model>,
    profile: RobotProfile,
    scene: Scene,
    params: EpisodeParams,
    substeps: usize,
    world: Box<dyn Physics>,
    sup: Supervisor,
    /// The eq. (37) solver with [`Formulation::Gauss`].
    paper: Option<GaussFormulation>,
    /// The tangent torques and accelerations of the comparison (`compare_tangent`).
    tau_tangent: DVector<f64>,
    qdd_tangent: DVector<f64>,
    builder: StackBuilder,
    status: EpisodeStatus,
    records: EpisodeRecords,
    ticks: u64,
    failed_run: usize,
    /// Optional torque bias added to the controller's (saturated) torques (njoints), e.g. actuator faults.
    torque_bias: Option<DVector<f64>>,
    /// Actuator saturation per joint (the URDF effort limits; `inf` where none is given).
    effort: DVector<f64>,
    // Workspace (allocated once).
    data: Data,
    q: DVector<f64>,
    v: DVector<f64>,
    tau: DVector<f64>,
    acc: DVector<f64>,
    touched: Vec<usize>,
    contact_body: Vec<usize>,
    contact_fsim: Vec<f64>,
}

/// The eq. (37) solver (quaternion chart) for [`Formulation::Gauss`], else `None`.
fn paper_formulation(model: &Arc<Model>, params: &EpisodeParams) -> Result<Option<GaussFormulation>> {
    match params.formulation {
        Formulation::Tangent => Ok(None),
        Formulation::Gauss => {
            GaussFormulation::new(model.clone(), Chart::Quaternion, params.controller.hqp.clone()).map(Some).map_err(controller_error)
        }
    }
}

/// The supervisor's tick at `(q, v)`: tangent without `paper`, else eq. (37), the
/// tangent torques and accelerations on the same state written to `tangent` if given.
fn control<'c>(
    sup: &'c mut Supervisor,
    paper: &mut Option<GaussFormulation>,
    tangent: Option<(&mut DVector<f64>, &mut DVector<f64>)>,
    q: &[f64],
    v: &[f64],
) -> contactgym_control::Result<&'c ControlOutput> {
    match paper {
        None => sup.tick(q, v),
        Some(p) => sup.tick_gauss(p, q, v, tangent),
    }
}


fn controller_error(e: contactgym_control::ControlError) -> SimError {
    SimError::Model(format!("controller: {e}"))
}

impl Episode {
    /// An episode of the robot `model` described by `profile` on `scene` (as given; use
    /// [`Episode::reset_seed`] for samples) with the default [`standing_stack`], the robot
    /// at the profile's standing configuration.
    pub fn new(model: Arc<Model>, profile: &RobotProfile, scene: &Scene, params: EpisodeParams) -> Result<Episode> {
        Self::with_stack(model, profile, scene, params, Arc::new(standing_stack))
    }

    /// The same with a custom stack builder (called at every reset).
    pub fn with_stack(model: Arc<Model>, profile: &RobotProfile, scene: &Scene, params: EpisodeParams, builder: StackBuilder) -> Result<Episode> {
        profile.check(&model).map_err(|e| SimError::Model(format!("robot profile '{}' does not fit model '{}': {e}", profile.name, model.name)))?;
        let substeps = params.steps_per_tick()?;
        let mut params = params;
        params.sim.dt = params.physics_dt;
        params.controller.dt = params.control_dt;
        // One armature for both sides (the controller must model the simulated rotors).
        match (params.sim.armature.is_empty(), params.controller.armature.is_empty()) {
            (false, true) => params.controller.armature = params.sim.armature.clone(),
            (true, false) => params.sim.armature = params.controller.armature.clone(),
            _ if params.sim.armature != params.controller.armature => {
                return Err(SimError::Params { field: "armature", reason: "sim.armature and controller.armature differ".into() });
            }
            _ => {}
        }
        let q0 = profile.standing_configuration(&model).map_err(controller_error)?;
        let v0 = DVector::zeros(model.nv);
        // The simulated robot: the model with the profile's sole boxes (the same tree and inertias).
        let sim_model = Arc::new(profile.simulation_model(&model).map_err(controller_error)?);
        let mut world = params.physics.build(sim_model, scene, params.sim.clone())?;
        world.reset(q0.as_slice(), v0.as_slice())?;
        let sup = Supervisor::new(builder(&model, profile, &q0, &params.controller).map_err(controller_error)?);
        let paper = paper_formulation(&model, &params)?;
        let nv = model.nv;
        Ok(Episode {
            data: Data::new(&model),
            q: q0,
            v: v0,
            tau: DVector::zeros(model.njoints()),
            acc: DVector::zeros(nv),
            touched: Vec::with_capacity(16),
            contact_body: Vec::with_capacity(16),
            contact_fsim: Vec::with_capacity(16),
            profile: profile.clone(),
            scene: scene.clone(),
            substeps,
            world,
            sup,
            paper,
            tau_tangent: DVector::zeros(model.njoints()),
            qdd_tangent: DVector::zeros(nv),
            builder,
            status: EpisodeStatus::Running,
            records: EpisodeRecords::default(),
            ticks: 0,
            failed_run: 0,
            torque_bias: None,
            effort: model.effort_limits().map(|e| if e > 0.0 { e } else { f64::INFINITY }),
            params,
            model,
        })
    }

    // ------------------------------------------------------------ accessors

    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }
    pub fn params(&self) -> &EpisodeParams {
        &self.params
    }
    /// Physics steps per control tick.
    pub fn steps_per_tick(&self) -> usize {
        self.substeps
    }
    /// The physics engine's world.
    pub fn world(&self) -> &dyn Physics {
        self.world.as_ref()
    }
    /// The robot profile the episode was built with.
    pub fn profile(&self) -> &RobotProfile {
        &self.profile
    }
    /// The profile's standing configuration of the robot.
    pub fn standing_configuration(&self) -> Result<DVector<f64>> {
        self.profile.standing_configuration(&self.model).map_err(controller_error)
    }
    pub fn controller(&self) -> &Controller {
        &self.sup.controller
    }
    /// The controller, for its task and contact API between steps.
    pub fn controller_mut(&mut self) -> &mut Controller {
        &mut self.sup.controller
    }
    /// The controller and its option runner.
    pub fn supervisor(&self) -> &Supervisor {
        &self.sup
    }
    /// The controller and its option runner, for their API between steps.
    pub fn supervisor_mut(&mut self) -> &mut Supervisor {
        &mut self.sup
    }
    pub fn status(&self) -> &EpisodeStatus {
        &self.status
    }
    pub fn records(&self) -> &EpisodeRecords {
        &self.records
    }
    pub fn clear_records(&mut self) {
        self.records.clear();
    }
    /// Control ticks since the last reset.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }
    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.world.time()
    }
    pub fn q(&self) -> &DVector<f64> {
        self.world.q()
    }
    pub fn v(&self) -> &DVector<f64> {
        self.world.v()
    }
    /// The joint torques of the last tick: the controller's, saturated at the effort
    /// limits, plus the bias (zeros before the first tick; not applied if they ended
    /// the episode as non-finite).
    pub fn applied_torques(&self) -> &DVector<f64> {
        &self.tau
    }
    /// The scene the episode was built with (ranges unsampled).
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Adds `bias` (one entry per joint) to the controller's torques every tick, after
    /// their saturation at the effort limits; `None` removes it. Not validated here: a
    /// non-finite sum ends the episode with [`EpisodeStatus::NonFinite`] (the bad-input
    /// path of the loop).
    pub fn set_torque_bias(&mut self, bias: Option<&[f64]>) -> Result<()> {
        match bias {
            None => self.torque_bias = None,
            Some(b) => {
                let nj = self.model.njoints();
                if b.len() != nj {
                    return Err(SimError::Shape { name: "torque_bias", expected: nj, got: b.len() });
                }
                self.torque_bias = Some(DVector::from_column_slice(b));
            }
        }
        Ok(())
    }

    /// A push: world `force` at `point` (link frame) of `body` for `duration` s.
    pub fn push(&mut self, body: usize, point: Vector3<f64>, force: Vector3<f64>, duration: f64) -> Result<()> {
        self.world.apply_external_force(body, point, force, duration)
    }

    // ------------------------------------------------------------ reset

    /// Resets world and controller to `(q, v)`: the world is rebuilt (time 0, no
    /// contact history), the controller is rebuilt by the stack builder at `q` (time 0,
    /// cold HQP) with a new option runner (no options, default option parameters),
    /// records cleared, status `Running`.
    pub fn reset(&mut self, q: &[f64], v: &[f64]) -> Result<()> {
        self.world.reset(q, v)?;
        self.restart()
    }

    /// The same at the standing configuration, at rest.
    pub fn reset_standing(&mut self) -> Result<()> {
        let q0 = self.standing_configuration()?;
        let v0 = DVector::zeros(self.model.nv);
        self.reset(q0.as_slice(), v0.as_slice())
    }

    /// Resets with a new sample of the episode's scene (`Scene::sample(seed)`), at `(q, v)`.
    pub fn reset_seed(&mut self, seed: u64, q: &[f64], v: &[f64]) -> Result<()> {
        let s = self.scene.sample(seed);
        self.world.reset_with_scene(&s, q, v)?;
        self.restart()
    }

    /// Replaces the episode's scene by `scene` (taken as given; its ranges at their
    /// mid-points unless sampled first) and resets at `(q, v)`. Later
    /// [`Episode::reset_seed`] calls sample this scene.
    pub fn reset_scene(&mut self, scene: &Scene, q: &[f64], v: &[f64]) -> Result<()> {
        self.world.reset_with_scene(scene, q, v)?;
        self.scene = scene.clone();
        self.restart()
    }

    /// The reset of the Python API: `scene` (if given) replaces the episode's scene,
    /// then `seed` (if given) draws a sample of it; the robot starts at `q` (default:
    /// the standing configuration) with velocity `v` (default: zero).
    pub fn reset_with(&mut self, options: &ResetOptions) -> Result<()> {
        let q = match &options.q {
            Some(q) => DVector::from_column_slice(q),
            None => self.standing_configuration()?,
        };
        let v = options.v.clone().map(DVector::from_vec).unwrap_or_else(|| DVector::zeros(self.model.nv));
        if let Some(scene) = &options.scene {
            self.reset_scene(scene, q.as_slice(), v.as_slice())?;
        }
        match options.seed {
            Some(s) => self.reset_seed(s, q.as_slice(), v.as_slice()),
            None if options.scene.is_none() => self.reset(q.as_slice(), v.as_slice()),
            None => Ok(()),
        }
    }

    fn restart(&mut self) -> Result<()> {
        self.q.copy_from(self.world.q());
        self.sup = Supervisor::new((self.builder)(&self.model, &self.profile, &self.q, &self.params.controller).map_err(controller_error)?);
        self.paper = paper_formulation(&self.model, &self.params)?;
        self.status = EpisodeStatus::Running;
        self.records.clear();
        self.ticks = 0;
        self.failed_run = 0;
        Ok(())
    }

    // ------------------------------------------------------------ stepping

    /// Runs up to `n_ticks` control ticks; stops early when the episode ends. Returns
    /// the status (also [`Episode::status`]).
    pub fn step(&mut self, n_ticks: usize) -> &EpisodeStatus {
        if self.params.record && self.status.is_running() {
            self.records.reserve(n_ticks, self.model.nv, self.params.record_vectors, self.sup.controller.contacts().len());
        }
        let every = self.params.robustness_every as u64;
        for i in 0..n_ticks {
            if !self.status.is_running() {
                break;
            }
            self.sup.controller.set_robustness(every <= 1 || i + 1 == n_ticks || self.ticks % every == 0);
            self.tick();
        }
        if !self.status.is_running() && !self.sup.controller.robustness_on() {
            // The episode ended on a tick that skipped the criterion: its output is the
            // last one the caller reads. (That tick is not in the records.)
            self.sup.controller.complete_robustness();
        }
        &self.status
    }


    /// Runs up to `n_ticks` ticks ([`Episode::step`]) and reports the option events
    /// of the run (drained from the option runner) and the consistency of its ticks.
    pub fn run(&mut self, n_ticks: usize) -> StepReport {
        let start = self.records.len();
        self.step(n_ticks);
        StepReport { events: self.sup.drain_option_events(), consistency: self.records.consistency(start..usize::MAX) }
    }

    /// Per robot link touching something after the last tick: its name and normal force (N).
    pub fn link_forces(&self) -> Vec<(String, f64)> {
        self.world.contacts().iter().filter(|c| c.touching).map(|c| (self.model.bodies[c.body].name.clone(), c.normal_force)).collect()
    }

    /// Summary of the records over the ticks `range`.
    pub fn consistency(&self, range: std::ops::Range<usize>) -> Consistency {
        self.records.consistency(range)
    }
}
