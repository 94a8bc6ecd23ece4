//! `_core.bench_dynamics`, `_core.bench_hqp`, `_core.bench_controller`,
//! `_core.bench_robustness`: the suites
//! of `contactgym_bench`, run with the GIL released, each result a dict in the
//! format of the design notes: `{"name", "model", "size", "mean_us", "median_us",
//! "p99_us", "n"}`.

use contactgym_bench::{BenchError, Record};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

fn to_py<'py>(py: Python<'py>, records: Result<Vec<Record>, BenchError>) -> PyResult<Bound<'py, PyList>> {
    let records = records.map_err(|e| match e {
        BenchError::Input(m) => PyValueError::new_err(m),
        BenchError::Failed(m) => PyRuntimeError::new_err(m),
    })?;
    let list = PyList::empty(py);
    for r in records {
        let d = PyDict::new(py);
        d.set_item("name", r.name)?;
        d.set_item("model", r.model)?;
        let size = PyDict::new(py);
        for (k, v) in r.size {
            size.set_item(k, v)?;
        }
        d.set_item("size", size)?;
        d.set_item("mean_us", r.timing.mean_us)?;
        d.set_item("median_us", r.timing.median_us)?;
        d.set_item("p99_us", r.timing.p99_us)?;
        d.set_item("n", r.timing.n)?;
        list.append(d)?;
    }
    Ok(list)
}

/// See `contactgym_bench::dynamics`: RNEA, CRBA, ABA, NLE, frame Jacobians and the
/// Gauss-principle terms of the floating-base model of `urdf_path`.
#[pyfunction]
#[pyo3(signature = (urdf_path, model_label, seconds))]
fn bench_dynamics<'py>(py: Python<'py>, urdf_path: std::path::PathBuf, model_label: &str, seconds: f64) -> PyResult<Bound<'py, PyList>> {
    let r = py.detach(|| contactgym_bench::dynamics(&urdf_path, model_label, seconds));
    to_py(py, r)
}

/// See `contactgym_bench::hqp`: the native solver (cold, warm) and the clarabel
/// cascade on every problem of the corpus directory.
#[pyfunction]
#[pyo3(signature = (corpus_dir, seconds))]
fn bench_hqp<'py>(py: Python<'py>, corpus_dir: std::path::PathBuf, seconds: f64) -> PyResult<Bound<'py, PyList>> {
    let r = py.detach(|| contactgym_bench::hqp(&corpus_dir, seconds));
    to_py(py, r)
}

/// See `contactgym_bench::controller`: the controller tick on stack ``"a"`` or
/// ``"b"`` of the robot of `urdf_path` with its profile `profile_path`.
#[pyfunction]
#[pyo3(signature = (urdf_path, profile_path, model_label, stack, seconds))]
fn bench_controller<'py>(
    py: Python<'py>,
    urdf_path: std::path::PathBuf,
    profile_path: std::path::PathBuf,
    model_label: &str,
    stack: &str,
    seconds: f64,
) -> PyResult<Bound<'py, PyList>> {
    let r = py.detach(|| contactgym_bench::controller(&urdf_path, &profile_path, model_label, stack, seconds).map(|r| vec![r]));
    to_py(py, r)
}

/// See `contactgym_bench::robustness`: the robustness criterion VI-C with four
/// planar contacts, facets computed afresh on every call, and the reference
/// `cone::facets` on the same placements.
#[pyfunction]
#[pyo3(signature = (seconds))]
fn bench_robustness<'py>(py: Python<'py>, seconds: f64) -> PyResult<Bound<'py, PyList>> {
    let r = py.detach(|| contactgym_bench::robustness(seconds));
    to_py(py, r)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(bench_dynamics, m)?)?;
    m.add_function(wrap_pyfunction!(bench_hqp, m)?)?;
    m.add_function(wrap_pyfunction!(bench_controller, m)?)?;
    m.add_function(wrap_pyfunction!(bench_robustness, m)?)?;
    Ok(())
}
