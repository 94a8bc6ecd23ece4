//! Benchmark corpus: hierarchies shaped like a humanoid whole-body controller
//! tick, stored as JSON files, and the timing of both backends on them.
//!
//! [`generate`] builds them from a shape (ticks recorded from the closed loop
//! are in `benches/data/sequences`, see `disturbed_sequence.rs`). The
//! variables are the joint accelerations (`6 + joints`) and the contact forces:
//! 4 corner forces per planar foot contact (reduced model, Sec. IV-B) and one
//! force per point hand contact. The levels follow the inverse-dynamics HQP of
//! Saab et al.:
//!
//! | level | rows |
//! |---|---|
//! | 0 | base dynamics (6 equalities); friction pyramids and unilaterality (5 per contact point); joint torque limits (two-sided, one per joint) |
//! | 1 | contact accelerations (6 equalities per foot, 3 per hand); joint acceleration limits (two-sided, on `acc_limited` joints) |
//! | 2 | ZMP in the support polygon (4 inequalities); an operational task (6 equalities) |
//! | 3 | posture band (two-sided, on `posture` joints) |
//! | 4 | gaze (2 equalities), if asked |
//! | 5 | normal-force band of the hands, if any |
//!
//! A problem also stores a *drift* of its bounds: tick `t` of the sequence adds
//! `sin(2 pi t / period)` times the drift to `lb` and `ub`, a slowly moving
//! target for warm starts. Entries are rounded to 6 significant digits before
//! they are stored, so the files are the problems exactly.
//!
//! For `contactgym bench --json`: [`load_dir`] reads a corpus directory
//! ([`default_dir`] is this crate's `benches/data`) and [`bench_corpus`] times
//! every problem cold and warm for [`crate::ActiveSetSolver`] and cold for the
//! clarabel cascade, returning [`Timing`] records named `hqp.active_set.cold`,
//! `hqp.active_set.warm` and `hqp.clarabel`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::problem::{Hierarchy, Level};
use crate::{cascade, ActiveSetSolver, HqpError, Options};

/// A corpus problem: a hierarchy and the drift of its bounds.
#[derive(Debug, Clone, PartialEq)]
pub struct CorpusProblem {
    pub name: String,
    pub hierarchy: Hierarchy,
    /// Per level, the drift added to both bounds, times `sin(2 pi t / period)`.
    pub drift: Vec<DVector<f64>>,
    pub period: f64,
    base_lb: Vec<DVector<f64>>,
    base_ub: Vec<DVector<f64>>,
}

/// Problem size, as printed by the benchmarks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Size {
    pub n: usize,
    pub levels: usize,
    pub equalities: usize,
    pub inequalities: usize,
}

impl std::fmt::Display for Size {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "n = {}, {} levels, {} equalities, {} inequalities",
            self.n, self.levels, self.equalities, self.inequalities
        )
    }
}

impl CorpusProblem {
    fn new(name: String, hierarchy: Hierarchy, drift: Vec<DVector<f64>>, period: f64) -> Self {
        let base_lb = hierarchy.levels.iter().map(|l| l.lb.clone()).collect();
        let base_ub = hierarchy.levels.iter().map(|l| l.ub.clone()).collect();
        Self {
            name,
            hierarchy,
            drift,
            period,
            base_lb,
            base_ub,
        }
    }

    /// Sets the bounds of tick `t` in place (same shape, no allocation).
    pub fn set_tick(&mut self, t: usize) {
        let s = (2.0 * std::f64::consts::PI * t as f64 / self.period).sin();
        for (k, l) in self.hierarchy.levels.iter_mut().enumerate() {
            for i in 0..l.rows() {
                l.lb[i] = self.base_lb[k][i] + s * self.drift[k][i];
                l.ub[i] = self.base_ub[k][i] + s * self.drift[k][i];
            }
        }
    }

    pub fn size(&self) -> Size {
        let h = &self.hierarchy;
        let equalities = h
            .levels
            .iter()
            .map(|l| (0..l.rows()).filter(|&i| l.is_equality(i)).count())
            .sum();
        let rows: usize = h.rows().sum();
        Size {
            n: h.n,
            levels: h.levels.len(),
            equalities,
            inequalities: rows - equalities,
        }
    }

    /// The JSON text of the problem (infinite bounds are `null`).
    pub fn to_json(&self) -> String {
        let levels = self
            .hierarchy
            .levels
            .iter()
            .enumerate()
            .map(|(k, l)| LevelFile {
                a: (0..l.rows()).map(|i| l.a.row(i).iter().copied().collect()).collect(),
                lb: l.lb.iter().map(|&v| v.is_finite().then_some(v)).collect(),
                ub: l.ub.iter().map(|&v| v.is_finite().then_some(v)).collect(),
                drift: self.drift[k].iter().copied().collect(),
            })
            .collect();
        let file = ProblemFile {
            name: self.name.clone(),
            n: self.hierarchy.n,
            period: self.period,
            levels,
        };
        serde_json::to_string(&file).expect("plain data serializes")
    }

    /// Parses the JSON text of a problem.
    pub fn from_json(text: &str) -> Result<Self, CorpusError> {
        let file: ProblemFile = serde_json::from_str(text)?;
        let n = file.n;
        let mut levels = Vec::new();
        let mut drift = Vec::new();
        for l in file.levels {
            let m = l.a.len();
            if l.a.iter().any(|r| r.len() != n) || l.drift.len() != m {
                return Err(CorpusError::Shape(file.name));
            }
            levels.push(Level::new(
                DMatrix::from_fn(m, n, |i, j| l.a[i][j]),
                DVector::from_iterator(l.lb.len(), l.lb.iter().map(|v| v.unwrap_or(f64::NEG_INFINITY))),
                DVector::from_iterator(l.ub.len(), l.ub.iter().map(|v| v.unwrap_or(f64::INFINITY))),
            ));
            drift.push(DVector::from_vec(l.drift));
        }
        Ok(Self::new(file.name, Hierarchy::new(n, levels)?, drift, file.period))
    }
}

#[derive(Serialize, Deserialize)]
struct LevelFile {
    a: Vec<Vec<f64>>,
    lb: Vec<Option<f64>>,
    ub: Vec<Option<f64>>,
    drift: Vec<f64>,
}

#[derive(Serialize, Deserialize)]
struct ProblemFile {
    name: String,
    n: usize,
    period: f64,
    levels: Vec<LevelFile>,
}

/// Why a corpus file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum CorpusError {
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("corpus JSON: {0}")]
    Json(#[from] serde_json::Error),
    #[error("corpus problem {0}: rows of A or the drift do not match n")]
    Shape(String),
    #[error("corpus problem: {0}")]
    Hierarchy(#[from] HqpError),
}

/// `v` rounded to 6 significant digits.
fn round6(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let digits = 5 - v.abs().log10().floor() as i32;
    let p = 10f64.powi(digits);
    (v * p).round() / p
}

/// The shape of a generated controller problem (see the module table).
#[derive(Debug, Clone, Copy)]
pub struct ControllerShape {
    /// Planar foot contacts, 4 corner points each.
    pub feet: usize,
    /// Point hand contacts.
    pub hands: usize,
    pub joints: usize,
    /// Joints with acceleration limits (the first ones).
    pub acc_limited: usize,
    /// Joints in the posture band (the last ones).
    pub posture: usize,
    pub gaze: bool,
}

/// A generated row: `(a, lb, ub, drift)`.
type Row = (DVector<f64>, f64, f64, f64);

/// Generates a controller-shaped problem of `shape` from `seed`.
pub fn generate(name: &str, seed: u64, shape: ControllerShape) -> CorpusProblem {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let nv = shape.joints + 6;
    let points = 4 * shape.feet + shape.hands;
    let nf = 3 * points;
    let n = nv + nf;
    let mut dense = |r: usize, c: usize, s: f64| DMatrix::from_fn(r, c, |_, _| round6(rng.random_range(-s..s)));
    // A dynamically consistent point: the levels above the tasks are feasible there.
    let qdd0 = dense(nv, 1, 1.0);
    // Forces in units of 100 N (so that the least-norm regularization weighs
    // accelerations and forces alike): 150 N normal, 10 N tangential.
    let f0 = DMatrix::from_fn(nf, 1, |i, _| if i % 3 == 2 { 1.5 } else { 0.1 });
    let x0 = DVector::from_iterator(n, qdd0.iter().chain(f0.iter()).copied());
    let mass = dense(nv, nv, 1.0) + DMatrix::identity(nv, nv) * 4.0;
    let jc = dense(nf, nv, 1.0);
    let rigid = dense(6 * shape.feet, nv, 1.0);
    let task = dense(6, nv, 1.0);
    let gaze = dense(2, nv, 1.0);
    let zmp = dense(4, nf, 1.0);
    let drifts = dense(6 * shape.feet + 3 * shape.hands + 8, 1, 1.0);

    let mut rows: Vec<Vec<Row>> = vec![Vec::new(); 6];
    let full = |qdd: &[f64], f: &[f64]| DVector::from_iterator(n, qdd.iter().chain(f).map(|v| round6(*v)));
    let unit = |len: usize, i: usize, v: f64| {
        let mut e = vec![0.0; len];
        e[i] = v;
        e
    };
    let equality = |a: DVector<f64>, offset: f64, drift: f64| {
        let b = round6(a.dot(&x0) + offset);
        (a, b, b, round6(drift))
    };
    let zeros_f = vec![0.0; nf];
    let zeros_q = vec![0.0; nv];
    // Level 0: base dynamics M_b qdd - J_b^T f = h_b (f in 100 N).
    for i in 0..6 {
        let a = full(mass.row(i).transpose().as_slice(), (-100.0 * jc.column(i)).as_slice());
        rows[0].push(equality(a, 0.0, 0.0));
    }
    // Friction pyramids (mu = 0.7) and unilaterality, 5 per contact point.
    for c in 0..points {
        for (t, sign) in [(0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0)] {
            let mut f = unit(nf, 3 * c + t, sign);
            f[3 * c + 2] = -0.7;
            rows[0].push((full(&zeros_q, &f), f64::NEG_INFINITY, 0.0, 0.0));
        }
        rows[0].push((full(&zeros_q, &unit(nf, 3 * c + 2, 1.0)), 0.05, f64::INFINITY, 0.0));
    }
    // Joint torque limits: tau_j = M_j qdd - J_j^T f + h_j within +-limit.
    for j in 6..nv {
        let a = full(mass.row(j).transpose().as_slice(), (-100.0 * jc.column(j)).as_slice());
        let limit = round6(a.dot(&x0).abs() * 1.3 + 20.0);
        rows[0].push((a, -limit, limit, 0.0));
    }
    // Level 1: contact accelerations (6 per foot, 3 per hand), joint acceleration limits.
    for r in 0..6 * shape.feet {
        rows[1].push(equality(full(rigid.row(r).transpose().as_slice(), &zeros_f), 0.0, 0.2 * drifts[r]));
    }
    for r in 0..3 * shape.hands {
        let a = full(jc.row(12 * shape.feet + r).transpose().as_slice(), &zeros_f);
        rows[1].push(equality(a, 0.0, 0.2 * drifts[6 * shape.feet + r]));
    }
    for j in 0..shape.acc_limited {
        rows[1].push((full(&unit(nv, 6 + j, 1.0), &zeros_f), -5.0, 5.0, 0.0));
    }
    // Level 2: ZMP in the support polygon, an operational task (target out of reach of the limits).
    for i in 0..4 {
        let a = full(&zeros_q, zmp.row(i).transpose().as_slice());
        let v = a.dot(&x0);
        rows[2].push((a, f64::NEG_INFINITY, round6(v + 0.5), 0.0));
    }
    let d0 = 6 * shape.feet + 3 * shape.hands;
    for i in 0..6 {
        rows[2].push(equality(full(task.row(i).transpose().as_slice(), &zeros_f), 2.0, 1.5 * drifts[d0 + i]));
    }
    // Level 3: posture band on the last joints.
    for j in nv - shape.posture..nv {
        rows[3].push((full(&unit(nv, j, 1.0), &zeros_f), -0.3, 0.3, 0.0));
    }
    // Level 4: gaze.
    if shape.gaze {
        for i in 0..2 {
            rows[4].push(equality(full(gaze.row(i).transpose().as_slice(), &zeros_f), 1.0, drifts[d0 + 6 + i]));
        }
    }
    // Level 5: normal-force band of the hands.
    for hnd in 0..shape.hands {
        let c = 4 * shape.feet + hnd;
        rows[5].push((full(&zeros_q, &unit(nf, 3 * c + 2, 1.0)), 0.2, 0.6, 0.0));
    }
    let mut levels = Vec::new();
    let mut drift = Vec::new();
    for level in rows.into_iter().filter(|r| !r.is_empty()) {
        let m = level.len();
        levels.push(Level::new(
            DMatrix::from_fn(m, n, |i, j| level[i].0[j]),
            DVector::from_fn(m, |i, _| level[i].1),
            DVector::from_fn(m, |i, _| level[i].2),
        ));
        drift.push(DVector::from_fn(m, |i, _| level[i].3));
    }
    let h = Hierarchy::new(n, levels).expect("generated problems are valid");
    CorpusProblem::new(name.to_string(), h, drift, 200.0)
}

/// The corpus committed with this crate.
pub fn default_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("benches").join("data")
}

/// Every `*.json` problem of `dir`, sorted by file name.
pub fn load_dir(dir: &Path) -> Result<Vec<CorpusProblem>, CorpusError> {
    let io = |source| CorpusError::Io {
        path: dir.to_path_buf(),
        source,
    };
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(io)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    paths.sort();
    paths
        .iter()
        .map(|p| {
            let text = std::fs::read_to_string(p).map_err(|source| CorpusError::Io {
                path: p.clone(),
                source,
            })?;
            CorpusProblem::from_json(&text)
        })
        .collect()
}

/// Timing statistics of one solver on one problem, in microseconds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Timing {
    /// `hqp.active_set.cold`, `hqp.active_set.warm` or `hqp.clarabel`.
    pub name: String,
    /// The corpus problem.
    pub model: String,
    pub size: Size,
    pub mean_us: f64,
    pub median_us: f64,
    pub p99_us: f64,
    pub n: usize,
}

fn stats(name: &str, p: &CorpusProblem, mut us: Vec<f64>) -> Timing {
    us.sort_by(f64::total_cmp);
    let n = us.len();
    Timing {
        name: name.to_string(),
        model: p.name.clone(),
        size: p.size(),
        mean_us: us.iter().sum::<f64>() / n as f64,
        median_us: us[n / 2],
        p99_us: us[((n as f64 * 0.99) as usize).min(n - 1)],
        n,
    }
}

/// Times `repetitions` solves of every problem: native cold (reset before
/// each solve, tick 0), native warm (ticks 1, 2, ... of the drifting
/// sequence, each warm-started from the previous one), and the clarabel
/// cascade (`repetitions / 10 + 1` solves, it is slow).
pub fn bench_corpus(problems: &mut [CorpusProblem], repetitions: usize) -> Result<Vec<Timing>, HqpError> {
    let repetitions = repetitions.max(1);
    let mut out = Vec::new();
    for p in problems.iter_mut() {
        let mut solver = ActiveSetSolver::new(Options::default());
        p.set_tick(0);
        solver.solve(&p.hierarchy)?;
        let mut cold = Vec::with_capacity(repetitions);
        for _ in 0..repetitions {
            solver.reset();
            let t = Instant::now();
            solver.solve(&p.hierarchy)?;
            cold.push(t.elapsed().as_secs_f64() * 1e6);
        }
        let mut warm = Vec::with_capacity(repetitions);
        for tick in 1..=repetitions {
            p.set_tick(tick);
            let t = Instant::now();
            solver.solve(&p.hierarchy)?;
            warm.push(t.elapsed().as_secs_f64() * 1e6);
        }
        p.set_tick(0);
        let mut reference = Vec::new();
        for _ in 0..repetitions / 10 + 1 {
            let t = Instant::now();
            cascade::solve(&p.hierarchy, &Options::default())?;
            reference.push(t.elapsed().as_secs_f64() * 1e6);
        }
        out.push(stats("hqp.active_set.cold", p, cold));
        out.push(stats("hqp.active_set.warm", p, warm));
        out.push(stats("hqp.clarabel", p, reference));
    }
    Ok(out)
}

/// The hard ticks under `dir` (`benches/data/hard`, written by the
/// `dump_hierarchies hard` example of `contactgym-sim`): one directory per
/// event (push, touch, release), sorted by name, its ticks in order, the first
/// the lead-in before the event.
pub fn load_hard(dir: &Path) -> Result<Vec<(String, Vec<CorpusProblem>)>, CorpusError> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|source| CorpusError::Io { path: dir.to_path_buf(), source })?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    dirs.iter().map(|d| Ok((d.file_name().unwrap_or_default().to_string_lossy().into_owned(), load_dir(d)?))).collect()
}

/// Times the hard ticks of `windows` ([`load_hard`]), `repetitions` replays
/// of each: `hqp.hard.warm`, each window replayed in order as the controller
/// runs it (the lead-in solved cold and not timed, every hard tick
/// warm-started from the tick before), and `hqp.hard.cold`, every hard tick
/// from a reset. One record per window (`model` its name, `size` its first
/// hard tick's) and one over all (`model` `hard`). With `updates` off
/// ([`Options::factorization_updates`]) the names end in `.refactorize`: the
/// algorithm that refactorizes at every active-set change, for comparison.
pub fn bench_hard(windows: &[(String, Vec<CorpusProblem>)], repetitions: usize, updates: bool) -> Result<Vec<Timing>, HqpError> {
    let options = Options { factorization_updates: updates, ..Options::default() };
    let suffix = if updates { "" } else { ".refactorize" };
    let (mut all_cold, mut all_warm) = (Vec::new(), Vec::new());
    let mut out = Vec::new();
    for (name, ticks) in windows.iter().filter(|(_, t)| t.len() > 1) {
        let (mut cold, mut warm) = (Vec::new(), Vec::new());
        let mut solver = ActiveSetSolver::new(options.clone());
        let mut fresh = ActiveSetSolver::new(options.clone());
        for _ in 0..repetitions.max(1) {
            solver.reset();
            solver.solve(&ticks[0].hierarchy)?;
            for p in &ticks[1..] {
                let t = Instant::now();
                solver.solve(&p.hierarchy)?;
                warm.push(t.elapsed().as_secs_f64() * 1e6);
                fresh.reset();
                let t = Instant::now();
                fresh.solve(&p.hierarchy)?;
                cold.push(t.elapsed().as_secs_f64() * 1e6);
            }
        }
        all_cold.extend_from_slice(&cold);
        all_warm.extend_from_slice(&warm);
        let mut p = ticks[1].clone();
        p.name = name.clone();
        out.push(stats(&format!("hqp.hard.cold{suffix}"), &p, cold));
        out.push(stats(&format!("hqp.hard.warm{suffix}"), &p, warm));
    }
    if let Some((_, ticks)) = windows.iter().find(|(_, t)| t.len() > 1) {
        let mut p = ticks[1].clone();
        p.name = "hard".to_string();
        out.push(stats(&format!("hqp.hard.cold{suffix}"), &p, all_cold));
        out.push(stats(&format!("hqp.hard.warm{suffix}"), &p, all_warm));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Status;

    #[test]
    fn committed_corpus_round_trips_and_is_controller_shaped() {
        let problems = load_dir(&default_dir()).unwrap();
        assert_eq!(problems.len(), 3);
        for p in &problems {
            let s = p.size();
            assert!((60..=90).contains(&s.n), "{}: {s}", p.name);
            assert!((18..=30).contains(&s.equalities), "{}: {s}", p.name);
            assert!((60..=120).contains(&s.inequalities), "{}: {s}", p.name);
            assert!((4..=6).contains(&s.levels), "{}: {s}", p.name);
            assert_eq!(&CorpusProblem::from_json(&p.to_json()).unwrap(), p);
        }
    }

    #[test]
    fn corpus_sequences_solve_and_use_inequalities() {
        let mut problems = load_dir(&default_dir()).unwrap();
        for p in &mut problems {
            let mut solver = ActiveSetSolver::new(Options::default());
            for t in 0..20 {
                p.set_tick(t);
                let s = solver.solve(&p.hierarchy).unwrap();
                assert_eq!(s.status, Status::Optimal, "{} tick {t}", p.name);
                let active_inequalities = s
                    .active_set
                    .levels
                    .iter()
                    .flatten()
                    .filter(|a| matches!(a, crate::Activity::Lower | crate::Activity::Upper))
                    .count();
                assert!(active_inequalities > 0, "{}: no inequality is active", p.name);
            }
        }
    }

    #[test]
    fn backends_agree_on_the_corpus() {
        let mut problems = load_dir(&default_dir()).unwrap();
        for p in &mut problems {
            for t in [0, 37] {
                p.set_tick(t);
                let native = crate::solve(&p.hierarchy, crate::Backend::ActiveSet, &Options::default()).unwrap();
                let reference = cascade::solve(&p.hierarchy, &Options::default()).unwrap();
                assert_eq!(reference.status, Status::Optimal);
                let scale = p.hierarchy.scale() * (1.0 + reference.x.amax());
                for (a, b) in native.slack_norms().iter().zip(reference.slack_norms()) {
                    assert!((a - b).abs() <= 1e-6 * scale, "{} tick {t}: {a} vs {b}", p.name);
                }
            }
        }
    }

    #[test]
    fn bench_corpus_reports_every_solver() {
        let mut problems = load_dir(&default_dir()).unwrap();
        problems.truncate(1);
        let timings = bench_corpus(&mut problems, 3).unwrap();
        let names: Vec<&str> = timings.iter().map(|t| t.name.as_str()).collect();
        assert_eq!(names, ["hqp.active_set.cold", "hqp.active_set.warm", "hqp.clarabel"]);
        assert!(timings.iter().all(|t| t.median_us > 0.0 && t.n > 0 && t.p99_us >= t.median_us));
    }
}
