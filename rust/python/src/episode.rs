//! `contactgym.Episode`: the closed loop (rapier world + controller and options)
//! stepped N control ticks at a time in Rust, the GIL released. Its controller is
//! `Episode.controller`, a `contactgym.Controller` on the episode's supervisor.

use contactgym_control::ControllerParams;
use contactgym_sim::episode::EpisodeRecords;
use contactgym_sim::{Consistency, Engine, Episode, EpisodeParams, Formulation, ResetOptions, Scene, SimError, SimParams, SurfaceShape};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::controller::{event_name, PyControlResult, PyController};
use crate::convert::{dvec_to_py, vector, vector3};
use nalgebra::Vector3;
use crate::model::PyModel;
use crate::profile::PyRobotProfile;

/// Simulator errors: bad input -> `ValueError`, numerical failure -> `RuntimeError`.
fn sim_err(e: SimError) -> PyErr {
    let inner = match &e {
        SimError::InFile { source, .. } => source.as_ref(),
        other => other,
    };
    match inner {
        SimError::Diverged { .. } | SimError::NeedsReset { .. } => PyRuntimeError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

fn rows3<'py>(py: Python<'py>, v: &[[f64; 3]]) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((v.len(), 3), |(i, j)| v[i][j]).into_pyarray(py)
}

fn consistency_dict<'py>(py: Python<'py>, c: &Consistency) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("ticks", c.ticks)?;
    d.set_item("qdd_rel", c.qdd_rel)?;
    d.set_item("qdd_rel_median", c.qdd_rel_median)?;
    d.set_item("qdd_rel_tick_mean", c.qdd_rel_tick_mean)?;
    d.set_item("qdd_err_mean", c.qdd_err_mean)?;
    d.set_item("qdd_sim_mean", c.qdd_sim_mean)?;
    d.set_item("normal_force_rel", c.normal_force_rel)?;
    d.set_item("normal_force_err_mean", c.normal_force_err_mean)?;
    d.set_item("contact_rows", c.contact_rows)?;
    d.set_item("zmp_err_mean", c.zmp_err_mean)?;
    d.set_item("zmp_err_max", c.zmp_err_max)?;
    d.set_item("zmp_ticks", c.zmp_ticks)?;
    Ok(d)
}

fn records_dict<'py>(py: Python<'py>, r: &EpisodeRecords, nv: usize) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("time", PyArray1::from_slice(py, &r.time))?;
    d.set_item("status", PyArray1::from_slice(py, &r.status))?;
    d.set_item("tick_time_us", PyArray1::from_slice(py, &r.tick_time_us))?;
    d.set_item("physics_time_us", PyArray1::from_slice(py, &r.physics_time_us))?;
    d.set_item("iterations", PyArray1::from_slice(py, &r.iterations))?;
    d.set_item("robustness", PyArray1::from_slice(py, &r.robustness))?;
    d.set_item("qdd_err", PyArray1::from_slice(py, &r.qdd_err))?;
    d.set_item("qdd_sim_norm", PyArray1::from_slice(py, &r.qdd_sim_norm))?;
    d.set_item("qdd_pred_norm", PyArray1::from_slice(py, &r.qdd_pred_norm))?;
    if !r.qdd_pred.is_empty() {
        let n = r.qdd_pred.len() / nv;
        d.set_item("qdd_pred", Array2::from_shape_fn((n, nv), |(i, j)| r.qdd_pred[i * nv + j]).into_pyarray(py))?;
        d.set_item("qdd_sim", Array2::from_shape_fn((n, nv), |(i, j)| r.qdd_sim[i * nv + j]).into_pyarray(py))?;
    }
    d.set_item("com", rows3(py, &r.com))?;
    d.set_item("zmp_pred", rows3(py, &r.zmp_pred))?;
    d.set_item("zmp_sim", rows3(py, &r.zmp_sim))?;
    d.set_item("zmp_valid", PyArray1::from_slice(py, &r.zmp_valid))?;
    d.set_item("contact_tick", PyArray1::from_slice(py, &r.contact_tick))?;
    d.set_item("contact_id", PyArray1::from_slice(py, &r.contact_id))?;
    d.set_item("normal_force_pred", PyArray1::from_slice(py, &r.normal_force_pred))?;
    d.set_item("normal_force_sim", PyArray1::from_slice(py, &r.normal_force_sim))?;
    d.set_item("contact_names", r.contact_names.clone())?;
    if !r.tau_gap.is_empty() {
        d.set_item("tau_gap", PyArray1::from_slice(py, &r.tau_gap))?;
        d.set_item("qdd_gap", PyArray1::from_slice(py, &r.qdd_gap))?;
    }
    Ok(d)
}

/// The closed loop: a robot in a rapier scene under the whole-body controller.
///
/// ``Episode(model, profile, scene_path=None, ...)`` builds the world from ``model``
/// (``scene_path`` a TOML scene, default a flat floor), the controller with the
/// standing stack of the robot profile (its feet, CoM, upright frame, posture) and
/// puts the robot at the profile's standing configuration. ``step(n_ticks)`` runs
/// ``n_ticks`` control ticks in Rust with the GIL released and returns a dict (state,
/// status, option events, consistency of the step's ticks). ``records()`` gives every
/// tick's diagnostics as numpy arrays. ``controller`` is the episode's
/// :class:`Controller` (tasks, contacts, options).
///
/// Keywords (``None``: the Rust defaults of ``EpisodeParams``): ``control_dt`` (2 ms),
/// ``physics_dt`` (1 ms), ``seed`` (a sample of the scene's ranges), ``substeps``
/// (rapier solver substeps), ``failed_ticks`` (consecutive non-ok controller ticks
/// that end the episode), ``record``/``record_vectors``, ``self_collisions``,
/// ``forces_first`` (the contact-force level above the non-motion level),
/// ``armature=k`` (every joint a rotor inertia ``k * effort_limit`` kg m^2, in the
/// simulator and the controller; 0 = none), ``robustness_every=k`` (the robustness
/// criterion VI-C is computed on ticks whose count is a multiple of ``k`` and on the
/// last tick of every ``step`` call, NaN on the others), ``task_damping`` (the damping
/// ``eta`` of the task levels, eq. (7) of Saab et al.; 0, the default, keeps their strict
/// least squares; tangent formulation only).
///
/// ``formulation``: ``"tangent"`` (default, the controller's tangent-space stack) or
/// ``"gauss"``, the same stack solved every tick on the paper coordinates of Bouyarmane &
/// Kheddar with the unit-quaternion chart (eq. 37: equation of motion (35) and chart
/// constraint (30) as the first level), its torques played by rapier. ``compare_tangent``
/// (with ``"gauss"``): every tick also solves the tangent stack on the same state and
/// records the largest joint-torque and acceleration differences in ``records()["tau_gap"]``
/// (N m) and ``["qdd_gap"]``. ``physics``: the engine, ``"rapier"`` (default) or ``"mujoco"``.
#[pyclass(name = "Episode", module = "contactgym._core")]
pub struct PyEpisode {
    pub(crate) ep: Episode,
}

#[pymethods]
impl PyEpisode {
    #[new]
    #[pyo3(signature = (model, profile, scene_path = None, control_dt = None, physics_dt = None, seed = None, substeps = None,
        failed_ticks = None, record = None, record_vectors = None, self_collisions = None, forces_first = None, armature = 0.0,
        robustness_every = None, formulation = "tangent", compare_tangent = None, physics = "rapier", task_damping = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        model: &PyModel,
        profile: &PyRobotProfile,
        scene_path: Option<std::path::PathBuf>,
        control_dt: Option<f64>,
        physics_dt: Option<f64>,
        seed: Option<u64>,
        substeps: Option<usize>,
        failed_ticks: Option<usize>,
        record: Option<bool>,
        record_vectors: Option<bool>,
        self_collisions: Option<bool>,
        forces_first: Option<bool>,
        armature: f64,
        robustness_every: Option<usize>,
        formulation: &str,
        compare_tangent: Option<bool>,
        physics: &str,
        task_damping: Option<f64>,
    ) -> PyResult<Self> {
        let d = EpisodeParams::default();
        let (ds, dc) = (SimParams::default(), ControllerParams::default());
        let mut params = EpisodeParams {
            control_dt: control_dt.unwrap_or(d.control_dt),
            physics_dt: physics_dt.unwrap_or(d.physics_dt),
            sim: SimParams { substeps: substeps.unwrap_or(ds.substeps), self_collisions: self_collisions.unwrap_or(ds.self_collisions), ..ds },
            controller: ControllerParams {
                forces_first: forces_first.unwrap_or(dc.forces_first),
                task_damping: task_damping.unwrap_or(dc.task_damping),
                ..dc
            },
            failed_ticks: failed_ticks.unwrap_or(d.failed_ticks),
            record: record.unwrap_or(d.record),
            record_vectors: record_vectors.unwrap_or(d.record_vectors),
            robustness_every: robustness_every.unwrap_or(d.robustness_every),
            formulation: Formulation::from_name(formulation).map_err(sim_err)?,
            compare_tangent: compare_tangent.unwrap_or(d.compare_tangent),
            physics: Engine::from_name(physics).map_err(sim_err)?,
        };
        params.set_effort_armature(&model.model, armature).map_err(sim_err)?;
        let scene = Scene::load(scene_path.as_deref()).map_err(sim_err)?;
        let mut ep = Episode::new(model.model.clone(), &profile.profile, &scene, params).map_err(sim_err)?;
        ep.reset_with(&ResetOptions { seed, q: None, v: None, scene: None }).map_err(sim_err)?;
        Ok(PyEpisode { ep })
    }

    /// Resets world and controller (time 0, standing stack rebuilt at ``q``, options
    /// and records cleared). ``seed`` draws a new sample of the scene's ranges; ``q``
    /// defaults to the profile's standing configuration, ``v`` to zero.
    ///
    /// ``scene`` (TOML text, validated: a bad field raises ``ValueError`` naming it)
    /// replaces the episode's scene first; ``seed`` then samples the new scene.
    #[pyo3(signature = (seed = None, q = None, v = None, scene = None))]
    fn reset(&mut self, seed: Option<u64>, q: Option<&Bound<'_, PyAny>>, v: Option<&Bound<'_, PyAny>>, scene: Option<&str>) -> PyResult<()> {
        let options = ResetOptions {
            seed,
            q: q.map(|q| vector(q, "q")).transpose()?,
            v: v.map(|v| vector(v, "v")).transpose()?,
            scene: scene.map(Scene::from_toml_str).transpose().map_err(sim_err)?,
        };
        self.ep.reset_with(&options).map_err(sim_err)
    }

    /// The static surfaces of the current scene instance: a list of dicts ``{"name",
    /// "shape" ("box" | "cylinder"), "half_extents" (box) or "radius", "half_length"
    /// (cylinder, along local y), "rotation" (3x3), "position", "friction"}``.
    fn surfaces<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.ep
            .world()
            .surfaces()
            .iter()
            .map(|s| {
                let d = PyDict::new(py);
                d.set_item("name", &s.name)?;
                match s.shape {
                    SurfaceShape::Box { half_extents: h } => {
                        d.set_item("shape", "box")?;
                        d.set_item("half_extents", PyArray1::from_slice(py, h.as_slice()))?;
                    }
                    SurfaceShape::Cylinder { radius, half_length } => {
                        d.set_item("shape", "cylinder")?;
                        d.set_item("radius", radius)?;
                        d.set_item("half_length", half_length)?;
                    }
                }
                let r = &s.pose.rot;
                d.set_item("rotation", Array2::from_shape_fn((3, 3), |(i, j)| r[(i, j)]).into_pyarray(py))?;
                d.set_item("position", PyArray1::from_slice(py, s.pose.trans.as_slice()))?;
                d.set_item("friction", s.friction)?;
                Ok(d)
            })
            .collect()
    }

    /// Runs ``n_ticks`` control ticks (fewer if the episode ends), GIL released.
    /// Returns ``{"q", "v", "time", "ticks", "status", "status_detail", "com",
    /// "contacts", "touching", "events", "consistency", "robustness", "tick_time_us"}``;
    /// ``events`` are the option events of the step (drained from the option runner).
    fn step<'py>(&mut self, py: Python<'py>, n_ticks: usize) -> PyResult<Bound<'py, PyDict>> {
        let ep = &mut self.ep;
        let report = py.detach(|| ep.run(n_ticks));
        let d = PyDict::new(py);
        d.set_item("q", dvec_to_py(py, self.ep.q()))?;
        d.set_item("v", dvec_to_py(py, self.ep.v()))?;
        d.set_item("time", self.ep.time())?;
        d.set_item("ticks", self.ep.ticks())?;
        d.set_item("status", self.ep.status().name())?;
        d.set_item("status_detail", self.ep.status().detail())?;
        if let Some(c) = self.ep.records().com.last() {
            d.set_item("com", PyArray1::from_slice(py, c))?;
        }
        let out = self.ep.controller().output();
        d.set_item("contacts", out.contact_names.clone())?;
        d.set_item("robustness", out.robustness)?;
        d.set_item("tick_time_us", out.tick_time_us)?;
        d.set_item("touching", self.ep.link_forces().into_iter().map(|(name, _)| name).collect::<Vec<_>>())?;
        d.set_item("events", report.events.into_iter().map(|(id, e)| (id, event_name(e))).collect::<Vec<_>>())?;
        d.set_item("consistency", consistency_dict(py, &report.consistency)?)?;
        Ok(d)
    }

    /// Every tick's diagnostics since the last reset, as numpy arrays (see the Rust
    /// ``EpisodeRecords``): ``time status tick_time_us physics_time_us iterations
    /// robustness qdd_err qdd_sim_norm qdd_pred_norm com zmp_pred zmp_sim zmp_valid
    /// contact_tick contact_id normal_force_pred normal_force_sim contact_names``
    /// (and ``qdd_pred qdd_sim`` with ``record_vectors``, ``tau_gap qdd_gap`` with ``compare_tangent``).
    fn records<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        records_dict(py, self.ep.records(), self.ep.model().nv)
    }

    fn clear_records(&mut self) {
        self.ep.clear_records();
    }

    /// Prediction vs outcome over the ticks ``start..end`` of the records.
    #[pyo3(signature = (start = 0, end = None))]
    fn consistency<'py>(&self, py: Python<'py>, start: usize, end: Option<usize>) -> PyResult<Bound<'py, PyDict>> {
        consistency_dict(py, &self.ep.consistency(start..end.unwrap_or(usize::MAX)))
    }

    /// A push: world ``force`` at ``point`` (link frame) of ``link`` for ``duration`` s.
    #[pyo3(signature = (link, force, point = None, duration = 0.1))]
    fn push(&mut self, link: &str, force: &Bound<'_, PyAny>, point: Option<&Bound<'_, PyAny>>, duration: f64) -> PyResult<()> {
        let body = self.ep.model().body_id(link).map_err(crate::errors::dynamics)?;
        let p = match point {
            Some(p) => vector3(p, "point")?,
            None => Vector3::zeros(),
        };
        self.ep.push(body, p, vector3(force, "force")?, duration).map_err(sim_err)
    }

    /// Adds ``bias`` (one per joint) to the controller's torques every tick (None
    /// removes it). A non-finite sum ends the episode with status ``"non_finite"``.
    #[pyo3(signature = (bias = None))]
    fn set_torque_bias(&mut self, bias: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let b = bias.map(|b| vector(b, "bias")).transpose()?;
        self.ep.set_torque_bias(b.as_deref()).map_err(sim_err)
    }

    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        dvec_to_py(py, self.ep.q())
    }
    #[getter]
    fn v<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        dvec_to_py(py, self.ep.v())
    }
    /// Joint torques of the last tick: the controller's saturated at the effort
    /// limits, plus the torque bias (not applied if non-finite: the episode ended).
    #[getter]
    fn applied_tau<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        dvec_to_py(py, self.ep.applied_torques())
    }
    #[getter]
    fn time(&self) -> f64 {
        self.ep.time()
    }
    #[getter]
    fn ticks(&self) -> u64 {
        self.ep.ticks()
    }
    #[getter]
    fn status(&self) -> &'static str {
        self.ep.status().name()
    }
    #[getter]
    fn status_detail(&self) -> Option<String> {
        self.ep.status().detail()
    }
    /// The physics engine's name.
    #[getter]
    fn physics(&self) -> &'static str {
        self.ep.world().engine().name()
    }
    /// ``"tangent"`` or ``"gauss"``.
    #[getter]
    fn formulation(&self) -> &'static str {
        self.ep.params().formulation.name()
    }
    #[getter]
    fn control_dt(&self) -> f64 {
        self.ep.params().control_dt
    }
    #[getter]
    fn physics_dt(&self) -> f64 {
        self.ep.params().physics_dt
    }
    /// The controller's output of the last tick.
    fn last_control(&self) -> PyControlResult {
        PyControlResult { out: self.ep.controller().output().clone() }
    }
    /// Per robot link touching something: ``[(link, normal force), ...]`` (after the last tick).
    fn link_forces(&self) -> Vec<(String, f64)> {
        self.ep.link_forces()
    }
    /// The episode's controller and its options (the API of :class:`Controller`).
    #[getter]
    fn controller(slf: Py<Self>) -> PyController {
        PyController::of_episode(slf)
    }
    /// The robot profile the episode was built with.
    #[getter]
    fn profile(&self) -> PyRobotProfile {
        PyRobotProfile { profile: self.ep.profile().clone() }
    }

    fn __repr__(&self) -> String {
        format!(
            "Episode(t={:.3} s, ticks={}, status={:?}, control_dt={}, physics_dt={})",
            self.ep.time(),
            self.ep.ticks(),
            self.ep.status().name(),
            self.ep.params().control_dt,
            self.ep.params().physics_dt
        )
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyEpisode>()
}
