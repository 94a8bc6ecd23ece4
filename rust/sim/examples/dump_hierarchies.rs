//! Records the HQP hierarchies of a disturbed closed-loop episode for the
//! `contactgym-hqp` benchmarks and tests.
//!
//! The episode runs at the environments' rates (control 10 ms, physics 5 ms, no
//! self-collisions, `forces_first`): 0.5 s of standing, then a forward push of
//! 100 N for 0.2 s at the chest, then the recovery. Every tick's hierarchy
//! (`Controller::hierarchy`) is kept with the tick's wall time and active-set
//! changes; the example prints the distribution and writes a window of
//! *consecutive* ticks around the most expensive ones (plus a window of ordinary
//! quiet-standing ticks), one directory per window (`push_forward/`,
//! `standing/`) and one file per tick in the corpus JSON format of
//! `contactgym_hqp::corpus` (`{name, n, period, levels: [{a, lb, ub, drift}]}`,
//! infinite bounds `null`, zero drift). Consecutive ticks matter: the solver is
//! warm-started from the previous tick's active set, and a replay in file order
//! does the same (the first file of a window is the cold lead-in).
//!
//! ```sh
//! CARGO_TARGET_DIR=target-hqp cargo run --release -p contactgym-sim --example dump_hierarchies -- [OUT_DIR] [WINDOW]
//! CARGO_TARGET_DIR=target-hqp cargo run --release -p contactgym-sim --example dump_hierarchies -- hard [OUT_DIR]
//! ```
//!
//! `OUT_DIR` defaults to `rust/hqp/benches/data/sequences`; `WINDOW` (ticks per
//! window, default 10) bounds the file sizes. With `OUT_DIR` = `-` nothing is
//! written (statistics only).
//!
//! `hard`: the *hard ticks* of a WallReach-v0 episode (the environment's recipe, as
//! `wall_reach_profile`: armature 3e-3 per N m, reach gain kp 300, 5 cm approach,
//! wall 1.0 m ahead): 0.3 s of standing, a chest push of 180 N for 0.2 s as both
//! hands start reaching the wall, the hands' touches (both may land in one tick), and 0.5 s after the first
//! touch the release of the left hand. One window per event (`push/`,
//! `touch_<contacts>/`, `release/`, `OUT_DIR` defaulting to
//! `rust/hqp/benches/data/hard`): the tick before the event (the lead-in, solved
//! cold by a replay) and the [`HARD_TICKS`] ticks from the event on (the first
//! whose hierarchy has the contact made or broken).

use std::fmt::Write as _;
use std::sync::Arc;
use std::time::Instant;

use contactgym_control::{ContactSpec, ControllerParams, OptionKind};
use contactgym_dynamics::spatial::Se3;
use contactgym_dynamics::Model;
use contactgym_sim::{Episode, EpisodeParams, Scene, SimParams};
use nalgebra::{Matrix3, Vector3};

/// Ticks recorded from each event on, in `hard` mode.
const HARD_TICKS: usize = 5;

/// The humanoid's robot profile, `models/humanoid/humanoid.profile.toml`.
fn humanoid_profile() -> contactgym_control::RobotProfile {
    contactgym_control::RobotProfile::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/humanoid/humanoid.profile.toml")).expect("profile loads")
}


struct Tick {
    time: f64,
    wall_us: f64,
    solve_iterations: u32,
    /// `(n, [(A column-major, lb, ub)])`.
    hierarchy: (usize, Vec<(usize, Vec<f64>, Vec<f64>, Vec<f64>)>),
}

/// A number as JSON, exactly (the shortest text that parses back to it), `null`
/// if infinite. Not rounded: rounding would turn rows that are exactly
/// dependent (the contact rows of a rigid foot) into nearly dependent ones,
/// and the replay would no longer be the controller's problem.
fn num(out: &mut String, v: f64) {
    if !v.is_finite() {
        out.push_str("null");
    } else if v == 0.0 {
        out.push('0');
    } else {
        let _ = write!(out, "{v:e}");
    }
}

/// The corpus JSON text of one hierarchy (see `contactgym_hqp::corpus::CorpusProblem::to_json`).
fn to_json(name: &str, n: usize, levels: &[(usize, Vec<f64>, Vec<f64>, Vec<f64>)]) -> String {
    let mut s = String::new();
    let _ = write!(s, "{{\"name\":\"{name}\",\"n\":{n},\"period\":1.0,\"levels\":[");
    for (k, (m, a, lb, ub)) in levels.iter().enumerate() {
        if k > 0 {
            s.push(',');
        }
        s.push_str("{\"a\":[");
        for i in 0..*m {
            if i > 0 {
                s.push(',');
            }
            s.push('[');
            for j in 0..n {
                if j > 0 {
                    s.push(',');
                }
                num(&mut s, a[j * m + i]);
            }
            s.push(']');
        }
        s.push_str("],\"lb\":[");
        for (i, &v) in lb.iter().enumerate() {
            if i > 0 {
                s.push(',');
            }
            num(&mut s, v);
        }
        s.push_str("],\"ub\":[");
        for (i, &v) in ub.iter().enumerate() {
            if i > 0 {
                s.push(',');
            }
            num(&mut s, v);
        }
        s.push_str("],\"drift\":[");
        for i in 0..*m {
            if i > 0 {
                s.push(',');
            }
            s.push('0');
        }
        s.push_str("]}");
    }
    s.push_str("]}");
    s
}

/// Steps `ep` one tick and keeps that tick's hierarchy.
fn record(ep: &mut Episode, ticks: &mut Vec<Tick>) -> contactgym_sim::EpisodeStatus {
    let t = ep.time();
    let start = Instant::now();
    let st = ep.step(1).clone();
    let wall_us = start.elapsed().as_secs_f64() * 1e6;
    let h = ep.controller().hierarchy();
    let levels = h.levels.iter().map(|l| (l.a.nrows(), l.a.as_slice().to_vec(), l.lb.as_slice().to_vec(), l.ub.as_slice().to_vec())).collect();
    let r = ep.records();
    ticks.push(Tick { time: t, wall_us, solve_iterations: *r.iterations.last().unwrap_or(&0), hierarchy: (h.n, levels) });
    st
}

/// Writes `ticks[range]` as the window `label` under `out_dir`; returns its size in bytes.
fn write_window(out_dir: &str, label: &str, ticks: &[Tick], range: std::ops::Range<usize>) -> usize {
    let dir = format!("{out_dir}/{label}");
    std::fs::create_dir_all(&dir).expect("output directory");
    let mut bytes = 0;
    for i in range {
        let t = &ticks[i];
        let name = format!("{label}_t{i:04}");
        let text = to_json(&name, t.hierarchy.0, &t.hierarchy.1);
        bytes += text.len();
        std::fs::write(format!("{dir}/{name}.json"), text).expect("write");
    }
    bytes
}

/// The `hard` mode (see the module documentation).
fn hard(model: Arc<Model>, out_dir: &str) {
    let mut params = EpisodeParams { control_dt: 0.01, physics_dt: 0.005, failed_ticks: 50, robustness_every: 10, ..Default::default() };
    params.sim.self_collisions = false;
    params.controller.forces_first = true;
    params.sim.armature = contactgym_control::effort_scaled_armature(&model, 3e-3);
    let d = 1.0;
    let scene = Scene::from_toml_str(&format!("name=\"w\"\n[floor]\nfriction=0.8\n[[wall]]\ndistance={d}\nheight=2.0\nyaw=0.0\nwidth=3.0\nthickness=0.1\nfriction=0.7\n")).expect("wall scene");
    let mut ep = Episode::new(model.clone(), &humanoid_profile(), &scene, params).expect("episode");
    let mut ticks: Vec<Tick> = Vec::new();
    for _ in 0..30 {
        record(&mut ep, &mut ticks);
    }
    let chest = model.body_id("chest").expect("chest body");
    ep.push(chest, Vector3::zeros(), Vector3::new(180.0, 0.0, 0.0), 0.2).expect("push");
    ep.supervisor_mut().options.params.reach_gain = (300.0, 300.0, 0.0);
    for t in ["com", "chest"] {
        let _ = ep.controller_mut().remove_task(t);
    }
    for (side, y) in [("l", 0.25), ("r", -0.25)] {
        let frame = format!("{side}_gripper_pad");
        let pad = model.frame_id(&frame).expect("gripper pad");
        let spec = ContactSpec::rectangle(&format!("{side}_hand"), pad, Se3::identity(), 0.05, 0.05, 0.7);
        let target = Se3::new(Matrix3::new(0.0, 0.0, 1.0, 0.0, -1.0, 0.0, 1.0, 0.0, 0.0), Vector3::new(d, y, 1.15));
        ep.supervisor_mut().start_option(OptionKind::Reach { frame, target, approach: 0.05, contact: spec }, 20, 3.0).expect("reach");
    }
    // Events: (label, first tick of the event). A contact made or broken
    // after tick i is in the hierarchy of tick i + 1 on.
    let mut events = vec![("push".to_string(), ticks.len())];
    let mut release_at = None;
    let names = |ep: &Episode| ep.controller().contacts().iter().map(|c| c.spec.name.clone()).collect::<Vec<_>>();
    for _ in 0..300 {
        let before = names(&ep);
        let st = record(&mut ep, &mut ticks);
        if !st.is_running() {
            println!("episode ended at t = {:.2} s: {st:?}", ep.time());
            break;
        }
        let i = ticks.len() - 1;
        let after = names(&ep);
        let made: Vec<&String> = after.iter().filter(|c| !before.contains(c)).collect();
        if !made.is_empty() {
            println!("tick {i}: contacts {before:?} -> {after:?}");
            events.push((format!("touch_{}", made.iter().map(|c| c.as_str()).collect::<Vec<_>>().join("_")), i + 1));
            release_at.get_or_insert(i + 50);
        } else if after.len() < before.len() {
            println!("tick {i}: contacts {before:?} -> {after:?}");
            events.push(("release".to_string(), i + 1));
        }
        if release_at == Some(i) {
            ep.supervisor_mut().start_option(OptionKind::Release { contact: "l_hand".to_string() }, 20, 1.0).expect("release");
        }
        if events.last().is_some_and(|e| e.0 == "release") && i >= events.last().expect("events").1 + HARD_TICKS {
            break;
        }
    }
    for (label, e) in &events {
        let range = e - 1..(e + HARD_TICKS).min(ticks.len());
        let changes: u32 = ticks[range.clone()].iter().map(|t| t.solve_iterations).sum();
        let us: f64 = ticks[range.clone()].iter().map(|t| t.wall_us).sum();
        let bytes = if out_dir == "-" { 0 } else { write_window(out_dir, label, &ticks, range.clone()) };
        println!("{label}: ticks {range:?}, {changes} active-set changes, {us:.0} us of tick time, {} kB", bytes / 1000);
    }
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() as f64 * p) as usize).min(sorted.len() - 1)]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    if args.get(1).is_some_and(|a| a == "hard") {
        let model = Arc::new(Model::from_urdf_file(&format!("{root}/models/humanoid/humanoid.urdf"), true).expect("humanoid loads"));
        return hard(model, &args.get(2).cloned().unwrap_or_else(|| format!("{root}/rust/hqp/benches/data/hard")));
    }
    let out_dir = args.get(1).cloned().unwrap_or_else(|| format!("{root}/rust/hqp/benches/data/sequences"));
    let window: usize = args.get(2).map(|s| s.parse().expect("WINDOW is a tick count")).unwrap_or(10);

    let model = Arc::new(Model::from_urdf_file(&format!("{root}/models/humanoid/humanoid.urdf"), true).expect("humanoid loads"));
    let params = EpisodeParams {
        control_dt: 0.01,
        physics_dt: 0.005,
        sim: SimParams { self_collisions: false, ..Default::default() },
        controller: ControllerParams { forces_first: true, ..Default::default() },
        failed_ticks: 1000,
        ..Default::default()
    };
    let mut ep = Episode::new(model.clone(), &humanoid_profile(), &Scene::flat_floor(0.8), params).expect("episode");
    let chest = model.body_id("chest").expect("chest body");
    let (settle, push_s, after) = (50usize, 0.2, 200usize);
    let mut ticks: Vec<Tick> = Vec::new();
    for _ in 0..settle {
        record(&mut ep, &mut ticks);
    }
    ep.push(chest, Vector3::zeros(), Vector3::new(100.0, 0.0, 0.0), push_s).expect("push");
    for _ in 0..after {
        let st = record(&mut ep, &mut ticks);
        if !st.is_running() {
            println!("episode ended at t = {:.2} s: {st:?}", ep.time());
            break;
        }
    }
    let tick_us: Vec<f64> = ep.records().tick_time_us.clone();
    let mut sorted = tick_us.clone();
    sorted.sort_by(f64::total_cmp);
    let mean = sorted.iter().sum::<f64>() / sorted.len() as f64;
    let iters: Vec<u32> = ticks.iter().map(|t| t.solve_iterations).collect();
    println!(
        "{} ticks: controller tick median {:.0} us, mean {:.0} us, p90 {:.0} us, p99 {:.0} us, max {:.0} us; iterations max {}",
        sorted.len(),
        percentile(&sorted, 0.5),
        mean,
        percentile(&sorted, 0.9),
        percentile(&sorted, 0.99),
        sorted[sorted.len() - 1],
        iters.iter().max().unwrap()
    );
    for (i, t) in ticks.iter().enumerate() {
        if tick_us[i] > 1000.0 || i % 25 == 0 {
            let rows: usize = t.hierarchy.1.iter().map(|l| l.0).sum();
            println!(
                "tick {i:3} t={:.2}: controller {:8.0} us, step {:8.0} us, {:3} active-set changes, n = {}, {} levels, {rows} rows",
                t.time,
                tick_us[i],
                t.wall_us,
                t.solve_iterations,
                t.hierarchy.0,
                t.hierarchy.1.len()
            );
        }
    }
    if out_dir == "-" {
        return;
    }
    // The window of consecutive ticks with the most active-set changes (the
    // simulation is deterministic, the wall times on a shared machine are not),
    // and a quiet one before the push.
    let w = window.min(ticks.len());
    let cost = |s: usize| iters[s..s + w].iter().sum::<u32>();
    let worst = (0..=ticks.len() - w).max_by_key(|&a| (cost(a), usize::MAX - a)).unwrap();
    let quiet = settle.saturating_sub(w);
    for (label, start, len) in [("push_forward", worst, w), ("standing", quiet, w.min(4))] {
        let dir = format!("{out_dir}/{label}");
        let bytes = write_window(&out_dir, label, &ticks, start..start + len);
        let total: f64 = tick_us[start..start + len].iter().sum();
        let changes: u32 = iters[start..start + len].iter().sum();
        println!("{label}: ticks {start}..{} ({len}, {changes} active-set changes, {total:.0} us of controller time) -> {dir}, {} kB", start + len, bytes / 1000);
    }
}
