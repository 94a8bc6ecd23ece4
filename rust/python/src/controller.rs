//! `contactgym.Controller`: the whole-body controller (stack of tasks and
//! contacts -> hierarchical QP inverse dynamics) with its option runner. The
//! same class serves a standalone controller and the one inside an `Episode`
//! (`Episode.controller`): both are a handle on a Rust `Supervisor`.

use contactgym_control::{ControlOutput, ControlStatus, Controller, ControllerParams, OptionEvent, OptionPhase, Supervisor, TaskReference};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::convert::{dvec_to_py, vec_to_py, vector};
use crate::episode::PyEpisode;
use crate::errors::control as err;
use crate::model::PyModel;
use crate::specs;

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

/// Where the controller lives: owned, or inside an episode.
enum Handle {
    Owned(Box<Supervisor>),
    Episode(Py<PyEpisode>),
}

/// The whole-body controller on a floating-base model, and its options.
///
/// ``Controller(model, dt=None, damping_gain=None, lambda_s=None, torque_limits=None,
/// joint_limits=None)`` (``None``: the Rust defaults, ``dt`` 1 ms). The stack is edited
/// with the typed specs of :mod:`contactgym.specs`: ``add_task(PoseTask(...))``
/// (``ComTask``, ``PostureTask``, ``GazeTask``; a smaller ``priority`` is a higher
/// level, equal priorities share a level with ``weight``), ``add_contact(Contact(...))``,
/// ``start_option(Reach(...))`` (``Release``, ``MoveCom``, ``Posture``, ``LookAt``,
/// ``LowerPelvis``). ``compute(q, v)`` runs one tick (the controller, then the options)
/// and returns a :class:`ControlResult`. ``Episode.controller`` is the same class on
/// the episode's controller, which ``Episode.step`` ticks.
#[pyclass(name = "Controller", module = "contactgym._core")]
pub struct PyController {
    handle: Handle,
}

impl PyController {
    pub(crate) fn of_episode(episode: Py<PyEpisode>) -> Self {
        PyController { handle: Handle::Episode(episode) }
    }

    fn with<R>(&self, py: Python<'_>, f: impl FnOnce(&Supervisor) -> PyResult<R>) -> PyResult<R> {
        match &self.handle {
            Handle::Owned(s) => f(s),
            Handle::Episode(e) => f(e.bind(py).try_borrow()?.ep.supervisor()),
        }
    }

    fn with_mut<R>(&mut self, py: Python<'_>, f: impl FnOnce(&mut Supervisor) -> PyResult<R>) -> PyResult<R> {
        match &mut self.handle {
            Handle::Owned(s) => f(s),
            Handle::Episode(e) => f(e.bind(py).try_borrow_mut()?.ep.supervisor_mut()),
        }
    }
}

#[pymethods]
impl PyController {
    #[new]
    #[pyo3(signature = (model, dt = None, damping_gain = None, lambda_s = None, torque_limits = None, joint_limits = None))]
    fn new(model: &PyModel, dt: Option<f64>, damping_gain: Option<f64>, lambda_s: Option<f64>, torque_limits: Option<bool>, joint_limits: Option<bool>) -> PyResult<Self> {
        let d = ControllerParams::default();
        let params = ControllerParams {
            dt: dt.unwrap_or(d.dt),
            damping_gain: damping_gain.unwrap_or(d.damping_gain),
            lambda_s: lambda_s.unwrap_or(d.lambda_s),
            torque_limits: torque_limits.unwrap_or(d.torque_limits),
            joint_limits: joint_limits.unwrap_or(d.joint_limits),
            ..d
        };
        let ctrl = Controller::new(model.model.clone(), params).map_err(err)?;
        Ok(PyController { handle: Handle::Owned(Box::new(Supervisor::new(ctrl))) })
    }

    /// Adaptive gain (49) ``(l0, linf, beta)`` of the reach options started from
    /// now on (default ``(450, 15, 100)``, the paper's); an episode's reset restores it.
    #[getter]
    fn reach_gain(&self, py: Python<'_>) -> PyResult<(f64, f64, f64)> {
        self.with(py, |s| Ok(s.options.params.reach_gain))
    }

    #[setter]
    fn set_reach_gain(&mut self, py: Python<'_>, gain: (f64, f64, f64)) -> PyResult<()> {
        self.with_mut(py, |s| s.options.set_reach_gain(gain).map_err(err))
    }

    /// Adds a task: a ``PoseTask``, ``ComTask``, ``PostureTask`` or ``GazeTask``.
    fn add_task(&mut self, py: Python<'_>, spec: &Bound<'_, PyAny>) -> PyResult<()> {
        self.with_mut(py, |s| {
            let task = specs::task(&s.controller.model, spec)?;
            s.controller.add_task(task).map_err(err)
        })
    }

    /// Moves a task's reference: ``target`` (position / CoM / joints), ``rotation``
    /// (pose, 3x3 or roll-pitch-yaw), ``velocity`` and ``acceleration`` feed-forward
    /// (pose: 6, com: 3), ``point`` (gaze). A part the task does not have is a ``ValueError``.
    #[pyo3(signature = (name, target = None, rotation = None, velocity = None, acceleration = None, point = None))]
    fn set_task_reference(
        &mut self,
        py: Python<'_>,
        name: &str,
        target: Option<&Bound<'_, PyAny>>,
        rotation: Option<&Bound<'_, PyAny>>,
        velocity: Option<&Bound<'_, PyAny>>,
        acceleration: Option<&Bound<'_, PyAny>>,
        point: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let vec = |o: Option<&Bound<'_, PyAny>>, n: &str| o.map(|o| vector(o, n)).transpose();
        let (target, velocity, acceleration, point) = (vec(target, "target")?, vec(velocity, "velocity")?, vec(acceleration, "acceleration")?, vec(point, "point")?);
        let rotation = rotation.map(|r| specs::rotation(Some(r), "rotation")).transpose()?;
        let reference = TaskReference {
            target: target.as_deref(),
            rotation: rotation.as_ref(),
            velocity: velocity.as_deref(),
            acceleration: acceleration.as_deref(),
            point: point.as_deref(),
        };
        self.with_mut(py, |s| s.controller.set_task_reference(name, &reference).map_err(err))
    }

    fn remove_task(&mut self, py: Python<'_>, name: &str) -> PyResult<()> {
        self.with_mut(py, |s| s.controller.remove_task(name).map(|_| ()).map_err(err))
    }

    #[getter]
    fn task_names(&self, py: Python<'_>) -> PyResult<Vec<String>> {
        self.with(py, |s| Ok(s.controller.tasks().iter().map(|t| t.name.clone()).collect()))
    }

    #[getter]
    fn contact_names(&self, py: Python<'_>) -> PyResult<Vec<String>> {
        self.with(py, |s| Ok(s.controller.contacts().iter().map(|c| c.spec.name.clone()).collect()))
    }

    /// Adds a contact (a ``Contact`` spec): planar rectangle (``size``), polygon
    /// (``vertices``) or point; ``established`` carries full force at once.
    fn add_contact(&mut self, py: Python<'_>, spec: &Bound<'_, PyAny>) -> PyResult<()> {
        self.with_mut(py, |s| {
            let (contact, established) = specs::contact(&s.controller.model, spec)?;
            if established { s.controller.add_established_contact(contact) } else { s.controller.add_contact(contact) }.map_err(err)
        })
    }

    /// Releases a contact: its force ramps out, then it is removed.
    fn remove_contact(&mut self, py: Python<'_>, name: &str) -> PyResult<()> {
        self.with_mut(py, |s| s.controller.remove_contact(name).map_err(err))
    }

    /// Starts an option (``Reach``, ``Release``, ``MoveCom``, ``Posture``, ``LookAt``,
    /// ``LowerPelvis``); returns its id. In an episode a ``Reach`` ends with ``"touch"``
    /// when the simulator detects the touch of the reaching link on a scene surface.
    fn start_option(&mut self, py: Python<'_>, spec: &Bound<'_, PyAny>) -> PyResult<usize> {
        self.with_mut(py, |s| {
            let (kind, priority, timeout) = specs::option(&s.controller.model, spec)?;
            s.start_option(kind, priority, timeout).map_err(err)
        })
    }

    /// ``"approach"``, ``"normal"``, ``"holding"`` or the terminal event name.
    fn option_status(&self, py: Python<'_>, id: usize) -> PyResult<String> {
        self.with(py, |s| {
            let b = s.option(id).ok_or_else(|| PyValueError::new_err(format!("unknown option id {id}")))?;
            Ok(match b.phase {
                OptionPhase::Approach => "approach".into(),
                OptionPhase::Normal => "normal".into(),
                OptionPhase::Holding => "holding".into(),
                OptionPhase::Done(e) => event_name(e).into(),
            })
        })
    }

    /// Stops an option and removes its task (a contact it made stays).
    fn cancel_option(&mut self, py: Python<'_>, id: usize) -> PyResult<()> {
        self.with_mut(py, |s| {
            s.cancel_option(id);
            Ok(())
        })
    }

    /// Signals a touch of ``frame``'s body (what a simulator does).
    fn signal_touch(&mut self, py: Python<'_>, frame: &str) -> PyResult<()> {
        self.with_mut(py, |s| s.signal_touch(frame).map_err(err))
    }

    /// Finished options since the last call: ``[(id, event), ...]``.
    fn drain_events(&mut self, py: Python<'_>) -> PyResult<Vec<(usize, &'static str)>> {
        self.with_mut(py, |s| Ok(s.drain_option_events().into_iter().map(|(id, e)| (id, event_name(e))).collect()))
    }

    /// One control tick at ``(q, v)`` (the controller, then the options). On an
    /// episode's controller this is a tick outside the simulation.
    fn compute(&mut self, py: Python<'_>, q: &Bound<'_, PyAny>, v: &Bound<'_, PyAny>) -> PyResult<PyControlResult> {
        let (q, v) = (vector(q, "q")?, vector(v, "v")?);
        self.with_mut(py, |s| Ok(PyControlResult { out: s.tick(&q, &v).map_err(err)?.clone() }))
    }

    /// The output of the last tick.
    #[getter]
    fn output(&self, py: Python<'_>) -> PyResult<PyControlResult> {
        self.with(py, |s| Ok(PyControlResult { out: s.controller.output().clone() }))
    }

    /// The hierarchy the last tick solved, in the form :func:`contactgym.hqp.solve`
    /// takes: a list of levels ``(A, lb, ub)``, highest priority first (names in
    /// ``output.level_names``), in the variables ``(qdd, lambda)``. With the
    /// ``"gauss"`` formulation of an episode this is the tangent stack's hierarchy,
    /// written only when ``compare_tangent`` solves it. Copies: editing them changes
    /// nothing in the controller.
    fn hierarchy<'py>(&self, py: Python<'py>) -> PyResult<Vec<(Bound<'py, PyArray2<f64>>, Vec1<'py>, Vec1<'py>)>> {
        self.with(py, |s| {
            let h = s.controller.hierarchy();
            Ok(h
                .levels
                .iter()
                .map(|l| {
                    let a = Array2::from_shape_fn((l.rows(), h.n), |(i, j)| l.a[(i, j)]).into_pyarray(py);
                    (a, PyArray1::from_slice(py, l.lb.as_slice()), PyArray1::from_slice(py, l.ub.as_slice()))
                })
                .collect())
        })
    }

    #[getter]
    fn time(&self, py: Python<'_>) -> PyResult<f64> {
        self.with(py, |s| Ok(s.controller.time()))
    }

    #[getter]
    fn dt(&self, py: Python<'_>) -> PyResult<f64> {
        self.with(py, |s| Ok(s.controller.params.dt))
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyController>()?;
    m.add_class::<PyControlResult>()
}
