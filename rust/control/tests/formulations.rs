//! The stack written on the paper coordinates (eq. (37)) gives the
//! same torques and mapped accelerations as the tangent-space stack, on several states along a QP-integrated reaching motion.

mod common;

use common::{humanoid, integrate_step, pose_task, standing_configuration, standing_controller};
use contactgym_control::gauss_formulation::GaussFormulation;
use contactgym_control::{ControlStatus, Gain, Task, TaskKind};
use contactgym_dynamics::gauss::Chart;
use contactgym_dynamics::kinematics::{forward_kinematics, frame_placement};
use contactgym_dynamics::Data;
use nalgebra::{DVector, Vector2, Vector3};

fn rel(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    (a - b).norm() / b.norm().max(1.0)
}

#[test]
fn tangent_and_paper_coordinates_give_the_same_control() {
    let model = humanoid();
    let mut q = standing_configuration(&model);
    let mut v = DVector::zeros(model.nv);
    let mut ctrl = standing_controller(&model, &q);
    let mut data = Data::new(&model);
    forward_kinematics(&model, &mut data, q.as_slice()).unwrap();
    let mut target = frame_placement(&model, &data, model.frame_id("r_gripper_pad").unwrap());
    target.trans += Vector3::new(0.25, -0.05, 0.2);
    ctrl.add_task(pose_task(&model, "right_hand", "r_gripper_pad", 20, target, [true, true, true, false, false, false], 60.0)).unwrap();
    ctrl.add_task(Task {
        name: "gaze".into(),
        priority: 25,
        weight: 1.0,
        gain: Gain::Constant { kp: 30.0, kd: None },
        kind: TaskKind::Gaze { frame: model.frame_id("head_camera").unwrap(), point: Vector3::new(1.0, -0.4, 0.8), image_target: Vector2::zeros() },
    })
    .unwrap();
    let mut worst = (0.0f64, 0.0f64);
    for chart in [Chart::Quaternion, Chart::Matrix, Chart::Rpy] {
        let mut paper = GaussFormulation::new(model.clone(), chart, ctrl.params.hqp.clone()).unwrap();
        for tick in 0..120 {
            let check = tick % 20 == 0;
            let p = if check { Some(paper.compute(&mut ctrl, q.as_slice(), v.as_slice()).unwrap().clone()) } else { None };
            let out = ctrl.compute(q.as_slice(), v.as_slice()).unwrap().clone();
            assert_eq!(out.status, Some(ControlStatus::Ok));
            if let Some(p) = p {
                let (et, ea) = (rel(&p.tau, &out.tau), rel(&p.ddq, &out.ddq));
                worst = (worst.0.max(et), worst.1.max(ea));
                assert!(et <= 1e-6, "{chart:?} tick {tick}: tau differs by {et:e}");
                assert!(ea <= 1e-6, "{chart:?} tick {tick}: qdd differs by {ea:e}");
            }
            integrate_step(&model, &mut q, &mut v, &out.ddq, ctrl.params.dt);
        }
    }
    println!("worst relative difference: tau {:.2e}, qdd {:.2e}", worst.0, worst.1);
}

/// [`GaussFormulation::tick`], the closed loop's entry point, against [`Controller::compute`]
/// on twin controllers with rotor inertias (armature) reaching with the right hand: the
/// same torques, accelerations,
/// contact wrenches and time, and the tangent comparison it offers equals `compute`'s.
#[test]
fn paper_tick_matches_compute_with_armature() {
    let model = humanoid();
    let mut q = standing_configuration(&model);
    let mut v = DVector::zeros(model.nv);
    let armature = contactgym_control::effort_scaled_armature(&model, 1e-3);
    let (mut tangent, mut paper_ctrl) = (standing_controller(&model, &q), standing_controller(&model, &q));
    let mut data = Data::new(&model);
    forward_kinematics(&model, &mut data, q.as_slice()).unwrap();
    let mut target = frame_placement(&model, &data, model.frame_id("r_gripper_pad").unwrap());
    target.trans += Vector3::new(0.25, -0.05, 0.2);
    for ctrl in [&mut tangent, &mut paper_ctrl] {
        ctrl.params.armature = armature.clone();
        ctrl.add_task(pose_task(&model, "right_hand", "r_gripper_pad", 20, target, [true, true, true, false, false, false], 60.0)).unwrap();
    }
    let mut paper = GaussFormulation::new(model.clone(), Chart::Quaternion, tangent.params.hqp.clone()).unwrap();
    let (mut tau_ref, mut qdd_ref) = (DVector::zeros(model.njoints()), DVector::zeros(model.nv));
    for tick in 0..60 {
        let t = tangent.compute(q.as_slice(), v.as_slice()).unwrap().clone();
        let p = paper.tick(&mut paper_ctrl, q.as_slice(), v.as_slice(), Some((&mut tau_ref, &mut qdd_ref))).unwrap().clone();
        assert_eq!(p.status, Some(ControlStatus::Ok));
        assert_eq!((p.time, paper_ctrl.time()), (t.time, tangent.time()));
        assert!(rel(&p.tau, &t.tau) <= 1e-6, "tick {tick}: tau differs by {:e}", rel(&p.tau, &t.tau));
        assert!(rel(&p.ddq, &t.ddq) <= 1e-6, "tick {tick}: qdd differs by {:e}", rel(&p.ddq, &t.ddq));
        assert!(rel(&tau_ref, &t.tau) <= 1e-9 && rel(&qdd_ref, &t.ddq) <= 1e-9, "tick {tick}: the reference is compute's");
        for (a, b) in p.contact_wrenches.iter().zip(&t.contact_wrenches) {
            assert!((a - b).norm() <= 1e-6 * b.norm().max(1.0), "tick {tick}: wrench {a} vs {b}");
        }
        integrate_step(&model, &mut q, &mut v, &t.ddq, tangent.params.dt);
    }
}
