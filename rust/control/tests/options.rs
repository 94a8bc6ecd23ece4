//! Options run QP-integrated, with the touch signalled by the test (the
//! simulator's job in the closed loop): reach -> contact -> three supports,
//! release, and the convergence events of the other options.

mod common;

use common::{humanoid, integrate_step, standing_configuration, standing_controller};
use contactgym_control::options::{capture_point, RECOVER_RELEASE_RADIUS};
use contactgym_control::{ContactSpec, ControlStatus, OptionEvent, OptionKind, OptionPhase, Supervisor};
use contactgym_dynamics::kinematics::{forward_kinematics, frame_placement};
use contactgym_dynamics::spatial::Se3;
use contactgym_dynamics::{com, Data};
use nalgebra::{DVector, Matrix3, Vector2, Vector3};

/// A pad pose facing a wall whose surface is the plane x = `wall_x` (normal -x).
fn wall_target(y: f64, z: f64, wall_x: f64) -> Se3 {
    // Pad z axis (outward normal) along +x; pad x axis up.
    let rot = Matrix3::new(0.0, 0.0, 1.0, 0.0, -1.0, 0.0, 1.0, 0.0, 0.0);
    Se3::new(rot, Vector3::new(wall_x, y, z))
}

#[test]
fn reach_touch_contact_then_release() {
    let model = humanoid();
    let mut q = standing_configuration(&model);
    let mut v = DVector::zeros(model.nv);
    let mut ctrl = Supervisor::new(standing_controller(&model, &q));
    let mut data = Data::new(&model);
    let pad = model.frame_id("r_gripper_pad").unwrap();
    let wall_x = 0.5;
    let mut spec = ContactSpec::rectangle("r_hand", pad, Se3::identity(), 0.05, 0.05, 0.8);
    spec.ramp_time = 0.1;
    let reach = ctrl
        .start_option(OptionKind::Reach { frame: "r_gripper_pad".into(), target: wall_target(-0.25, 1.0, wall_x), approach: 0.1, contact: spec }, 20, 4.0)
        .unwrap();
    let mut touched_at: Option<usize> = None;
    let mut last_tau: Option<DVector<f64>> = None;
    // Largest torque change between consecutive ticks from 50 ms before the touch on.
    let mut max_jump = 0.0f64;
    let mut history: Vec<f64> = Vec::new();
    for tick in 0..6000 {
        let out = ctrl.tick(q.as_slice(), v.as_slice()).unwrap().clone();
        assert_eq!(out.status, Some(ControlStatus::Ok), "tick {tick}: {:?}", out.status);
        if let Some(prev) = &last_tau {
            history.push((&out.tau - prev).amax());
        }
        last_tau = Some(out.tau.clone());
        integrate_step(&model, &mut q, &mut v, &out.ddq, ctrl.controller.params.dt);
        forward_kinematics(&model, &mut data, q.as_slice()).unwrap();
        let p = frame_placement(&model, &data, pad).trans;
        if touched_at.is_none() && p.x >= wall_x {
            ctrl.signal_touch("r_gripper_pad").unwrap();
            touched_at = Some(tick);
        }
        if touched_at.is_some_and(|t0| tick > t0 + 1000) {
            break;
        }
    }
    let t0 = touched_at.expect("the hand reached the wall");
    max_jump = history[t0.saturating_sub(50)..].iter().fold(max_jump, |m, x| m.max(*x));
    let argmax = history.iter().enumerate().skip(t0.saturating_sub(50)).fold((0, 0.0), |b, (i, x)| if *x > b.1 { (i, *x) } else { b });
    println!("max step at tick {} (touch {t0}): {:?}", argmax.0, &history[argmax.0 - 3..argmax.0 + 3]);
    let events = ctrl.drain_option_events();
    assert!(events.contains(&(reach, OptionEvent::Touch)), "events {events:?}");
    assert!(ctrl.controller.has_contact("r_hand"));
    // The robot now stands on three contacts, the hand carrying some force after the ramp.
    let out = ctrl.tick(q.as_slice(), v.as_slice()).unwrap().clone();
    assert_eq!(out.contact_names.len(), 3);
    let hand = out.contact_names.iter().position(|n| n == "r_hand").unwrap();
    println!("touch at tick {t0}; hand wrench {:?}; max torque step {max_jump:.2} N m", out.contact_wrenches[hand].as_slice());
    assert!(out.normal_forces[hand].iter().all(|f| *f >= -1e-9));
    // Around the contact transition no torque changes by more than a few N m per 1 ms tick.
    assert!(max_jump < 5.0, "torque jump {max_jump}");
    // Release: the contact ramps out and is removed.
    let rel = ctrl.start_option(OptionKind::Release { contact: "r_hand".into() }, 0, 1.0).unwrap();
    let mut release_jump = 0.0f64;
    let (mut max_force_step, mut last_force) = (0.0f64, None::<f64>);
    for _ in 0..300 {
        let out = ctrl.tick(q.as_slice(), v.as_slice()).unwrap().clone();
        assert_eq!(out.status, Some(ControlStatus::Ok));
        let force: f64 = out.contact_names.iter().position(|n| n == "r_hand").map(|i| out.normal_forces[i].iter().sum()).unwrap_or(0.0);
        if let Some(f0) = last_force {
            max_force_step = max_force_step.max((force - f0).abs());
        }
        last_force = Some(force);
        if let Some(prev) = &last_tau {
            release_jump = release_jump.max((&out.tau - prev).amax());
        }
        last_tau = Some(out.tau.clone());
        integrate_step(&model, &mut q, &mut v, &out.ddq, ctrl.controller.params.dt);
    }
    // The hand's force ramps out smoothly, and when the contact is dropped the
    // release's hold task takes over the hand: no torque step either way.
    println!("max torque step during the release: {release_jump:.2} N m, max hand force step {max_force_step:.2} N");
    assert!(max_force_step < 2.0, "hand force step {max_force_step}");
    assert!(release_jump < 5.0, "torque jump at release {release_jump}");
    assert!(!ctrl.controller.has_contact("r_hand"));
    assert!(ctrl.drain_option_events().contains(&(rel, OptionEvent::Converged)));
}

#[test]
fn move_com_and_look_at_converge_and_timeouts_fire() {
    let model = humanoid();
    let mut q = standing_configuration(&model);
    let mut v = DVector::zeros(model.nv);
    let mut ctrl = Supervisor::new(standing_controller(&model, &q));
    ctrl.controller.remove_task("com").unwrap();
    let mut data = Data::new(&model);
    let c0 = com::com(&model, &mut data, q.as_slice()).unwrap();
    let mv = ctrl.start_option(OptionKind::MoveCom { target: c0 + Vector3::new(0.02, 0.03, -0.02) }, 10, 3.0).unwrap();
    let look = ctrl.start_option(OptionKind::LookAt { frame: "head_camera".into(), point: Vector3::new(1.0, 0.5, 1.0) }, 25, 3.0).unwrap();
    // A pelvis move given too little time times out.
    let z0 = q[2];
    let low = ctrl.start_option(OptionKind::LowerPelvis { frame: "base_link".into(), height: z0 - 0.05, duration: 0.0 }, 28, 0.2).unwrap();
    let mut events = Vec::new();
    for _ in 0..3000 {
        let out = ctrl.tick(q.as_slice(), v.as_slice()).unwrap().clone();
        integrate_step(&model, &mut q, &mut v, &out.ddq, ctrl.controller.params.dt);
        events.extend(ctrl.drain_option_events());
        if events.len() == 3 {
            break;
        }
    }
    assert!(events.contains(&(mv, OptionEvent::Converged)), "{events:?}");
    assert!(events.contains(&(look, OptionEvent::Converged)), "{events:?}");
    assert!(events.contains(&(low, OptionEvent::TimedOut)), "{events:?}");
    let c = com::com(&model, &mut data, q.as_slice()).unwrap();
    assert!((c - (c0 + Vector3::new(0.02, 0.03, -0.02))).norm() < 0.011);
}

#[test]
fn timed_lowering_follows_a_minimum_jerk_height() {
    let model = humanoid();
    let mut q = standing_configuration(&model);
    let mut v = DVector::zeros(model.nv);
    let mut ctrl = Supervisor::new(standing_controller(&model, &q));
    ctrl.controller.remove_task("com").unwrap();
    let dt = ctrl.controller.params.dt;
    // One tick first: the descent starts from the pelvis height of the last tick.
    let out = ctrl.tick(q.as_slice(), v.as_slice()).unwrap().clone();
    integrate_step(&model, &mut q, &mut v, &out.ddq, dt);
    let (z0, depth, duration) = (q[2], 0.05, 0.5);
    let low = ctrl.start_option(OptionKind::LowerPelvis { frame: "base_link".into(), height: z0 - depth, duration }, 20, 3.0).unwrap();
    let mut worst = 0.0f64;
    let mut events = Vec::new();
    for tick in 1..=3000 {
        let out = ctrl.tick(q.as_slice(), v.as_slice()).unwrap().clone();
        integrate_step(&model, &mut q, &mut v, &out.ddq, dt);
        events.extend(ctrl.drain_option_events());
        let tau = (tick as f64 * dt / duration).min(1.0);
        let s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
        worst = worst.max((q[2] - (z0 - depth * s)).abs());
        if !events.is_empty() {
            break;
        }
    }
    assert_eq!(events, vec![(low, OptionEvent::Converged)]);
    // The height tracks the profile (its velocity and acceleration fed forward) within 2 mm.
    assert!(worst < 2e-3, "largest height error {worst}");
    assert!(ctrl.start_option(OptionKind::LowerPelvis { frame: "base_link".into(), height: z0, duration: -1.0 }, 20, 1.0).is_err());
}

#[test]
fn options_reject_bad_input() {
    let model = humanoid();
    let q = standing_configuration(&model);
    let mut ctrl = Supervisor::new(standing_controller(&model, &q));
    assert!(ctrl.start_option(OptionKind::LookAt { frame: "nope".into(), point: Vector3::zeros() }, 25, 1.0).is_err());
    assert!(ctrl.start_option(OptionKind::MoveCom { target: Vector3::new(f64::NAN, 0.0, 0.0) }, 10, 1.0).is_err());
    assert!(ctrl.start_option(OptionKind::Release { contact: "nope".into() }, 10, 1.0).is_err());
    assert!(ctrl.signal_touch("nope").is_err());
    // Still usable.
    let v = DVector::zeros(model.nv);
    assert_eq!(ctrl.tick(q.as_slice(), v.as_slice()).unwrap().status, Some(ControlStatus::Ok));
}

/// `Recover` from a stance with the right hand on a wall and the standing CoM task
/// removed (as WallReach's reach does): the CoM follows its minimum-jerk path while
/// the hand is still in contact, the hand is released at the first tick where the
/// capture point is within `RECOVER_RELEASE_RADIUS` of the target, and the option
/// converges leaving the standing tasks `com` and `chest` in the stack.
#[test]
fn recover_moves_the_com_then_releases_the_hands() {
    let model = humanoid();
    let mut q = standing_configuration(&model);
    let mut v = DVector::zeros(model.nv);
    let mut ctrl = Supervisor::new(standing_controller(&model, &q));
    let dt = ctrl.controller.params.dt;
    let mut data = Data::new(&model);
    let pad = model.frame_id("r_gripper_pad").unwrap();
    let wall_x = 0.5;
    let spec = ContactSpec::rectangle("r_hand", pad, Se3::identity(), 0.05, 0.05, 0.8);
    let reach = OptionKind::Reach { frame: "r_gripper_pad".into(), target: wall_target(-0.25, 1.0, wall_x), approach: 0.1, contact: spec };
    ctrl.start_option(reach, 20, 4.0).unwrap();
    for _ in 0..6000 {
        let out = ctrl.tick(q.as_slice(), v.as_slice()).unwrap().clone();
        integrate_step(&model, &mut q, &mut v, &out.ddq, dt);
        forward_kinematics(&model, &mut data, q.as_slice()).unwrap();
        if frame_placement(&model, &data, pad).trans.x >= wall_x {
            ctrl.signal_touch("r_gripper_pad").unwrap();
            break;
        }
    }
    assert!(ctrl.controller.has_contact("r_hand"), "the hand reached the wall");
    ctrl.controller.remove_task("com").unwrap();
    for _ in 0..200 {
        let out = ctrl.tick(q.as_slice(), v.as_slice()).unwrap().clone();
        integrate_step(&model, &mut q, &mut v, &out.ddq, dt);
    }
    ctrl.drain_option_events();

    let c0 = com::com(&model, &mut data, q.as_slice()).unwrap();
    // Sideways over the right foot: far enough that the capture point starts outside
    // the release disc.
    let target = c0 + Vector3::new(0.0, -0.09, 0.0);
    let duration = 0.5;
    let kind = OptionKind::Recover { com: target, duration, upright: Some("chest".into()), release: vec!["r_hand".into()] };
    let rec = ctrl.start_option(kind, 10, 5.0).unwrap();
    assert_eq!(ctrl.option(rec).unwrap().phase, OptionPhase::Approach);
    let (mut worst, mut released_at, mut events) = (0.0f64, None, Vec::new());
    for tick in 1..=5000 {
        let out = ctrl.tick(q.as_slice(), v.as_slice()).unwrap().clone();
        assert_eq!(out.status, Some(ControlStatus::Ok), "tick {tick}");
        // The capture point the option sees after this tick (the state it was computed at).
        let c = com::com(&model, &mut data, q.as_slice()).unwrap();
        let jv = com::com_jacobian(&model, &mut data, q.as_slice()).unwrap() * &v;
        let cd = Vector3::new(jv[0], jv[1], jv[2]);
        let capture = capture_point(&c, &cd);
        let inside = (capture - Vector2::new(target.x, target.y)).norm() < RECOVER_RELEASE_RADIUS;
        let t = tick as f64 * dt;
        if released_at.is_none() {
            if ctrl.option(rec).unwrap().phase == OptionPhase::Normal {
                assert!(inside, "released at {t} s with the capture point {capture} outside the disc");
                released_at = Some(t);
            } else {
                assert!(!inside, "not released at {t} s with the capture point {capture} inside the disc");
                assert!(ctrl.controller.has_contact("r_hand"));
            }
        }
        if t <= duration && released_at.is_none() {
            let tau = t / duration;
            let s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
            worst = worst.max((c - (c0 + (target - c0) * s)).norm());
        }
        integrate_step(&model, &mut q, &mut v, &out.ddq, dt);
        events.extend(ctrl.drain_option_events());
        if events.contains(&(rec, OptionEvent::Converged)) {
            break;
        }
    }
    // The CoM tracks its path (velocity and acceleration fed forward) within 2 mm.
    assert!(worst < 2e-3, "largest CoM path error {worst}");
    let released_at = released_at.expect("the hand was released");
    assert!(released_at > 0.05 && released_at < duration, "released at {released_at} s");
    assert!(events.contains(&(rec, OptionEvent::Converged)), "{events:?}");
    assert!(!ctrl.controller.has_contact("r_hand"));
    let names: Vec<_> = ctrl.controller.tasks().iter().map(|t| t.name.clone()).collect();
    assert!(names.contains(&"com".to_string()) && names.contains(&"chest".to_string()), "{names:?}");
    let c = com::com(&model, &mut data, q.as_slice()).unwrap();
    assert!((c - target).norm() < 0.01, "CoM {c} vs target {target}");
}

#[test]
fn recover_rejects_bad_input() {
    let model = humanoid();
    let q = standing_configuration(&model);
    let v = DVector::zeros(model.nv);
    let mut ctrl = Supervisor::new(standing_controller(&model, &q));
    ctrl.tick(q.as_slice(), v.as_slice()).unwrap();
    let c = Vector3::new(0.0, 0.0, 0.8);
    let recover = |com, duration, upright: Option<&str>, release: &[&str]| OptionKind::Recover {
        com,
        duration,
        upright: upright.map(str::to_string),
        release: release.iter().map(|s| s.to_string()).collect(),
    };
    assert!(ctrl.start_option(recover(Vector3::new(f64::NAN, 0.0, 0.8), 0.5, None, &[]), 10, 1.0).is_err());
    assert!(ctrl.start_option(recover(c, 0.0, None, &[]), 10, 1.0).is_err());
    assert!(ctrl.start_option(recover(c, 0.5, None, &["r_hand"]), 10, 1.0).is_err(), "no r_hand contact");
    assert!(ctrl.start_option(recover(c, 0.5, Some("nope"), &[]), 10, 1.0).is_err());
    // Nothing was changed by the rejected starts.
    assert!(ctrl.controller.tasks().iter().any(|t| t.name == "com"));
    assert_eq!(ctrl.tick(q.as_slice(), v.as_slice()).unwrap().status, Some(ControlStatus::Ok));
}
