//! Options (behaviours): small state machines that edit the stack over time,
//! triggered by an RL agent or a script, as in the experiments B and C of
//! Saab et al. Each reports one terminal [`OptionEvent`].
//!
//! The [`OptionRunner`] owns them; it edits a [`Controller`]'s stack through the
//! controller's public API and is stepped explicitly after each control tick.
//!
//! * `Reach`: pose task to a pre-contact point `approach` metres off the
//!   surface along its normal, then along the normal to the surface; on a touch
//!   signalled from outside ([`OptionRunner::signal_touch`], the simulator), the
//!   pose task is removed and a planar contact is added on the hand's pad
//!   (its force ramps in, see [`crate::contact`]).
//! * `Release`: ramps a contact's force out, then removes it; a pose task holds
//!   the released frame in place (so dropping the contact does not step the
//!   torques) until a new reach or release of that frame, or [`OptionRunner::cancel`].
//! * `MoveCom`, `Posture`, `LookAt`, `LowerPelvis`: add a CoM, posture, gaze
//!   (50) or pelvis task (vertical position and upright orientation) and report
//!   convergence.
//! * `Recover`: back to standing on the feet with the hands free, from a lean on
//!   the hands: the standing stack's CoM and upright tasks come back (the CoM along
//!   a minimum-jerk path to its target), pushing the body off the supports; when the
//!   capture point is back near the target, the hands' contacts are released.
//!
//! Events: `Touch` (reach made contact), `Converged`, `TimedOut` (the option's
//! deadline passed), `Infeasible` (the controller reported an infeasible
//! constraint level for `infeasible_ticks` consecutive ticks).

use nalgebra::{DVector, Matrix3, Vector2, Vector3, Vector6};

use contactgym_dynamics::kinematics::frame_placement;
use contactgym_dynamics::spatial::Se3;

use crate::contact::ContactSpec;
use crate::controller::{ControlStatus, Controller};
use crate::reference::TaskReference;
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
    /// Return to standing on the feet: the CoM task `com` (the standing stack's name)
    /// moves the CoM to `com` (above the feet) along a minimum-jerk path of `duration`
    /// s, and the task named after the frame `upright` (if given) holds that frame
    /// upright, one level below: the hands push the body off its supports. Once the
    /// capture point of the linear inverted pendulum, `c + c_dot / omega` with
    /// `omega = sqrt(g / c_z)`, is within [`RECOVER_RELEASE_RADIUS`] of the target
    /// (horizontally), the momentum carries the CoM over the feet and the contacts
    /// `release` are released, each by a `Release` option. Converges when they are gone
    /// and the CoM is at its target; the two tasks then stay in the stack, as the
    /// standing stack's. If the hands cannot push the capture point that far, they
    /// hold on until the option times out.
    Recover { com: Vector3<f64>, duration: f64, upright: Option<String>, release: Vec<String> },
}

/// `Recover`: the horizontal distance of the capture point to the CoM target under
/// which the hands are released (m): well inside the support of two feet around
/// their centre.
pub const RECOVER_RELEASE_RADIUS: f64 = 0.07;
/// Gravity of the capture point (m/s^2).
const GRAVITY: f64 = 9.81;
/// Gains of `Recover`'s CoM and upright tasks (critically damped).
const RECOVER_COM_KP: f64 = 50.0;
const RECOVER_UPRIGHT_KP: f64 = 50.0;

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
    /// Release only, once converged: the task holding the released frame. Recover:
    /// its upright task.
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

/// The option runner: owns the running and finished behaviours and their
/// events, and edits a [`Controller`]'s stack through its public API. The closed
/// loop steps it explicitly after every control tick ([`OptionRunner::update`]).
#[derive(Clone, Debug, Default)]
pub struct OptionRunner {
    behaviours: Vec<Behaviour>,
    next_id: usize,
    events: Vec<(usize, OptionEvent)>,
    pub params: OptionParams,
}

impl OptionRunner {
    pub fn new(params: OptionParams) -> Self {
        OptionRunner { params, ..Default::default() }
    }

    /// Sets the adaptive gain (49) `(l0, linf, beta)` of the reach options started
    /// from now on; an error unless finite with `l0 >= linf > 0` and `beta >= 0`.
    pub fn set_reach_gain(&mut self, gain: (f64, f64, f64)) -> Result<()> {
        let (l0, linf, beta) = gain;
        if !(l0.is_finite() && linf.is_finite() && beta.is_finite() && linf > 0.0 && l0 >= linf && beta >= 0.0) {
            return Err(ControlError::InvalidValue { name: "reach_gain".into(), reason: format!("{gain:?}: need finite l0 >= linf > 0 and beta >= 0") });
        }
        self.params.reach_gain = gain;
        Ok(())
    }

    /// Starts an option on `ctrl`; returns its id. `timeout` in seconds, `priority` of its task.
    pub fn start(&mut self, ctrl: &mut Controller, kind: OptionKind, priority: i32, timeout: f64) -> Result<usize> {
        // Ids are never reused, not even those of a start that failed.
        let id = self.next_id;
        self.next_id += 1;
        if !(timeout > 0.0) {
            return Err(ControlError::InvalidValue { name: "timeout".into(), reason: format!("{timeout} must be > 0 (inf: never)") });
        }
        let name = format!("option{id}");
        let model = ctrl.model.clone();
        let frame = |n: &str| model.frame_id(n).map_err(ControlError::from);
        let mut path = None;
        let task = match &kind {
            OptionKind::Reach { frame: f, target, approach, contact } => {
                // The contact made on the touch is checked now, not when it is added.
                contact.validate()?;
                finite("reach target", target.trans.as_slice())?;
                finite("reach target", target.rot.as_slice())?;
                if !(approach.is_finite() && *approach >= 0.0) {
                    return Err(ControlError::InvalidValue { name: "approach".into(), reason: "must be finite and >= 0".into() });
                }
                self.drop_holds(ctrl, frame(f)?);
                let (l0, linf, beta) = self.params.reach_gain;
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
                let frame = ctrl.contacts().iter().find(|c| &c.spec.name == contact).map(|c| c.spec.frame);
                ctrl.remove_contact(contact)?;
                match frame {
                    Some(f) => {
                        self.drop_holds(ctrl, f);
                        Some(Task {
                            name: name.clone(),
                            priority,
                            weight: 1.0,
                            gain: Gain::Constant { kp: 100.0, kd: None },
                            kind: TaskKind::Pose {
                                frame: f,
                                mask: [true; 6],
                                target: frame_placement(&ctrl.model, ctrl.data(), f),
                                velocity: Vector6::zeros(),
                                acceleration: Vector6::zeros(),
                            },
                        })
                    }
                    None => None,
                }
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
            OptionKind::Recover { com: target, duration, upright, release } => {
                finite("recover com", target.as_slice())?;
                if !(duration.is_finite() && *duration > 0.0) {
                    return Err(ControlError::InvalidValue { name: "duration".into(), reason: "must be finite and > 0".into() });
                }
                for c in release {
                    if !ctrl.has_contact(c) {
                        return Err(ControlError::InvalidValue { name: "release".into(), reason: format!("no contact '{c}' in the stack") });
                    }
                }
                let upright_task = match upright {
                    Some(f) => {
                        let id = frame(f)?;
                        let placement = frame_placement(&ctrl.model, ctrl.data(), id);
                        Some(Task {
                            name: f.clone(),
                            priority: priority + 5,
                            weight: 1.0,
                            gain: Gain::Constant { kp: RECOVER_UPRIGHT_KP, kd: None },
                            kind: TaskKind::Pose {
                                frame: id,
                                mask: [false, false, false, true, true, true],
                                target: Se3::new(Matrix3::identity(), placement.trans),
                                velocity: Vector6::zeros(),
                                acceleration: Vector6::zeros(),
                            },
                        })
                    }
                    None => None,
                };
                // The standing stack's tasks of these names (still there if the lean
                // did not remove them) give way to the option's.
                for n in std::iter::once("com").chain(upright.as_deref()) {
                    if ctrl.tasks().iter().any(|t| t.name == n) {
                        ctrl.remove_task(n)?;
                    }
                }
                if let Some(t) = upright_task {
                    ctrl.add_task(t)?;
                }
                let start = ctrl.data().com;
                path = Some((ctrl.time(), start, *target, *duration));
                Some(Task::com("com", priority, RECOVER_COM_KP, start))
            }
            OptionKind::LowerPelvis { frame: f, height, duration } => {
                finite("height", &[*height])?;
                if !(duration.is_finite() && *duration >= 0.0) {
                    return Err(ControlError::InvalidValue { name: "duration".into(), reason: "must be finite and >= 0".into() });
                }
                let start = Vector3::new(0.0, 0.0, frame_placement(&ctrl.model, ctrl.data(), frame(f)?).trans.z);
                let end = Vector3::new(0.0, 0.0, *height);
                path = (*duration > 0.0).then_some((ctrl.time(), start, end, *duration));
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
                let n = t.name.clone();
                ctrl.add_task(t)?;
                Some(n)
            }
            None => None,
        };
        let hold = match &kind {
            OptionKind::Recover { upright, .. } => upright.clone(),
            _ => None,
        };
        let phase = if matches!(kind, OptionKind::Reach { .. } | OptionKind::Recover { .. }) { OptionPhase::Approach } else { OptionPhase::Holding };
        self.behaviours.push(Behaviour { id, kind, phase, started: ctrl.time(), timeout, priority, task: task_name, infeasible_run: 0, path, hold });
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

    /// Stops an option and removes its task from `ctrl` (its contact, if made, stays).
    pub fn cancel(&mut self, ctrl: &mut Controller, id: usize) {
        if let Some(b) = self.behaviours.iter_mut().find(|b| b.id == id) {
            for t in [b.task.take(), b.hold.take()].into_iter().flatten() {
                let _ = ctrl.remove_task(&t);
            }
            if !matches!(b.phase, OptionPhase::Done(_)) {
                b.phase = OptionPhase::Done(OptionEvent::TimedOut);
            }
        }
    }

    /// A touch of the frame `frame` detected outside the controller (the simulator):
    /// every reach of a frame on the same body adds its contact to `ctrl` and ends.
    pub fn signal_touch(&mut self, ctrl: &mut Controller, frame: &str) -> Result<()> {
        let model = ctrl.model.clone();
        let body = model.frames[model.frame_id(frame)?].body;
        let mut pending = Vec::new();
        for b in &self.behaviours {
            if let OptionKind::Reach { frame: f, contact, .. } = &b.kind {
                let rf = model.frame_id(f)?;
                let touching = model.frames[rf].body == body;
                if touching && matches!(b.phase, OptionPhase::Approach | OptionPhase::Normal) {
                    let mut spec = contact.clone();
                    spec.frame = rf;
                    spec.offset = spec.offset.compose(&flip());
                    pending.push((b.id, spec));
                }
            }
        }
        for (id, spec) in pending {
            if !ctrl.has_contact(&spec.name) {
                ctrl.add_contact(spec)?;
            }
            self.finish(ctrl, id, OptionEvent::Touch);
        }
        Ok(())
    }

    fn finish(&mut self, ctrl: &mut Controller, id: usize, event: OptionEvent) {
        if let Some(b) = self.behaviours.iter_mut().find(|b| b.id == id) {
            if matches!((&b.kind, event), (OptionKind::Recover { .. }, OptionEvent::Converged)) {
                // A completed recover leaves the standing tasks it restored.
                b.task = None;
                b.hold = None;
            } else if matches!(b.kind, OptionKind::Recover { .. }) {
                if let Some(t) = b.hold.take() {
                    let _ = ctrl.remove_task(&t);
                }
            }
            let keep = matches!((&b.kind, event), (OptionKind::Release { .. }, OptionEvent::Converged));
            if let Some(t) = b.task.take() {
                if keep {
                    // A completed release leaves its hold task in the stack (see `drop_holds`).
                    b.hold = Some(t);
                } else {
                    let _ = ctrl.remove_task(&t);
                }
            }
            b.phase = OptionPhase::Done(event);
            self.events.push((id, event));
        }
    }

    /// Removes the hold tasks that completed releases left on `frame` (a new
    /// reach or release of that frame takes over).
    fn drop_holds(&mut self, ctrl: &mut Controller, frame: usize) {
        for b in &mut self.behaviours {
            if let Some(h) = &b.hold {
                let on_frame = ctrl.tasks().iter().any(|t| &t.name == h && matches!(t.kind, TaskKind::Pose { frame: f, .. } if f == frame));
                if on_frame {
                    let _ = ctrl.remove_task(h);
                    b.hold = None;
                }
            }
        }
    }

    /// Events of finished options since the last call.
    pub fn drain_events(&mut self) -> Vec<(usize, OptionEvent)> {
        std::mem::take(&mut self.events)
    }

    /// Advances the options after the tick of `ctrl` at `(q, v)` (its output and
    /// kinematics): convergence, time-outs, infeasibility, and the targets of the
    /// tasks that follow a path, for the next tick.
    pub fn update(&mut self, ctrl: &mut Controller, q: &[f64], v: &[f64]) {
        if self.behaviours.iter().all(|b| matches!(b.phase, OptionPhase::Done(_))) {
            return;
        }
        let infeasible = matches!(ctrl.output().status, Some(ControlStatus::Infeasible { .. }));
        let p = self.params.clone();
        let t = ctrl.output().time;
        let model = ctrl.model.clone();
        let mut finished = Vec::new();
        let mut releases = Vec::new();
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
            let task = b.task.as_ref().and_then(|n| ctrl.tasks().iter().find(|x| &x.name == n));
            match (&b.kind, b.phase) {
                (OptionKind::Reach { target, approach, .. }, OptionPhase::Approach) => {
                    if let Some(task) = task {
                        let e = task.error(&model, ctrl.data(), q);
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
                    if !ctrl.has_contact(contact) {
                        finished.push((b.id, OptionEvent::Converged));
                    }
                }
                (OptionKind::Recover { com: target, release, .. }, phase) => {
                    let data = ctrl.data();
                    // c_dot = J_com v, column by column (no temporary vector).
                    let com_velocity = data.com_jacobian.column_iter().zip(v).fold(Vector3::zeros(), |acc, (col, vj)| {
                        acc + Vector3::new(col[0], col[1], col[2]) * *vj
                    });
                    match phase {
                        OptionPhase::Approach => {
                            let capture = capture_point(&data.com, &com_velocity);
                            if (capture - Vector2::new(target.x, target.y)).norm() < RECOVER_RELEASE_RADIUS {
                                b.phase = OptionPhase::Normal;
                                releases.extend(release.iter().filter(|c| ctrl.has_contact(c)).cloned());
                            }
                        }
                        OptionPhase::Normal => {
                            let free = release.iter().all(|c| !ctrl.has_contact(c));
                            let at_rest = com_velocity.norm() < p.velocity_tolerance;
                            if free && (data.com - target).norm() < p.position_tolerance && at_rest {
                                finished.push((b.id, OptionEvent::Converged));
                            }
                        }
                        _ => {}
                    }
                }
                (_, _) => {
                    if let Some(task) = task {
                        let e = task.error(&model, ctrl.data(), q);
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
        self.follow_paths(ctrl, t);
        for (id, ev) in finished {
            self.finish(ctrl, id, ev);
        }
        for contact in releases {
            // The contact exists (checked above): the release cannot fail.
            let _ = self.start(ctrl, OptionKind::Release { contact }, 20, 1.0);
        }
    }

    /// Moves the targets of the running options' tasks that follow a path (a reach's
    /// move along the normal, a timed lowering, a recover's CoM) to the path's point at time `t`, with
    /// its velocity and acceleration as the reference of (48).
    fn follow_paths(&self, ctrl: &mut Controller, t: f64) {
        for b in &self.behaviours {
            let (Some(path), Some(name)) = (b.path, &b.task) else { continue };
            if matches!(b.phase, OptionPhase::Done(_)) {
                continue;
            }
            let (pos, vel, acc) = min_jerk(path, t);
            let com = matches!(b.kind, OptionKind::Recover { .. });
            let (vel6, acc6) = ([vel.x, vel.y, vel.z, 0.0, 0.0, 0.0], [acc.x, acc.y, acc.z, 0.0, 0.0, 0.0]);
            let reference = TaskReference {
                target: Some(pos.as_slice()),
                velocity: Some(if com { &vel6[..3] } else { &vel6[..] }),
                acceleration: Some(if com { &acc6[..3] } else { &acc6[..] }),
                ..TaskReference::default()
            };
            // A path's values are finite and sized for its pose task: this cannot fail.
            let _ = ctrl.set_task_reference(name, &reference);
        }
    }
}

/// The horizontal capture point `c + c_dot / omega` of the linear inverted pendulum,
/// `omega = sqrt(g / c_z)` (Pratt et al. 2006, see `docs/references.md`).
pub fn capture_point(com: &Vector3<f64>, com_velocity: &Vector3<f64>) -> Vector2<f64> {
    let omega = (GRAVITY / com.z.max(1e-3)).sqrt();
    Vector2::new(com.x + com_velocity.x / omega, com.y + com_velocity.y / omega)
}

/// `target` moved back by `d` along its z axis (the pad's outward normal).
fn approach_pose(target: &Se3, d: f64) -> Se3 {
    Se3::new(target.rot, target.trans - target.rot.column(2) * d)
}
