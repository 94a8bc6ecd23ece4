//! [`Episode`]: the closed loop. A [`SimWorld`] and a [`Controller`] built from the
//! same `Arc<Model>`; each control tick reads `(q, v)` from the world, runs the
//! controller, plays its torques for the tick's physics steps, feeds the touches
//! the simulator detected back to the controller's options, and records how well
//! the controller's prediction matched what the simulator did (seed 002, VII-A:
//! "the controller computes torques, an independent dynamics simulator plays them").
//!
//! # A tick
//!
//! 1. `(q_k, v_k)` from the world (Pinocchio's convention);
//! 2. `controller.compute(q_k, v_k)` -> `tau`, predicted `qdd`, contact wrenches, ZMP
//!    (with [`Formulation::Gauss`], the same stack solved on the paper coordinates of
//!    Bouyarmane & Kheddar, eq. (37), quaternion chart: [`GaussFormulation::tick`]);
//! 3. `tau` (+ the optional torque bias) is checked finite, then applied for
//!    `control_dt / physics_dt` physics steps (zero-order hold);
//! 4. every touch that *started* between a robot link and a scene surface during
//!    those steps is signalled to the controller (`signal_touch(link name)`), which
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
//!   error: an HQP re-solve, a push, the impact of a touch. At the defaults, mean
//!   over ticks 4.4 % standing, 2.6 % after a forward push, 3.7 % after a sideways
//!   push, 3.0 % reaching (`examples/consistency_probe.rs`, `tests/closed_loop.rs`).
//!   Standing measured 8.2 % while the HQP's least-norm level could jump on the
//!   ticks of an active-set change (see `contactgym_hqp::least_norm`): the ankle
//!   torques then moved along the internal-force directions between the feet, which
//!   the rigid-contact model does not see, and rocked the light feet on rapier's
//!   compliant sole contacts;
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
//! rapier solver substep (`SimParams`' defaults). Measured on the reach to a wall
//! (dev profile, approach phase; qdd relative error as ratio of means / per-tick
//! median) and standing, with the HQP before commit d2a30bd (whose round-off
//! pivots caused bursts of sole chatter; since then the default stands 3 s with
//! 0.016 mm slip and a 0.03 mm CoM error):
//!
//! | control / physics / substeps | qdd mean-ratio | qdd median | normal forces | standing 3 s |
//! |---|---|---|---|---|
//! | 2 ms / 2 ms / 1 | 56 % | -     | 0.5 % | stands, slip < 1 mm |
//! | 2 ms / 2 ms / 2 | 17 % | 1.8 % | 0.1 % | sole chatter (limit cycle), slip 1.8 mm, fails |
//! | 2 ms / 1 ms / 1 | 16 % | 2.0 % | 0.1 % | stands (the default) |
//! | 1 ms / 1 ms / 1 | 28 % | 0.7 % | 0.2 % | stands |
//!
//! rapier's step cost (~0.4 ms, release) is dominated by the multibody
//! factorisation, nearly independent of `dt`; a controller tick is ~0.13 ms.
//! 2 ms / 1 ms keeps the simulator at its validated 1 ms step and halves the
//! controller's share against 1 ms / 1 ms (real-time factor ~2.2 vs ~1.8; 2 ms /
//! 2 ms runs at ~3.7). See the crate README for the benchmark figures.

use std::sync::Arc;
use std::time::Instant;

use contactgym_control::gauss_formulation::GaussFormulation;
use contactgym_control::{ControlOutput, ControlStatus, Controller, ControllerParams};
use contactgym_dynamics::gauss::Chart;
use contactgym_dynamics::{com, Data, Model};
use nalgebra::{DVector, Vector3};

use crate::contact::{Contactee, TouchKind};
use crate::error::{Result, SimError};
use crate::params::SimParams;
use crate::scene::Scene;
use crate::world::SimWorld;

/// Builds the controller's stack for an episode start at `q` (called by `new` and every `reset`).
pub type StackBuilder = Arc<dyn Fn(&Arc<Model>, &DVector<f64>, &ControllerParams) -> contactgym_control::Result<Controller> + Send + Sync>;

/// How the controller's stack is solved every tick.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Formulation {
    /// [`Controller::compute`]: tangent space, no allocation per tick.
    #[default]
    Tangent,
    /// The same stack on the paper coordinates `x = (x0, theta0, qhat)` with the unit
    /// quaternion chart: eq. (37) of Bouyarmane & Kheddar, the equation of motion (35)
    /// and the chart constraint (30) as its first level ([`GaussFormulation`]). Its
    /// torques are played. It allocates per tick and does not support `task_damping`.
    Gauss,
}

impl Formulation {
    /// `"tangent"` or `"gauss"`.
    pub fn name(&self) -> &'static str {
        match self {
            Formulation::Tangent => "tangent",
            Formulation::Gauss => "gauss",
        }
    }

    /// Parses `"tangent"` or `"gauss"`.
    pub fn from_name(name: &str) -> Result<Formulation> {
        match name {
            "tangent" => Ok(Formulation::Tangent),
            "gauss" => Ok(Formulation::Gauss),
            other => Err(SimError::Params { field: "formulation", reason: format!("must be \"tangent\" or \"gauss\" (got {other:?})") }),
        }
    }
}

/// Parameters of an [`Episode`]. See the module docs for the defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodeParams {
    /// Control period, s (the controller's `dt`).
    pub control_dt: f64,
    /// Physics step, s; `control_dt` must be an integer multiple of it.
    pub physics_dt: f64,
    /// Simulator parameters; `dt` is overwritten by `physics_dt`; `armature`, when
    /// only one of `sim` and `controller` sets it, is copied to the other.
    pub sim: SimParams,
    /// Controller parameters; `dt` is overwritten by `control_dt`.
    pub controller: ControllerParams,
    /// Consecutive ticks with a non-`Ok` controller status that end the episode.
    /// Torques of a non-`Ok` tick (the relaxed optimum) are still played.
    pub failed_ticks: usize,
    /// Record every tick (scalars, CoM, ZMP, contact forces).
    pub record: bool,
    /// Also record the full predicted and simulated `qdd` vectors (nv per tick).
    pub record_vectors: bool,
    /// The robustness criterion VI-C is computed every `robustness_every` ticks
    /// (those whose tick count is a multiple of it) and on the last tick of every
    /// [`Episode::step`] call; on the other ticks the controller skips it (NaN in
    /// its output and in the records). 1 (the default): every tick. Its cone
    /// facets take milliseconds a tick while hands slide on a wall, far more than
    /// the rest of the tick; the environments read it once per decision.
    pub robustness_every: usize,
    /// The formulation of the controller's stack (default tangent).
    pub formulation: Formulation,
    /// With [`Formulation::Gauss`] and `record`: every tick also solves the tangent
    /// stack on the same state and records the largest torque and acceleration
    /// differences ([`EpisodeRecords::tau_gap`], `qdd_gap`). Ignored with the tangent
    /// formulation.
    pub compare_tangent: bool,
}

impl Default for EpisodeParams {
    fn default() -> Self {
        EpisodeParams {
            control_dt: 2e-3,
            physics_dt: 1e-3,
            sim: SimParams::default(),
            controller: ControllerParams::default(),
            failed_ticks: 10,
            record: true,
            record_vectors: false,
            robustness_every: 1,
            formulation: Formulation::Tangent,
            compare_tangent: false,
        }
    }
}

impl EpisodeParams {
    /// Physics steps per control tick; checks the rates.
    pub fn steps_per_tick(&self) -> Result<usize> {
        let bad = |field: &'static str, reason: String| Err(SimError::Params { field, reason });
        if !(self.control_dt.is_finite() && self.control_dt > 0.0) {
            return bad("control_dt", format!("must be > 0 (got {})", self.control_dt));
        }
        if !(self.physics_dt.is_finite() && self.physics_dt > 0.0) {
            return bad("physics_dt", format!("must be > 0 (got {})", self.physics_dt));
        }
        let n = (self.control_dt / self.physics_dt).round();
        if n < 1.0 || (n * self.physics_dt - self.control_dt).abs() > 1e-9 * self.control_dt.max(1.0) {
            return bad("control_dt", format!("must be an integer multiple of physics_dt (got {} and {})", self.control_dt, self.physics_dt));
        }
        if self.failed_ticks == 0 {
            return bad("failed_ticks", "must be >= 1".into());
        }
        if self.robustness_every == 0 {
            return bad("robustness_every", "must be >= 1".into());
        }
        if self.formulation == Formulation::Gauss && self.controller.task_damping > 0.0 {
            return bad("formulation", format!("\"gauss\" does not support task_damping (got {})", self.controller.task_damping));
        }
        Ok(n as usize)
    }
}

/// How the episode stands.
#[derive(Clone, Debug, PartialEq)]
pub enum EpisodeStatus {
    Running,
    /// The controller reported a non-`Ok` status for `failed_ticks` ticks, or an error.
    ControllerFailed { level: String },
    /// The simulated state became non-finite or too fast (see `SimParams::max_speed`).
    Diverged { time: f64, what: String },
    /// A torque to apply was not finite (nothing was applied).
    NonFinite { what: String },
}

impl EpisodeStatus {
    pub fn is_running(&self) -> bool {
        matches!(self, EpisodeStatus::Running)
    }
    /// `"running"`, `"controller_failed"`, `"diverged"`, `"non_finite"`.
    pub fn name(&self) -> &'static str {
        match self {
            EpisodeStatus::Running => "running",
            EpisodeStatus::ControllerFailed { .. } => "controller_failed",
            EpisodeStatus::Diverged { .. } => "diverged",
            EpisodeStatus::NonFinite { .. } => "non_finite",
        }
    }
    /// The failing level / quantity, if any.
    pub fn detail(&self) -> Option<String> {
        match self {
            EpisodeStatus::Running => None,
            EpisodeStatus::ControllerFailed { level } => Some(level.clone()),
            EpisodeStatus::Diverged { what, .. } => Some(what.clone()),
            EpisodeStatus::NonFinite { what } => Some(what.clone()),
        }
    }
}

/// Controller status codes in [`EpisodeRecords::status`].
pub mod status_code {
    pub const OK: u8 = 0;
    pub const INFEASIBLE: u8 = 1;
    pub const SOLVER_FAILED: u8 = 2;
    pub const MAX_ITERATIONS: u8 = 3;
}

/// Per-tick records, as a struct of arrays (one entry per tick unless said).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EpisodeRecords {
    /// Time at the start of the tick, s.
    pub time: Vec<f64>,
    /// Controller status ([`status_code`]).
    pub status: Vec<u8>,
    /// Controller wall time, µs.
    pub tick_time_us: Vec<f64>,
    /// Wall time of the tick's physics steps, µs.
    pub physics_time_us: Vec<f64>,
    /// HQP iterations.
    pub iterations: Vec<u32>,
    /// Robustness criterion VI-C (NaN on the ticks that skip it, see
    /// [`EpisodeParams::robustness_every`]).
    pub robustness: Vec<f64>,
    /// `|qdd_pred - qdd_sim|`, `|qdd_sim|`, `|qdd_pred|` (Euclidean, all nv rows).
    pub qdd_err: Vec<f64>,
    pub qdd_sim_norm: Vec<f64>,
    pub qdd_pred_norm: Vec<f64>,
    /// Only with `record_vectors`: the vectors, `nv` per tick, row-major.
    pub qdd_pred: Vec<f64>,
    pub qdd_sim: Vec<f64>,
    /// CoM at the start of the tick (world).
    pub com: Vec<[f64; 3]>,
    /// Controller ZMP and the simulator's centre of pressure on the same links;
    /// `zmp_valid` is false (and both zero) when the controller has no ZMP or the
    /// simulator no force on those links.
    pub zmp_pred: Vec<[f64; 3]>,
    pub zmp_sim: Vec<[f64; 3]>,
    pub zmp_valid: Vec<bool>,
    /// Contact rows, one per (tick, controller contact): the tick index, the contact's
    /// index in `contact_names`, the predicted total normal force (sum over vertices)
    /// and the simulator's normal force on the contact's link, N.
    pub contact_tick: Vec<u32>,
    pub contact_id: Vec<u16>,
    pub normal_force_pred: Vec<f64>,
    pub normal_force_sim: Vec<f64>,
    /// Names of the contacts seen so far (indexed by `contact_id`).
    pub contact_names: Vec<String>,
    /// Only with [`Formulation::Gauss`] and `compare_tangent`, one per tick: the largest
    /// `|tau_gauss_j - tau_tangent_j|` over the joints (N m, before saturation), the
    /// tangent stack solved on the same state and hierarchy; `qdd_gap` the same for the
    /// accelerations (eq. (37)'s mapped to the tangent space, over the nv rows).
    pub tau_gap: Vec<f64>,
    pub qdd_gap: Vec<f64>,
}

impl EpisodeRecords {
    pub fn len(&self) -> usize {
        self.time.len()
    }
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }
    fn clear(&mut self) {
        let names = std::mem::take(&mut self.contact_names);
        *self = EpisodeRecords { contact_names: names, ..Default::default() };
        self.contact_names.clear();
    }
    fn reserve(&mut self, n: usize, nv: usize, vectors: bool, ncontacts: usize) {
        self.time.reserve(n);
        self.status.reserve(n);
        self.tick_time_us.reserve(n);
        self.physics_time_us.reserve(n);
        self.iterations.reserve(n);
        self.robustness.reserve(n);
        self.qdd_err.reserve(n);
        self.qdd_sim_norm.reserve(n);
        self.qdd_pred_norm.reserve(n);
        if vectors {
            self.qdd_pred.reserve(n * nv);
            self.qdd_sim.reserve(n * nv);
        }
        self.com.reserve(n);
        self.zmp_pred.reserve(n);
        self.zmp_sim.reserve(n);
        self.zmp_valid.reserve(n);
        let m = n * (ncontacts + 1);
        self.contact_tick.reserve(m);
        self.contact_id.reserve(m);
        self.normal_force_pred.reserve(m);
        self.normal_force_sim.reserve(m);
        self.tau_gap.reserve(n);
        self.qdd_gap.reserve(n);
    }

    /// Consistency over the ticks `range` (clamped to the records; see the module docs
    /// for the definitions).
    pub fn consistency(&self, range: std::ops::Range<usize>) -> Consistency {
        let n = range.end.min(self.len());
        let from = range.start.min(n);
        let ticks = n - from;
        let mean = |x: &[f64]| if x.is_empty() { 0.0 } else { x.iter().sum::<f64>() / x.len() as f64 };
        let qe = mean(&self.qdd_err[from..n]);
        let qs = mean(&self.qdd_sim_norm[from..n]);
        let (mut fe, mut fs, mut rows) = (0.0, 0.0, 0usize);
        for r in 0..self.contact_tick.len() {
            let t = self.contact_tick[r] as usize;
            if t < from || t >= n {
                continue;
            }
            fe += (self.normal_force_pred[r] - self.normal_force_sim[r]).abs();
            fs += self.normal_force_sim[r].abs();
            rows += 1;
        }
        let (mut ze, mut zmax, mut zn) = (0.0, 0.0f64, 0usize);
        for t in from..n {
            if self.zmp_valid[t] {
                let (a, b) = (self.zmp_pred[t], self.zmp_sim[t]);
                let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
                ze += d;
                zmax = zmax.max(d);
                zn += 1;
            }
        }
        let mut ratios: Vec<f64> =
            (from..n).filter(|&t| self.qdd_sim_norm[t] > 0.0).map(|t| self.qdd_err[t] / self.qdd_sim_norm[t]).collect();
        ratios.sort_by(|a, b| a.total_cmp(b));
        let tick_mean = if ratios.is_empty() { 0.0 } else { ratios.iter().sum::<f64>() / ratios.len() as f64 };
        Consistency {
            ticks,
            qdd_rel: if qs > 0.0 { qe / qs } else { 0.0 },
            qdd_rel_median: if ratios.is_empty() { 0.0 } else { ratios[ratios.len() / 2] },
            qdd_rel_tick_mean: tick_mean,
            qdd_err_mean: qe,
            qdd_sim_mean: qs,
            normal_force_rel: if fs > 0.0 { fe / fs } else { 0.0 },
            normal_force_err_mean: if rows > 0 { fe / rows as f64 } else { 0.0 },
            contact_rows: rows,
            zmp_err_mean: if zn > 0 { ze / zn as f64 } else { 0.0 },
            zmp_err_max: zmax,
            zmp_ticks: zn,
        }
    }
}

/// Summary of the prediction/outcome agreement over a run (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Consistency {
    pub ticks: usize,
    /// `mean |qdd_pred - qdd_sim| / mean |qdd_sim|`.
    pub qdd_rel: f64,
    /// Median over ticks of `|qdd_pred - qdd_sim| / |qdd_sim|` (robust to the rare
    /// impulsive ticks of rapier's foot contacts that dominate the mean).
    pub qdd_rel_median: f64,
    /// Mean over ticks of `|qdd_pred - qdd_sim| / |qdd_sim|` (ticks with `|qdd_sim| > 0`):
    /// "differ by <= 5 % relative on average" read per tick. Between the median and
    /// the ratio of means: a burst of large errors (see the module docs) weighs by
    /// its number of ticks, not by its magnitude.
    pub qdd_rel_tick_mean: f64,
    pub qdd_err_mean: f64,
    pub qdd_sim_mean: f64,
    /// `sum |f_pred - f_sim| / sum |f_sim|` over (tick, contact) rows.
    pub normal_force_rel: f64,
    /// Mean `|f_pred - f_sim|` per row, N.
    pub normal_force_err_mean: f64,
    pub contact_rows: usize,
    /// Mean and largest distance between the predicted ZMP and the simulator's CoP, m.
    pub zmp_err_mean: f64,
    pub zmp_err_max: f64,
    pub zmp_ticks: usize,
}

/// The standing stack used by default: [`contactgym_control::stacks::standing`]
/// with mu 0.7 (both soles, CoM kp 100 @10, chest upright kp 50 @15, posture kp 25 @30).
pub fn standing_stack(model: &Arc<Model>, q: &DVector<f64>, params: &ControllerParams) -> contactgym_control::Result<Controller> {
    contactgym_control::stacks::standing(model, q, params.clone(), 0.7)
}

/// The controller's ZMP when it reported none because its coplanarity test (0.1 mm)
/// is tighter than the feet's sinking into rapier's soft contacts: the centre of
/// pressure of the vertex normal forces when every contact is planar and the planes
/// are parallel within 0.01 rad and offset by at most 5 mm.
fn coplanar_zmp(out: &contactgym_control::ControlOutput) -> Option<Vector3<f64>> {
    let mut plane: Option<(Vector3<f64>, f64)> = None;
    for vs in &out.vertex_positions {
        if vs.len() < 3 {
            return None;
        }
        let n = (vs[1] - vs[0]).cross(&(vs[2] - vs[0]));
        let n = n.try_normalize(1e-12)?;
        match plane {
            None => plane = Some((n, n.dot(&vs[0]))),
            Some((n0, d0)) => {
                if n.dot(&n0).abs() < 0.99995 || (n0.dot(&vs[0]) - d0).abs() > 5e-3 {
                    return None;
                }
            }
        }
    }
    plane?;
    let (mut s, mut f) = (Vector3::zeros(), 0.0);
    for (vs, fs) in out.vertex_positions.iter().zip(&out.normal_forces) {
        for (p, x) in vs.iter().zip(fs) {
            s += p * *x;
            f += *x;
        }
    }
    if f > 1e-9 { Some(s / f) } else { None }
}

/// The closed loop: a world, a controller on the same model, records.
pub struct Episode {
    model: Arc<Model>,
    scene: Scene,
    params: EpisodeParams,
    substeps: usize,
    world: SimWorld,
    ctrl: Controller,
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

/// The controller's tick at `(q, v)`: tangent without `paper`, else eq. (37), the
/// tangent torques and accelerations on the same state written to `tangent` if given.
fn control<'c>(
    ctrl: &'c mut Controller,
    paper: &mut Option<GaussFormulation>,
    tangent: Option<(&mut DVector<f64>, &mut DVector<f64>)>,
    q: &[f64],
    v: &[f64],
) -> contactgym_control::Result<&'c ControlOutput> {
    match paper {
        None => ctrl.compute(q, v),
        Some(p) => p.tick(ctrl, q, v, tangent),
    }
}

/// `max_i |a_i - b_i|`.
fn max_gap(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    a.iter().zip(b.iter()).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

fn controller_error(e: contactgym_control::ControlError) -> SimError {
    SimError::Model(format!("controller: {e}"))
}

impl Episode {
    /// An episode on `scene` (as given; use [`Episode::reset_seed`] for samples) with the
    /// default [`standing_stack`], the robot standing at [`contactgym_control::stacks::humanoid_standing`].
    pub fn new(model: Arc<Model>, scene: &Scene, params: EpisodeParams) -> Result<Episode> {
        Self::with_stack(model, scene, params, Arc::new(standing_stack))
    }

    /// The same with a custom stack builder (called at every reset).
    pub fn with_stack(model: Arc<Model>, scene: &Scene, params: EpisodeParams, builder: StackBuilder) -> Result<Episode> {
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
        let q0 = contactgym_control::stacks::humanoid_standing(&model).map_err(controller_error)?;
        let v0 = DVector::zeros(model.nv);
        let mut world = SimWorld::new(model.clone(), scene, params.sim.clone())?;
        world.reset(q0.as_slice(), v0.as_slice())?;
        let ctrl = builder(&model, &q0, &params.controller).map_err(controller_error)?;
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
            scene: scene.clone(),
            substeps,
            world,
            ctrl,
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
    pub fn world(&self) -> &SimWorld {
        &self.world
    }
    pub fn controller(&self) -> &Controller {
        &self.ctrl
    }
    /// The controller, for its task/contact/option API between steps.
    pub fn controller_mut(&mut self) -> &mut Controller {
        &mut self.ctrl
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
    /// cold HQP, no options), records cleared, status `Running`.
    pub fn reset(&mut self, q: &[f64], v: &[f64]) -> Result<()> {
        self.world.reset(q, v)?;
        self.restart()
    }

    /// The same at the standing configuration, at rest.
    pub fn reset_standing(&mut self) -> Result<()> {
        let q0 = contactgym_control::stacks::humanoid_standing(&self.model).map_err(controller_error)?;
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

    fn restart(&mut self) -> Result<()> {
        self.q.copy_from(self.world.q());
        self.ctrl = (self.builder)(&self.model, &self.q, &self.params.controller).map_err(controller_error)?;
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
            self.records.reserve(n_ticks, self.model.nv, self.params.record_vectors, self.ctrl.contacts().len());
        }
        let every = self.params.robustness_every as u64;
        for i in 0..n_ticks {
            if !self.status.is_running() {
                break;
            }
            self.ctrl.set_robustness(every <= 1 || i + 1 == n_ticks || self.ticks % every == 0);
            self.tick();
        }
        &self.status
    }

    fn tick(&mut self) {
        let model = self.model.clone();
        self.q.copy_from(self.world.q());
        self.v.copy_from(self.world.v());
        let t0 = self.world.time();
        let record = self.params.record;
        let robustness_on = self.ctrl.robustness_on();
        let com_now = if record { com::com(&model, &mut self.data, self.q.as_slice()).unwrap_or_else(|_| Vector3::zeros()) } else { Vector3::zeros() };

        // 1-2. the controller.
        let compare = record && self.params.compare_tangent;
        let tangent = if compare { Some((&mut self.tau_tangent, &mut self.qdd_tangent)) } else { None };
        let out = match control(&mut self.ctrl, &mut self.paper, tangent, self.q.as_slice(), self.v.as_slice()) {
            Ok(out) => out,
            Err(e) => {
                self.status = EpisodeStatus::ControllerFailed { level: e.to_string() };
                return;
            }
        };
        let code = match &out.status {
            Some(ControlStatus::Ok) | None => status_code::OK,
            Some(ControlStatus::Infeasible { .. }) => status_code::INFEASIBLE,
            Some(ControlStatus::SolverFailed { .. }) => status_code::SOLVER_FAILED,
            Some(ControlStatus::MaxIterations) => status_code::MAX_ITERATIONS,
        };
        self.failed_run = if code == status_code::OK { 0 } else { self.failed_run + 1 };
        if self.failed_run >= self.params.failed_ticks {
            let level = match &out.status {
                Some(ControlStatus::Infeasible { level }) | Some(ControlStatus::SolverFailed { level }) => level.clone(),
                _ => "max_iterations".into(),
            };
            self.status = EpisodeStatus::ControllerFailed { level };
            return;
        }

        // 3. torques, checked before anything is applied.
        // The motors saturate at their effort limits: the controller's torques are
        // within them whenever the torque limits (51) hold; this matters on the ticks
        // where a higher level is infeasible (e.g. a foot contact the controller keeps
        // while the foot has left the floor). The bias (a fault) comes on top. A NaN
        // stays a NaN (caught below).
        self.tau.copy_from(&out.tau);
        for (t, &e) in self.tau.iter_mut().zip(self.effort.iter()) {
            *t = t.clamp(-e, e);
        }
        if let Some(b) = &self.torque_bias {
            self.tau += b;
        }
        if let Some((i, x)) = self.tau.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            self.status = EpisodeStatus::NonFinite { what: format!("tau[{i}] ({}) = {x}", model.joint_names()[i]) };
            return;
        }
        // Links carrying the controller's contacts.
        self.contact_body.clear();
        self.contact_fsim.clear();
        for c in self.ctrl.contacts() {
            self.contact_body.push(model.frames[c.spec.frame].body);
            self.contact_fsim.push(0.0);
        }
        let out = self.ctrl.output();
        let zmp_pred = out.zmp.or_else(|| coplanar_zmp(out));
        let (mut cop, mut cop_f) = (Vector3::zeros(), 0.0);
        self.touched.clear();
        let start = Instant::now();
        for _ in 0..self.substeps {
            match self.world.step(self.tau.as_slice()) {
                Ok(_) => {}
                Err(SimError::Diverged { time, what }) => {
                    self.status = EpisodeStatus::Diverged { time, what };
                    return;
                }
                Err(SimError::NonFinite { name, index, value }) => {
                    self.status = EpisodeStatus::NonFinite { what: format!("{name}[{index}] = {value}") };
                    return;
                }
                Err(e) => {
                    self.status = EpisodeStatus::Diverged { time: self.world.time(), what: e.to_string() };
                    return;
                }
            }
            for (k, &b) in self.contact_body.iter().enumerate() {
                let lc = self.world.link_contact(b);
                self.contact_fsim[k] += lc.normal_force;
                if zmp_pred.is_some() && !self.contact_body[..k].contains(&b) {
                    for p in &lc.points {
                        cop += p.point * p.normal_force;
                        cop_f += p.normal_force;
                    }
                }
            }
            for e in self.world.touch_events() {
                if e.kind == TouchKind::Started && matches!(e.other, Contactee::Surface(_)) && !self.touched.contains(&e.body) {
                    self.touched.push(e.body);
                }
            }
        }
        let physics_us = start.elapsed().as_secs_f64() * 1e6;
        let inv = 1.0 / self.substeps as f64;
        self.ticks += 1;

        // 5. records (before the touches edit the stack).
        if record {
            let inv_dt = 1.0 / self.params.control_dt;
            let v1 = self.world.v();
            let (mut e2, mut s2, mut p2) = (0.0, 0.0, 0.0);
            for i in 0..model.nv {
                let a = (v1[i] - self.v[i]) * inv_dt;
                self.acc[i] = a;
                let p = out.ddq[i];
                e2 += (p - a) * (p - a);
                s2 += a * a;
                p2 += p * p;
            }
            let r = &mut self.records;
            let tick_index = r.time.len() as u32;
            r.time.push(t0);
            r.status.push(code);
            r.tick_time_us.push(out.tick_time_us);
            r.physics_time_us.push(physics_us);
            r.iterations.push(out.iterations as u32);
            r.robustness.push(if !robustness_on {
                f64::NAN
            } else if out.robustness.is_finite() {
                out.robustness
            } else {
                0.0
            });
            r.qdd_err.push(e2.sqrt());
            r.qdd_sim_norm.push(s2.sqrt());
            r.qdd_pred_norm.push(p2.sqrt());
            if self.params.record_vectors {
                r.qdd_pred.extend_from_slice(out.ddq.as_slice());
                r.qdd_sim.extend_from_slice(self.acc.as_slice());
            }
            r.com.push([com_now.x, com_now.y, com_now.z]);
            match zmp_pred {
                Some(z) if cop_f > 0.0 => {
                    let c = cop / cop_f;
                    r.zmp_pred.push([z.x, z.y, z.z]);
                    r.zmp_sim.push([c.x, c.y, c.z]);
                    r.zmp_valid.push(true);
                }
                _ => {
                    r.zmp_pred.push([0.0; 3]);
                    r.zmp_sim.push([0.0; 3]);
                    r.zmp_valid.push(false);
                }
            }
            for (k, name) in out.contact_names.iter().enumerate() {
                let id = match r.contact_names.iter().position(|n| n == name) {
                    Some(i) => i,
                    None => {
                        r.contact_names.push(name.clone());
                        r.contact_names.len() - 1
                    }
                };
                r.contact_tick.push(tick_index);
                r.contact_id.push(id as u16);
                r.normal_force_pred.push(out.normal_forces[k].iter().sum());
                r.normal_force_sim.push(self.contact_fsim.get(k).copied().unwrap_or(0.0) * inv);
            }
            if compare && self.paper.is_some() {
                r.tau_gap.push(max_gap(&out.tau, &self.tau_tangent));
                r.qdd_gap.push(max_gap(&out.ddq, &self.qdd_tangent));
            }
        }

        // 4. touches -> the controller's options.
        for i in 0..self.touched.len() {
            let b = self.touched[i];
            // Every link name is a frame of the model; a reach on that link becomes a contact.
            if let Err(e) = self.ctrl.signal_touch(&model.bodies[b].name) {
                self.status = EpisodeStatus::ControllerFailed { level: format!("signal_touch({}): {e}", model.bodies[b].name) };
                return;
            }
        }
    }

    /// Summary of the records over the ticks `range`.
    pub fn consistency(&self, range: std::ops::Range<usize>) -> Consistency {
        self.records.consistency(range)
    }
}
