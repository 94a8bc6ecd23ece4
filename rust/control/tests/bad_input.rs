//! Bad input and recovery.
//!
//! Unknown frames, wrong dimensions and non-finite values are typed errors
//! that name the culprit, leave the controller untouched, and the next valid
//! tick is normal. An infeasible stack is not an error: the tick returns
//! `Infeasible { level }` naming the constraint level that cannot be met, and
//! once the cause is gone the next tick is `Ok` again. Two real cases:
//! - a box held under a ceiling by a planar contact: the contact can only push
//!   it down, so holding it needs lambda < 0 -> the contact forces level (38);
//! - the humanoid with its elbow 0.1 mrad from its limit and moving at 30 rad/s
//!   towards it: stopping in time needs more torque than the motor has; the
//!   torque limits (51) come first, so the joint limits level (52) fails.

mod common;

use std::sync::Arc;

use common::{humanoid, pose_task, standing_configuration, standing_controller};
use contactgym_control::{ContactSpec, ControlError, ControlStatus, Controller, ControllerParams, Gain, Task, TaskKind};
use contactgym_dynamics::spatial::Se3;
use contactgym_dynamics::{DynamicsError, Model};
use nalgebra::{DVector, Matrix3, Vector2, Vector3};

const POSITION: [bool; 6] = [true, true, true, false, false, false];

fn assert_invalid(r: contactgym_control::Result<()>, culprit: &str) {
    match r {
        Err(ControlError::InvalidValue { name, reason }) => {
            assert!(name.contains(culprit), "error '{name}: {reason}' does not name '{culprit}'");
        }
        other => panic!("expected InvalidValue naming '{culprit}', got {other:?}"),
    }
}

/// A valid tick after an error: Ok, and the time advanced by exactly one dt from `t0`.
fn assert_recovers(ctrl: &mut Controller, q: &DVector<f64>, v: &DVector<f64>, t0: f64) {
    assert_eq!(ctrl.time(), t0, "a rejected call must not advance the controller");
    let out = ctrl.compute(q.as_slice(), v.as_slice()).expect("valid input").clone();
    assert_eq!(out.status, Some(ControlStatus::Ok), "{:?} slacks {:?}", out.status, out.slacks);
    assert!(out.tau.iter().chain(out.ddq.iter()).all(|x| x.is_finite()));
}

#[test]
fn unknown_frames_are_errors_naming_the_culprit() {
    let model = humanoid();
    let q = standing_configuration(&model);
    let v = DVector::zeros(model.nv);
    let mut ctrl = standing_controller(&model, &q);
    ctrl.compute(q.as_slice(), v.as_slice()).unwrap();
    let t0 = ctrl.time();

    // Frames are looked up by name once, then used by index.
    match model.frame_id("nope") {
        Err(e @ DynamicsError::UnknownFrame(_)) => assert!(e.to_string().contains("nope"), "{e}"),
        other => panic!("frame 'nope' should be unknown, got {other:?}"),
    }
    let mut task = pose_task(&model, "hand", "r_gripper_pad", 20, Se3::identity(), POSITION, 10.0);
    if let TaskKind::Pose { frame, .. } = &mut task.kind {
        *frame = model.frames.len();
    }
    assert_invalid(ctrl.add_task(task), "task 'hand'");
    assert!(!ctrl.has_task("hand"), "a rejected task must not be added");
    let gaze = Task {
        name: "look".into(),
        priority: 20,
        weight: 1.0,
        gain: Gain::Constant { kp: 10.0, kd: None },
        kind: TaskKind::Gaze { frame: usize::MAX, point: Vector3::new(1.0, 0.0, 1.0), image_target: Vector2::zeros() },
    };
    assert_invalid(ctrl.add_task(gaze), "task 'look'");
    let mut contact = ContactSpec::point("wall", model.frames.len() + 3, Se3::identity(), 0.5);
    assert_invalid(ctrl.add_contact(contact.clone()), "contact 'wall'");
    contact.frame = model.frame_id("r_gripper_pad").unwrap();
    contact.mu = f64::NAN;
    assert_invalid(ctrl.add_contact(contact), "contact 'wall'");
    assert!(!ctrl.has_contact("wall"));
    // Unknown names in the editing calls.
    assert!(matches!(ctrl.remove_task("nope"), Err(ControlError::UnknownTask(n)) if n == "nope"));
    assert!(matches!(ctrl.remove_contact("nope"), Err(ControlError::UnknownContact(n)) if n == "nope"));
    let ghost = pose_task(&model, "ghost", "r_gripper_pad", 20, Se3::identity(), POSITION, 10.0);
    assert!(matches!(ctrl.update_task(ghost), Err(ControlError::UnknownTask(n)) if n == "ghost"));
    assert_recovers(&mut ctrl, &q, &v, t0);
}

#[test]
fn wrong_dimensions_are_errors_naming_the_argument() {
    let model = humanoid();
    let q = standing_configuration(&model);
    let v = DVector::zeros(model.nv);
    let mut ctrl = standing_controller(&model, &q);
    ctrl.compute(q.as_slice(), v.as_slice()).unwrap();
    let t0 = ctrl.time();

    let short_q = &q.as_slice()[..model.nq - 1];
    match ctrl.compute(short_q, v.as_slice()) {
        Err(ControlError::Dynamics(DynamicsError::Shape { name, expected, got })) => {
            assert_eq!((name.as_str(), expected, got), ("q", model.nq, model.nq - 1));
        }
        other => panic!("short q: {:?}", other.map(|_| ())),
    }
    let long_v: Vec<f64> = v.iter().copied().chain([0.0]).collect();
    match ctrl.compute(q.as_slice(), &long_v) {
        Err(ControlError::Dynamics(DynamicsError::Shape { name, expected, got })) => {
            assert_eq!((name.as_str(), expected, got), ("v", model.nv, model.nv + 1));
        }
        other => panic!("long v: {:?}", other.map(|_| ())),
    }
    // A posture target or mask of the wrong length.
    let nj = model.njoints();
    let mut posture = ctrl.task("posture").unwrap().clone();
    posture.name = "posture2".into();
    posture.kind = TaskKind::Posture { target: DVector::zeros(nj - 1), mask: vec![true; nj] };
    assert_invalid(ctrl.add_task(posture.clone()), "task 'posture2'");
    posture.kind = TaskKind::Posture { target: DVector::zeros(nj), mask: vec![true; nj + 2] };
    assert_invalid(ctrl.add_task(posture), "task 'posture2'");
    // Replacing the existing posture task with a wrong length keeps the old one.
    let old = ctrl.task("posture").unwrap().clone();
    let mut bad = old.clone();
    bad.kind = TaskKind::Posture { target: DVector::zeros(nj + 1), mask: vec![true; nj + 1] };
    assert_invalid(ctrl.update_task(bad), "task 'posture'");
    assert_eq!(ctrl.task("posture").unwrap(), &old);
    // A zero quaternion.
    let mut q0 = q.clone();
    q0.rows_mut(3, 4).fill(0.0);
    assert!(matches!(ctrl.compute(q0.as_slice(), v.as_slice()), Err(ControlError::Dynamics(DynamicsError::InvalidValue { .. }))));
    assert_recovers(&mut ctrl, &q, &v, t0);
}

#[test]
fn non_finite_targets_and_states_are_errors_naming_the_culprit() {
    let model = humanoid();
    let q = standing_configuration(&model);
    let v = DVector::zeros(model.nv);
    let mut ctrl = standing_controller(&model, &q);
    ctrl.compute(q.as_slice(), v.as_slice()).unwrap();
    let t0 = ctrl.time();

    let mut target = Se3::new(Matrix3::identity(), Vector3::new(0.4, -0.3, 1.0));
    target.trans.y = f64::NAN;
    assert_invalid(ctrl.add_task(pose_task(&model, "hand", "r_gripper_pad", 20, target, POSITION, 10.0)), "task 'hand' target");
    let mut target = Se3::identity();
    target.rot[(1, 1)] = f64::INFINITY;
    assert_invalid(ctrl.add_task(pose_task(&model, "hand", "r_gripper_pad", 20, target, POSITION, 10.0)), "task 'hand' target");
    let good = pose_task(&model, "hand", "r_gripper_pad", 20, Se3::new(Matrix3::identity(), Vector3::new(0.4, -0.3, 1.0)), POSITION, 10.0);
    let mut bad_gain = good.clone();
    bad_gain.gain = Gain::Constant { kp: f64::NAN, kd: None };
    assert_invalid(ctrl.add_task(bad_gain), "task 'hand'");
    ctrl.add_task(good.clone()).unwrap();
    // A NaN CoM target in an update is rejected and the task keeps its old reference.
    let old_com = ctrl.task("com").unwrap().clone();
    let mut com = old_com.clone();
    if let TaskKind::Com { target, .. } = &mut com.kind {
        target.z = f64::NAN;
    }
    assert_invalid(ctrl.update_task(com), "task 'com' target");
    assert_eq!(ctrl.task("com").unwrap(), &old_com);
    let mut hand = good.clone();
    if let TaskKind::Pose { velocity, .. } = &mut hand.kind {
        velocity[4] = f64::NAN;
    }
    assert_invalid(ctrl.update_task(hand), "task 'hand' velocity");
    assert_eq!(ctrl.task("hand").unwrap(), &good);
    let mut posture = ctrl.task("posture").unwrap().clone();
    if let TaskKind::Posture { target, .. } = &mut posture.kind {
        target[5] = f64::NAN;
    }
    assert_invalid(ctrl.update_task(posture), "task 'posture' target");

    // NaN in the state.
    let mut qn = q.clone();
    qn[7 + 4] = f64::NAN;
    match ctrl.compute(qn.as_slice(), v.as_slice()) {
        Err(ControlError::Dynamics(DynamicsError::NonFinite { name, index, .. })) => assert_eq!((name.as_str(), index), ("q", 11)),
        other => panic!("NaN in q: {:?}", other.map(|_| ())),
    }
    let mut vn = v.clone();
    vn[9] = f64::NAN;
    match ctrl.compute(q.as_slice(), vn.as_slice()) {
        Err(ControlError::InvalidValue { name, .. }) => assert_eq!(name, "v[9]"),
        Err(ControlError::Dynamics(DynamicsError::NonFinite { name, index, .. })) => assert_eq!((name.as_str(), index), ("v", 9)),
        other => panic!("NaN in v: {:?}", other.map(|_| ())),
    }
    vn[9] = f64::NEG_INFINITY;
    assert!(ctrl.compute(q.as_slice(), vn.as_slice()).is_err());
    // Bad parameters.
    let bad = ControllerParams { dt: 0.0, ..ControllerParams::default() };
    assert!(matches!(Controller::new(model.clone(), bad).err(), Some(ControlError::InvalidValue { name, .. }) if name == "dt"));
    let bad = ControllerParams { lambda_s: f64::NAN, ..ControllerParams::default() };
    assert!(matches!(Controller::new(model.clone(), bad).err(), Some(ControlError::InvalidValue { name, .. }) if name == "lambda_s"));
    assert_recovers(&mut ctrl, &q, &v, t0);
}

const BOX_URDF: &str = r#"<robot name="box">
  <link name="box">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.04"/>
    </inertial>
  </link>
</robot>"#;

#[test]
fn box_under_a_ceiling_is_infeasible_at_the_contact_forces_level_and_recovers_when_released() {
    let model = Arc::new(Model::from_urdf_str(BOX_URDF, true).unwrap());
    assert_eq!((model.nv, model.njoints()), (6, 0));
    let frame = model.frame_id("box").unwrap();
    let mut ctrl = Controller::new(model.clone(), ControllerParams::default()).unwrap();
    // The box's top face (0.2 x 0.2, 5 cm above its centre) touches a ceiling: the
    // reaction can only push down, so the contact frame's z axis points down.
    let flip = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0));
    let mut ceiling = ContactSpec::rectangle("ceiling", frame, Se3::new(flip, Vector3::new(0.0, 0.0, 0.05)), 0.2, 0.2, 0.5);
    ceiling.ramp_time = 0.0;
    ctrl.add_established_contact(ceiling).unwrap();
    let mut q = model.neutral();
    q[2] = 2.0;
    let v = DVector::zeros(6);
    let out = ctrl.compute(q.as_slice(), v.as_slice()).unwrap().clone();
    println!("box under a ceiling: {:?}, levels {:?}, slacks {:?}", out.status, out.level_names, out.slacks);
    assert_eq!(out.status, Some(ControlStatus::Infeasible { level: "contact forces (38)".into() }));
    let k = out.level_names.iter().position(|n| n == "contact forces (38)").unwrap();
    assert!(out.slacks[k] > 1.0, "the forces level should be clearly infeasible: slack {}", out.slacks[k]);
    for (name, s) in out.level_names.iter().zip(&out.slacks).take(k) {
        assert!(*s <= 1e-9 * model.mass() * 9.81, "level {name} above the failing one has slack {s}");
    }
    // Keeps failing while the cause is there ...
    let out = ctrl.compute(q.as_slice(), v.as_slice()).unwrap();
    assert!(matches!(&out.status, Some(ControlStatus::Infeasible { level }) if level == "contact forces (38)"));
    // ... and recovers on the next tick once the contact is released: the box falls freely.
    ctrl.remove_contact("ceiling").unwrap();
    let out = ctrl.compute(q.as_slice(), v.as_slice()).unwrap().clone();
    assert_eq!(out.status, Some(ControlStatus::Ok), "{:?}", out.slacks);
    let g = model.gravity;
    assert!((out.ddq.fixed_rows::<3>(0) - g).norm() <= 1e-9 * g.norm(), "free fall expected, qdd = {:?}", out.ddq);
    // A floor contact under the box is feasible too.
    let mut floor = ContactSpec::rectangle("floor", frame, Se3::new(Matrix3::identity(), Vector3::new(0.0, 0.0, -0.05)), 0.2, 0.2, 0.5);
    floor.ramp_time = 0.0;
    ctrl.add_established_contact(floor).unwrap();
    let out = ctrl.compute(q.as_slice(), v.as_slice()).unwrap();
    assert_eq!(out.status, Some(ControlStatus::Ok), "{:?}", out.slacks);
    let fz: f64 = out.normal_forces[0].iter().sum();
    assert!((fz - model.mass() * g.norm()).abs() <= 1e-6, "the floor carries the box: {fz}");
}

#[test]
fn joint_overrunning_its_limit_is_infeasible_at_the_limits_level_and_recovers() {
    let model = humanoid();
    let q0 = standing_configuration(&model);
    let v0 = DVector::zeros(model.nv);
    let mut ctrl = standing_controller(&model, &q0);
    assert_eq!(ctrl.compute(q0.as_slice(), v0.as_slice()).unwrap().status, Some(ControlStatus::Ok));
    let j = model.joint_names().iter().position(|n| n == "r_elbow").unwrap();
    let b = &model.bodies[j + 1];
    let (mut q, mut v) = (q0.clone(), v0.clone());
    // 0.1 mrad from the bound the joint is moving towards, at 30 rad/s.
    let (bound, dir) = if b.upper - q0[b.idx_q] < q0[b.idx_q] - b.lower { (b.upper, 1.0) } else { (b.lower, -1.0) };
    q[b.idx_q] = bound - dir * 1e-4;
    v[b.idx_v] = dir * 30.0;
    let out = ctrl.compute(q.as_slice(), v.as_slice()).unwrap().clone();
    println!(
        "r_elbow at {:.5} (limit {bound}) moving at {} rad/s, effort {}: {:?}, slacks {:?}",
        q[b.idx_q], v[b.idx_v], b.effort_limit, out.status, out.slacks
    );
    let limits = "joint limits (52)";
    assert_eq!(out.status, Some(ControlStatus::Infeasible { level: limits.into() }));
    let k = out.level_names.iter().position(|n| n == limits).unwrap();
    for (i, (name, s)) in out.level_names.iter().zip(&out.slacks).enumerate().take(k) {
        assert!(*s <= 1e-8 * (1.0 + common::level_scale(ctrl.hierarchy(), i)), "level {name} above the failing one has slack {s}");
    }
    // The torque limits held: every motor at most at its effort.
    for (jj, t) in out.tau.iter().enumerate() {
        assert!(t.abs() <= model.bodies[jj + 1].effort_limit * (1.0 + 1e-9), "tau[{jj}] = {t}");
    }
    assert!(out.slacks[k] > 1.0, "the joint limits level should be clearly infeasible: slack {}", out.slacks[k]);
    // The next feasible tick (the joint stopped) is Ok again, and so is the standing loop after it.
    let out = ctrl.compute(q0.as_slice(), v0.as_slice()).unwrap();
    assert_eq!(out.status, Some(ControlStatus::Ok), "{:?}", out.slacks);
    let (mut q, mut v) = (q0.clone(), v0.clone());
    for tick in 0..50 {
        let out = ctrl.compute(q.as_slice(), v.as_slice()).unwrap().clone();
        assert_eq!(out.status, Some(ControlStatus::Ok), "tick {tick}: {:?}", out.slacks);
        common::integrate_step(&model, &mut q, &mut v, &out.ddq, ctrl.params.dt);
    }
    assert!(v.amax() < 1e-6, "standing still after recovery: |v| = {}", v.amax());
}

/// Found by fuzzing the Python `Controller` (tests/test_controller_fuzz.py): a contact
/// of 40 vertices (160 generators with the feet's 32) panicked in the robustness
/// criterion's cone code ("at most 128 generators"), 1000 generators per vertex made a
/// tick take minutes, and a NaN option timeout was accepted (it never times out).
#[test]
fn generator_counts_and_timeouts_are_bounded() {
    let model = humanoid();
    let q = standing_configuration(&model);
    let v = DVector::zeros(model.nv);
    let pad = model.frame_id("r_gripper_pad").unwrap();
    let mut ctrl = standing_controller(&model, &q);
    let mut many = ContactSpec::rectangle("pad", pad, Se3::identity(), 0.05, 0.05, 0.7);
    many.generators = contactgym_control::contact::MAX_GENERATORS_PER_VERTEX + 1;
    assert_invalid(ctrl.add_contact(many), "contact 'pad'");

    let mut ring = ContactSpec::rectangle("pad", pad, Se3::identity(), 0.05, 0.05, 0.7);
    ring.vertices = (0..40).map(|k| {
        let a = std::f64::consts::TAU * k as f64 / 40.0;
        Vector3::new(0.02 * a.cos(), 0.02 * a.sin(), 0.0)
    }).collect();
    ctrl.add_established_contact(ring).unwrap();
    let out = ctrl.compute(q.as_slice(), v.as_slice()).expect("valid input");
    assert!(out.robustness.is_nan(), "more generators than the cone code takes: not computed, got {}", out.robustness);
    assert!(out.tau.iter().all(|x| x.is_finite()));

    let mut sup = contactgym_control::Supervisor::new(standing_controller(&model, &q));
    for timeout in [f64::NAN, 0.0, -1.0] {
        let r = sup.start_option(contactgym_control::OptionKind::MoveCom { target: Vector3::new(0.0, 0.0, 0.75) }, 10, timeout);
        assert_invalid(r.map(|_| ()), "timeout");
    }
    assert!(sup.start_option(contactgym_control::OptionKind::MoveCom { target: Vector3::new(0.0, 0.0, 0.75) }, 10, f64::INFINITY).is_ok());
    // A reach's contact (made on the touch) with a NaN friction coefficient.
    let contact = ContactSpec::rectangle("r_hand", pad, Se3::identity(), 0.05, 0.05, f64::NAN);
    let target = Se3::new(Matrix3::identity(), Vector3::new(0.4, -0.3, 1.0));
    let reach = contactgym_control::OptionKind::Reach { frame: "r_gripper_pad".into(), target, approach: 0.1, contact };
    assert_invalid(sup.start_option(reach, 20, 3.0).map(|_| ()), "contact 'r_hand'");
}
