//! Shared set-up of the controller tests: the humanoid standing on two feet,
//! and the QP-integrated loop (semi-implicit Euler on the controller's own qdd).

#![allow(dead_code)]

use std::sync::Arc;

use contactgym_control::{ContactSpec, Controller, ControllerParams, Gain, Task, TaskKind};
use contactgym_dynamics::kinematics::{forward_kinematics, frame_placement, integrate};
use contactgym_dynamics::spatial::Se3;
use contactgym_dynamics::{com, Data, Model};
use nalgebra::{DVector, Vector3, Vector6};

pub fn humanoid() -> Arc<Model> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/humanoid/humanoid.urdf");
    Arc::new(Model::from_urdf_file(path, true).expect("humanoid loads"))
}

/// A slightly bent standing posture with the soles on z = 0.
pub fn standing_configuration(model: &Model) -> DVector<f64> {
    let mut q = model.neutral();
    let names = model.joint_names();
    let set = |q: &mut DVector<f64>, name: &str, value: f64| {
        let j = names.iter().position(|n| n == name).expect("joint exists");
        q[7 + j] = value;
    };
    for side in ["l", "r"] {
        set(&mut q, &format!("{side}_hip_pitch"), -0.3);
        set(&mut q, &format!("{side}_knee"), 0.6);
        set(&mut q, &format!("{side}_ankle_pitch"), -0.3);
        set(&mut q, &format!("{side}_elbow"), -0.3);
    }
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, q.as_slice()).unwrap();
    let sole = frame_placement(model, &data, model.frame_id("l_sole").unwrap());
    q[2] -= sole.trans.z;
    q
}

/// The sole contact: the sole box (0.22 x 0.13 m) is 1.5 cm ahead of the sole frame.
pub fn sole_contact(model: &Model, side: &str, lx: f64, ly: f64) -> ContactSpec {
    let frame = model.frame_id(&format!("{side}_sole")).unwrap();
    let offset = Se3::new(nalgebra::Matrix3::identity(), Vector3::new(0.015, 0.0, 0.0));
    let mut c = ContactSpec::rectangle(&format!("{side}_foot"), frame, offset, lx, ly, 0.8);
    c.ramp_time = 0.0;
    c
}

/// Controller with both feet in contact, a CoM task and a posture task.
pub fn standing_controller(model: &Arc<Model>, q: &DVector<f64>) -> Controller {
    let mut ctrl = Controller::new(model.clone(), ControllerParams::default()).unwrap();
    ctrl.add_established_contact(sole_contact(model, "l", 0.22, 0.13)).unwrap();
    ctrl.add_established_contact(sole_contact(model, "r", 0.22, 0.13)).unwrap();
    let mut data = Data::new(model);
    let c = com::com(model, &mut data, q.as_slice()).unwrap();
    ctrl.add_task(Task::com("com", 10, 100.0, c))
    .unwrap();
    let nj = model.njoints();
    ctrl.add_task(Task::posture("posture", 30, 25.0, q.rows(7, nj).into_owned()))
    .unwrap();
    ctrl
}

/// A pose task on `frame` towards `target`.
pub fn pose_task(model: &Model, name: &str, frame: &str, priority: i32, target: Se3, mask: [bool; 6], kp: f64) -> Task {
    Task {
        name: name.into(),
        priority,
        weight: 1.0,
        gain: Gain::Constant { kp, kd: None },
        kind: TaskKind::Pose {
            frame: model.frame_id(frame).unwrap(),
            mask,
            target,
            velocity: Vector6::zeros(),
            acceleration: Vector6::zeros(),
        },
    }
}

/// One QP-integrated step: `v += qdd dt`, `q = q (+) v dt`.
pub fn integrate_step(model: &Model, q: &mut DVector<f64>, v: &mut DVector<f64>, qdd: &DVector<f64>, dt: f64) {
    *v += qdd * dt;
    *q = integrate(model, q.as_slice(), (&*v * dt).as_slice()).unwrap();
}

/// Scale of a level's right-hand side: the norm of its finite bounds.
pub fn level_scale(h: &contactgym_hqp::Hierarchy, k: usize) -> f64 {
    let l = &h.levels[k];
    l.lb.iter().chain(l.ub.iter()).filter(|x| x.is_finite()).map(|x| x * x).sum::<f64>().sqrt()
}

/// Index of the level whose name starts with `prefix`.
pub fn level_index(out: &contactgym_control::ControlOutput, prefix: &str) -> usize {
    out.level_names.iter().position(|n| n.starts_with(prefix)).unwrap_or_else(|| panic!("no level '{prefix}' in {:?}", out.level_names))
}

/// World placement of a frame at `q`.
pub fn placement(model: &Model, q: &DVector<f64>, frame: &str) -> Se3 {
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, q.as_slice()).unwrap();
    frame_placement(model, &data, model.frame_id(frame).unwrap())
}

/// Centre of mass at `q`.
pub fn com_at(model: &Model, q: &DVector<f64>) -> Vector3<f64> {
    let mut data = Data::new(model);
    com::com(model, &mut data, q.as_slice()).unwrap()
}
