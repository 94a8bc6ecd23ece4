//! Options (behaviours): small state machines that edit the stack over time,
//! triggered by an RL agent or a script, as in the experiments B and C of
//! Saab et al. Each reports one terminal [`OptionEvent`].
//!
//! * `Reach`: pose task to a pre-contact point `approach` metres off the
//!   surface along its normal, then along the normal to the surface; on a touch
//!   signalled from outside ([`Controller::signal_touch`], the simulator), the
//!   pose task is removed and a planar contact is added on the hand's pad
//!   (its force ramps in, see [`crate::contact`]).
//! * `Release`: ramps a contact's force out, then removes it; a pose task holds
//!   the released frame in place (so dropping the contact does not step the
//!   torques) until a new reach or release of that frame, or `cancel_option`.
//! * `MoveCom`, `Posture`, `LookAt`, `LowerPelvis`: add a CoM, posture, gaze
//!   (50) or pelvis task (vertical position and upright orientation) and report
//!   convergence.
//!
//! Events: `Touch` (reach made contact), `Converged`, `TimedOut` (the option's
//! deadline passed), `Infeasible` (the controller reported an infeasible
//! constraint level for `infeasible_ticks` consecutive ticks).

use nalgebra::{DVector, Matrix3, Vector2, Vector3, Vector6};

use contactgym_dynamics::kinematics::frame_placement;
use contactgym_dynamics::spatial::Se3;

use crate::contact::ContactSpec;
use crate::controller::{ControlStatus, Controller};
use crate::error::{finite, ControlError, Result};
use crate::task::{Gain, Task, TaskKind};

/// What an option does.
#[derive(Clone, Debug, PartialEq)]
pub enum OptionKind {
    /// Bring `frame` (a contact pad, z = its outward normal) to the world pose
    /// `target` through a pre-contact point `approach` metres back along the
    /// surface normal; make `contact` (its `frame` is overwritten) on touch.
    Reach { frame: String, target: Se3, approach: f64, contact: ContactSpec },
    /// Release the contact called `contact`.
    Release { contact: String },
    /// Move the CoM to `target`.
    MoveCom { target: Vector3<f64> },
    /// Move the joints to `target`.
    Posture { target: DVector<f64> },
    /// Look at a world point with the camera `frame`.
    LookAt { frame: String, point: Vector3<f64> },
    /// Lower the pelvis (`frame`, usually the base link) to `height`, upright. With
    /// `duration > 0` the height reference follows a minimum-jerk profile from the
    /// frame's height at the last tick to `height` over `duration` seconds (with its
    /// velocity and acceleration fed forward in (48)); `0` sets the target at once.
    LowerPelvis { frame: String, height: f64, duration: f64 },
}

/// How an option ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OptionEvent {
    Touch,
    Converged,
    TimedOut,
    Infeasible,
}

/// Phase of a running option.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OptionPhase {
    Approach,
    Normal,
    Holding,
    Done(OptionEvent),
}

/// A started option.
#[derive(Clone, Debug, PartialEq)]
pub struct Behaviour {
    pub id: usize,
    pub kind: OptionKind,
    pub phase: OptionPhase,
    pub started: f64,
    /// Time allowed before `TimedOut` (s).
    pub timeout: f64,
    /// Priority of the task it adds.
    pub priority: i32,
    /// The task it owns (if any).
    pub task: Option<String>,
    infeasible_run: usize,
    /// The straight minimum-jerk move of the task's target `(t0, from, to, duration)`:
    /// a reach's final move along the normal, or a timed lowering of the pelvis.
    path: Option<Path>,
    /// Release only, once converged: the task holding the released frame.
    pub hold: Option<String>,
}

/// A straight move `(t0, from, to, duration)` (see [`min_jerk`]).
type Path = (f64, Vector3<f64>, Vector3<f64>, f64);

/// Position, velocity and acceleration at time `t` of the minimum-jerk move `path`,
/// `s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5`, `tau = (t - t0) / duration` clamped to [0, 1].
fn min_jerk(path: Path, t: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let (t0, from, to, duration) = path;
    let tau = ((t - t0) / duration).clamp(0.0, 1.0);
    let s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
    let sd = if tau < 1.0 { 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / duration } else { 0.0 };
    let sdd = if tau < 1.0 { 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (duration * duration) } else { 0.0 };
    let d = to - from;
    (from + d * s, d * sd, d * sdd)
}

/// Option tuning shared by all options.
#[derive(Clone, Debug, PartialEq)]
pub struct OptionParams {
    /// Position tolerance for convergence (m) and orientation tolerance (rad).
    pub position_tolerance: f64,
    pub angle_tolerance: f64,
    /// Velocity below which a converged task is at rest (m/s or rad/s).
    pub velocity_tolerance: f64,
    /// Depth the reach aims beyond the surface, so the touch happens (m).
    pub overshoot: f64,
    /// Consecutive infeasible ticks before an option reports `Infeasible`.
    pub infeasible_ticks: usize,
    /// Adaptive gain (49) of reach tasks `(l0, linf, beta)` (the paper's typical setting).
    pub reach_gain: (f64, f64, f64),
    /// Mean speed of the final move along the surface normal (m/s).
    pub normal_speed: f64,
}

impl OptionParams {
    /// Shortest duration of the move along the normal (s).
    fn dt_floor(&self) -> f64 {
        0.05
    }
}

impl Default for OptionParams {
    fn default() -> Self {
        OptionParams {
            position_tolerance: 0.01,
            angle_tolerance: 0.05,
            velocity_tolerance: 0.02,
            overshoot: 0.01,
            infeasible_ticks: 50,
            reach_gain: (450.0, 15.0, 100.0),
            normal_speed: 0.15,
        }
    }
}

/// Rotation by pi about x: turns a pad frame (z outward) into a contact frame
/// (z along the reaction, into the robot).
fn flip() -> Se3 {
    Se3::new(Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0), Vector3::zeros())
}

impl Controller {
    /// Starts an option; returns its id. `timeout` in seconds, `priority` of its task.
    pub fn start_option(&mut self, kind: OptionKind, priority: i32, timeout: f64) -> Result<usize> {
        let id = self.next_option_id;
        self.next_option_id += 1;
        let name = format!("option{id}");
        let model = self.model.clone();
        let frame = |n: &str| model.frame_id(n).map_err(ControlError::from);
        let mut path = None;
        let task = match &kind {
            OptionKind::Reach { frame: f, target, approach, .. } => {
                finite("reach target", target.trans.as_slice())?;
                finite("reach target", target.rot.as_slice())?;
                if !(approach.is_finite() && *approach >= 0.0) {
                    return Err(ControlError::InvalidValue { name: "approach".into(), reason: "must be finite and >= 0".into() });
                }
                self.drop_holds(frame(f)?);
                let (l0, linf, beta) = self.option_params.reach_gain;
                Some(Task {
                    name: name.clone(),
                    priority,
                    weight: 1.0,
                    gain: Gain::Adaptive { l0, linf, beta },
                    kind: TaskKind::Pose {
                        frame: frame(f)?,
                        mask: [true; 6],
                        target: approach_pose(target, *approach),
                        velocity: Vector6::zeros(),
                        acceleration: Vector6::zeros(),
                    },
                })
            }
            OptionKind::Release { contact } => {
                // Hold the released frame where it is: when the contact is finally
                // dropped, this task asks for the same (zero) acceleration the
                // non-motion constraint did, so the torques do not step.
                let frame = self.contacts.iter().find(|c| &c.spec.name == contact).map(|c| c.spec.frame);
                self.remove_contact(contact)?;
                frame.map(|f| {
                    self.drop_holds(f);
                    Task {
                        name: name.clone(),
                        priority,
                        weight: 1.0,
                        gain: Gain::Constant { kp: 100.0, kd: None },
                        kind: TaskKind::Pose {
                            frame: f,
                            mask: [true; 6],
                            target: frame_placement(&self.model, &self.data, f),
                            velocity: Vector6::zeros(),
                            acceleration: Vector6::zeros(),
                        },
                    }
                })
            }
            OptionKind::MoveCom { target } => Some(Task::com(&name, priority, 50.0, *target)),
            OptionKind::Posture { target } => Some(Task::posture(&name, priority, 30.0, target.clone())),
            OptionKind::LookAt { frame: f, point } => Some(Task {
                name: name.clone(),
                priority,
                weight: 1.0,
                gain: Gain::Constant { kp: 30.0, kd: None },
                kind: TaskKind::Gaze { frame: frame(f)?, point: *point, image_target: Vector2::zeros() },
            }),
            OptionKind::LowerPelvis { frame: f, height, duration } => {
                finite("height", &[*height])?;
                if !(duration.is_finite() && *duration >= 0.0) {
                    return Err(ControlError::InvalidValue { name: "duration".into(), reason: "must be finite and >= 0".into() });
                }
                let start = Vector3::new(0.0, 0.0, frame_placement(&self.model, &self.data, frame(f)?).trans.z);
                let end = Vector3::new(0.0, 0.0, *height);
                path = (*duration > 0.0).then_some((self.time, start, end, *duration));
                Some(Task {
                    name: name.clone(),
                    priority,
                    weight: 1.0,
                    gain: Gain::Constant { kp: 20.0, kd: None },
                    kind: TaskKind::Pose {
                        frame: frame(f)?,
                        mask: [false, false, true, true, true, false],
                        target: Se3::new(Matrix3::identity(), if *duration > 0.0 { start } else { end }),
                        velocity: Vector6::zeros(),
                        acceleration: Vector6::zeros(),
                    },
                })
            }
        };
        let task_name = match task {
            Some(t) => {
                self.add_task(t)?;
                Some(name)
            }
            None => None,
        };
        let phase = if matches!(kind, OptionKind::Reach { .. }) { OptionPhase::Approach } else { OptionPhase::Holding };
        self.behaviours.push(Behaviour { id, kind, phase, started: self.time, timeout, priority, task: task_name, infeasible_run: 0, path, hold: None });
        Ok(id)
    }

    /// The option with id `id`.
    pub fn option(&self, id: usize) -> Option<&Behaviour> {
        self.behaviours.iter().find(|b| b.id == id)
    }

    /// Options started so far (running and finished).
    pub fn options(&self) -> &[Behaviour] {
        &self.behaviours
    }

    /// Stops an option and removes its task (its contact, if made, stays).
    pub fn cancel_option(&mut self, id: usize) {
        if let Some(b) = self.behaviours.iter_mut().find(|b| b.id == id) {
            for t in [b.task.take(), b.hold.take()].into_iter().flatten() {
                self.tasks.retain(|x| x.name != t);
            }
            if !matches!(b.phase, OptionPhase::Done(_)) {
                b.phase = OptionPhase::Done(OptionEvent::TimedOut);
            }
        }
    }

    /// A touch of the frame `frame` detected outside the controller (the simulator).
    pub fn signal_touch(&mut self, frame: &str) -> Result<()> {
        let fid = self.model.frame_id(frame)?;
        let body = self.model.frames[fid].body;
        let mut pending = Vec::new();
        for b in &self.behaviours {
            if let OptionKind::Reach { frame: f, contact, .. } = &b.kind {
                let rf = self.model.frame_id(f)?;
                let touching = self.model.frames[rf].body == body;
                if touching && matches!(b.phase, OptionPhase::Approach | OptionPhase::Normal) {
                    let mut spec = contact.clone();
                    spec.frame = rf;
                    spec.offset = spec.offset.compose(&flip());
                    pending.push((b.id, spec));
                }
            }
        }
        for (id, spec) in pending {
            if !self.has_contact(&spec.name) {
                self.add_contact(spec)?;
            }
            self.finish_option(id, OptionEvent::Touch);
        }
        Ok(())
    }

    fn finish_option(&mut self, id: usize, event: OptionEvent) {
        if let Some(b) = self.behaviours.iter_mut().find(|b| b.id == id) {
            let keep = matches!((&b.kind, event), (OptionKind::Release { .. }, OptionEvent::Converged));
            if let Some(t) = b.task.take() {
                if keep {
                    // A completed release leaves its hold task in the stack (see `drop_holds`).
                    b.hold = Some(t);
                } else {
                    self.tasks.retain(|x| x.name != t);
                }
            }
            b.phase = OptionPhase::Done(event);
            self.option_events.push((id, event));
        }
    }

    /// Removes the hold tasks that completed releases left on `frame` (a new
    /// reach or release of that frame takes over).
    fn drop_holds(&mut self, frame: usize) {
        for b in &mut self.behaviours {
            if let Some(h) = &b.hold {
                let on_frame = self.tasks.iter().any(|t| &t.name == h && matches!(t.kind, TaskKind::Pose { frame: f, .. } if f == frame));
                if on_frame {
                    self.tasks.retain(|t| &t.name != h);
                    b.hold = None;
                }
            }
        }
    }

    /// Events of finished options since the last call.
    pub fn drain_option_events(&mut self) -> Vec<(usize, OptionEvent)> {
        std::mem::take(&mut self.option_events)
    }

    /// Advances the options after a tick at `(q, v)`, from the kinematics of that tick.
    pub(crate) fn update_options(&mut self, q: &[f64], v: &[f64]) {
        if self.behaviours.iter().all(|b| matches!(b.phase, OptionPhase::Done(_))) {
            return;
        }
        let infeasible = matches!(self.output().status, Some(ControlStatus::Infeasible { .. }));
        let p = self.option_params.clone();
        let t = self.time;
        let model = self.model.clone();
        let mut finished = Vec::new();
        for b in &mut self.behaviours {
            if matches!(b.phase, OptionPhase::Done(_)) {
                continue;
            }
            b.infeasible_run = if infeasible { b.infeasible_run + 1 } else { 0 };
            if b.infeasible_run >= p.infeasible_ticks {
                finished.push((b.id, OptionEvent::Infeasible));
                continue;
            }
            if t - b.started > b.timeout {
                finished.push((b.id, OptionEvent::TimedOut));
                continue;
            }
            let task = b.task.as_ref().and_then(|n| self.tasks.iter().find(|x| &x.name == n));
            match (&b.kind, b.phase) {
                (OptionKind::Reach { target, approach, .. }, OptionPhase::Approach) => {
                    if let Some(task) = task {
                        let e = task.error(&model, &self.data, q);
                        let pos = e.rows(0, 3).norm();
                        let ang = e.rows(3, 3).norm();
                        if pos < p.position_tolerance.max(0.25 * approach) && ang < p.angle_tolerance * 4.0 {
                            b.phase = OptionPhase::Normal;
                            let from = approach_pose(target, *approach).trans;
                            let to = approach_pose(target, -p.overshoot).trans;
                            let duration = ((to - from).norm() / p.normal_speed).max(p.dt_floor());
                            b.path = Some((t, from, to, duration));
                        }
                    }
                }
                (OptionKind::Reach { .. }, _) => {}
                (OptionKind::Release { contact }, _) => {
                    if !self.contacts.iter().any(|c| &c.spec.name == contact) {
                        finished.push((b.id, OptionEvent::Converged));
                    }
                }
                (_, _) => {
                    if let Some(task) = task {
                        let e = task.error(&model, &self.data, q);
                        let tol = match task.kind {
                            TaskKind::Gaze { .. } => 0.02,
                            TaskKind::Posture { .. } => 0.02,
                            _ => p.position_tolerance,
                        };
                        let moving = v.iter().any(|x| x.abs() > p.velocity_tolerance);
                        if e.amax() < tol && !moving {
                            finished.push((b.id, OptionEvent::Converged));
                        }
                    }
                }
            }
        }
        self.follow_paths(t);
        for (id, ev) in finished {
            self.finish_option(id, ev);
        }
    }
}

impl Controller {
    /// Moves the targets of the running options' tasks that follow a path (a reach's
    /// move along the normal, a timed lowering) to the path's point at time `t`, with
    /// its velocity and acceleration as the reference of (48).
    fn follow_paths(&mut self, t: f64) {
        for b in &self.behaviours {
            let (Some(path), Some(name)) = (b.path, &b.task) else { continue };
            if matches!(b.phase, OptionPhase::Done(_)) {
                continue;
            }
            let (pos, vel, acc) = min_jerk(path, t);
            if let Some(TaskKind::Pose { target, velocity, acceleration, .. }) = self.tasks.iter_mut().find(|x| &x.name == name).map(|x| &mut x.kind) {
                target.trans = pos;
                *velocity = Vector6::new(vel.x, vel.y, vel.z, 0.0, 0.0, 0.0);
                *acceleration = Vector6::new(acc.x, acc.y, acc.z, 0.0, 0.0, 0.0);
            }
        }
    }
}

/// `target` moved back by `d` along its z axis (the pad's outward normal).
fn approach_pose(target: &Se3, d: f64) -> Se3 {
    Se3::new(target.rot, target.trans - target.rot.column(2) * d)
}
