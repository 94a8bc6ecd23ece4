//! Bindings of `contactgym-hqp`: `_core.hqp_solve` (one-shot, either backend),
//! `_core.HqpSolver` (the native solver keeping its warm start) and
//! `_core.HqpResult`. The Python module `contactgym.hqp` wraps them.
//!
//! Levels come in as a sequence of `(A, lb, ub)` (or `(A, b)` for equalities);
//! malformed input raises `ValueError` naming the level and row. The solve runs
//! with the GIL released, and a panic inside it becomes a `RuntimeError`.

use contactgym_hqp::{ActiveSetSolver, Activity, Backend, Hierarchy, HqpError, Level, Options, Solution, Status};
use nalgebra::{DMatrix, DVector};
use numpy::{AllowTypeChange, PyArray1, PyArrayLike2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PySequence};

use crate::convert::{dvec_to_py, vector};

fn bad_input(e: HqpError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// `A` of level `k`: a 2-D float array.
fn matrix(obj: &Bound<'_, PyAny>, k: usize) -> PyResult<DMatrix<f64>> {
    let arr: PyArrayLike2<f64, AllowTypeChange> = obj
        .extract()
        .map_err(|e| PyValueError::new_err(format!("level {k}: A must be a 2-D array of floats ({e})")))?;
    let a = arr.as_array();
    let (m, n) = a.dim();
    Ok(DMatrix::from_fn(m, n, |i, j| a[(i, j)]))
}

/// A hierarchy from a sequence of `(A, lb, ub)` or `(A, b)`.
fn hierarchy(levels: &Bound<'_, PyAny>) -> PyResult<Hierarchy> {
    let seq = levels
        .cast::<PySequence>()
        .map_err(|_| PyValueError::new_err("levels must be a sequence of (A, lb, ub) tuples"))?;
    let mut out = Vec::new();
    let mut n = None;
    for k in 0..seq.len()? {
        let item = seq.get_item(k)?;
        let parts = item
            .cast::<PySequence>()
            .map_err(|_| PyValueError::new_err(format!("level {k}: expected (A, lb, ub) or (A, b)")))?;
        let len = parts.len()?;
        if len == 0 {
            return Err(PyValueError::new_err(format!("level {k}: expected (A, lb, ub) or (A, b), got an empty sequence")));
        }
        let a = matrix(&parts.get_item(0)?, k)?;
        n.get_or_insert(a.ncols());
        let level = match len {
            2 => Level::equality(a, DVector::from_vec(vector(&parts.get_item(1)?, &format!("level {k}: b"))?)),
            3 => Level::new(
                a,
                DVector::from_vec(vector(&parts.get_item(1)?, &format!("level {k}: lb"))?),
                DVector::from_vec(vector(&parts.get_item(2)?, &format!("level {k}: ub"))?),
            ),
            len => {
                return Err(PyValueError::new_err(format!(
                    "level {k}: expected (A, lb, ub) or (A, b), got {len} items"
                )))
            }
        };
        out.push(level);
    }
    let n = n.ok_or_else(|| PyValueError::new_err("levels must not be empty"))?;
    Hierarchy::new(n, out).map_err(bad_input)
}

/// Solver options from keyword arguments.
fn options(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Options> {
    let mut o = Options::default();
    let Some(kwargs) = kwargs else { return Ok(o) };
    for (key, value) in kwargs.iter() {
        let key: String = key.extract()?;
        let float = |v: &Bound<'_, PyAny>| -> PyResult<f64> {
            v.extract().map_err(|_| PyValueError::new_err(format!("option {key} must be a number")))
        };
        match key.as_str() {
            "max_iterations" => {
                o.max_iterations = value
                    .extract::<Option<usize>>()
                    .map_err(|_| PyValueError::new_err("option max_iterations must be a non-negative integer or None"))?
            }
            "damping" => o.damping = vector(&value, "option damping")?,
            "rank_tolerance" => o.rank_tolerance = float(&value)?,
            "tolerance" => o.tolerance = float(&value)?,
            "fixed_slack_tolerance" => o.fixed_slack_tolerance = float(&value)?,
            other => {
                return Err(PyValueError::new_err(format!(
                    "unknown option {other:?} (max_iterations, damping, rank_tolerance, tolerance, fixed_slack_tolerance)"
                )))
            }
        }
    }
    Ok(o)
}

/// Runs `f` without the GIL; a panic becomes a `RuntimeError`.
fn guarded<T: Send>(py: Python<'_>, f: impl FnOnce() -> Result<T, HqpError> + Send) -> PyResult<T> {
    py.detach(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)))
        .map_err(|_| PyRuntimeError::new_err("internal error in the HQP solver (panic)"))?
        .map_err(bad_input)
}

/// The result of a hierarchical solve.
#[pyclass(name = "HqpResult", module = "contactgym._core", frozen)]
pub struct PyHqpResult {
    sol: Solution,
}

#[pymethods]
impl PyHqpResult {
    /// The solution x.
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        dvec_to_py(py, &self.sol.x)
    }

    /// The slack w_k of every level (eq. 10 of Saab et al.), evaluated at x.
    #[getter]
    fn slacks<'py>(&self, py: Python<'py>) -> Vec<Bound<'py, PyArray1<f64>>> {
        self.sol.slacks.iter().map(|w| dvec_to_py(py, w)).collect()
    }

    /// ``"optimal"``, ``"max_iterations"`` or ``"numerical_error"``.
    #[getter]
    fn status(&self) -> &'static str {
        match self.sol.status {
            Status::Optimal => "optimal",
            Status::MaxIterations => "max_iterations",
            Status::NumericalError { .. } => "numerical_error",
        }
    }

    /// The level whose solve failed, for ``status == "numerical_error"``.
    #[getter]
    fn error_level(&self) -> Option<usize> {
        match self.sol.status {
            Status::NumericalError { level } => Some(level),
            _ => None,
        }
    }

    /// Active-set changes (active_set) or interior-point iterations (clarabel).
    #[getter]
    fn iterations(&self) -> usize {
        self.sol.iterations
    }

    /// Per level, one int per row: 0 inactive, -1 at lb, +1 at ub, 2 equality.
    #[getter]
    fn active_set(&self) -> Vec<Vec<i8>> {
        self.sol
            .active_set
            .levels
            .iter()
            .map(|l| {
                l.iter()
                    .map(|a| match a {
                        Activity::Inactive => 0,
                        Activity::Lower => -1,
                        Activity::Upper => 1,
                        Activity::Equal => 2,
                    })
                    .collect()
            })
            .collect()
    }

    fn __repr__(&self) -> String {
        let norms: Vec<String> = self.sol.slack_norms().iter().map(|v| format!("{v:.3e}")).collect();
        format!(
            "HqpResult(status={}, iterations={}, slack norms=[{}])",
            self.status(),
            self.sol.iterations,
            norms.join(", ")
        )
    }
}

/// One cold solve with ``solver`` = ``"active_set"`` or ``"clarabel"``.
#[pyfunction]
#[pyo3(signature = (levels, solver = "active_set", **kwargs))]
fn hqp_solve(
    py: Python<'_>,
    levels: &Bound<'_, PyAny>,
    solver: &str,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<PyHqpResult> {
    let h = hierarchy(levels)?;
    let o = options(kwargs)?;
    let backend: Backend = solver.parse().map_err(PyValueError::new_err)?;
    let sol = guarded(py, || contactgym_hqp::solve(&h, backend, &o))?;
    Ok(PyHqpResult { sol })
}

/// The native solver, warm-started from its previous solve.
#[pyclass(name = "HqpSolver", module = "contactgym._core")]
pub struct PyHqpSolver {
    solver: ActiveSetSolver,
}

#[pymethods]
impl PyHqpSolver {
    #[new]
    #[pyo3(signature = (**kwargs))]
    fn new(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        Ok(Self {
            solver: ActiveSetSolver::new(options(kwargs)?),
        })
    }

    /// Solves ``levels``, warm-started from the previous solve when the shape
    /// is the same.
    fn solve(&mut self, py: Python<'_>, levels: &Bound<'_, PyAny>) -> PyResult<PyHqpResult> {
        let h = hierarchy(levels)?;
        let solver = &mut self.solver;
        let sol = guarded(py, || solver.solve(&h).cloned())?;
        Ok(PyHqpResult { sol })
    }

    /// Forgets the warm start.
    fn reset(&mut self) {
        self.solver.reset();
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(hqp_solve, m)?)?;
    m.add_class::<PyHqpSolver>()?;
    m.add_class::<PyHqpResult>()
}
