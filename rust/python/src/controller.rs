//! `contactgym.Controller`: the whole-body controller (stack of tasks and
//! contacts -> hierarchical QP inverse dynamics) and its options.

use contactgym_control::{
    ContactSpec, ControlOutput, ControlStatus, Controller, ControllerParams, Gain, OptionEvent, OptionKind, OptionPhase, Task,
    TaskKind,
};
use contactgym_dynamics::spatial::{rpy_to_rot, Se3};
use contactgym_dynamics::Model;
use nalgebra::{DVector, Matrix3, Vector2, Vector3, Vector6};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::convert::{dvec_to_py, matrix3, vec_to_py, vector, vector3};
use crate::errors::control as err;
use crate::model::PyModel;

type Vec1<'py> = Bound<'py, PyArray1<f64>>;

pub(crate) fn event_name(e: OptionEvent) -> &'static str {
    match e {
        OptionEvent::Touch => "touch",
        OptionEvent::Converged => "converged",
        OptionEvent::TimedOut => "timed_out",
        OptionEvent::Infeasible => "infeasible",
    }
}

/// One tick's result: torques, accelerations, contact forces, slacks, status, indicators.
#[pyclass(name = "ControlResult", module = "contactgym._core", frozen)]
pub struct PyControlResult {
    pub(crate) out: ControlOutput,
}

#[pymethods]
impl PyControlResult {
    /// Joint torques (one per actuated joint, in ``model.joint_names`` order).
    #[getter]
    fn tau<'py>(&self, py: Python<'py>) -> Vec1<'py> {
        dvec_to_py(py, &self.out.tau)
    }
    /// Generalized accelerations (nv).
    #[getter]
    fn ddq<'py>(&self, py: Python<'py>) -> Vec1<'py> {
        dvec_to_py(py, &self.out.ddq)
    }
    #[getter]
    fn contact_names(&self) -> Vec<String> {
        self.out.contact_names.clone()
    }
    /// Contact wrenches applied by the environment, world axes at each contact origin (n x 6).
    #[getter]
    fn contact_wrenches<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let m = nalgebra::DMatrix::from_fn(self.out.contact_wrenches.len(), 6, |i, j| self.out.contact_wrenches[i][j]);
        crate::convert::mat_to_py(py, &m)
    }
    /// Per contact, the normal force at each vertex.
    #[getter]
    fn normal_forces<'py>(&self, py: Python<'py>) -> Vec<Vec1<'py>> {
        self.out.normal_forces.iter().map(|f| vec_to_py(py, f)).collect()
    }
    /// Per contact, the world positions of its vertices (k x 3).
    #[getter]
    fn vertex_positions<'py>(&self, py: Python<'py>) -> Vec<Bound<'py, PyArray2<f64>>> {
        self.out
            .vertex_positions
            .iter()
            .map(|ps| crate::convert::mat_to_py(py, &nalgebra::DMatrix::from_fn(ps.len(), 3, |i, j| ps[i][j])))
            .collect()
    }
    #[getter]
    fn level_names(&self) -> Vec<String> {
        self.out.level_names.clone()
    }
    /// Slack norm of each level.
    #[getter]
    fn slacks<'py>(&self, py: Python<'py>) -> Vec1<'py> {
        vec_to_py(py, &self.out.slacks)
    }
    /// ``"ok"``, ``"infeasible"``, ``"solver_failed"`` or ``"max_iterations"``.
    #[getter]
    fn status(&self) -> &'static str {
        match &self.out.status {
            Some(ControlStatus::Ok) | None => "ok",
            Some(ControlStatus::Infeasible { .. }) => "infeasible",
            Some(ControlStatus::SolverFailed { .. }) => "solver_failed",
            Some(ControlStatus::MaxIterations) => "max_iterations",
        }
    }
    /// The level that failed, if any.
    #[getter]
    fn failing_level(&self) -> Option<String> {
        match &self.out.status {
            Some(ControlStatus::Infeasible { level }) | Some(ControlStatus::SolverFailed { level }) => Some(level.clone()),
            _ => None,
        }
    }
    #[getter]
    fn iterations(&self) -> usize {
        self.out.iterations
    }
    /// Wall time of the tick, µs.
    #[getter]
    fn tick_time_us(&self) -> f64 {
        self.out.tick_time_us
    }
    /// ZMP of coplanar contacts (world), or None.
    #[getter]
    fn zmp<'py>(&self, py: Python<'py>) -> Option<Vec1<'py>> {
        self.out.zmp.map(|z| vec_to_py(py, z.as_slice()))
    }
    /// Robustness criterion VI-C.
    #[getter]
    fn robustness(&self) -> f64 {
        self.out.robustness
    }
    /// Base wrench ``psi* = A_u qdd + b_u`` (base axes).
    #[getter]
    fn base_wrench<'py>(&self, py: Python<'py>) -> Vec1<'py> {
        vec_to_py(py, self.out.base_wrench.as_slice())
    }
    #[getter]
    fn time(&self) -> f64 {
        self.out.time
    }
    fn __repr__(&self) -> String {
        format!("ControlResult(status={:?}, contacts={:?}, tick={:.1} us)", self.status(), self.out.contact_names, self.out.tick_time_us)
    }
}

/// The whole-body controller on a floating-base model.
///
/// Tasks: ``add_task(name, kind, ...)`` with ``kind`` in ``"pose"``, ``"com"``,
/// ``"posture"``, ``"gaze"``; a smaller ``priority`` is a higher level, equal
/// priorities share a level with ``weight``. Contacts: ``add_contact``
/// (planar rectangle, polygon or point, friction cone). ``compute(q, v)``
/// runs one tick and returns a :class:`ControlResult`.
#[pyclass(name = "Controller", module = "contactgym._core", unsendable)]
pub struct PyController {
    ctrl: Controller,
}

fn gain(kp: f64, kd: Option<f64>, adaptive: Option<(f64, f64, f64)>) -> Gain {
    match adaptive {
        Some((l0, linf, beta)) => Gain::Adaptive { l0, linf, beta },
        None => Gain::Constant { kp, kd },
    }
}

fn mask_from(obj: Option<&Bound<'_, PyAny>>, n: usize, name: &str) -> PyResult<Vec<bool>> {
    match obj {
        None => Ok(vec![true; n]),
        Some(o) => {
            let m: Vec<bool> = o.extract().map_err(|_| PyValueError::new_err(format!("{name} must be a sequence of {n} booleans")))?;
            if m.len() != n {
                return Err(PyValueError::new_err(format!("{name} has {} entries, expected {n}", m.len())));
            }
            Ok(m)
        }
    }
}

/// Index of the model frame `name` (a `ValueError` naming it if unknown).
pub(crate) fn frame_id(model: &Model, name: &str) -> PyResult<usize> {
    model.frame_id(name).map_err(crate::errors::dynamics)
}

/// A rotation argument: a 3x3 matrix or roll-pitch-yaw; identity when absent.
pub(crate) fn rotation_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Matrix3<f64>> {
    match obj {
        None => Ok(Matrix3::identity()),
        Some(o) => {
            if let Ok(rpy) = vector(o, "rotation") {
                if rpy.len() == 3 {
                    return Ok(rpy_to_rot(rpy[0], rpy[1], rpy[2]));
                }
            }
            matrix3(o, "rotation")
        }
    }
}

#[pymethods]
impl PyController {
    #[new]
    #[pyo3(signature = (model, dt = 1e-3, damping_gain = 10.0, lambda_s = 0.1, torque_limits = true, joint_limits = true))]
    fn new(model: &PyModel, dt: f64, damping_gain: f64, lambda_s: f64, torque_limits: bool, joint_limits: bool) -> PyResult<Self> {
        let params = ControllerParams { dt, damping_gain, lambda_s, torque_limits, joint_limits, ..ControllerParams::default() };
        Ok(PyController { ctrl: Controller::new(model.model.clone(), params).map_err(err)? })
    }

    /// Adaptive gain (49) ``(l0, linf, beta)`` of the reach options started from
    /// now on (default ``(450, 15, 100)``, the paper's).
    #[getter]
    fn reach_gain(&self) -> (f64, f64, f64) {
        self.ctrl.option_params.reach_gain
    }

    #[setter]
    fn set_reach_gain(&mut self, gain: (f64, f64, f64)) -> PyResult<()> {
        set_reach_gain(&mut self.ctrl, gain)
    }

    /// Adds a task. ``kind="pose"``: ``frame``, ``target`` (position), ``rotation``
    /// (3x3 or roll-pitch-yaw), ``mask`` (6 booleans, world ``x y z rx ry rz``);
    /// ``"com"``: ``target``, ``mask`` (3); ``"posture"``: ``target`` (joint
    /// positions), ``mask``; ``"gaze"``: ``frame`` (camera, optical axis z),
    /// ``point`` (world), ``image_target``. Gains: ``kp``, ``kd`` (default
    /// ``2 sqrt(kp)``) or ``adaptive=(l0, linf, beta)`` (eq. (49)).
    #[pyo3(signature = (name, kind, priority = 20, weight = 1.0, kp = 100.0, kd = None, adaptive = None, frame = None,
        target = None, rotation = None, mask = None, point = None, image_target = None))]
    #[allow(clippy::too_many_arguments)]
    fn add_task(
        &mut self,
        name: &str,
        kind: &str,
        priority: i32,
        weight: f64,
        kp: f64,
        kd: Option<f64>,
        adaptive: Option<(f64, f64, f64)>,
        frame: Option<&str>,
        target: Option<&Bound<'_, PyAny>>,
        rotation: Option<&Bound<'_, PyAny>>,
        mask: Option<&Bound<'_, PyAny>>,
        point: Option<&Bound<'_, PyAny>>,
        image_target: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        add_task(&mut self.ctrl, name, kind, priority, weight, kp, kd, adaptive, frame, target, rotation, mask, point, image_target)
    }

    /// Moves a task's reference: ``target`` (position / CoM / joints), ``rotation``,
    /// ``velocity`` and ``acceleration`` feed-forward (pose: 6, com: 3), ``point`` (gaze).
    #[pyo3(signature = (name, target = None, rotation = None, velocity = None, acceleration = None, point = None))]
    fn set_task_reference(
        &mut self,
        name: &str,
        target: Option<&Bound<'_, PyAny>>,
        rotation: Option<&Bound<'_, PyAny>>,
        velocity: Option<&Bound<'_, PyAny>>,
        acceleration: Option<&Bound<'_, PyAny>>,
        point: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        set_task_reference(&mut self.ctrl, name, target, rotation, velocity, acceleration, point)
    }

    fn remove_task(&mut self, name: &str) -> PyResult<()> {
        self.ctrl.remove_task(name).map(|_| ()).map_err(err)
    }

    #[getter]
    fn task_names(&self) -> Vec<String> {
        self.ctrl.tasks().iter().map(|t| t.name.clone()).collect()
    }

    #[getter]
    fn contact_names(&self) -> Vec<String> {
        self.ctrl.contacts().iter().map(|c| c.spec.name.clone()).collect()
    }

    /// Adds a contact on ``frame``: ``size=(lx, ly)`` makes a planar rectangle,
    /// ``vertices`` a polygon (contact-frame xy), neither a point contact. The
    /// contact frame is ``frame`` moved by ``offset`` / ``offset_rotation``; its
    /// z axis must point from the environment into the robot (the reaction).
    /// ``established=True`` carries full force at once (initial stance).
    #[pyo3(signature = (name, frame, size = None, vertices = None, offset = None, offset_rotation = None, mu = 0.8,
        generators = 4, kd = 20.0, ramp_time = 0.05, max_normal_force = 2000.0, established = false))]
    #[allow(clippy::too_many_arguments)]
    fn add_contact(
        &mut self,
        name: &str,
        frame: &str,
        size: Option<(f64, f64)>,
        vertices: Option<Vec<Vec<f64>>>,
        offset: Option<&Bound<'_, PyAny>>,
        offset_rotation: Option<&Bound<'_, PyAny>>,
        mu: f64,
        generators: usize,
        kd: f64,
        ramp_time: f64,
        max_normal_force: f64,
        established: bool,
    ) -> PyResult<()> {
        add_contact(&mut self.ctrl, name, frame, size, vertices, offset, offset_rotation, mu, generators, kd, ramp_time, max_normal_force, established)
    }

    /// Releases a contact: its force ramps out, then it is removed.
    fn remove_contact(&mut self, name: &str) -> PyResult<()> {
        self.ctrl.remove_contact(name).map_err(err)
    }

    /// Starts an option; returns its id. ``kind``: ``"reach"`` (``frame``,
    /// ``target``, ``rotation``, ``approach``, ``contact`` name, ``size``, ``mu``),
    /// ``"release"`` (``contact``), ``"move_com"`` (``target``), ``"posture"``
    /// (``target``), ``"look_at"`` (``frame``, ``point``), ``"lower_pelvis"``
    /// (``frame``, ``height``, ``duration``: 0 sets the height target at once, more
    /// lowers it along a minimum-jerk profile over that many seconds).
    #[pyo3(signature = (kind, priority = 20, timeout = 5.0, frame = None, target = None, rotation = None, approach = 0.1,
        contact = None, size = (0.05, 0.05), mu = 0.8, point = None, height = None, duration = 0.0))]
    #[allow(clippy::too_many_arguments)]
    fn start_option(
        &mut self,
        kind: &str,
        priority: i32,
        timeout: f64,
        frame: Option<String>,
        target: Option<&Bound<'_, PyAny>>,
        rotation: Option<&Bound<'_, PyAny>>,
        approach: f64,
        contact: Option<String>,
        size: (f64, f64),
        mu: f64,
        point: Option<&Bound<'_, PyAny>>,
        height: Option<f64>,
        duration: f64,
    ) -> PyResult<usize> {
        start_option(&mut self.ctrl, kind, priority, timeout, frame, target, rotation, approach, contact, size, mu, point, height, duration)
    }

    /// ``"approach"``, ``"normal"``, ``"holding"`` or the terminal event name.
    fn option_status(&self, id: usize) -> PyResult<String> {
        option_status(&self.ctrl, id)
    }

    /// Signals a touch of ``frame``'s body (from a simulator).
    fn signal_touch(&mut self, frame: &str) -> PyResult<()> {
        self.ctrl.signal_touch(frame).map_err(err)
    }

    /// Finished options since the last call: ``[(id, event), ...]``.
    fn drain_events(&mut self) -> Vec<(usize, &'static str)> {
        self.ctrl.drain_option_events().into_iter().map(|(id, e)| (id, event_name(e))).collect()
    }

    /// One control tick at ``(q, v)``.
    fn compute(&mut self, q: &Bound<'_, PyAny>, v: &Bound<'_, PyAny>) -> PyResult<PyControlResult> {
        let (q, v) = (vector(q, "q")?, vector(v, "v")?);
        let out = self.ctrl.compute(&q, &v).map_err(err)?;
        Ok(PyControlResult { out: out.clone() })
    }

    #[getter]
    fn time(&self) -> f64 {
        self.ctrl.time()
    }

    #[getter]
    fn dt(&self) -> f64 {
        self.ctrl.params.dt
    }
}

// The controller API shared by `Controller` and `Episode` (see `crate::episode`).

#[allow(clippy::too_many_arguments)]
pub(crate) fn add_task(
    ctrl: &mut Controller,
    name: &str,
    kind: &str,
    priority: i32,
    weight: f64,
    kp: f64,
    kd: Option<f64>,
    adaptive: Option<(f64, f64, f64)>,
    frame: Option<&str>,
    target: Option<&Bound<'_, PyAny>>,
    rotation: Option<&Bound<'_, PyAny>>,
    mask: Option<&Bound<'_, PyAny>>,
    point: Option<&Bound<'_, PyAny>>,
    image_target: Option<&Bound<'_, PyAny>>,
) -> PyResult<()> {
    let need_frame = || frame.ok_or_else(|| PyValueError::new_err(format!("task '{name}': kind '{kind}' needs frame=")));
    let task_kind = match kind {
        "pose" => {
            let t = match target {
                Some(t) => vector3(t, "target")?,
                None => return Err(PyValueError::new_err(format!("task '{name}': pose needs target="))),
            };
            let m = mask_from(mask, 6, "mask")?;
            TaskKind::Pose {
                frame: frame_id(&ctrl.model, need_frame()?)?,
                mask: [m[0], m[1], m[2], m[3], m[4], m[5]],
                target: Se3::new(rotation_arg(rotation)?, t),
                velocity: Vector6::zeros(),
                acceleration: Vector6::zeros(),
            }
        }
        "com" => {
            let t = match target {
                Some(t) => vector3(t, "target")?,
                None => return Err(PyValueError::new_err(format!("task '{name}': com needs target="))),
            };
            let m = mask_from(mask, 3, "mask")?;
            TaskKind::Com { mask: [m[0], m[1], m[2]], target: t, velocity: Vector3::zeros(), acceleration: Vector3::zeros() }
        }
        "posture" => {
            let nj = ctrl.model.njoints();
            let t = match target {
                Some(t) => vector(t, "target")?,
                None => return Err(PyValueError::new_err(format!("task '{name}': posture needs target="))),
            };
            TaskKind::Posture { target: DVector::from_vec(t), mask: mask_from(mask, nj, "mask")? }
        }
        "gaze" => {
            let p = match point {
                Some(p) => vector3(p, "point")?,
                None => return Err(PyValueError::new_err(format!("task '{name}': gaze needs point="))),
            };
            let s = match image_target {
                Some(s) => {
                    let s = vector(s, "image_target")?;
                    if s.len() != 2 {
                        return Err(PyValueError::new_err("image_target must have 2 entries"));
                    }
                    Vector2::new(s[0], s[1])
                }
                None => Vector2::zeros(),
            };
            TaskKind::Gaze { frame: frame_id(&ctrl.model, need_frame()?)?, point: p, image_target: s }
        }
        other => return Err(PyValueError::new_err(format!("task kind '{other}' is not one of pose, com, posture, gaze"))),
    };
    let task = Task { name: name.to_string(), priority, weight, gain: gain(kp, kd, adaptive), kind: task_kind };
    ctrl.add_task(task).map_err(err)
}

#[allow(clippy::too_many_arguments)]
pub(crate) fn set_task_reference(
    ctrl: &mut Controller,
    name: &str,
    target: Option<&Bound<'_, PyAny>>,
    rotation: Option<&Bound<'_, PyAny>>,
    velocity: Option<&Bound<'_, PyAny>>,
    acceleration: Option<&Bound<'_, PyAny>>,
    point: Option<&Bound<'_, PyAny>>,
) -> PyResult<()> {
    let mut task = ctrl.task(name).map_err(err)?.clone();
    let v6 = |o: &Bound<'_, PyAny>, n: &str| -> PyResult<Vector6<f64>> {
        let v = vector(o, n)?;
        if v.len() != 6 {
            return Err(PyValueError::new_err(format!("{n} must have 6 entries")));
        }
        Ok(Vector6::from_column_slice(&v))
    };
    match &mut task.kind {
        TaskKind::Pose { target: t, velocity: vel, acceleration: acc, .. } => {
            if let Some(o) = target {
                t.trans = vector3(o, "target")?;
            }
            if rotation.is_some() {
                t.rot = rotation_arg(rotation)?;
            }
            if let Some(o) = velocity {
                *vel = v6(o, "velocity")?;
            }
            if let Some(o) = acceleration {
                *acc = v6(o, "acceleration")?;
            }
        }
        TaskKind::Com { target: t, velocity: vel, acceleration: acc, .. } => {
            if let Some(o) = target {
                *t = vector3(o, "target")?;
            }
            if let Some(o) = velocity {
                *vel = vector3(o, "velocity")?;
            }
            if let Some(o) = acceleration {
                *acc = vector3(o, "acceleration")?;
            }
        }
        TaskKind::Posture { target: t, .. } => {
            if let Some(o) = target {
                *t = DVector::from_vec(vector(o, "target")?);
            }
        }
        TaskKind::Gaze { point: p, .. } => {
            if let Some(o) = point {
                *p = vector3(o, "point")?;
            }
        }
    }
    ctrl.update_task(task).map_err(err)
}

#[allow(clippy::too_many_arguments)]
pub(crate) fn add_contact(
    ctrl: &mut Controller,
    name: &str,
    frame: &str,
    size: Option<(f64, f64)>,
    vertices: Option<Vec<Vec<f64>>>,
    offset: Option<&Bound<'_, PyAny>>,
    offset_rotation: Option<&Bound<'_, PyAny>>,
    mu: f64,
    generators: usize,
    kd: f64,
    ramp_time: f64,
    max_normal_force: f64,
    established: bool,
) -> PyResult<()> {
    let fid = frame_id(&ctrl.model, frame)?;
    let t = match offset {
        Some(o) => vector3(o, "offset")?,
        None => Vector3::zeros(),
    };
    let pl = Se3::new(rotation_arg(offset_rotation)?, t);
    let mut spec = match (size, vertices) {
        (Some((lx, ly)), None) => ContactSpec::rectangle(name, fid, pl, lx, ly, mu),
        (None, Some(vs)) => {
            let mut s = ContactSpec::point(name, fid, pl, mu);
            s.vertices = vs
                .iter()
                .map(|v| match v.len() {
                    2 => Ok(Vector3::new(v[0], v[1], 0.0)),
                    3 => Ok(Vector3::new(v[0], v[1], v[2])),
                    n => Err(PyValueError::new_err(format!("a vertex has {n} coordinates, expected 2 or 3"))),
                })
                .collect::<PyResult<_>>()?;
            s
        }
        (None, None) => ContactSpec::point(name, fid, pl, mu),
        (Some(_), Some(_)) => return Err(PyValueError::new_err("give size= or vertices=, not both")),
    };
    spec.generators = generators;
    spec.kd = kd;
    spec.ramp_time = ramp_time;
    spec.max_normal_force = max_normal_force;
    if established { ctrl.add_established_contact(spec) } else { ctrl.add_contact(spec) }.map_err(err)
}

/// Sets the adaptive gain (49) `(l0, linf, beta)` of the reach options started
/// from now on; `ValueError` unless finite with `l0 >= linf > 0` and `beta >= 0`.
pub(crate) fn set_reach_gain(ctrl: &mut Controller, gain: (f64, f64, f64)) -> PyResult<()> {
    let (l0, linf, beta) = gain;
    if !(l0.is_finite() && linf.is_finite() && beta.is_finite() && linf > 0.0 && l0 >= linf && beta >= 0.0) {
        return Err(PyValueError::new_err(format!("reach_gain = {gain:?}: need finite l0 >= linf > 0 and beta >= 0")));
    }
    ctrl.option_params.reach_gain = gain;
    Ok(())
}

#[allow(clippy::too_many_arguments)]
pub(crate) fn start_option(
    ctrl: &mut Controller,
    kind: &str,
    priority: i32,
    timeout: f64,
    frame: Option<String>,
    target: Option<&Bound<'_, PyAny>>,
    rotation: Option<&Bound<'_, PyAny>>,
    approach: f64,
    contact: Option<String>,
    size: (f64, f64),
    mu: f64,
    point: Option<&Bound<'_, PyAny>>,
    height: Option<f64>,
    duration: f64,
) -> PyResult<usize> {
    let need = |what: &str| PyValueError::new_err(format!("option '{kind}' needs {what}="));
    let option = match kind {
        "reach" => {
            let f = frame.ok_or_else(|| need("frame"))?;
            let fid = frame_id(&ctrl.model, &f)?;
            let t = vector3(target.ok_or_else(|| need("target"))?, "target")?;
            let name = contact.unwrap_or_else(|| f.clone());
            let spec = ContactSpec::rectangle(&name, fid, Se3::identity(), size.0, size.1, mu);
            OptionKind::Reach { frame: f, target: Se3::new(rotation_arg(rotation)?, t), approach, contact: spec }
        }
        "release" => OptionKind::Release { contact: contact.ok_or_else(|| need("contact"))? },
        "move_com" => OptionKind::MoveCom { target: vector3(target.ok_or_else(|| need("target"))?, "target")? },
        "posture" => OptionKind::Posture { target: DVector::from_vec(vector(target.ok_or_else(|| need("target"))?, "target")?) },
        "look_at" => OptionKind::LookAt {
            frame: frame.ok_or_else(|| need("frame"))?,
            point: vector3(point.ok_or_else(|| need("point"))?, "point")?,
        },
        "lower_pelvis" => {
            OptionKind::LowerPelvis { frame: frame.ok_or_else(|| need("frame"))?, height: height.ok_or_else(|| need("height"))?, duration }
        }
        other => {
            return Err(PyValueError::new_err(format!(
                "option kind '{other}' is not one of reach, release, move_com, posture, look_at, lower_pelvis"
            )))
        }
    };
    ctrl.start_option(option, priority, timeout).map_err(err)
}

pub(crate) fn option_status(ctrl: &Controller, id: usize) -> PyResult<String> {
    let b = ctrl.option(id).ok_or_else(|| PyValueError::new_err(format!("unknown option id {id}")))?;
    Ok(match b.phase {
        OptionPhase::Approach => "approach".into(),
        OptionPhase::Normal => "normal".into(),
        OptionPhase::Holding => "holding".into(),
        OptionPhase::Done(e) => event_name(e).into(),
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyController>()?;
    m.add_class::<PyControlResult>()
}
