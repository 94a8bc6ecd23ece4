//! The benchmark suites behind `contactgym bench` (one JSON record per result,
//! the format of the design notes: name, model, size, mean / median / p99 µs, n):
//!
//! * [`dynamics`]: RNEA, CRBA, ABA, nonlinear effects, frame Jacobians and the
//!   Gauss-principle terms of Bouyarmane & Kheddar on one model;
//! * [`hqp`]: the native active-set solver (cold and warm) and the clarabel
//!   cascade on the stored corpus of controller hierarchies;
//! * [`controller`]: the whole controller tick on a reference stack of
//!   `contactgym_control::stacks`, following the controller's own motion;
//! * [`robustness`]: the robustness criterion VI-C with four planar contacts,
//!   fresh evaluations, and the reference facet enumeration on the same contacts.
//!
//! Each call times for about `seconds` per result and returns [`Record`]s; bad
//! input is a [`BenchError::Input`], a failed computation a [`BenchError::Failed`].

use std::path::Path;
use std::sync::Arc;

use contactgym_control::{stacks, RobotProfile};
use contactgym_dynamics::gauss::{Chart, GaussModel};
use contactgym_dynamics::timing::{self, Timing};
use contactgym_dynamics::{aba, crba, jacobian, kinematics, rnea, Data, Model, Reference};
use contactgym_hqp::corpus::{self, CorpusProblem};
use contactgym_hqp::{cascade, ActiveSetSolver, Options};
use nalgebra::{DMatrix, DVector};
use thiserror::Error;

mod robustness;
pub use robustness::{four_planar_contacts, robustness, SCENES};

/// Every dynamics and controller benchmark runs at least this many timed calls,
/// whatever `seconds` is.
const MIN_ITERS: usize = 100;
/// The HQP corpus runs at least this many repetitions per problem (cold solves
/// can take milliseconds; the clarabel cascade runs `reps / 10 + 1` times).
const MIN_HQP_REPS: usize = 10;

/// One benchmark result.
#[derive(Clone, Debug)]
pub struct Record {
    pub name: String,
    pub model: String,
    /// The problem size it ran, e.g. `[("nv", 36), ("levels", 9)]`.
    pub size: Vec<(&'static str, usize)>,
    pub timing: Timing,
}

/// Why a benchmark did not run.
#[derive(Debug, Error)]
pub enum BenchError {
    /// Bad input: a file that does not load, an unknown stack, a bad duration.
    #[error("{0}")]
    Input(String),
    /// A computation failed on valid input.
    #[error("{0}")]
    Failed(String),
}

pub type Result<T> = std::result::Result<T, BenchError>;

fn check_seconds(seconds: f64) -> Result<f64> {
    if seconds.is_finite() && seconds > 0.0 {
        Ok(seconds)
    } else {
        Err(BenchError::Input(format!("seconds must be a positive finite number of seconds per benchmark, got {seconds}")))
    }
}

fn load_model(urdf: &Path) -> Result<Model> {
    Model::from_urdf_file(&urdf.to_string_lossy(), true).map_err(|e| BenchError::Input(e.to_string()))
}

fn failed(e: impl std::fmt::Display) -> BenchError {
    BenchError::Failed(e.to_string())
}

/// Times the tangent-space algorithms and the Gauss-principle terms on the
/// floating-base model loaded from `urdf`, labelled `label`: `dynamics.rnea`,
/// `.crba`, `.aba`, `.nle`, `.frame_jacobians` (forward kinematics plus the
/// world-aligned Jacobian of every frame), `.gauss_mass_n` (M (25) and N (26)),
/// `.gauss_forward`. `size` holds `nq`, `nv`, `bodies` (and `frames`, `nx`).
pub fn dynamics(urdf: &Path, label: &str, seconds: f64) -> Result<Vec<Record>> {
    let seconds = check_seconds(seconds)?;
    let model = load_model(urdf)?;
    dynamics_records(&model, label, seconds).map_err(failed)
}

/// Deterministic, non-trivial velocity / acceleration vectors (as in the
/// criterion bench `rust/dynamics/benches/dynamics.rs`).
fn wave(n: usize, freq: f64, cos: bool) -> Vec<f64> {
    (0..n).map(|k| if cos { (k as f64 * freq).cos() } else { (k as f64 * freq).sin() }).collect()
}

/// Times the tangent-space algorithms on one model, at a random configuration
/// (seed 1) with fixed non-zero `v`, `a` and `tau`. Each algorithm is first run
/// once outside the timer so a bad input raises instead of being timed.
fn dynamics_records(model: &Model, label: &str, seconds: f64) -> std::result::Result<Vec<Record>, contactgym_dynamics::DynamicsError> {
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
/// state and the stack, solve it warm, read the outputs) on a reference stack of
/// `contactgym_control::stacks` built from the robot's profile: `"a"` (the
/// humanoid: feet, CoM, chest, hands, gaze of the profile's camera, posture, limits, damping)
/// or `"b"` (talos_reduced, TSID's demo stack). The state follows the controller's
/// own QP-integrated motion from the profile's standing configuration; the timing
/// starts at the first tick. `size` holds `nv`, `variables`, `levels` and `rows`
/// (of the first tick's hierarchy).
pub fn controller(urdf: &Path, profile: &Path, label: &str, stack: &str, seconds: f64) -> Result<Record> {
    let seconds = check_seconds(seconds)?;
    if stack != "a" && stack != "b" {
        return Err(BenchError::Input(format!("stack must be 'a' or 'b', got '{stack}'")));
    }
    let model = Arc::new(load_model(urdf)?);
    let profile = RobotProfile::from_file(profile).map_err(|e| BenchError::Input(e.to_string()))?;
    profile.check(&model).map_err(|e| BenchError::Input(e.to_string()))?;
    let mut q = profile.standing_configuration(&model).map_err(failed)?;
    let mut ctrl = if stack == "a" { stacks::stack_a(&model, &profile, &q) } else { stacks::stack_b(&model, &profile, &q) }.map_err(failed)?;
    let mut v = DVector::zeros(model.nv);
    let dt = ctrl.params.dt;
    // Warm-up ticks: shapes, cone facets, the first (cold) active set.
    for _ in 0..10 {
        let ddq = ctrl.compute(q.as_slice(), v.as_slice()).map_err(failed)?.ddq.clone();
        v += ddq * dt;
        q = kinematics::integrate(&model, q.as_slice(), (&v * dt).as_slice()).map_err(failed)?;
    }
    let h = ctrl.hierarchy();
    let size = vec![("nv", model.nv), ("variables", h.n), ("levels", h.levels.len()), ("rows", h.levels.iter().map(|l| l.rows()).sum())];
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
        return Err(failed(e));
    }
    Ok(Record { name: "controller.tick".into(), model: format!("{label} stack ({stack})"), size, timing: t })
}

/// Repetitions for [`corpus::bench_corpus`] so that one problem takes about
/// `3 * seconds` in all (one repetition = a cold and a warm native solve plus a
/// tenth of a clarabel solve), estimated from one solve of each backend.
/// At least [`MIN_HQP_REPS`].
fn hqp_repetitions(p: &CorpusProblem, seconds: f64) -> std::result::Result<usize, contactgym_hqp::HqpError> {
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

/// Times the native active-set solver (`hqp.active_set.cold`: reset before each
/// solve; `hqp.active_set.warm`: a slowly drifting sequence, each solve
/// warm-started from the previous) and the clarabel cascade (`hqp.clarabel`) on
/// every `*.json` problem of the corpus directory `corpus_dir` (the repository's
/// `rust/hqp/benches/data`), for about `seconds` per result. `model` is the
/// problem name, `size` = `n`, `levels`, `equalities`, `inequalities`. Then
/// the hard ticks of `corpus_dir/hard` ([`corpus::bench_hard`]: `hqp.hard.cold`
/// and `hqp.hard.warm`, and the same without factorization updates,
/// `*.refactorize`), for about `seconds` per replay set.
pub fn hqp(corpus_dir: &Path, seconds: f64) -> Result<Vec<Record>> {
    let seconds = check_seconds(seconds)?;
    let problems = corpus::load_dir(corpus_dir).map_err(|e| BenchError::Input(format!("HQP benchmark corpus: {e}")))?;
    let mut out = Vec::new();
    for p in problems {
        let name = p.name.clone();
        let solve_error = |e: contactgym_hqp::HqpError| BenchError::Failed(format!("HQP corpus problem {name}: {e}"));
        let reps = hqp_repetitions(&p, seconds).map_err(solve_error)?;
        let mut one = [p];
        let timings = corpus::bench_corpus(&mut one, reps).map_err(solve_error)?;
        out.extend(timings.into_iter().map(hqp_record));
    }
    // The hard ticks (after pushes, touches, releases), with and without the
    // factorization updates, in one run.
    let hard_dir = corpus_dir.join("hard");
    if hard_dir.is_dir() {
        let windows = corpus::load_hard(&hard_dir).map_err(|e| BenchError::Input(format!("HQP hard ticks: {e}")))?;
        let solve_error = |e: contactgym_hqp::HqpError| BenchError::Failed(format!("HQP hard ticks: {e}"));
        let t = std::time::Instant::now();
        corpus::bench_hard(&windows, 1, false).map_err(solve_error)?;
        let reps = ((seconds / t.elapsed().as_secs_f64().max(1e-9)).ceil() as usize).clamp(1, 1000);
        for updates in [false, true] {
            out.extend(corpus::bench_hard(&windows, reps, updates).map_err(solve_error)?.into_iter().map(hqp_record));
        }
    }
    Ok(out)
}

/// The record of one HQP timing.
fn hqp_record(t: corpus::Timing) -> Record {
    Record {
        name: t.name,
        model: t.model,
        size: vec![("n", t.size.n), ("levels", t.size.levels), ("equalities", t.size.equalities), ("inequalities", t.size.inequalities)],
        timing: Timing { n: t.n, mean_us: t.mean_us, median_us: t.median_us, p99_us: t.p99_us },
    }
}
