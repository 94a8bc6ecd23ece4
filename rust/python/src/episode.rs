//! `contactgym.Episode`: the closed loop (rapier world + controller) stepped
//! N control ticks at a time in Rust, the GIL released. The controller's task,
//! contact and option API is the one of `contactgym.Controller` (same Rust
//! helpers, `crate::controller`).

use contactgym_control::stacks::humanoid_standing;
use contactgym_control::ControllerParams;
use contactgym_sim::episode::EpisodeRecords;
use contactgym_sim::{Consistency, Episode, EpisodeParams, Formulation, Scene, SimError, SimParams, SurfaceShape};
use nalgebra::{DVector, Vector3};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::controller::{self as ctl, event_name, PyControlResult};
use crate::convert::{dvec_to_py, vector, vector3};
use crate::errors::control as err;
use crate::model::PyModel;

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

/// The closed loop: the humanoid in a rapier scene under the whole-body controller.
///
/// ``Episode(model, scene_path=None, control_dt=0.002, physics_dt=0.001)`` builds the
/// world (``scene_path`` a TOML scene, default a flat floor), the controller with the
/// standing stack (both soles, CoM, chest, posture) and puts the robot standing.
/// ``step(n_ticks)`` runs ``n_ticks`` control ticks in Rust with the GIL released and
/// returns a dict (state, status, option events, consistency of the step's ticks).
/// ``records()`` gives every tick's diagnostics as numpy arrays. The controller's API
/// (``add_task``, ``add_contact``, ``start_option``...) is ``contactgym.Controller``'s.
///
/// Other keywords: ``seed`` (a sample of the scene's ranges), ``substeps`` (rapier
/// solver substeps), ``failed_ticks`` (consecutive non-ok controller ticks that end
/// the episode), ``record``/``record_vectors``, ``self_collisions``, ``forces_first``
/// (the contact-force level above the non-motion level), ``armature=k`` (every joint a
/// rotor inertia ``k * effort_limit`` kg m^2, in the simulator and the controller; 0 = none),
/// ``robustness_every=k`` (the robustness criterion VI-C is computed on ticks whose count
/// is a multiple of ``k`` and on the last tick of every ``step`` call, NaN on the others;
/// 1 = every tick: its cone facets take milliseconds per tick while hands slide on a wall).
///
/// ``formulation``: ``"tangent"`` (default, the controller's tangent-space stack) or
/// ``"gauss"``, the same stack solved every tick on the paper coordinates of Bouyarmane &
/// Kheddar with the unit-quaternion chart (eq. 37: equation of motion (35) and chart
/// constraint (30) as the first level), its torques played by rapier. ``compare_tangent``
/// (with ``"gauss"``): every tick also solves the tangent stack on the same state and
/// records the largest joint-torque and acceleration differences in ``records()["tau_gap"]``
/// (N m) and ``["qdd_gap"]``.
#[pyclass(name = "Episode", module = "contactgym._core", unsendable)]
pub struct PyEpisode {
    pub(crate) ep: Episode,
}

#[pymethods]
impl PyEpisode {
    #[new]
    #[pyo3(signature = (model, scene_path = None, control_dt = 2e-3, physics_dt = 1e-3, seed = None, substeps = 1,
        failed_ticks = 10, record = true, record_vectors = false, self_collisions = true, forces_first = false, armature = 0.0,
        robustness_every = 1, formulation = "tangent", compare_tangent = false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        model: &PyModel,
        scene_path: Option<std::path::PathBuf>,
        control_dt: f64,
        physics_dt: f64,
        seed: Option<u64>,
        substeps: usize,
        failed_ticks: usize,
        record: bool,
        record_vectors: bool,
        self_collisions: bool,
        forces_first: bool,
        armature: f64,
        robustness_every: usize,
        formulation: &str,
        compare_tangent: bool,
    ) -> PyResult<Self> {
        let formulation = Formulation::from_name(formulation).map_err(sim_err)?;
        if !(armature.is_finite() && armature >= 0.0) {
            return Err(PyValueError::new_err(format!("armature must be finite and >= 0 (got {armature})")));
        }
        let armature = if armature > 0.0 { contactgym_control::effort_scaled_armature(&model.model, armature) } else { Vec::new() };
        let scene = match &scene_path {
            Some(p) => Scene::from_file(p).map_err(sim_err)?,
            None => Scene::flat_floor(0.8),
        };
        let params = EpisodeParams {
            control_dt,
            physics_dt,
            sim: SimParams { substeps, self_collisions, armature, ..SimParams::default() },
            controller: ControllerParams { forces_first, ..ControllerParams::default() },
            failed_ticks,
            record,
            record_vectors,
            robustness_every,
            formulation,
            compare_tangent,
        };
        let mut ep = Episode::new(model.model.clone(), &scene, params).map_err(sim_err)?;
        if let Some(s) = seed {
            let q = ep.q().clone();
            let v = DVector::zeros(ep.model().nv);
            ep.reset_seed(s, q.as_slice(), v.as_slice()).map_err(sim_err)?;
        }
        Ok(PyEpisode { ep })
    }

    /// Resets world and controller (time 0, standing stack rebuilt at ``q``, records
    /// cleared). ``seed`` draws a new sample of the scene's ranges; ``q`` defaults to
    /// the standing configuration, ``v`` to zero.
    ///
    /// ``scene`` (TOML text, validated: a bad field raises ``ValueError`` naming it)
    /// replaces the episode's scene first; ``seed`` then samples the new scene.
    #[pyo3(signature = (seed = None, q = None, v = None, scene = None))]
    fn reset(&mut self, seed: Option<u64>, q: Option<&Bound<'_, PyAny>>, v: Option<&Bound<'_, PyAny>>, scene: Option<&str>) -> PyResult<()> {
        let model = self.ep.model().clone();
        let q = match q {
            Some(q) => vector(q, "q")?,
            None => humanoid_standing(&model).map_err(err)?.as_slice().to_vec(),
        };
        let v = match v {
            Some(v) => vector(v, "v")?,
            None => vec![0.0; model.nv],
        };
        if let Some(text) = scene {
            let scene = Scene::from_toml_str(text).map_err(sim_err)?;
            self.ep.reset_scene(&scene, &q, &v).map_err(sim_err)?;
        }
        match seed {
            Some(s) => self.ep.reset_seed(s, &q, &v),
            None if scene.is_none() => self.ep.reset(&q, &v),
            None => Ok(()),
        }
        .map_err(sim_err)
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
    /// ``events`` are the option events of the step (drained from the controller).
    fn step<'py>(&mut self, py: Python<'py>, n_ticks: usize) -> PyResult<Bound<'py, PyDict>> {
        let start = self.ep.records().len();
        let ep = &mut self.ep;
        py.detach(|| {
            ep.step(n_ticks);
        });
        let d = PyDict::new(py);
        d.set_item("q", dvec_to_py(py, self.ep.q()))?;
        d.set_item("v", dvec_to_py(py, self.ep.v()))?;
        d.set_item("time", self.ep.time())?;
        d.set_item("ticks", self.ep.ticks())?;
        d.set_item("status", self.ep.status().name())?;
        d.set_item("status_detail", self.ep.status().detail())?;
        let r = self.ep.records();
        if let Some(c) = r.com.last() {
            d.set_item("com", PyArray1::from_slice(py, c))?;
        }
        let out = self.ep.controller().output();
        d.set_item("contacts", out.contact_names.clone())?;
        d.set_item("robustness", out.robustness)?;
        d.set_item("tick_time_us", out.tick_time_us)?;
        let model = self.ep.model();
        let touching: Vec<String> =
            self.ep.world().contacts().iter().filter(|c| c.touching).map(|c| model.bodies[c.body].name.clone()).collect();
        d.set_item("touching", touching)?;
        let events: Vec<(usize, &'static str)> =
            self.ep.controller_mut().drain_option_events().into_iter().map(|(id, e)| (id, event_name(e))).collect();
        d.set_item("events", events)?;
        d.set_item("consistency", consistency_dict(py, &self.ep.consistency(start..usize::MAX))?)?;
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
    /// Per robot link touching something: ``{link: normal force}`` (after the last tick).
    fn link_forces(&self) -> Vec<(String, f64)> {
        let model = self.ep.model();
        self.ep.world().contacts().iter().filter(|c| c.touching).map(|c| (model.bodies[c.body].name.clone(), c.normal_force)).collect()
    }

    // ---------------------------------------------------------------- the controller's API

    /// See ``Controller.add_task``.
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
        ctl::add_task(self.ep.controller_mut(), name, kind, priority, weight, kp, kd, adaptive, frame, target, rotation, mask, point, image_target)
    }

    /// See ``Controller.set_task_reference``.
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
        ctl::set_task_reference(self.ep.controller_mut(), name, target, rotation, velocity, acceleration, point)
    }

    fn remove_task(&mut self, name: &str) -> PyResult<()> {
        self.ep.controller_mut().remove_task(name).map(|_| ()).map_err(err)
    }

    #[getter]
    fn task_names(&self) -> Vec<String> {
        self.ep.controller().tasks().iter().map(|t| t.name.clone()).collect()
    }

    #[getter]
    fn contact_names(&self) -> Vec<String> {
        self.ep.controller().contacts().iter().map(|c| c.spec.name.clone()).collect()
    }

    /// See ``Controller.add_contact``.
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
        ctl::add_contact(
            self.ep.controller_mut(),
            name,
            frame,
            size,
            vertices,
            offset,
            offset_rotation,
            mu,
            generators,
            kd,
            ramp_time,
            max_normal_force,
            established,
        )
    }

    fn remove_contact(&mut self, name: &str) -> PyResult<()> {
        self.ep.controller_mut().remove_contact(name).map_err(err)
    }

    /// See ``Controller.reach_gain``; a reset restores the default.
    #[getter]
    fn reach_gain(&self) -> (f64, f64, f64) {
        self.ep.controller().option_params.reach_gain
    }

    #[setter]
    fn set_reach_gain(&mut self, gain: (f64, f64, f64)) -> PyResult<()> {
        ctl::set_reach_gain(self.ep.controller_mut(), gain)
    }

    /// See ``Controller.start_option``. A ``reach`` ends with ``"touch"`` when the
    /// simulator detects the touch of the reaching link on a scene surface.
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
        ctl::start_option(self.ep.controller_mut(), kind, priority, timeout, frame, target, rotation, approach, contact, size, mu, point, height, duration)
    }

    fn option_status(&self, id: usize) -> PyResult<String> {
        ctl::option_status(self.ep.controller(), id)
    }

    fn cancel_option(&mut self, id: usize) {
        self.ep.controller_mut().cancel_option(id);
    }

    /// Option events not yet returned by ``step``: ``[(id, event), ...]``.
    fn drain_events(&mut self) -> Vec<(usize, &'static str)> {
        self.ep.controller_mut().drain_option_events().into_iter().map(|(id, e)| (id, event_name(e))).collect()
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
