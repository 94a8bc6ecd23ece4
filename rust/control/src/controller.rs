//! The controller: one tick turns `(q, v)`, the contacts and the task stack
//! into the hierarchical QP of inverse dynamics and solves it.
//!
//! Variables `x = (qdd, lambda_1, ..., lambda_n)`: the torques are eliminated
//! through the actuated rows of the dynamics (39),
//! `tau = A_a qdd + b_a - sum_i (J_i^T W_i)_a lambda_i`, and each contact
//! wrench is `phi_i = W_i lambda_i` (generator wrenches `W_i`, see
//! [`crate::contact`]). The levels, strictly ordered as in Sec. V-C:
//!
//! 1. (39) the six unactuated rows: `A_u qdd + b_u = sum_i (J_i^T W_i)_u lambda_i`;
//! 2. (22.i) contact non-motion `J_i qdd = -Jdot_i v - K_d J_i v` (6 rows planar, 3 point);
//! 3. (38.i) friction-cone positivity `lambda >= 0`, plus `sum lambda_i <= s(t) F_max`
//!    for contacts whose force is ramping;
//! 4. (51) torque limits;
//! 5. (52) joint limits `q_min <= q + T_S v + T_S^2/2 qdd <= q_max`, `T_S = dt / lambda_s`
//!    (below the torque limits as in the paper: when a joint cannot stop in
//!    time within the torque bounds, the preview yields, not the actuators);
//! 6. the tasks, one level per priority value (equal priorities share a level, weighted);
//! 7. (40) the damping `qdd = -K v`.
//!
//! The solution is the hierarchy's lexicographic optimum (native active-set
//! solver, warm-started between ticks). Workspaces are sized per stack shape;
//! a tick with an unchanged shape does not allocate.

use std::sync::Arc;
use std::time::Instant;

use nalgebra::{DMatrix, DVector, Vector3, Vector6};

use contactgym_dynamics::jacobian::express;
use contactgym_dynamics::all_terms::all_terms;
use contactgym_dynamics::kinematics::{check_configuration, frame_placement};
use contactgym_dynamics::spatial::{Motion, Se3};
use contactgym_dynamics::{com, Data, Model, Reference};
use contactgym_hqp::{ActiveSetSolver, Hierarchy, Level, Options, Status};

use crate::contact::{Contact, ContactPhase, ContactSpec};
use crate::error::{finite, ControlError, Result};
use crate::indicators::{zmp, Robustness};
use crate::task::{Task, TaskKind, TaskScratch};

/// Tuning of the controller.
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerParams {
    /// Control period (s): the preview of the joint limits (52) uses it.
    pub dt: f64,
    /// Gain `K` of the final damping level (40), 1/s.
    pub damping_gain: f64,
    /// `lambda_s` of (52): `T_S = dt / lambda_s` (the paper uses 0.1).
    pub lambda_s: f64,
    pub torque_limits: bool,
    pub joint_limits: bool,
    /// Deceleration (rad/s^2, m/s^2) a joint is assumed able to brake with:
    /// the joint-limit level keeps `|v_next| <= sqrt(2 a (distance to the limit))`
    /// so that a joint can still stop before its limit (viability), and
    /// `|v_next| <= velocity limit`. `0` disables both.
    pub braking_deceleration: f64,
    /// Damping `eta` of the task levels (the damped inverse of eq. (7)); 0 keeps
    /// the tasks' strict least-squares solution.
    pub task_damping: f64,
    /// Characteristic length of the robustness criterion (m).
    pub characteristic_length: f64,
    /// A constraint level whose slack norm exceeds `slack_tolerance (1 + |rhs|)`
    /// makes the tick infeasible.
    pub slack_tolerance: f64,
    /// Puts the contact-force level (38: unilateral normal forces, friction cones,
    /// ramps) strictly above the non-motion level (22). The paper's order (`false`,
    /// the default) assumes the contact set is feasible; when it is not (a push
    /// that tips the robot over its toes), (22) would win and the torques would
    /// rely on pulling forces the ground cannot give. With `true` the forces stay
    /// physical and it is the non-motion that yields, so the predicted motion is
    /// a fall the simulator can reproduce. The environments use `true`.
    pub forces_first: bool,
    /// Reflected rotor inertia per joint (model joint order; kg m^2 for revolute
    /// joints), added to the joint rows of the mass matrix: the dynamics (39) become
    /// `(A + diag(0, I_a)) qdd + b = S^T tau + sum J^T phi`. Empty = none. It must be
    /// the simulator's (`SimParams::armature`; the episode copies it). See
    /// [`effort_scaled_armature`].
    pub armature: Vec<f64>,
    pub hqp: Options,
}

/// An armature proportional to each joint's effort limit, `I_a,j = k tau_max,j`
/// (kg m^2 per N m): a stronger joint has a bigger motor and gearbox. `k = 1e-3`
/// gives 0.3 kg m^2 on the 300 N m hips and knees, 0.03 on the wrists and 0.01 on the
/// 10 N m grippers, the order of the reflected rotor inertias of HRP-2-class geared
/// joints (rotor 1e-5..1e-4 kg m^2 times a gear ratio of 100..200, squared).
pub fn effort_scaled_armature(model: &Model, k: f64) -> Vec<f64> {
    (0..model.njoints()).map(|j| k * model.bodies[j + 1].effort_limit.max(0.0)).collect()
}

impl Default for ControllerParams {
    fn default() -> Self {
        ControllerParams {
            dt: 1e-3,
            damping_gain: 10.0,
            lambda_s: 0.1,
            braking_deceleration: 20.0,
            task_damping: 0.0,
            torque_limits: true,
            joint_limits: true,
            characteristic_length: 1.0,
            slack_tolerance: 1e-6,
            forces_first: false,
            armature: Vec::new(),
            hqp: Options::default(),
        }
    }
}

/// What a level holds.
#[derive(Clone, Debug, PartialEq)]
pub enum LevelKind {
    Dynamics,
    ContactMotion,
    ContactForces,
    TorqueLimits,
    JointLimits,
    Tasks(i32),
    Damping,
}

impl LevelKind {
    /// Constraint levels must have zero slack for the tick to be feasible.
    pub fn is_constraint(&self) -> bool {
        !matches!(self, LevelKind::Tasks(_) | LevelKind::Damping)
    }

    pub fn name(&self) -> String {
        match self {
            LevelKind::Dynamics => "dynamics (39)".into(),
            LevelKind::ContactMotion => "contact non-motion (22)".into(),
            LevelKind::ContactForces => "contact forces (38)".into(),
            LevelKind::TorqueLimits => "torque limits (51)".into(),
            LevelKind::JointLimits => "joint limits (52)".into(),
            LevelKind::Tasks(p) => format!("tasks (priority {p})"),
            LevelKind::Damping => "damping (40)".into(),
        }
    }
}

/// Outcome of a tick.
#[derive(Clone, Debug, PartialEq)]
pub enum ControlStatus {
    Ok,
    /// A constraint level could not be met (nonzero slack); the named level.
    Infeasible { level: String },
    /// The solver failed numerically on the named level.
    SolverFailed { level: String },
    /// The active-set iteration cap was hit.
    MaxIterations,
}

/// Results of a tick.
#[derive(Clone, Debug, Default)]
pub struct ControlOutput {
    /// Joint torques (one per actuated joint).
    pub tau: DVector<f64>,
    /// Generalized accelerations (nv).
    pub ddq: DVector<f64>,
    /// Per contact: the wrench applied by the environment, world axes at the contact origin.
    pub contact_names: Vec<String>,
    pub contact_wrenches: Vec<Vector6<f64>>,
    /// Per contact: the normal force at each vertex and the vertex world positions.
    pub normal_forces: Vec<Vec<f64>>,
    pub vertex_positions: Vec<Vec<Vector3<f64>>>,
    /// Per level: its description and slack norm.
    pub level_names: Vec<String>,
    pub slacks: Vec<f64>,
    pub status: Option<ControlStatus>,
    pub iterations: usize,
    /// Wall time of the whole tick (µs).
    pub tick_time_us: f64,
    /// ZMP of coplanar contacts (VI-A), if any.
    pub zmp: Option<Vector3<f64>>,
    /// Robustness criterion VI-C (0 with no contact interior; NaN on a tick that
    /// does not compute it, see [`Controller::set_robustness`]).
    pub robustness: f64,
    /// Base wrench `psi* = A_u qdd + b_u` (base axes).
    pub base_wrench: Vector6<f64>,
    /// Controller time at this tick.
    pub time: f64,
}

/// Per-contact workspace.
#[derive(Clone, Debug)]
pub(crate) struct ContactWork {
    pub(crate) placement: Se3,
    jac: DMatrix<f64>,
    drift: Vector6<f64>,
    pub(crate) w: DMatrix<f64>,
    jtw: DMatrix<f64>,
    pub(crate) col: usize,
}

/// The whole-body controller.
pub struct Controller {
    pub model: Arc<Model>,
    pub params: ControllerParams,
    pub(crate) data: Data,
    pub(crate) tasks: Vec<Task>,
    pub(crate) contacts: Vec<Contact>,
    pub(crate) time: f64,
    // Workspace.
    pub(crate) b: DVector<f64>,
    pub(crate) m: DMatrix<f64>,
    pub(crate) work: Vec<ContactWork>,
    scratch: TaskScratch,
    pub(crate) kinds: Vec<LevelKind>,
    pub(crate) hierarchy: Hierarchy,
    solver: ActiveSetSolver,
    robustness: Robustness,
    /// Whether the ticks compute the robustness criterion (see [`Controller::set_robustness`]).
    robustness_on: bool,
    generators: Vec<Vector6<f64>>,
    layout: Vec<(LevelKind, usize)>,
    pub(crate) output: ControlOutput,
    // Options (see crate::options).
    pub(crate) behaviours: Vec<crate::options::Behaviour>,
    pub(crate) next_option_id: usize,
    pub(crate) option_events: Vec<(usize, crate::options::OptionEvent)>,
    pub option_params: crate::options::OptionParams,
}

/// An [`Extract`] over the controller's fields (a macro so that the borrow of its
/// solver's solution stays disjoint).
macro_rules! extractor {
    ($c:ident) => {
        Extract {
            model: &$c.model,
            params: &$c.params,
            contacts: &$c.contacts,
            work: &$c.work,
            kinds: &$c.kinds,
            hierarchy: &$c.hierarchy,
            b: &$c.b,
            m: &$c.m,
            base: $c.data.omi[0],
            robustness: if $c.robustness_on { Some(&mut $c.robustness) } else { None },
            generators: &mut $c.generators,
            output: &mut $c.output,
        }
    };
}

impl Controller {
    /// A controller for a floating-base model with an empty stack.
    pub fn new(model: Arc<Model>, params: ControllerParams) -> Result<Self> {
        if !model.floating_base {
            return Err(ControlError::InvalidValue { name: "model".into(), reason: "the controller needs a floating base".into() });
        }
        Self::check_params(&params)?;
        let (nv, nj) = (model.nv, model.njoints());
        if !params.armature.is_empty() && params.armature.len() != nj {
            return Err(ControlError::InvalidValue { name: "armature".into(), reason: format!("needs one entry per joint ({nj}), got {}", params.armature.len()) });
        }
        let data = Data::new(&model);
        let solver = ActiveSetSolver::new(params.hqp.clone());
        Ok(Controller {
            data,
            tasks: Vec::new(),
            contacts: Vec::new(),
            time: 0.0,
            b: DVector::zeros(nv),
            m: DMatrix::zeros(nv, nv),
            work: Vec::new(),
            scratch: TaskScratch { jac: DMatrix::zeros(6, nv) },
            kinds: Vec::new(),
            hierarchy: Hierarchy { n: nv, levels: Vec::new() },
            solver,
            robustness: Robustness::default(),
            robustness_on: true,
            generators: Vec::new(),
            layout: Vec::new(),
            output: ControlOutput { tau: DVector::zeros(nj), ddq: DVector::zeros(nv), ..Default::default() },
            behaviours: Vec::new(),
            next_option_id: 0,
            option_events: Vec::new(),
            option_params: crate::options::OptionParams::default(),
            model,
            params,
        })
    }

    fn check_params(p: &ControllerParams) -> Result<()> {
        let bad = |name: &str, reason: &str| Err(ControlError::InvalidValue { name: name.into(), reason: reason.into() });
        if !(p.dt > 0.0 && p.dt.is_finite()) {
            return bad("dt", "must be > 0");
        }
        if !(p.lambda_s > 0.0 && p.lambda_s.is_finite()) {
            return bad("lambda_s", "must be > 0");
        }
        if !(p.damping_gain >= 0.0 && p.damping_gain.is_finite()) {
            return bad("damping_gain", "must be >= 0");
        }
        if !(p.braking_deceleration >= 0.0 && p.braking_deceleration.is_finite()) {
            return bad("braking_deceleration", "must be finite and >= 0");
        }
        if !(p.task_damping >= 0.0 && p.task_damping.is_finite()) {
            return bad("task_damping", "must be finite and >= 0");
        }
        if p.armature.iter().any(|a| !(a.is_finite() && *a >= 0.0)) {
            return bad("armature", "entries must be finite and >= 0");
        }
        if !(p.characteristic_length > 0.0) {
            return bad("characteristic_length", "must be > 0");
        }
        Ok(())
    }

    /// Controller time (s), advanced by `dt` every tick.
    pub fn time(&self) -> f64 {
        self.time
    }

    pub fn set_time(&mut self, t: f64) {
        self.time = t;
    }

    pub fn tasks(&self) -> &[Task] {
        &self.tasks
    }

    pub fn contacts(&self) -> &[Contact] {
        &self.contacts
    }

    /// Whether the next ticks compute the robustness criterion VI-C (default
    /// on). Off, [`ControlOutput::robustness`] is NaN; nothing else changes (the
    /// criterion is an indicator, not part of the control law). The criterion's
    /// cone facets cost milliseconds once contacts move (four contacts: 64
    /// generators), so a caller that reads it only now and then, such as an
    /// environment at its decision rate, turns it on for those ticks only.
    pub fn set_robustness(&mut self, on: bool) {
        self.robustness_on = on;
    }

    /// Whether the ticks compute the robustness criterion (see [`Controller::set_robustness`]).
    pub fn robustness_on(&self) -> bool {
        self.robustness_on
    }

    pub fn output(&self) -> &ControlOutput {
        &self.output
    }

    /// Adds a task after validating its frame, dimensions and finiteness.
    pub fn add_task(&mut self, task: Task) -> Result<()> {
        if self.tasks.iter().any(|t| t.name == task.name) {
            return Err(ControlError::Duplicate { what: "task", name: task.name });
        }
        self.validate_task(&task)?;
        self.tasks.push(task);
        Ok(())
    }

    fn validate_task(&self, task: &Task) -> Result<()> {
        let bad = |reason: String| ControlError::InvalidValue { name: format!("task '{}'", task.name), reason };
        let nframes = self.model.frames.len();
        if !(task.weight > 0.0 && task.weight.is_finite()) {
            return Err(bad("weight must be > 0".into()));
        }
        match &task.kind {
            TaskKind::Pose { frame, target, velocity, acceleration, .. } => {
                if *frame >= nframes {
                    return Err(bad(format!("frame index {frame} out of range")));
                }
                finite(&format!("task '{}' target", task.name), target.rot.as_slice())?;
                finite(&format!("task '{}' target", task.name), target.trans.as_slice())?;
                finite(&format!("task '{}' velocity", task.name), velocity.as_slice())?;
                finite(&format!("task '{}' acceleration", task.name), acceleration.as_slice())?;
            }
            TaskKind::Com { target, velocity, acceleration, .. } => {
                finite(&format!("task '{}' target", task.name), target.as_slice())?;
                finite(&format!("task '{}' velocity", task.name), velocity.as_slice())?;
                finite(&format!("task '{}' acceleration", task.name), acceleration.as_slice())?;
            }
            TaskKind::Posture { target, mask } => {
                let nj = self.model.njoints();
                if target.len() != nj || mask.len() != nj {
                    return Err(bad(format!("posture target and mask need {nj} entries, got {} and {}", target.len(), mask.len())));
                }
                finite(&format!("task '{}' target", task.name), target.as_slice())?;
            }
            TaskKind::Gaze { frame, point, image_target } => {
                if *frame >= nframes {
                    return Err(bad(format!("frame index {frame} out of range")));
                }
                finite(&format!("task '{}' point", task.name), point.as_slice())?;
                finite(&format!("task '{}' image_target", task.name), image_target.as_slice())?;
            }
        }
        match task.gain {
            crate::task::Gain::Constant { kp, kd } => {
                if !(kp >= 0.0 && kp.is_finite()) || kd.is_some_and(|d| !(d >= 0.0 && d.is_finite())) {
                    return Err(bad("gains must be finite and >= 0".into()));
                }
            }
            crate::task::Gain::Adaptive { l0, linf, beta } => {
                if ![l0, linf, beta].iter().all(|g| g.is_finite() && *g >= 0.0) {
                    return Err(bad("adaptive gains must be finite and >= 0".into()));
                }
            }
        }
        Ok(())
    }

    pub fn remove_task(&mut self, name: &str) -> Result<Task> {
        let i = self.tasks.iter().position(|t| t.name == name).ok_or_else(|| ControlError::UnknownTask(name.into()))?;
        Ok(self.tasks.remove(i))
    }

    pub fn has_task(&self, name: &str) -> bool {
        self.tasks.iter().any(|t| t.name == name)
    }

    /// Replaces a task's definition (e.g. a new reference), validated.
    pub fn update_task(&mut self, task: Task) -> Result<()> {
        self.validate_task(&task)?;
        let slot = self.tasks.iter_mut().find(|t| t.name == task.name).ok_or_else(|| ControlError::UnknownTask(task.name.clone()))?;
        *slot = task;
        Ok(())
    }

    pub fn task(&self, name: &str) -> Result<&Task> {
        self.tasks.iter().find(|t| t.name == name).ok_or_else(|| ControlError::UnknownTask(name.into()))
    }

    /// Adds a contact; its force ramps in from now over `spec.ramp_time`.
    pub fn add_contact(&mut self, spec: ContactSpec) -> Result<()> {
        if self.contacts.iter().any(|c| c.spec.name == spec.name) {
            return Err(ControlError::Duplicate { what: "contact", name: spec.name });
        }
        if spec.frame >= self.model.frames.len() {
            return Err(ControlError::InvalidValue { name: format!("contact '{}'", spec.name), reason: "frame out of range".into() });
        }
        spec.validate()?;
        let phase = if spec.ramp_time > 0.0 { ContactPhase::Establishing { t0: self.time } } else { ContactPhase::Established };
        self.contacts.push(Contact { spec, phase, initial_acceleration: None });
        Ok(())
    }

    /// Adds a contact already carrying its full force (initial stance).
    pub fn add_established_contact(&mut self, spec: ContactSpec) -> Result<()> {
        self.add_contact(spec)?;
        if let Some(c) = self.contacts.last_mut() {
            c.phase = ContactPhase::Established;
        }
        Ok(())
    }

    /// Starts releasing a contact: its force ramps to zero, then it is removed.
    pub fn remove_contact(&mut self, name: &str) -> Result<()> {
        let t = self.time;
        let c = self.contacts.iter_mut().find(|c| c.spec.name == name).ok_or_else(|| ControlError::UnknownContact(name.into()))?;
        if c.spec.ramp_time > 0.0 {
            c.phase = ContactPhase::Releasing { t0: t };
        } else {
            self.contacts.retain(|c| c.spec.name != name);
        }
        Ok(())
    }

    pub fn has_contact(&self, name: &str) -> bool {
        self.contacts.iter().any(|c| c.spec.name == name)
    }

    /// Number of optimisation variables for the current stack.
    pub fn n_variables(&self) -> usize {
        self.model.nv + self.contacts.iter().map(|c| c.spec.n_lambda()).sum::<usize>()
    }

    /// The hierarchy of the last tick (for recording and benchmarks).
    pub fn hierarchy(&self) -> &Hierarchy {
        &self.hierarchy
    }

    /// Rows per level for the current stack, with each level's kind, into
    /// `self.layout` (reused: no allocation once its capacity is reached).
    fn layout(&mut self) {
        let (nv, nj) = (self.model.nv, self.model.njoints());
        let out = &mut self.layout;
        out.clear();
        out.push((LevelKind::Dynamics, 6));
        if !self.contacts.is_empty() {
            let motion = (LevelKind::ContactMotion, self.contacts.iter().map(|c| c.spec.motion_rows()).sum());
            let ramps = self.contacts.iter().filter(|c| c.ramping()).count();
            let forces = (LevelKind::ContactForces, self.contacts.iter().map(|c| c.spec.n_lambda()).sum::<usize>() + ramps);
            if self.params.forces_first {
                out.extend([forces, motion]);
            } else {
                out.extend([motion, forces]);
            }
        }
        if self.params.torque_limits {
            out.push((LevelKind::TorqueLimits, nj));
        }
        if self.params.joint_limits {
            out.push((LevelKind::JointLimits, nj));
        }
        // Task levels by increasing priority value, equal values merged.
        let mut last: Option<i32> = None;
        loop {
            let next = self.tasks.iter().map(|t| t.priority).filter(|p| last.is_none_or(|l| *p > l)).min();
            let Some(p) = next else { break };
            out.push((LevelKind::Tasks(p), self.tasks.iter().filter(|t| t.priority == p).map(|t| t.rows()).sum()));
            last = Some(p);
        }
        out.push((LevelKind::Damping, nv));
    }

    /// Reallocates the hierarchy and workspaces when the stack shape changed.
    fn ensure_shape(&mut self) {
        self.layout();
        let layout = &self.layout;
        let n = self.n_variables();
        let same = self.hierarchy.n == n
            && self.kinds.len() == layout.len()
            && self.kinds.iter().zip(layout.iter()).all(|(k, (l, _))| k == l)
            && self.hierarchy.levels.iter().zip(layout.iter()).all(|(lv, (_, r))| lv.rows() == *r)
            && self.work.len() == self.contacts.len()
            && self.work.iter().zip(&self.contacts).all(|(w, c)| w.w.ncols() == c.spec.n_lambda());
        if same {
            return;
        }
        let layout = self.layout.clone();
        let nv = self.model.nv;
        self.kinds = layout.iter().map(|(k, _)| k.clone()).collect();
        self.hierarchy = Hierarchy {
            n,
            levels: layout
                .iter()
                .map(|(_, r)| Level::new(DMatrix::zeros(*r, n), DVector::zeros(*r), DVector::zeros(*r)))
                .collect(),
        };
        let mut col = nv;
        self.work = self
            .contacts
            .iter()
            .map(|c| {
                let nl = c.spec.n_lambda();
                let w = ContactWork {
                    placement: Se3::identity(),
                    jac: DMatrix::zeros(6, nv),
                    drift: Vector6::zeros(),
                    w: DMatrix::zeros(6, nl),
                    jtw: DMatrix::zeros(nv, nl),
                    col,
                };
                col += nl;
                w
            })
            .collect();
        if self.params.task_damping > 0.0 {
            // Eq. (7): damp the task levels only; constraint levels stay exact.
            let mut options = self.params.hqp.clone();
            options.damping = self.kinds.iter().map(|k| if matches!(k, LevelKind::Tasks(_)) { self.params.task_damping } else { 0.0 }).collect();
            self.solver = ActiveSetSolver::new(options);
        }
        let nc = self.contacts.len();
        self.output.contact_names = self.contacts.iter().map(|c| c.spec.name.clone()).collect();
        self.output.contact_wrenches = vec![Vector6::zeros(); nc];
        self.output.normal_forces = self.contacts.iter().map(|c| vec![0.0; c.spec.vertices.len()]).collect();
        self.output.vertex_positions = self.contacts.iter().map(|c| vec![Vector3::zeros(); c.spec.vertices.len()]).collect();
        self.output.level_names = self.kinds.iter().map(|k| k.name()).collect();
        self.output.slacks = vec![0.0; self.kinds.len()];
        self.generators = vec![Vector6::zeros(); self.contacts.iter().map(|c| c.spec.n_lambda()).sum()];
    }

    /// Advances contact ramps; completed releases are removed.
    fn advance_contacts(&mut self) {
        let t = self.time;
        let mut done = Vec::new();
        for c in &mut self.contacts {
            if c.advance(t) {
                done.push(c.spec.name.clone());
            }
        }
        if !done.is_empty() {
            self.contacts.retain(|c| !done.contains(&c.spec.name));
        }
    }

    /// One control tick at state `(q, v)`. Advances the controller time by `dt`.
    pub fn compute(&mut self, q: &[f64], v: &[f64]) -> Result<&ControlOutput> {
        let start = Instant::now();
        self.check_state(q, v)?;
        self.prepare(q, v)?;
        let sol = self.solver.solve(&self.hierarchy)?;
        let status = solver_status(&self.kinds, &sol.status);
        extractor!(self).run(&sol.x, &sol.slacks, sol.iterations, status);
        self.advance(q, v, start);
        Ok(&self.output)
    }

    /// Checks `q` (unit quaternion, size, finite) and `v` (size, finite).
    pub(crate) fn check_state(&self, q: &[f64], v: &[f64]) -> Result<()> {
        check_configuration(&self.model, q)?;
        if v.len() != self.model.nv {
            return Err(contactgym_dynamics::DynamicsError::Shape { name: "v".into(), expected: self.model.nv, got: v.len() }.into());
        }
        finite("v", v)
    }

    /// Reads the output (torques, forces, indicators, status) from a solution
    /// `x = (qdd, lambda)` of the prepared hierarchy, its slacks and solver status.
    pub(crate) fn extract(&mut self, x: &DVector<f64>, slacks: &[DVector<f64>], iterations: usize, status: &Status) {
        let status = solver_status(&self.kinds, status);
        extractor!(self).run(x, slacks, iterations, status);
    }

    /// Ends a tick: the options react to its output, the time advances by `dt`,
    /// the tick's wall time since `start` is recorded.
    pub(crate) fn advance(&mut self, q: &[f64], v: &[f64], start: Instant) {
        self.update_options(q, v);
        self.output.time = self.time;
        self.time += self.params.dt;
        self.output.tick_time_us = start.elapsed().as_secs_f64() * 1e6;
    }

    /// Advances the contact ramps and writes the hierarchy for `(q, v)`.
    pub(crate) fn prepare(&mut self, q: &[f64], v: &[f64]) -> Result<()> {
        self.advance_contacts();
        self.ensure_shape();
        self.fill(q, v)
    }

    /// Computes the dynamics terms and writes every level.
    fn fill(&mut self, q: &[f64], v: &[f64]) -> Result<()> {
        let model = self.model.clone();
        let (nv, nj) = (model.nv, model.njoints());
        // One pass of the kinematics: h(q, v), M(q), the CoM Jacobian, the bias accelerations.
        all_terms(&model, &mut self.data, q, v)?;
        self.b.copy_from(&self.data.tau);
        self.m.copy_from(&self.data.mass_matrix);
        for (j, a) in self.params.armature.iter().enumerate() {
            let i = model.bodies[j + 1].idx_v;
            self.m[(i, i)] += a;
        }
        let com_drift = com::com_drift_from_data(&model, &self.data);
        // Contact Jacobians (world-aligned at the contact origin), drifts, generator wrenches.
        for (c, w) in self.contacts.iter().zip(self.work.iter_mut()) {
            let spec = &c.spec;
            let frame = &model.frames[spec.frame];
            let placement = frame_placement(&model, &self.data, spec.frame).compose(&spec.offset);
            w.placement = placement;
            w.jac.as_mut_slice().fill(0.0);
            for &d in &model.bodies[frame.body].support {
                let col = express(&self.data.jcol[d], &placement, Reference::WorldAligned);
                for r in 0..3 {
                    w.jac[(r, d)] = col.lin[r];
                    w.jac[(3 + r, d)] = col.ang[r];
                }
            }
            let (a, vb) = (self.data.oa[frame.body], self.data.ov[frame.body]);
            let p = placement.trans;
            let lin = a.point_velocity(&p) + vb.ang.cross(&vb.point_velocity(&p));
            w.drift = Vector6::new(lin.x, lin.y, lin.z, a.ang.x, a.ang.y, a.ang.z);
            for i in 0..spec.vertices.len() {
                for k in 0..spec.generators {
                    let col = i * spec.generators + k;
                    w.w.set_column(col, &spec.generator_wrench(&placement.rot, i, k));
                }
            }
            w.jtw.gemm_tr(1.0, &w.jac, &w.w, 0.0);
        }
        let t = self.time;
        let ts = self.params.dt / self.params.lambda_s;
        for (lk, kind) in self.kinds.iter().enumerate() {
            let level = &mut self.hierarchy.levels[lk];
            level.a.as_mut_slice().fill(0.0);
            match kind {
                LevelKind::Dynamics => {
                    write_dynamics_rows(&mut level.a, 0..6, &self.m, &self.work);
                    for r in 0..6 {
                        level.lb[r] = -self.b[r];
                        level.ub[r] = -self.b[r];
                    }
                }
                LevelKind::ContactMotion => {
                    let mut row = 0;
                    for (c, w) in self.contacts.iter_mut().zip(&self.work) {
                        let mut vel = Vector6::zeros();
                        for (c, vc) in v.iter().enumerate() {
                            vel += w.jac.fixed_view::<6, 1>(0, c) * *vc;
                        }
                        if matches!(c.phase, ContactPhase::Establishing { .. }) && c.initial_acceleration.is_none() {
                            let mut a = w.drift;
                            for (col, qdd) in self.output.ddq.iter().enumerate() {
                                a += w.jac.fixed_view::<6, 1>(0, col) * *qdd;
                            }
                            c.initial_acceleration = Some(a);
                        }
                        let a0 = c.initial_acceleration.unwrap_or_else(Vector6::zeros) * c.blend(t);
                        level.a.view_mut((row, 0), (c.spec.motion_rows(), nv)).copy_from(&w.jac.rows(0, c.spec.motion_rows()));
                        for r in 0..c.spec.motion_rows() {
                            let rhs = -w.drift[r] - c.damping_gain(t) * vel[r] + a0[r];
                            level.lb[row] = rhs;
                            level.ub[row] = rhs;
                            row += 1;
                        }
                    }
                }
                LevelKind::ContactForces => {
                    let mut row = 0;
                    for w in &self.work {
                        for j in 0..w.w.ncols() {
                            level.a[(row, w.col + j)] = 1.0;
                            level.lb[row] = 0.0;
                            level.ub[row] = f64::INFINITY;
                            row += 1;
                        }
                    }
                    for (c, w) in self.contacts.iter().zip(&self.work) {
                        if c.ramping() {
                            for j in 0..w.w.ncols() {
                                level.a[(row, w.col + j)] = 1.0;
                            }
                            level.lb[row] = f64::NEG_INFINITY;
                            level.ub[row] = c.force_scale(t) * c.spec.max_normal_force;
                            row += 1;
                        }
                    }
                }
                LevelKind::TorqueLimits => {
                    write_dynamics_rows(&mut level.a, 6..6 + nj, &self.m, &self.work);
                    for j in 0..nj {
                        let r = 6 + j;
                        let e = model.bodies[j + 1].effort_limit;
                        level.lb[j] = -e - self.b[r];
                        level.ub[j] = e - self.b[r];
                    }
                }
                LevelKind::JointLimits => {
                    let k = 2.0 / (ts * ts);
                    let dt = self.params.dt;
                    // One-tick bound: the next position stays inside for the semi-implicit Euler
                    // step (q + dt v + dt^2 qdd) and the exact constant-acceleration one
                    // (q + dt v + dt^2/2 qdd). The preview (52) alone is an underdamped
                    // second-order law (zeta = 1/sqrt 2) that overshoots the limit.
                    let step = |e: f64| (e / (dt * dt)).min(2.0 * e / (dt * dt));
                    for j in 0..nj {
                        let body = &model.bodies[j + 1];
                        let (qj, vj) = (q[body.idx_q], v[body.idx_v]);
                        level.a[(j, body.idx_v)] = 1.0;
                        let (mut lo1, mut hi1) = (-step(qj + dt * vj - body.lower), step(body.upper - qj - dt * vj));
                        let brake = self.params.braking_deceleration;
                        if brake > 0.0 {
                            // Viability: the next velocity can still be braked to rest before the
                            // limit, and stays within the velocity limit.
                            let up = (2.0 * brake * (body.upper - qj).max(0.0)).sqrt().min(body.velocity_limit);
                            let down = (2.0 * brake * (qj - body.lower).max(0.0)).sqrt().min(body.velocity_limit);
                            hi1 = hi1.min((up - vj) / dt).max(lo1);
                            lo1 = lo1.max((-down - vj) / dt).min(hi1);
                        }
                        let (lo, hi) = if lo1 <= hi1 {
                            // The preview interval, moved into the one-tick interval when they are disjoint.
                            (((body.lower - qj - ts * vj) * k).max(lo1).min(hi1), ((body.upper - qj - ts * vj) * k).min(hi1).max(lo1))
                        } else {
                            // The one-tick interval is empty (lower == upper, or a joint
                            // overrunning more than its whole range within one tick).
                            let mid = 0.5 * (lo1 + hi1);
                            (mid, mid)
                        };
                        level.lb[j] = if lo.is_nan() { f64::NEG_INFINITY } else { lo };
                        level.ub[j] = if hi.is_nan() { f64::INFINITY } else { hi };
                    }
                }
                LevelKind::Tasks(p) => {
                    let mut row = 0;
                    for task in self.tasks.iter().filter(|t| t.priority == *p) {
                        task.write_rows(&model, &self.data, q, v, &com_drift, &mut self.scratch, &mut level.a, &mut level.lb, row);
                        for r in row..row + task.rows() {
                            level.ub[r] = level.lb[r];
                        }
                        row += task.rows();
                    }
                }
                LevelKind::Damping => {
                    for r in 0..nv {
                        level.a[(r, r)] = 1.0;
                        level.lb[r] = -self.params.damping_gain * v[r];
                        level.ub[r] = level.lb[r];
                    }
                }
            }
        }
        // Rows with non-finite data (e.g. a target behind the camera) are reported by the HQP validation.
        Ok(())
    }

}

/// Rows `rows` of the dynamics (39) in the variables `(qdd, lambda)`,
/// `[A_r, -(J^T W)_r]`, into the first rows of `a`, block by block.
fn write_dynamics_rows(a: &mut DMatrix<f64>, rows: std::ops::Range<usize>, m: &DMatrix<f64>, work: &[ContactWork]) {
    let (r0, nr) = (rows.start, rows.len());
    a.view_mut((0, 0), (nr, m.ncols())).copy_from(&m.rows(r0, nr));
    for w in work {
        let mut block = a.view_mut((0, w.col), (nr, w.jtw.ncols()));
        block.copy_from(&w.jtw.rows(r0, nr));
        block.neg_mut();
    }
}

/// The controller status of a solver status (`None`: optimal).
fn solver_status(kinds: &[LevelKind], status: &Status) -> Option<ControlStatus> {
    match status {
        Status::Optimal => None,
        Status::MaxIterations => Some(ControlStatus::MaxIterations),
        Status::NumericalError { level } => Some(ControlStatus::SolverFailed { level: kinds[*level].name() }),
    }
}

/// The fields the extraction of a solution reads and writes (split borrows).
struct Extract<'a> {
    model: &'a Model,
    params: &'a ControllerParams,
    contacts: &'a [Contact],
    work: &'a [ContactWork],
    kinds: &'a [LevelKind],
    hierarchy: &'a Hierarchy,
    b: &'a DVector<f64>,
    m: &'a DMatrix<f64>,
    base: Se3,
    /// `None`: the criterion is not computed this tick.
    robustness: Option<&'a mut Robustness>,
    generators: &'a mut Vec<Vector6<f64>>,
    output: &'a mut ControlOutput,
}

impl Extract<'_> {
    /// Reads torques, forces and indicators from the solution.
    fn run(&mut self, x: &DVector<f64>, slacks: &[DVector<f64>], iterations: usize, solver_status: Option<ControlStatus>) {
        let nv = self.model.nv;
        for i in 0..nv {
            self.output.ddq[i] = x[i];
        }
        // tau = A_a qdd + b_a - sum (J^T W)_a lambda; psi = A_u qdd + b_u.
        for r in 0..nv {
            let mut s = self.b[r];
            for c in 0..nv {
                s += self.m[(r, c)] * x[c];
            }
            if r < 6 {
                self.output.base_wrench[r] = s;
                continue;
            }
            for w in self.work {
                for k in 0..w.w.ncols() {
                    s -= w.jtw[(r, k)] * x[w.col + k];
                }
            }
            self.output.tau[r - 6] = s;
        }
        let mut gen = 0;
        let mut coplanar = true;
        let first_normal = self.work.first().map(|w| w.placement.rot.column(2).into_owned());
        for (ci, (c, w)) in self.contacts.iter().zip(self.work).enumerate() {
            let lam = x.rows(w.col, w.w.ncols());
            let mut wrench = Vector6::zeros();
            for j in 0..w.w.ncols() {
                wrench += w.w.fixed_view::<6, 1>(0, j) * lam[j];
            }
            self.output.contact_wrenches[ci] = wrench;
            let kgen = c.spec.generators;
            for i in 0..c.spec.vertices.len() {
                self.output.normal_forces[ci][i] = (0..kgen).map(|k| lam[i * kgen + k]).sum();
                self.output.vertex_positions[ci][i] = w.placement.act_point(&c.spec.vertices[i]);
                for k in 0..kgen {
                    let wr = c.spec.generator_wrench(&w.placement.rot, i, k);
                    let g = Vector3::new(wr[0], wr[1], wr[2]);
                    let p = w.placement.act_point(&c.spec.vertices[i]);
                    let n = p.cross(&g);
                    self.generators[gen] = Vector6::new(g.x, g.y, g.z, n.x, n.y, n.z);
                    gen += 1;
                }
            }
            if let Some(n0) = &first_normal {
                let n = w.placement.rot.column(2);
                let d0 = n0.dot(&self.work[0].placement.trans);
                if (n - n0).norm() > 1e-6 || (n0.dot(&w.placement.trans) - d0).abs() > 1e-4 {
                    coplanar = false;
                }
            }
        }
        self.output.zmp = if coplanar && !self.contacts.is_empty() {
            zmp(self.output.vertex_positions.iter().flatten().zip(self.output.normal_forces.iter().flatten()))
        } else {
            None
        };
        self.output.robustness = match self.robustness.as_deref_mut() {
            Some(r) => r.evaluate(self.generators, &self.base, &self.output.base_wrench, self.params.characteristic_length),
            None => f64::NAN,
        };
        let mut status = solver_status;
        for (k, kind) in self.kinds.iter().enumerate() {
            let w = slacks[k].norm();
            self.output.slacks[k] = w;
            if status.is_none() && kind.is_constraint() {
                let lvl = &self.hierarchy.levels[k];
                let scale: f64 = lvl.lb.iter().chain(lvl.ub.iter()).filter(|v| v.is_finite()).map(|v| v * v).sum::<f64>().sqrt();
                if w > self.params.slack_tolerance * (1.0 + scale) {
                    status = Some(ControlStatus::Infeasible { level: kind.name() });
                }
            }
        }
        self.output.status = Some(status.unwrap_or(ControlStatus::Ok));
        self.output.iterations = iterations;
    }
}

/// Base twist of `v` as a [`Motion`] (helper for tests and options).
pub fn base_twist(v: &[f64]) -> Motion {
    Motion::new(Vector3::new(v[0], v[1], v[2]), Vector3::new(v[3], v[4], v[5]))
}
