//! Timing entry points for `contactgym bench`: `_core.bench_dynamics`,
//! `_core.bench_hqp` and `_core.bench_controller`.
//!
//! Both time Rust calls with the GIL released and return one dict per benchmark
//! in the format of DESIGN.md: `{"name", "model", "size", "mean_us",
//! "median_us", "p99_us", "n"}`. The dynamics use
//! [`contactgym_dynamics::timing::time`]; the HQP uses the corpus timing of
//! [`contactgym_hqp::corpus::bench_corpus`].

use contactgym_control::stacks;
use contactgym_dynamics::gauss::{Chart, GaussModel};
use contactgym_dynamics::timing::{self, Timing};
use contactgym_dynamics::{aba, crba, jacobian, kinematics, rnea, Data, Model, Reference};
use contactgym_hqp::corpus::{self, CorpusProblem};
use contactgym_hqp::{cascade, ActiveSetSolver, Options};
use nalgebra::DMatrix;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::errors::dynamics as err;

/// Every dynamics benchmark runs at least this many timed calls, whatever
/// `seconds` is.
const MIN_ITERS: usize = 100;
/// The HQP corpus runs at least this many repetitions per problem (cold solves
/// can take milliseconds; the clarabel cascade runs `reps / 10 + 1` times).
const MIN_HQP_REPS: usize = 10;

/// One benchmark result before it becomes a Python dict.
struct Record {
    name: String,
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
    let rec = |name: &str, timing, size: &Vec<(&'static str, usize)>| Record {
        name: name.to_string(),
        model: label.to_string(),
        size: size.clone(),
        timing,
    };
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
    // The Gauss-principle formulation on the quaternion chart: M (25) + N (26), and forward dynamics.
    let gauss = GaussModel::new(std::sync::Arc::new(model.clone()), Chart::Quaternion)?;
    let mut gdata = gauss.data();
    let (x, xd) = gauss.from_tangent(q, &v)?;
    let (x, xd) = (x.as_slice().to_vec(), xd.as_slice().to_vec());
    let u = &tau[6..];
    gauss.forward(&mut gdata, &x, &xd, u, &[])?;
    let mut gsize = size.clone();
    gsize.push(("nx", gauss.nx));
    let t = timing::time(MIN_ITERS, seconds, || {
        let _ = std::hint::black_box(gauss.compute_terms(&mut gdata, &x, &xd));
    });
    out.push(rec("dynamics.gauss_mass_n", t, &gsize));
    let t = timing::time(MIN_ITERS, seconds, || {
        let _ = std::hint::black_box(gauss.forward(&mut gdata, &x, &xd, u, &[]));
    });
    out.push(rec("dynamics.gauss_forward", t, &gsize));
    Ok(out)
}

/// Times the whole controller tick (`controller.tick`: build the HQP from the
/// state and the stack, solve it warm, read the outputs) on a reference stack
/// of `contactgym_control::stacks`: ``"a"`` (the humanoid: feet, CoM, chest,
/// hands, gaze, posture, limits, damping) or ``"b"`` (talos_reduced, TSID's
/// demo stack). The state follows the controller's own QP-integrated motion.
/// ``size`` holds ``nv``, ``variables``, ``levels`` and ``rows``.
#[pyfunction]
#[pyo3(signature = (urdf_path, model_label, stack, seconds = 1.0))]
fn bench_controller<'py>(
    py: Python<'py>,
    urdf_path: std::path::PathBuf,
    model_label: &str,
    stack: &str,
    seconds: f64,
) -> PyResult<Bound<'py, PyList>> {
    let seconds = check_seconds(seconds)?;
    if stack != "a" && stack != "b" {
        return Err(PyValueError::new_err(format!("stack must be 'a' or 'b', got '{stack}'")));
    }
    let path = urdf_path.to_string_lossy().to_string();
    let (label, stack) = (model_label.to_string(), stack.to_string());
    let record = py.detach(move || -> Result<Record, contactgym_control::ControlError> {
        let model = std::sync::Arc::new(Model::from_urdf_file(&path, true)?);
        let (mut q, mut ctrl) = if stack == "a" {
            let q = stacks::humanoid_standing(&model)?;
            let c = stacks::stack_a(&model, &q)?;
            (q, c)
        } else {
            let q = stacks::talos_standing(&model)?;
            let c = stacks::stack_b(&model, &q)?;
            (q, c)
        };
        let mut v = nalgebra::DVector::zeros(model.nv);
        let dt = ctrl.params.dt;
        // Warm-up ticks: shapes, cone facets, the first (cold) active set.
        for _ in 0..10 {
            let ddq = ctrl.compute(q.as_slice(), v.as_slice())?.ddq.clone();
            v += ddq * dt;
            q = kinematics::integrate(&model, q.as_slice(), (&v * dt).as_slice())?;
        }
        let h = ctrl.hierarchy();
        let size = vec![
            ("nv", model.nv),
            ("variables", h.n),
            ("levels", h.levels.len()),
            ("rows", h.levels.iter().map(|l| l.rows()).sum()),
        ];
        let mut failure = None;
        let t = timing::time(MIN_ITERS, seconds, || match ctrl.compute(q.as_slice(), v.as_slice()) {
            Ok(out) => {
                v.axpy(dt, &out.ddq, 1.0);
                if let Ok(next) = kinematics::integrate(&model, q.as_slice(), (&v * dt).as_slice()) {
                    q = next;
                }
            }
            Err(e) => failure = Some(e),
        });
        if let Some(e) = failure {
            return Err(e);
        }
        Ok(Record { name: "controller.tick".into(), model: format!("{label} stack ({stack})"), size, timing: t })
    });
    records_to_py(py, vec![record.map_err(crate::errors::control)?])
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

/// Why an HQP benchmark could not run.
enum HqpBenchError {
    /// The corpus directory or one of its files is unreadable or malformed.
    Corpus(corpus::CorpusError),
    /// A solve failed on a corpus problem.
    Solve(String, contactgym_hqp::HqpError),
}

impl From<HqpBenchError> for PyErr {
    fn from(e: HqpBenchError) -> PyErr {
        match e {
            HqpBenchError::Corpus(e) => PyValueError::new_err(format!("HQP benchmark corpus: {e}")),
            HqpBenchError::Solve(name, e) => PyRuntimeError::new_err(format!("HQP corpus problem {name}: {e}")),
        }
    }
}

/// Repetitions for [`corpus::bench_corpus`] so that one problem takes about
/// `3 * seconds` in all (one repetition = a cold and a warm native solve plus a
/// tenth of a clarabel solve), estimated from one solve of each backend.
/// At least [`MIN_HQP_REPS`].
fn hqp_repetitions(p: &CorpusProblem, seconds: f64) -> Result<usize, contactgym_hqp::HqpError> {
    let mut solver = ActiveSetSolver::new(Options::default());
    solver.solve(&p.hierarchy)?; // first solve sets the workspace up
    solver.reset();
    let t = std::time::Instant::now();
    solver.solve(&p.hierarchy)?;
    let native = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    cascade::solve(&p.hierarchy, &Options::default())?;
    let clarabel = t.elapsed().as_secs_f64();
    let per_rep = (2.0 * native + clarabel / 10.0).max(1e-9);
    Ok(((3.0 * seconds / per_rep).ceil() as usize).clamp(MIN_HQP_REPS, 10_000_000))
}

/// Times the native active-set solver (`hqp.active_set.cold`: reset before
/// each solve; `hqp.active_set.warm`: a slowly drifting sequence, each solve
/// warm-started from the previous) and the clarabel cascade (`hqp.clarabel`)
/// on every ``*.json`` problem of the corpus directory ``corpus_dir`` (the
/// repository's ``rust/hqp/benches/data``), for about ``seconds`` per result
/// (at least 10 native solves of each kind and 2 clarabel solves), GIL
/// released.
///
/// Returns dicts as :func:`bench_dynamics` does, with ``model`` the problem
/// name and ``size`` = ``{"n", "levels", "equalities", "inequalities"}``.
/// Raises ``ValueError`` for an unreadable corpus, ``RuntimeError`` if a solve
/// fails.
#[pyfunction]
#[pyo3(signature = (corpus_dir, seconds = 1.0))]
fn bench_hqp<'py>(py: Python<'py>, corpus_dir: std::path::PathBuf, seconds: f64) -> PyResult<Bound<'py, PyList>> {
    let seconds = check_seconds(seconds)?;
    let timings = py.detach(move || -> Result<Vec<corpus::Timing>, HqpBenchError> {
        let problems = corpus::load_dir(&corpus_dir).map_err(HqpBenchError::Corpus)?;
        let mut out = Vec::new();
        for p in problems {
            let name = p.name.clone();
            let reps = hqp_repetitions(&p, seconds).map_err(|e| HqpBenchError::Solve(name.clone(), e))?;
            let mut one = [p];
            out.extend(corpus::bench_corpus(&mut one, reps).map_err(|e| HqpBenchError::Solve(name, e))?);
        }
        Ok(out)
    })?;
    let records = timings
        .into_iter()
        .map(|t| Record {
            name: t.name,
            model: t.model,
            size: vec![
                ("n", t.size.n),
                ("levels", t.size.levels),
                ("equalities", t.size.equalities),
                ("inequalities", t.size.inequalities),
            ],
            timing: Timing { n: t.n, mean_us: t.mean_us, median_us: t.median_us, p99_us: t.p99_us },
        })
        .collect();
    records_to_py(py, records)
}

/// Adds the benchmark functions to `contactgym._core`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(bench_dynamics, m)?)?;
    m.add_function(wrap_pyfunction!(bench_hqp, m)?)?;
    m.add_function(wrap_pyfunction!(bench_controller, m)?)?;
    Ok(())
}
