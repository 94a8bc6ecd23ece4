//! Conversions between nalgebra (our physics types) and rapier's glam-based math
//! types (`rapier3d_f64::math::{Vector, Rotation, Pose}` = glam `DVec3`, `DQuat`,
//! glamx `DPose3`). Only used at the boundary of the rapier world.

use contactgym_dynamics::spatial::{quat_to_rot, rot_to_quat, Se3};
use nalgebra::{Matrix3, Vector3};
use rapier3d_f64::math::{Pose, Rotation, Vector};

#[inline]
pub fn vec_to_r(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

#[inline]
pub fn vec_from_r(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// Rotation matrix -> glam quaternion (Shepperd's method, `w >= 0`).
#[inline]
pub fn rot_to_r(m: &Matrix3<f64>) -> Rotation {
    let [x, y, z, w] = rot_to_quat(m);
    Rotation::from_xyzw(x, y, z, w)
}

/// Unit quaternion `(x, y, z, w)` -> glam quaternion (normalised).
#[inline]
pub fn quat_to_r(x: f64, y: f64, z: f64, w: f64) -> Rotation {
    let n = (x * x + y * y + z * z + w * w).sqrt();
    Rotation::from_xyzw(x / n, y / n, z / n, w / n)
}

/// glam quaternion -> rotation matrix.
#[inline]
pub fn rot_from_r(r: Rotation) -> Matrix3<f64> {
    quat_to_rot(r.x, r.y, r.z, r.w)
}

#[inline]
pub fn se3_to_r(m: &Se3) -> Pose {
    Pose::from_parts(vec_to_r(&m.trans), rot_to_r(&m.rot))
}
