//! Reference stacks used by the benchmarks and the CLI (`contactgym bench`):
//!
//! * stack (a), the humanoid: two planar foot contacts (4 vertices, friction
//!   cones), CoM, chest orientation, both hands, gaze, posture, torque and
//!   joint limits, damping;
//! * stack (b), talos_reduced, TSID's demo stack: two foot contacts, CoM,
//!   posture, a right-hand pose, torque and joint bounds (each task on its
//!   own level here: strict priorities, not TSID's two weighted levels).

use std::sync::Arc;

use nalgebra::{DVector, Matrix3, Vector2, Vector3, Vector6};

use contactgym_dynamics::kinematics::{forward_kinematics, frame_placement};
use contactgym_dynamics::spatial::Se3;
use contactgym_dynamics::{com, Data, Model};

use crate::{ContactSpec, Controller, ControllerParams, Gain, Task, TaskKind};

fn pose(model: &Model, name: &str, frame: &str, priority: i32, target: Se3, mask: [bool; 6], kp: f64) -> crate::Result<Task> {
    Ok(Task {
        name: name.into(),
        priority,
        weight: 1.0,
        gain: Gain::Constant { kp, kd: None },
        kind: TaskKind::Pose { frame: model.frame_id(frame)?, mask, target, velocity: Vector6::zeros(), acceleration: Vector6::zeros() },
    })
}

/// Places `q`'s base so that frame `sole` is on z = 0.
fn on_floor(model: &Model, q: &mut DVector<f64>, sole: &str) -> crate::Result<()> {
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, q.as_slice())?;
    q[2] -= frame_placement(model, &data, model.frame_id(sole)?).trans.z;
    Ok(())
}

/// Bent-knee standing configuration of the project's humanoid.
pub fn humanoid_standing(model: &Model) -> crate::Result<DVector<f64>> {
    let mut q = model.neutral();
    let names = model.joint_names();
    for (joint, value) in [("hip_pitch", -0.3), ("knee", 0.6), ("ankle_pitch", -0.3), ("elbow", -0.3)] {
        for side in ["l", "r"] {
            if let Some(j) = names.iter().position(|n| *n == format!("{side}_{joint}")) {
                q[7 + j] = value;
            }
        }
    }
    on_floor(model, &mut q, "l_sole")?;
    Ok(q)
}

/// The standing stack on the humanoid at `q`: both soles in contact (the sole
/// box 0.22 x 0.13 m, 1.5 cm ahead of the sole frame, friction `mu`), the CoM
/// held at its value at `q` (kp 100, priority 10), the chest upright (kp 50,
/// priority 15), and a posture task towards `q` (kp 25, priority 30).
pub fn standing(model: &Arc<Model>, q: &DVector<f64>, params: ControllerParams, mu: f64) -> crate::Result<Controller> {
    let mut ctrl = Controller::new(model.clone(), params)?;
    for side in ["l", "r"] {
        let frame = model.frame_id(&format!("{side}_sole"))?;
        let offset = Se3::new(Matrix3::identity(), Vector3::new(0.015, 0.0, 0.0));
        ctrl.add_established_contact(ContactSpec::rectangle(&format!("{side}_foot"), frame, offset, 0.22, 0.13, mu))?;
    }
    let mut data = Data::new(model);
    let c = com::com(model, &mut data, q.as_slice())?;
    forward_kinematics(model, &mut data, q.as_slice())?;
    ctrl.add_task(Task::com("com", 10, 100.0, c))?;
    let chest = frame_placement(model, &data, model.frame_id("chest")?);
    ctrl.add_task(pose(model, "chest", "chest", 15, chest, [false, false, false, true, true, true], 50.0)?)?;
    let nj = model.njoints();
    ctrl.add_task(Task::posture("posture", 30, 25.0, q.rows(7, nj).into_owned()))?;
    Ok(ctrl)
}

/// Stack (a) on the humanoid at `q`: the standing stack (mu 0.8) plus both
/// hands (priorities 20, 21) and the gaze (25).
pub fn stack_a(model: &Arc<Model>, q: &DVector<f64>) -> crate::Result<Controller> {
    let mut ctrl = standing(model, q, ControllerParams::default(), 0.8)?;
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, q.as_slice())?;
    let place = |n: &str| -> crate::Result<Se3> { Ok(frame_placement(model, &data, model.frame_id(n)?)) };
    for (i, side) in ["l", "r"].iter().enumerate() {
        let mut t = place(&format!("{side}_gripper_pad"))?;
        t.trans += Vector3::new(0.2, 0.0, 0.15);
        ctrl.add_task(pose(model, &format!("{side}_hand"), &format!("{side}_gripper_pad"), 20 + i as i32, t, [true; 6], 60.0)?)?;
    }
    ctrl.add_task(Task {
        name: "gaze".into(),
        priority: 25,
        weight: 1.0,
        gain: Gain::Constant { kp: 30.0, kd: None },
        kind: TaskKind::Gaze { frame: model.frame_id("head_camera")?, point: Vector3::new(1.5, 0.2, 1.0), image_target: Vector2::zeros() },
    })?;
    Ok(ctrl)
}

/// talos_reduced's half-sitting-like configuration (knees bent), feet on z = 0.
pub fn talos_standing(model: &Model) -> crate::Result<DVector<f64>> {
    let mut q = model.neutral();
    let names = model.joint_names();
    let set = |q: &mut DVector<f64>, n: &str, v: f64| {
        if let Some(j) = names.iter().position(|x| x == n) {
            q[7 + j] = v;
        }
    };
    for side in ["left", "right"] {
        set(&mut q, &format!("leg_{side}_3_joint"), -0.41);
        set(&mut q, &format!("leg_{side}_4_joint"), 0.82);
        set(&mut q, &format!("leg_{side}_5_joint"), -0.41);
    }
    on_floor(model, &mut q, "left_sole_link")?;
    Ok(q)
}

/// Stack (b) on talos_reduced at `q` (TSID's demo: feet 0.2 x 0.1 m, mu 0.3).
pub fn stack_b(model: &Arc<Model>, q: &DVector<f64>) -> crate::Result<Controller> {
    let mut ctrl = Controller::new(model.clone(), ControllerParams::default())?;
    for side in ["left", "right"] {
        let frame = model.frame_id(&format!("{side}_sole_link"))?;
        ctrl.add_established_contact(ContactSpec::rectangle(&format!("{side}_foot"), frame, Se3::identity(), 0.2, 0.1, 0.3))?;
    }
    let mut data = Data::new(model);
    let c = com::com(model, &mut data, q.as_slice())?;
    forward_kinematics(model, &mut data, q.as_slice())?;
    ctrl.add_task(Task::com("com", 10, 20.0, c))?;
    let mut hand = frame_placement(model, &data, model.frame_id("gripper_right_base_link")?);
    hand.trans += Vector3::new(0.1, 0.0, 0.1);
    ctrl.add_task(pose(model, "right_hand", "gripper_right_base_link", 20, hand, [true; 6], 30.0)?)?;
    let nj = model.njoints();
    ctrl.add_task(Task::posture("posture", 30, 10.0, q.rows(7, nj).into_owned()))?;
    Ok(ctrl)
}
