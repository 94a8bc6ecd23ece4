//! The closed loop: the controller in the loop of the rapier world (and of MuJoCo's:
//! the `mujoco_*` tests, with the same bounds), at the
//! default rates (control 2 ms, physics 1 ms, 1 substep): standing, pushes,
//! reaching and touching, consistency of prediction and simulation, bad input.
//!
//! Standing measures (CoM error, slip) start after the initial settling of the
//! feet (0.5 s: the robot starts with its soles exactly on the floor and rapier's
//! contacts sink in; the soles move up to ~2 mm during it).
//!
//! The default run keeps each test to a few simulated seconds (the dev profile runs
//! the loop at ~0.3x real time); `standing_60s` is the long version
//! (`cargo test --release -p contactgym-sim --test closed_loop -- --ignored --nocapture`).
//!
//! Consistency windows. The controller cannot predict what it does not model: the
//! initial settling of the feet into rapier's soft contacts (first 0.5 s), a push
//! (unknown external force) and the impact of a touch. The relative errors are
//! measured over windows that exclude those events plus 0.2 s after them, and are
//! `sum |f_pred - f_sim| / sum |f_sim|` over (tick, contact) rows for the normal
//! forces, and for qdd the per-tick median of `|qdd_pred - qdd_sim| / |qdd_sim|`
//! (Euclidean norms over all nv rows) and the mean over ticks of the same ratio
//! (`qdd_rel_tick_mean`), both asserted <= 5 %: standing 4.4 % (median 4.3 %; 0.5-3.5 s,
//! the robot coming to rest; fully at rest, over `standing_60s`, |qdd_sim| is 4e-4 rad/s^2
//! and |qdd_pred - qdd_sim| 3e-5: noise against noise, per-tick ratios ~1, not asserted),
//! after the forward push 2.6 %, after the sideways push 3.7 %, reaching 3.0 %.
//! The ratio of means `mean_t |qdd_pred - qdd_sim| / mean_t |qdd_sim|` is printed
//! too (7.8 % standing, where `|qdd_sim|` is 0.008 rad/s^2 on average; 2.2 %
//! forward, 5.7 % sideways, 13 % reaching, where a few ticks of re-solves weigh).
//! These figures rely on the HQP solving its least-norm level exactly
//! (`contactgym_hqp::least_norm`): a contact-force split off the least-norm point
//! moves the ankle torques by ~2 N m along the internal-force directions of the two
//! feet, which the rigid-contact model cannot see, and rapier's compliant sole
//! contacts rock the light feet (ankle-roll qdd +-100 rad/s^2, decaying over ~20
//! ticks). See `examples/consistency_probe.rs` and the crate README.

use std::sync::Arc;

use contactgym_control::{ContactSpec, ControlStatus, OptionEvent, OptionKind, TaskKind};
use contactgym_dynamics::kinematics::{forward_kinematics, frame_placement};
use contactgym_dynamics::spatial::Se3;
use contactgym_dynamics::{Data, Model};
use contactgym_sim::{Engine, Episode, EpisodeParams, EpisodeStatus, Scene};
use nalgebra::{Matrix3, Vector3};

/// The humanoid's robot profile, `models/humanoid/humanoid.profile.toml`.
fn humanoid_profile() -> contactgym_control::RobotProfile {
    contactgym_control::RobotProfile::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/humanoid/humanoid.profile.toml")).expect("profile loads")
}


fn humanoid() -> Arc<Model> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/humanoid/humanoid.urdf");
    Arc::new(Model::from_urdf_file(path, true).expect("humanoid loads"))
}

/// The default rates on `engine`.
fn params(engine: Engine) -> EpisodeParams {
    EpisodeParams { physics: engine, ..EpisodeParams::default() }
}

fn floor_episode(model: &Arc<Model>, engine: Engine) -> Episode {
    Episode::new(model.clone(), &humanoid_profile(), &Scene::flat_floor(0.8), params(engine)).unwrap()
}

fn ticks(ep: &Episode, seconds: f64) -> usize {
    (seconds / ep.params().control_dt).round() as usize
}

/// The controller's CoM target (the standing stack's "com" task).
fn com_target(ep: &Episode) -> Vector3<f64> {
    match &ep.controller().task("com").unwrap().kind {
        TaskKind::Com { target, .. } => *target,
        _ => unreachable!(),
    }
}

fn sole_positions(model: &Model, ep: &Episode) -> [Vector3<f64>; 2] {
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, ep.q().as_slice()).unwrap();
    ["l_sole", "r_sole"].map(|s| frame_placement(model, &data, model.frame_id(s).unwrap()).trans)
}

fn horizontal(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    ((a.x - b.x).powi(2) + (a.y - b.y).powi(2)).sqrt()
}

/// Initial settling of the feet into rapier's soft contacts, excluded from the
/// standing measures (the start-up, not the standing).
const SETTLE: f64 = 0.5;

/// Settles, then stands for `seconds`; returns (max CoM error, max sole slip) after the settling.
fn stand(model: &Arc<Model>, ep: &mut Episode, seconds: f64) -> (f64, f64) {
    ep.step(ticks(ep, SETTLE));
    let soles0 = sole_positions(model, ep);
    let target = com_target(ep);
    let (mut com_err, mut slip) = (0.0f64, 0.0f64);
    let chunk = ticks(ep, 0.1);
    let n = (seconds / 0.1).round() as usize;
    for _ in 0..n {
        let st = ep.step(chunk).clone();
        assert_eq!(st, EpisodeStatus::Running, "at t = {}", ep.time());
        let soles = sole_positions(model, ep);
        for k in 0..2 {
            slip = slip.max(horizontal(&soles[k], &soles0[k]));
        }
    }
    let r = ep.records();
    let from = ticks(ep, SETTLE);
    for c in &r.com[from..] {
        com_err = com_err.max((Vector3::new(c[0], c[1], c[2]) - target).norm());
    }
    (com_err, slip)
}

/// Stands `seconds` (>= 3) after the settling on `engine`: CoM within 5 mm, soles within
/// 1 mm, the consistency within 5 % over the 3 s after the settling.
fn standing(engine: Engine, seconds: f64) {
    let model = humanoid();
    let mut ep = floor_episode(&model, engine);
    let (com_err, slip) = stand(&model, &mut ep, seconds);
    // The consistency window: the 3 s after the settling, while the robot comes to rest.
    // Later, at rest, |qdd_sim| is ~1e-5 rad/s^2 (MuJoCo) and the ratio is noise over noise.
    let c = ep.consistency(ticks(&ep, SETTLE)..ticks(&ep, SETTLE + 3.0));
    println!("{engine:?}: standing {seconds} s (after {SETTLE} s settling): CoM error max {:.2} mm, sole slip max {:.3} mm; {c:?}", com_err * 1e3, slip * 1e3);
    assert!(com_err <= 5e-3, "CoM error {com_err}");
    assert!(slip <= 1e-3, "slip {slip}");
    assert!(c.normal_force_rel <= 0.05, "normal force relative error {}", c.normal_force_rel);
    assert!(c.qdd_rel_median <= 0.05, "qdd relative error (median) {}", c.qdd_rel_median);
    if engine == Engine::Mujoco {
        // MuJoCo's robot starts at rest (its contacts need no settling): |qdd_sim| is
        // ~2e-3 rad/s^2 on average over the window, and the mean of per-tick ratios is
        // dominated by ticks where it is ~1e-4 (noise over noise, 24 %); the ratio of
        // means is the measure that stays meaningful at rest.
        assert!(c.qdd_rel <= 0.05, "qdd relative error (ratio of means) {}", c.qdd_rel);
    } else {
        assert!(c.qdd_rel_tick_mean <= 0.05, "qdd relative error (mean over ticks) {}", c.qdd_rel_tick_mean);
    }
    assert!(c.zmp_err_mean <= 5e-3, "ZMP error {}", c.zmp_err_mean);
}

#[test]
fn standing_short() {
    standing(Engine::Rapier, 3.0);
}

#[test]
fn mujoco_standing_10s() {
    standing(Engine::Mujoco, 10.0);
}

#[test]
#[ignore = "long: 60 s of standing (run with --release --ignored)"]
fn standing_60s() {
    let model = humanoid();
    let mut ep = floor_episode(&model, Engine::Rapier);
    let t = std::time::Instant::now();
    let (com_err, slip) = stand(&model, &mut ep, 60.0);
    let wall = t.elapsed().as_secs_f64();
    let c = ep.consistency(ticks(&ep, SETTLE)..usize::MAX);
    println!("standing 60 s (after {SETTLE} s settling): CoM error max {:.3} mm, sole slip max {:.4} mm, wall {wall:.1} s (RTF {:.2}); {c:?}", com_err * 1e3, slip * 1e3, 60.0 / wall);
    assert!(com_err <= 5e-3, "CoM error {com_err}");
    assert!(slip <= 1e-3, "slip {slip}");
    assert!(c.normal_force_rel <= 0.05);
}

/// Pushes 50 N for 0.1 s at the chest; the robot recovers: CoM back within 5 mm of its
/// target, at rest, feet in place; the consistency over the recovery is within 5 %.
fn push_recovery(engine: Engine, direction: Vector3<f64>, label: &str) {
    let model = humanoid();
    let mut ep = floor_episode(&model, engine);
    ep.step(ticks(&ep, 0.5));
    let soles0 = sole_positions(&model, &ep);
    let target = com_target(&ep);
    let chest = model.body_id("chest").unwrap();
    let push_tick = ep.records().len();
    ep.push(chest, Vector3::zeros(), direction * 50.0, 0.1).unwrap();
    let mut peak = 0.0f64;
    for _ in 0..25 {
        assert!(ep.step(ticks(&ep, 0.1)).is_running(), "{label}: {:?}", ep.status());
        let c = ep.records().com.last().unwrap();
        peak = peak.max((Vector3::new(c[0], c[1], c[2]) - target).norm());
    }
    let c = ep.records().com.last().unwrap();
    let err = (Vector3::new(c[0], c[1], c[2]) - target).norm();
    let speed = ep.v().amax();
    let soles = sole_positions(&model, &ep);
    let slip = (0..2).map(|k| horizontal(&soles[k], &soles0[k])).fold(0.0, f64::max);
    // Recovery window: from 0.2 s after the push ended, 1 s long.
    let from = push_tick + ticks(&ep, 0.3);
    let cons = ep.consistency(from..from + ticks(&ep, 1.0));
    println!(
        "{engine:?}: push {label}: CoM peak {:.1} mm, after 2.5 s {:.2} mm, max |v| {speed:.4}, slip {:.3} mm; recovery {cons:?}",
        peak * 1e3,
        err * 1e3,
        slip * 1e3
    );
    assert!(peak > 2e-3, "{label}: the push moved the CoM ({peak})");
    assert!(err <= 5e-3, "{label}: CoM error after recovery {err}");
    assert!(speed < 0.1, "{label}: not at rest, max |v| = {speed}");
    assert!(slip <= 1e-3, "{label}: slip {slip}");
    assert!(cons.qdd_rel_median <= 0.05, "{label}: qdd relative error (median) {}", cons.qdd_rel_median);
    assert!(cons.normal_force_rel <= 0.05, "{label}: normal force relative error {}", cons.normal_force_rel);
    assert!(cons.qdd_rel_tick_mean <= 0.05, "{label}: qdd relative error (mean over ticks) {}", cons.qdd_rel_tick_mean);
}

#[test]
fn push_forward_recovers() {
    push_recovery(Engine::Rapier, Vector3::x(), "forward");
}

#[test]
fn push_sideways_recovers() {
    push_recovery(Engine::Rapier, Vector3::y(), "sideways");
}

#[test]
fn mujoco_push_forward_recovers() {
    push_recovery(Engine::Mujoco, Vector3::x(), "forward");
}

#[test]
fn mujoco_push_sideways_recovers() {
    push_recovery(Engine::Mujoco, Vector3::y(), "sideways");
}

/// A pad pose on the plane x = `x` (pad z, the outward normal, along +x; pad x up).
fn wall_target(x: f64, y: f64, z: f64) -> Se3 {
    Se3::new(Matrix3::new(0.0, 0.0, 1.0, 0.0, -1.0, 0.0, 1.0, 0.0, 0.0), Vector3::new(x, y, z))
}

/// The right hand reaches the wall 0.6 m ahead, the simulator detects the touch, the
/// controller adds the contact (Reach -> Touch), the CoM then leans towards the wall
/// beyond the toes so that the wall must carry force, and the robot stands on three
/// contacts; the wall force appears in both the controller and the simulator.
#[test]
fn reach_touch_and_stand_on_three_contacts() {
    reach_touch_and_stand(Engine::Rapier);
}

#[test]
fn mujoco_reach_touch_and_stand_on_three_contacts() {
    reach_touch_and_stand(Engine::Mujoco);
}

fn reach_touch_and_stand(engine: Engine) {
    let model = humanoid();
    let scene = Scene::from_toml_str(
        "name = \"wall_0.6\"\n[floor]\nfriction = 0.8\n[[wall]]\ndistance = 0.6\nheight = 2.0\nyaw = 0.0\nwidth = 2.0\nthickness = 0.1\nfriction = 0.7\n",
    )
    .unwrap();
    let mut ep = Episode::new(model.clone(), &humanoid_profile(), &scene, params(engine)).unwrap();
    ep.step(ticks(&ep, 0.2));
    let pad = model.frame_id("r_gripper_pad").unwrap();
    let wrist = model.frames[pad].body;
    let mut spec = ContactSpec::rectangle("r_hand", pad, Se3::identity(), 0.05, 0.05, 0.6);
    spec.ramp_time = 0.1;
    let reach = ep
        .supervisor_mut()
        .start_option(OptionKind::Reach { frame: "r_gripper_pad".into(), target: wall_target(0.6, -0.25, 1.0), approach: 0.1, contact: spec }, 20, 4.0)
        .unwrap();
    let start = ep.records().len();
    let mut touch_tick = None;
    for _ in 0..ticks(&ep, 4.0) {
        assert!(ep.step(1).is_running(), "{:?}", ep.status());
        let events = ep.supervisor_mut().drain_option_events();
        if !events.is_empty() {
            assert_eq!(events, vec![(reach, OptionEvent::Touch)]);
            touch_tick = Some(ep.records().len() - 1);
            break;
        }
    }
    let touch = touch_tick.expect("the hand touched the wall");
    assert!(ep.world().is_touching(wrist), "the simulator sees the wrist on the wall");
    assert!(ep.controller().has_contact("r_hand"));
    println!("{engine:?}: touch at t = {:.3} s", ep.records().time[touch]);
    // Consistency during the reach motion (after the settling, before the impact).
    let reach_cons = ep.consistency(start + ticks(&ep, 0.1)..touch.saturating_sub(ticks(&ep, 0.05)));
    println!("{engine:?}: reaching: {reach_cons:?}");

    // Let the contact ramp in, then lean: move the CoM target 15 cm towards the wall over 2 s.
    ep.step(ticks(&ep, 0.3));
    let c0 = com_target(&ep);
    let lean = Vector3::new(0.15, -0.03, 0.0);
    let n = ticks(&ep, 2.0);
    for k in 1..=n {
        let s = k as f64 / n as f64;
        let s = s * s * (3.0 - 2.0 * s);
        let mut task = ep.controller().task("com").unwrap().clone();
        if let TaskKind::Com { target, .. } = &mut task.kind {
            *target = c0 + lean * s;
        }
        ep.controller_mut().update_task(task).unwrap();
        assert!(ep.step(1).is_running(), "{:?}", ep.status());
    }
    // Hold on three contacts.
    let hold = ep.records().len() + ticks(&ep, 0.5);
    ep.step(ticks(&ep, 1.5));
    assert!(ep.status().is_running(), "{:?}", ep.status());
    let out = ep.controller().output();
    assert_eq!(out.contact_names.len(), 3, "{:?}", out.contact_names);
    assert_eq!(out.status, Some(ControlStatus::Ok));
    let r = ep.records();
    let hand = r.contact_names.iter().position(|n| n == "r_hand").unwrap() as u16;
    let (mut fp, mut fs, mut rows) = (0.0, 0.0, 0);
    for i in 0..r.contact_tick.len() {
        if r.contact_tick[i] as usize >= hold && r.contact_id[i] == hand {
            fp += r.normal_force_pred[i];
            fs += r.normal_force_sim[i];
            rows += 1;
        }
    }
    let (fp, fs) = (fp / rows as f64, fs / rows as f64);
    let hold_cons = ep.consistency(hold..usize::MAX);
    let c = ep.records().com.last().unwrap();
    println!("{engine:?}: three contacts: wall normal force controller {fp:.2} N, simulator {fs:.2} N; CoM x {:.3}; {hold_cons:?}", c[0]);
    assert!(ep.world().is_touching(wrist));
    assert!(fp > 10.0 && fs > 10.0, "wall force: controller {fp}, simulator {fs}");
    assert!((fp - fs).abs() <= 0.05 * fs, "wall force: controller {fp}, simulator {fs}");
    assert!(hold_cons.normal_force_rel <= 0.05, "{hold_cons:?}");
    assert!(reach_cons.qdd_rel_median <= 0.05, "qdd while reaching (median) {}", reach_cons.qdd_rel_median);
    assert!(reach_cons.qdd_rel_tick_mean <= 0.05, "qdd while reaching (mean over ticks) {}", reach_cons.qdd_rel_tick_mean);
    assert!(reach_cons.normal_force_rel <= 0.05, "normal forces while reaching {}", reach_cons.normal_force_rel);
}

#[test]
fn non_finite_torques_end_the_episode_and_reset_works() {
    let model = humanoid();
    let mut ep = floor_episode(&model, Engine::Rapier);
    ep.step(50);
    let nj = model.njoints();
    let mut bias = vec![0.0; nj];
    bias[3] = f64::NAN;
    ep.set_torque_bias(Some(&bias)).unwrap();
    let q_before = ep.q().clone();
    let st = ep.step(10).clone();
    assert!(matches!(&st, EpisodeStatus::NonFinite { what } if what.contains("tau[3]")), "{st:?}");
    assert_eq!(ep.ticks(), 50, "the bad tick was not played");
    assert_eq!(ep.q(), &q_before, "nothing was applied");
    assert!(ep.q().iter().chain(ep.v().iter()).all(|x| x.is_finite()));
    assert!(ep.records().qdd_err.iter().chain(ep.records().normal_force_sim.iter()).all(|x| x.is_finite()));
    // Ended: further steps do nothing.
    assert!(!ep.step(5).is_running());
    assert_eq!(ep.ticks(), 50);
    // Reset: stands again.
    ep.set_torque_bias(None).unwrap();
    ep.reset_standing().unwrap();
    assert_eq!(ep.status(), &EpisodeStatus::Running);
    assert_eq!(ep.controller().time(), 0.0);
    assert!(ep.step(100).is_running());
    assert_eq!(ep.records().len(), 100);
}

#[test]
fn diverging_state_ends_the_episode_and_reset_works() {
    diverging(Engine::Rapier);
}

#[test]
fn mujoco_diverging_state_ends_the_episode_and_reset_works() {
    diverging(Engine::Mujoco);
}

fn diverging(engine: Engine) {
    let model = humanoid();
    let mut ep = floor_episode(&model, engine);
    ep.step(20);
    // A huge torque on every joint: speeds exceed SimParams::max_speed.
    let bias = vec![1e5; model.njoints()];
    ep.set_torque_bias(Some(&bias)).unwrap();
    let st = ep.step(200).clone();
    assert!(matches!(st, EpisodeStatus::Diverged { .. }), "{st:?}");
    assert!(ep.q().iter().all(|x| x.is_finite()));
    assert!(ep.records().qdd_err.iter().all(|x| x.is_finite()));
    ep.set_torque_bias(None).unwrap();
    let q0 = humanoid_profile().standing_configuration(&model).unwrap();
    ep.reset(q0.as_slice(), &vec![0.0; model.nv]).unwrap();
    assert!(ep.step(100).is_running(), "{:?}", ep.status());
    assert_eq!(ep.records().len(), 100);
}

#[test]
fn deterministic_bitwise() {
    deterministic(Engine::Rapier);
}

#[test]
fn mujoco_deterministic_bitwise() {
    deterministic(Engine::Mujoco);
}

fn deterministic(engine: Engine) {
    let model = humanoid();
    let run = |ep: &mut Episode| {
        ep.step(ticks(ep, 0.3));
        ep.push(model.body_id("chest").unwrap(), Vector3::zeros(), Vector3::new(0.0, 50.0, 0.0), 0.1).unwrap();
        ep.step(ticks(ep, 0.2));
        (ep.q().clone(), ep.v().clone(), ep.records().qdd_err.clone(), ep.records().normal_force_sim.clone())
    };
    let mut a = floor_episode(&model, engine);
    let ra = run(&mut a);
    let mut b = floor_episode(&model, engine);
    let rb = run(&mut b);
    assert_eq!(ra, rb, "two episodes");
    a.reset_standing().unwrap();
    let rc = run(&mut a);
    assert_eq!(ra, rc, "after reset");
}

/// `robustness_every`: the criterion is computed on the ticks whose count is a
/// multiple of it and on the last tick of every `step` call (NaN elsewhere), with
/// the values it has when computed every tick (to `FACET_REFRESH m g`: the cached
/// facets may come from different ticks, within `FACET_REFRESH` of the generators,
/// and the criterion is a distance to a facet from `psi*`, `|psi*| ~ m g`), and nothing else changes
/// (the trajectories are bitwise identical: the criterion is not in the control law).
#[test]
fn robustness_every_skips_the_criterion_and_nothing_else() {
    use contactgym_control::indicators::FACET_REFRESH;
    let model = humanoid();
    let weight = 9.81 * model.mass();
    let run = |every: usize| {
        let params = EpisodeParams { robustness_every: every, ..EpisodeParams::default() };
        let mut ep = Episode::new(model.clone(), &humanoid_profile(), &Scene::flat_floor(0.8), params).unwrap();
        let chest = model.body_id("chest").unwrap();
        ep.push(chest, Vector3::zeros(), Vector3::new(40.0, 15.0, 0.0), 0.1).unwrap();
        for _ in 0..20 {
            assert!(ep.step(7).is_running());
        }
        (ep.records().robustness.clone(), ep.q().clone(), ep.v().clone())
    };
    let (r1, q1, v1) = run(1);
    let (r5, q5, v5) = run(5);
    assert_eq!((q1, v1), (q5, v5), "the trajectories differ");
    assert_eq!(r1.len(), 140);
    for (k, (a, b)) in r1.iter().zip(&r5).enumerate() {
        assert!(a.is_finite(), "tick {k}: robustness {a}");
        if k % 5 == 0 || k % 7 == 6 {
            assert!((a - b).abs() <= FACET_REFRESH * weight, "tick {k}: computed every tick {a}, every 5 {b}");
        } else {
            assert!(b.is_nan(), "tick {k} should skip the criterion: {b}");
        }
    }
    let bad = EpisodeParams { robustness_every: 0, ..EpisodeParams::default() };
    assert!(Episode::new(model.clone(), &humanoid_profile(), &Scene::flat_floor(0.8), bad).is_err());
}

/// An episode that ends on a tick skipping the criterion (`robustness_every`) still
/// leaves it in the controller's last output: the value the environments read.
#[test]
fn robustness_of_an_episode_ending_mid_step() {
    let model = humanoid();
    let params = EpisodeParams { robustness_every: 1000, ..EpisodeParams::default() };
    let mut ep = Episode::new(model.clone(), &humanoid_profile(), &Scene::flat_floor(0.8), params).unwrap();
    ep.step(3);
    ep.set_torque_bias(Some(&vec![1e5; model.njoints()])).unwrap();
    let st = ep.step(200).clone();
    assert!(matches!(st, EpisodeStatus::Diverged { .. }), "{st:?}");
    let ended_at = ep.records().len();
    assert!(ended_at < 3 + 199, "the episode ran to the last tick of the step ({ended_at} ticks)");
    let r = ep.supervisor().controller.output().robustness;
    assert!(r.is_finite(), "robustness {r}");
}
