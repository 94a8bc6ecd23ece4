//! Timing entry points for `contactgym bench` (`_core.bench_dynamics`, ...).
//!
//! Each function times Rust calls with [`contactgym_dynamics::timing::time`]
//! with the GIL released, and returns one dict per benchmark in the format of
//! DESIGN.md: `{"name", "model", "size", "mean_us", "median_us", "p99_us", "n"}`.

use contactgym_dynamics::timing::{self, Timing};
use contactgym_dynamics::{aba, crba, jacobian, kinematics, rnea, Data, Model, Reference};
use nalgebra::DMatrix;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::errors::dynamics as err;

/// Every benchmark runs at least this many timed calls, whatever `seconds` is.
const MIN_ITERS: usize = 100;

/// One benchmark result before it becomes a Python dict.
struct Record {
    name: &'static str,
    model: String,
    size: Vec<(&'static str, usize)>,
    timing: Timing,
}

impl Record {
    fn into_py<'py>(self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("name", self.name)?;
        d.set_item("model", self.model)?;
        let size = PyDict::new(py);
        for (k, v) in self.size {
            size.set_item(k, v)?;
        }
        d.set_item("size", size)?;
        d.set_item("mean_us", self.timing.mean_us)?;
        d.set_item("median_us", self.timing.median_us)?;
        d.set_item("p99_us", self.timing.p99_us)?;
        d.set_item("n", self.timing.n)?;
        Ok(d)
    }
}

fn records_to_py<'py>(py: Python<'py>, records: Vec<Record>) -> PyResult<Bound<'py, PyList>> {
    let list = PyList::empty(py);
    for r in records {
        list.append(r.into_py(py)?)?;
    }
    Ok(list)
}

fn check_seconds(seconds: f64) -> PyResult<f64> {
    if seconds.is_finite() && seconds > 0.0 {
        Ok(seconds)
    } else {
        Err(PyValueError::new_err(format!("seconds must be a positive finite number of seconds per benchmark, got {seconds}")))
    }
}

/// Deterministic, non-trivial velocity / acceleration vectors (as in the
/// criterion bench `rust/dynamics/benches/dynamics.rs`).
fn wave(n: usize, freq: f64, cos: bool) -> Vec<f64> {
    (0..n).map(|k| if cos { (k as f64 * freq).cos() } else { (k as f64 * freq).sin() }).collect()
}

/// Times the tangent-space algorithms on one model, at a random configuration
/// (seed 1) with fixed non-zero `v`, `a` and `tau`. Each algorithm is first run
/// once outside the timer so a bad input raises instead of being timed.
fn dynamics_records(model: &Model, label: &str, seconds: f64) -> Result<Vec<Record>, contactgym_dynamics::DynamicsError> {
    let mut data = Data::new(model);
    let q = model.random_configuration(1);
    let q = q.as_slice();
    let v = wave(model.nv, 0.37, false);
    let a = wave(model.nv, 0.91, true);
    let tau = wave(model.nv, 0.53, true);
    let nframes = model.frames.len();
    let mut jac = DMatrix::zeros(6, model.nv);

    rnea::rnea(model, &mut data, q, &v, &a)?;
    rnea::nle(model, &mut data, q, &v)?;
    crba::crba(model, &mut data, q)?;
    aba::aba(model, &mut data, q, &v, &tau, None)?;
    kinematics::forward_kinematics(model, &mut data, q)?;

    let size = vec![("nq", model.nq), ("nv", model.nv), ("bodies", model.nbodies())];
    let rec = |name, timing, size: &Vec<(&'static str, usize)>| Record { name, model: label.to_string(), size: size.clone(), timing };
    let mut out = Vec::with_capacity(5);

    let t = timing::time(MIN_ITERS, seconds, || {
        let _ = std::hint::black_box(rnea::rnea(model, &mut data, q, &v, &a));
    });
    out.push(rec("dynamics.rnea", t, &size));
    let t = timing::time(MIN_ITERS, seconds, || {
        let _ = std::hint::black_box(crba::crba(model, &mut data, q));
    });
    out.push(rec("dynamics.crba", t, &size));
    let t = timing::time(MIN_ITERS, seconds, || {
        let _ = std::hint::black_box(aba::aba(model, &mut data, q, &v, &tau, None));
    });
    out.push(rec("dynamics.aba", t, &size));
    let t = timing::time(MIN_ITERS, seconds, || {
        let _ = std::hint::black_box(rnea::nle(model, &mut data, q, &v));
    });
    out.push(rec("dynamics.nle", t, &size));
    // Forward kinematics, then the world-aligned Jacobian of every frame.
    let t = timing::time(MIN_ITERS, seconds, || {
        let _ = kinematics::forward_kinematics(model, &mut data, q);
        for f in 0..nframes {
            jacobian::frame_jacobian_into(model, &data, f, Reference::WorldAligned, &mut jac);
            std::hint::black_box(&jac);
        }
    });
    let mut jsize = size.clone();
    jsize.push(("frames", nframes));
    out.push(rec("dynamics.frame_jacobians", t, &jsize));
    Ok(out)
}

/// Times `dynamics.rnea`, `dynamics.crba`, `dynamics.aba`, `dynamics.nle` and
/// `dynamics.frame_jacobians` (forward kinematics plus the world-aligned
/// Jacobian of every frame) on the floating-base model loaded from
/// `urdf_path`, labelled `model_label` in the results. Each benchmark runs for
/// at least `seconds` (and at least 100 calls) with the GIL released.
///
/// Returns a list of dicts ``{"name", "model", "size", "mean_us",
/// "median_us", "p99_us", "n"}``; ``size`` holds ``nq``, ``nv``, ``bodies``
/// (and ``frames`` for the Jacobians). Raises ``ValueError`` for a bad URDF or
/// a non-positive ``seconds``.
#[pyfunction]
#[pyo3(signature = (urdf_path, model_label, seconds = 1.0))]
fn bench_dynamics<'py>(py: Python<'py>, urdf_path: std::path::PathBuf, model_label: &str, seconds: f64) -> PyResult<Bound<'py, PyList>> {
    let seconds = check_seconds(seconds)?;
    let path = urdf_path.to_string_lossy().to_string();
    let label = model_label.to_string();
    let records = py.detach(move || {
        let model = Model::from_urdf_file(&path, true)?;
        dynamics_records(&model, &label, seconds)
    });
    records_to_py(py, records.map_err(err)?)
}

/// Adds the benchmark functions to `contactgym._core`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(bench_dynamics, m)?)?;
    Ok(())
}
