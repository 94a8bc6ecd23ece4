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

use contactgym_dynamics::kinematics::check_configuration;
use contactgym_dynamics::spatial::{Motion, Se3};
use contactgym_dynamics::{Data, Model};
use contactgym_hqp::{ActiveSetSolver, Hierarchy, Options, Status};

use crate::contact::Contact;
use crate::error::{finite, ControlError, Result};
use crate::indicators::Robustness;
use crate::task::{Task, TaskScratch};

use assemble::ContactWork;
use extract::{solver_status, Extract};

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

mod assemble;
mod extract;
mod stack;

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

/// The whole-body controller.
pub struct Controller {
    pub model: Arc<Model>,
    pub params: ControllerParams,
    data: Data,
    tasks: Vec<Task>,
    contacts: Vec<Contact>,
    time: f64,
    // Workspace.
    b: DVector<f64>,
    m: DMatrix<f64>,
    work: Vec<ContactWork>,
    scratch: TaskScratch,
    kinds: Vec<LevelKind>,
    hierarchy: Hierarchy,
    solver: ActiveSetSolver,
    robustness: Robustness,
    /// Whether the ticks compute the robustness criterion (see [`Controller::set_robustness`]).
    robustness_on: bool,
    generators: Vec<Vector6<f64>>,
    layout: Vec<(LevelKind, usize)>,
    output: ControlOutput,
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

    /// Computes the robustness criterion VI-C of the last tick if that tick left it
    /// out ([`Controller::set_robustness`] off), from the tick's contact generators,
    /// base placement and base wrench; returns it. For a caller that learns only
    /// after a tick that it needs the criterion there: an episode that ends between
    /// the ticks it reads.
    pub fn complete_robustness(&mut self) -> f64 {
        if self.output.robustness.is_nan() {
            let base = self.data.omi[0];
            self.output.robustness = self.robustness.evaluate(&self.generators, &base, &self.output.base_wrench, self.params.characteristic_length);
        }
        self.output.robustness
    }

    pub fn output(&self) -> &ControlOutput {
        &self.output
    }


    /// The kinematics and dynamics terms of the last prepared tick (placements,
    /// velocities, CoM, mass matrix), as [`Controller::prepare`] left them.
    pub fn data(&self) -> &Data {
        &self.data
    }

    /// Number of optimisation variables for the current stack.
    pub fn n_variables(&self) -> usize {
        self.model.nv + self.contacts.iter().map(|c| c.spec.n_lambda()).sum::<usize>()
    }

    /// The hierarchy of the last tick (for recording and benchmarks).
    pub fn hierarchy(&self) -> &Hierarchy {
        &self.hierarchy
    }

    /// What each level of [`Controller::hierarchy`] holds.
    pub fn level_kinds(&self) -> &[LevelKind] {
        &self.kinds
    }

    /// World placement of contact `i`'s frame at the last prepared tick.
    pub fn contact_placement(&self, i: usize) -> &Se3 {
        &self.work[i].placement
    }

    /// Index of contact `i`'s first generator multiplier in the variables `x = (qdd, lambda)`.
    pub fn lambda_offset(&self, i: usize) -> usize {
        self.work[i].col
    }

    /// One control tick at state `(q, v)`: [`Controller::prepare`], the native
    /// solve, [`Controller::read_solution`], [`Controller::finish_tick`].
    pub fn compute(&mut self, q: &[f64], v: &[f64]) -> Result<&ControlOutput> {
        let start = Instant::now();
        self.check_state(q, v)?;
        self.prepare(q, v)?;
        let sol = self.solver.solve(&self.hierarchy)?;
        let status = solver_status(&self.kinds, &sol.status);
        extractor!(self).run(&sol.x, &sol.slacks, sol.iterations, status);
        self.finish_tick(start.elapsed().as_secs_f64() * 1e6);
        Ok(&self.output)
    }

    /// Checks `q` (unit quaternion, size, finite) and `v` (size, finite).
    pub fn check_state(&self, q: &[f64], v: &[f64]) -> Result<()> {
        check_configuration(&self.model, q)?;
        if v.len() != self.model.nv {
            return Err(contactgym_dynamics::DynamicsError::Shape { name: "v".into(), expected: self.model.nv, got: v.len() }.into());
        }
        finite("v", v)
    }

    /// The first half of a tick: advances the contact ramps and writes the
    /// hierarchy for `(q, v)` ([`Controller::hierarchy`]), which another
    /// formulation may then solve on its own coordinates.
    pub fn prepare(&mut self, q: &[f64], v: &[f64]) -> Result<()> {
        self.advance_contacts();
        self.ensure_shape();
        self.fill(q, v)
    }

    /// Reads the output (torques, forces, indicators, status) from a solution
    /// `x = (qdd, lambda)` of the prepared hierarchy, its slacks and solver status.
    pub fn read_solution(&mut self, x: &DVector<f64>, slacks: &[DVector<f64>], iterations: usize, status: &Status) {
        let status = solver_status(&self.kinds, status);
        extractor!(self).run(x, slacks, iterations, status);
    }

    /// Replaces the output's joint torques (a formulation that computes them itself).
    pub fn set_output_torques(&mut self, tau: &DVector<f64>) {
        self.output.tau.copy_from(tau);
    }

    /// Ends a tick: stamps the output with the tick's time, advances the time by
    /// `dt`, records the tick's wall time `tick_time_us`.
    pub fn finish_tick(&mut self, tick_time_us: f64) {
        self.output.time = self.time;
        self.time += self.params.dt;
        self.output.tick_time_us = tick_time_us;
    }
}

/// Base twist of `v` as a [`Motion`] (helper for tests and options).
pub fn base_twist(v: &[f64]) -> Motion {
    Motion::new(Vector3::new(v[0], v[1], v[2]), Vector3::new(v[3], v[4], v[5]))
}
