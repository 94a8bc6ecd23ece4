//! Experiment C of Saab et al. (seed 002), "reach the wall", at the environment's
//! rates (control 10 ms, physics 5 ms, no self-collisions, forces first, failed
//! ticks unbounded), with the effort-scaled armature `1e-3 N m -> kg m^2`
//! ([`contactgym_control::effort_scaled_armature`]) in both simulator and controller.
//!
//! Measured (release; `explore` with `WC_ARM=0` for the armature-free figures):
//!
//! | push (chest, 0.2 s) | armature 0 | armature 1e-3 |
//! |---|---|---|
//! | none, 3 s | CoM error 0.04 mm | 0.013 mm |
//! | 70 N | recovered, CoM peak 8 mm | recovered, 8 mm |
//! | 100 N | recovered, 29 infeasible ticks (52), CoM peak 69 mm | recovered, 0 infeasible ticks, 12 mm |
//! | 200 N | falls at 1.38 s, then diverges at 3.17 s (wrist yaw) | falls at 2.74 s, no divergence in 3 s |
//!
//! The catch (both hands on the wall, four-contact stance) is NOT met yet, at
//! 10/5 ms nor at 2/1 ms: see `catch_on_the_wall` (ignored) and its reason.
//!
//! `sweep` (armature 1e-3, default stack and reach options, push 0.2 s, 3.5 s run):
//! 100 and 150 N are recovered at every d in {0.8, 1.0, 1.2} (with or without the
//! reach, whose hands then do not touch); 200 N falls at 2.7-3.0 s without
//! divergence (no reach); 250 N falls at 1.2 s (d 1.0, 1.2) or 2.4 s (d 0.8), and the
//! sim diverges 0.6-1.3 s after the fall at d 0.8, 1.0. With the reach, one hand (two at
//! d 1.0, 250 N) touches, no four-contact stance is reached, and the sim diverges
//! after the touch in 5 of 6 cases.
//!
//! `explore` is a diagnosis harness driven by environment variables (`WC_D`
//! wall distance, `WC_F` push N, `WC_T` push s, `WC_REACH=1` reach with both hands
//! right after the push, `WC_H` horizon s, `WC_CDT`/`WC_PDT` rates, `WC_ARM`
//! armature factor, `WC_COMZ=1` keep only the CoM height task while reaching,
//! `WC_NOCOM=1` drop the CoM task while reaching, `WC_NS` reach normal speed,
//! `WC_LINF` reach far-field gain, `WC_EVERY` print period in ticks):
//! `cargo test --release -p contactgym-sim --test wall_catch -- --ignored --nocapture explore`.

use std::sync::Arc;

use contactgym_control::{ContactSpec, ControlStatus, OptionKind};
use contactgym_dynamics::spatial::Se3;
use contactgym_dynamics::{com, Data, Model};
use contactgym_sim::{Contactee, Episode, EpisodeParams, EpisodeStatus, Scene};
use nalgebra::{Matrix3, Vector3};

fn humanoid() -> Arc<Model> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/humanoid/humanoid.urdf");
    Arc::new(Model::from_urdf_file(path, true).expect("humanoid loads"))
}

fn env_params() -> EpisodeParams {
    let get = |k: &str, d: f64| std::env::var(k).ok().and_then(|s| s.parse().ok()).unwrap_or(d);
    let mut p = EpisodeParams { control_dt: get("WC_CDT", 0.01), physics_dt: get("WC_PDT", 0.005), failed_ticks: 100_000, ..Default::default() };
    p.sim.self_collisions = false;
    p.controller.forces_first = true;
    p.sim.armature = contactgym_control::effort_scaled_armature(&humanoid(), get("WC_ARM", ARMATURE));
    p
}

/// Armature per N m of effort limit (kg m^2 per N m).
const ARMATURE: f64 = 1e-3;

fn wall_scene(d: f64) -> Scene {
    Scene::from_toml_str(&format!(
        "name=\"w\"\n[floor]\nfriction=0.8\n[[wall]]\ndistance={d}\nheight=2.0\nyaw=0.0\nwidth=2.0\nthickness=0.1\nfriction=0.7\n"
    ))
    .unwrap()
}

/// A pad pose on the plane x = `x` (pad z, the outward normal, along +x; pad x up).
fn wall_target(x: f64, y: f64, z: f64) -> Se3 {
    Se3::new(Matrix3::new(0.0, 0.0, 1.0, 0.0, -1.0, 0.0, 1.0, 0.0, 0.0), Vector3::new(x, y, z))
}

#[derive(Clone, Debug, Default)]
struct Outcome {
    /// Time the fall was detected (base low or a non-foot link on the floor).
    fell: Option<f64>,
    diverged: Option<(f64, String)>,
    touches: Vec<(String, f64)>,
    /// Time the robot was stable on four contacts for 0.5 s.
    stable4: Option<f64>,
    /// Time stable on the feet (both feet, CoM speed < 0.05 for 0.5 s) with no hand contact.
    stable2: Option<f64>,
    infeasible_ticks: usize,
    max_com_err: f64,
    min_base_z: f64,
}

fn run(model: &Arc<Model>, d: f64, force: f64, duration: f64, reach: bool, horizon: f64, verbose: bool) -> Outcome {
    let mut ep = Episode::new(model.clone(), &wall_scene(d), env_params()).unwrap();
    let mut out = Outcome { min_base_z: f64::INFINITY, ..Default::default() };
    let dt = ep.params().control_dt;
    ep.step((0.3 / dt).round() as usize);
    let c0 = ep.records().com.last().copied().unwrap();
    let chest = model.body_id("chest").unwrap();
    if force > 0.0 {
        ep.push(chest, Vector3::zeros(), Vector3::new(force, 0.0, 0.0), duration).unwrap();
    }
    let mut reached = false;
    let feet: Vec<usize> = ["l_sole", "r_sole"].iter().map(|f| model.frames[model.frame_id(f).unwrap()].body).collect();
    let hands: Vec<usize> = ["l_gripper_pad", "r_gripper_pad"].iter().map(|f| model.frames[model.frame_id(f).unwrap()].body).collect();
    let floor = ep.world().surface_id("floor").unwrap();
    let mut data = Data::new(model);
    let mut com_prev = None;
    let mut still_since: Option<f64> = None;
    let t_push_end = ep.time() + duration;
    let n = (horizon / dt).round() as usize;
    for k in 0..n {
        if reach && !reached && ep.time() >= t_push_end - 1e-9 {
            reached = true;
            if let Some(ns) = std::env::var("WC_NS").ok().and_then(|s| s.parse().ok()) {
                ep.controller_mut().option_params.normal_speed = ns;
            }
            if let Some(g) = std::env::var("WC_LINF").ok().and_then(|s| s.parse().ok()) {
                ep.controller_mut().option_params.reach_gain = (450.0, g, 10.0);
            }
            if std::env::var("WC_COMZ").is_ok() {
                let mut task = ep.controller().task("com").unwrap().clone();
                if let contactgym_control::TaskKind::Com { mask, .. } = &mut task.kind {
                    *mask = [false, false, true];
                }
                ep.controller_mut().update_task(task).unwrap();
            }
            if std::env::var("WC_NOCOM").is_ok() {
                ep.controller_mut().remove_task("com").unwrap();
            }
            for (side, y) in [("l", 0.25), ("r", -0.25)] {
                let frame = format!("{side}_gripper_pad");
                let pad = model.frame_id(&frame).unwrap();
                let spec = ContactSpec::rectangle(&format!("{side}_hand"), pad, Se3::identity(), 0.05, 0.05, 0.7);
                ep.controller_mut()
                    .start_option(OptionKind::Reach { frame, target: wall_target(d, y, 1.15), approach: 0.1, contact: spec }, 20, 4.0)
                    .unwrap();
            }
        }
        let st = ep.step(1).clone();
        if let EpisodeStatus::Diverged { time, what } = &st {
            out.diverged = Some((*time, what.clone()));
            break;
        }
        if !st.is_running() {
            out.diverged = Some((ep.time(), format!("{st:?}")));
            break;
        }
        if ep.records().status.last() != Some(&0) {
            out.infeasible_ticks += 1;
        }
        for (id, ev) in ep.controller_mut().drain_option_events() {
            out.touches.push((format!("option{id} {ev:?}"), ep.time()));
        }
        let q = ep.q().clone();
        let t = ep.time();
        out.min_base_z = out.min_base_z.min(q[2]);
        let on_floor_other = ep.world().contacts().iter().any(|lc| {
            lc.touching && !feet.contains(&lc.body) && !hands.contains(&lc.body) && lc.points.iter().any(|p| p.other == Contactee::Surface(floor))
        });
        if out.fell.is_none() && (q[2] < 0.55 || on_floor_other) {
            out.fell = Some(t);
        }
        let c = com::com(model, &mut data, q.as_slice()).unwrap();
        out.max_com_err = out.max_com_err.max((c - Vector3::new(c0[0], c0[1], c0[2])).norm());
        let speed = com_prev.map(|p: Vector3<f64>| (c - p).norm() / dt).unwrap_or(0.0);
        com_prev = Some(c);
        let feet_down = feet.iter().all(|&b| ep.world().is_touching(b));
        let hands_on = ep.controller().has_contact("l_hand") && ep.controller().has_contact("r_hand");
        let hands_touch = hands.iter().all(|&b| ep.world().is_touching(b));
        if speed < 0.05 && feet_down && t > t_push_end + 0.1 {
            let s = *still_since.get_or_insert(t);
            if t - s >= 0.5 {
                if hands_on && hands_touch && out.stable4.is_none() && out.fell.is_none() {
                    out.stable4 = Some(t);
                }
                if !hands_on && out.stable2.is_none() && out.fell.is_none() {
                    out.stable2 = Some(t);
                }
            }
        } else {
            still_since = None;
        }
        let every = std::env::var("WC_EVERY").ok().and_then(|s| s.parse().ok()).unwrap_or(5usize);
        if verbose && k % every == 0 {
            let (imax, vmax) = ep.v().iter().enumerate().map(|(i, x)| (i, x.abs())).fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
            let o = ep.controller().output();
            let st = match &o.status {
                Some(ControlStatus::Ok) => "ok".to_string(),
                Some(ControlStatus::Infeasible { level }) => format!("inf {level}"),
                s => format!("{s:?}"),
            };
            let touching: Vec<&str> =
                ep.world().contacts().iter().filter(|l| l.touching).map(|l| model.bodies[l.body].name.as_str()).collect();
            let (jt, tmax) = o.tau.iter().enumerate().map(|(i, x)| (i, x.abs())).fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
            let sl: Vec<String> = o.level_names.iter().zip(&o.slacks).filter(|(_, s)| **s > 1e-6).map(|(n, s)| format!("{}={s:.2}", &n[..n.len().min(14)])).collect();
            println!("   tau max {tmax:.1}@{jt} qdd max {:.1} slacks {sl:?}", o.ddq.amax());
            println!(
                "t {t:.2} z {:.3} com ({:.3} {:.3} {:.3}) |c'| {speed:.3} vmax {vmax:.1}@{imax} {st} contacts {:?} touching {touching:?}",
                q[2], c.x, c.y, c.z, o.contact_names
            );
        }
    }
    out
}

/// Exploration: `WC_D`, `WC_F`, `WC_T`, `WC_REACH`, `WC_H` from the environment.
#[test]
#[ignore = "exploration harness"]
fn explore() {
    let get = |k: &str, d: f64| std::env::var(k).ok().and_then(|s| s.parse().ok()).unwrap_or(d);
    let model = humanoid();
    let o = run(&model, get("WC_D", 1.0), get("WC_F", 200.0), get("WC_T", 0.2), get("WC_REACH", 0.0) > 0.5, get("WC_H", 3.0), true);
    println!("{o:?}");
}

/// Pushes and no reach: the standing controller alone.
#[test]
fn standing_small_push_large_push() {
    let model = humanoid();
    // 1. No push: stands 3 s.
    let o = run(&model, 1.0, 0.0, 0.2, false, 3.0, false);
    println!("no push: {o:?}");
    assert!(o.diverged.is_none() && o.fell.is_none(), "{o:?}");
    assert!(o.max_com_err < 5e-3, "CoM error {}", o.max_com_err);
    assert_eq!(o.infeasible_ticks, 0);
    // 2. A moderate push (70 N x 0.2 s) is recovered without reaching.
    let o = run(&model, 1.0, 70.0, 0.2, false, 3.0, false);
    println!("70 N: {o:?}");
    assert!(o.diverged.is_none() && o.fell.is_none(), "{o:?}");
    assert!(o.stable2.is_some(), "back at rest on both feet: {o:?}");
    assert!(o.max_com_err > 2e-3 && o.max_com_err < 0.05, "the push moved the CoM, not too far: {o:?}");
    // 3. A large push (200 N x 0.2 s: the capture point leaves the support) makes it fall,
    // and the simulation does not diverge before the fall is detectable.
    let o = run(&model, 1.0, 200.0, 0.2, false, 3.0, false);
    println!("200 N: {o:?}");
    let fell = o.fell.expect("the robot falls");
    if let Some((t, what)) = &o.diverged {
        assert!(*t > fell, "diverged ({what}) at {t} before the fall at {fell}");
    }
    assert!(o.stable2.is_none());
}

/// 4. The large push with both hands reaching right after it: both hands touch the
/// wall, the contacts are added, the robot ends stable on four contacts.
#[test]
#[ignore = "not met: the reach is slower than the fall (arm joints at their 4-6 rad/s velocity limits); the head reaches the wall with the first hand and the sim diverges after the touch"]
fn catch_on_the_wall() {
    let model = humanoid();
    let o = run(&model, 1.0, 200.0, 0.2, true, 3.5, false);
    println!("200 N, reach: {o:?}");
    assert!(o.diverged.is_none(), "{o:?}");
    assert!(o.touches.iter().filter(|(e, _)| e.ends_with("Touch")).count() == 2, "{o:?}");
    assert!(o.stable4.is_some(), "{o:?}");
}

/// 5. Sweep over wall distances and push sizes (prints a table).
#[test]
#[ignore = "long sweep (~1 min release); prints the outcomes"]
fn sweep() {
    let model = humanoid();
    for d in [0.8, 1.0, 1.2] {
        for f in [100.0, 150.0, 200.0, 250.0] {
            for reach in [false, true] {
                let o = run(&model, d, f, 0.2, reach, 3.5, false);
                println!(
                    "d {d:.1} F {f:>5.0} reach {reach:5}: fell {:?} diverged {:?} touches {} stable4 {:?} stable2 {:?} infeasible {}",
                    o.fell,
                    o.diverged.as_ref().map(|x| x.0),
                    o.touches.iter().filter(|(e, _)| e.ends_with("Touch")).count(),
                    o.stable4,
                    o.stable2,
                    o.infeasible_ticks
                );
            }
        }
    }
}
