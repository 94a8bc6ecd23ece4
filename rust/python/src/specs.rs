//! Python spec objects (the dataclasses of `contactgym.specs`) -> the Rust task,
//! contact and option types. Each spec has a `kind` and the fields of its Rust
//! counterpart; the defaults live in the Python dataclasses.

use contactgym_control::{ContactSpec, Gain, OptionKind, Task, TaskKind};
use contactgym_dynamics::spatial::{rpy_to_rot, Se3};
use contactgym_dynamics::Model;
use nalgebra::{DVector, Matrix3, Vector2, Vector3, Vector6};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::convert::{matrix3, vector, vector3};

/// Attribute `name` of `spec`, converted; a `ValueError` naming the spec and field.
fn field<'py, T>(spec: &Bound<'py, PyAny>, name: &str) -> PyResult<T>
where
    T: for<'a> FromPyObject<'a, 'py>,
    for<'a> <T as FromPyObject<'a, 'py>>::Error: Into<PyErr>,
{
    let value = spec.getattr(name).map_err(|e| PyValueError::new_err(format!("{}.{name}: {e}", type_name(spec))))?;
    value.extract::<T>().map_err(|e| PyValueError::new_err(format!("{}.{name}: {}", type_name(spec), e.into())))
}

/// Attribute `name` of `spec`, `None` when absent or `None`.
fn optional<'py>(spec: &Bound<'py, PyAny>, name: &str) -> Option<Bound<'py, PyAny>> {
    spec.getattr(name).ok().filter(|v| !v.is_none())
}

fn required<'py>(spec: &Bound<'py, PyAny>, name: &str) -> PyResult<Bound<'py, PyAny>> {
    optional(spec, name).ok_or_else(|| PyValueError::new_err(format!("{}.{name} is required", type_name(spec))))
}

fn type_name(spec: &Bound<'_, PyAny>) -> String {
    spec.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "spec".into())
}

/// Index of the model frame `name` (a `ValueError` naming it if unknown).
pub(crate) fn frame_id(model: &Model, name: &str) -> PyResult<usize> {
    model.frame_id(name).map_err(crate::errors::dynamics)
}

/// A rotation: a 3x3 matrix or roll-pitch-yaw (3 numbers); identity when absent.
pub(crate) fn rotation(obj: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Matrix3<f64>> {
    match obj {
        None => Ok(Matrix3::identity()),
        Some(o) => match vector(o, name) {
            Ok(rpy) if rpy.len() == 3 => Ok(rpy_to_rot(rpy[0], rpy[1], rpy[2])),
            _ => matrix3(o, name),
        },
    }
}

fn mask<const N: usize>(spec: &Bound<'_, PyAny>) -> PyResult<[bool; N]> {
    let m: Vec<bool> = field(spec, "mask")?;
    m.try_into().map_err(|m: Vec<bool>| PyValueError::new_err(format!("{}.mask has {} entries, expected {N}", type_name(spec), m.len())))
}

fn gain(spec: &Bound<'_, PyAny>) -> PyResult<Gain> {
    Ok(match field::<Option<(f64, f64, f64)>>(spec, "adaptive")? {
        Some((l0, linf, beta)) => Gain::Adaptive { l0, linf, beta },
        None => Gain::Constant { kp: field(spec, "kp")?, kd: field(spec, "kd")? },
    })
}

/// A task spec (`PoseTask`, `ComTask`, `PostureTask`, `GazeTask`).
pub(crate) fn task(model: &Model, spec: &Bound<'_, PyAny>) -> PyResult<Task> {
    let kind: String = field(spec, "kind")?;
    let task_kind = match kind.as_str() {
        "pose" => TaskKind::Pose {
            frame: frame_id(model, &field::<String>(spec, "frame")?)?,
            mask: mask::<6>(spec)?,
            target: Se3::new(rotation(optional(spec, "rotation").as_ref(), "rotation")?, vector3(&required(spec, "target")?, "target")?),
            velocity: Vector6::zeros(),
            acceleration: Vector6::zeros(),
        },
        "com" => TaskKind::Com {
            mask: mask::<3>(spec)?,
            target: vector3(&required(spec, "target")?, "target")?,
            velocity: Vector3::zeros(),
            acceleration: Vector3::zeros(),
        },
        "posture" => {
            let target = DVector::from_vec(vector(&required(spec, "target")?, "target")?);
            let mask = match optional(spec, "mask") {
                Some(m) => m.extract().map_err(|e| PyValueError::new_err(format!("PostureTask.mask: {e}")))?,
                None => vec![true; target.len()],
            };
            TaskKind::Posture { target, mask }
        }
        "gaze" => {
            let s = vector(&required(spec, "image_target")?, "image_target")?;
            if s.len() != 2 {
                return Err(PyValueError::new_err(format!("GazeTask.image_target must have 2 entries, got {}", s.len())));
            }
            TaskKind::Gaze {
                frame: frame_id(model, &field::<String>(spec, "frame")?)?,
                point: vector3(&required(spec, "point")?, "point")?,
                image_target: Vector2::new(s[0], s[1]),
            }
        }
        other => return Err(PyValueError::new_err(format!("task kind '{other}' is not one of pose, com, posture, gaze"))),
    };
    Ok(Task { name: field(spec, "name")?, priority: field(spec, "priority")?, weight: field(spec, "weight")?, gain: gain(spec)?, kind: task_kind })
}

/// A `Contact` spec and whether it is `established` (full force at once).
pub(crate) fn contact(model: &Model, spec: &Bound<'_, PyAny>) -> PyResult<(ContactSpec, bool)> {
    let name: String = field(spec, "name")?;
    let frame = frame_id(model, &field::<String>(spec, "frame")?)?;
    let offset = Se3::new(rotation(optional(spec, "offset_rotation").as_ref(), "offset_rotation")?, vector3(&required(spec, "offset")?, "offset")?);
    let mu: f64 = field(spec, "mu")?;
    let size: Option<(f64, f64)> = field(spec, "size")?;
    let vertices: Option<Vec<Vec<f64>>> = field(spec, "vertices")?;
    let mut c = match (size, vertices) {
        (Some((lx, ly)), None) => ContactSpec::rectangle(&name, frame, offset, lx, ly, mu),
        (None, Some(vs)) => {
            let mut s = ContactSpec::point(&name, frame, offset, mu);
            s.vertices = vs
                .iter()
                .map(|v| match v.len() {
                    2 => Ok(Vector3::new(v[0], v[1], 0.0)),
                    3 => Ok(Vector3::new(v[0], v[1], v[2])),
                    n => Err(PyValueError::new_err(format!("contact '{name}': a vertex has {n} coordinates, expected 2 or 3"))),
                })
                .collect::<PyResult<_>>()?;
            s
        }
        (None, None) => ContactSpec::point(&name, frame, offset, mu),
        (Some(_), Some(_)) => return Err(PyValueError::new_err(format!("contact '{name}': give size or vertices, not both"))),
    };
    c.generators = field(spec, "generators")?;
    c.kd = field(spec, "kd")?;
    c.ramp_time = field(spec, "ramp_time")?;
    c.max_normal_force = field(spec, "max_normal_force")?;
    Ok((c, field(spec, "established")?))
}

/// An option spec (`Reach`, `Release`, `MoveCom`, `Posture`, `LookAt`,
/// `LowerPelvis`), with its task's `priority` and its `timeout`.
pub(crate) fn option(model: &Model, spec: &Bound<'_, PyAny>) -> PyResult<(OptionKind, i32, f64)> {
    let kind: String = field(spec, "kind")?;
    let option = match kind.as_str() {
        "reach" => {
            let frame: String = field(spec, "frame")?;
            let fid = frame_id(model, &frame)?;
            let (lx, ly): (f64, f64) = field(spec, "size")?;
            let name = field::<Option<String>>(spec, "contact")?.unwrap_or_else(|| frame.clone());
            let contact = ContactSpec::rectangle(&name, fid, Se3::identity(), lx, ly, field(spec, "mu")?);
            let target = Se3::new(rotation(optional(spec, "rotation").as_ref(), "rotation")?, vector3(&required(spec, "target")?, "target")?);
            OptionKind::Reach { frame, target, approach: field(spec, "approach")?, contact }
        }
        "release" => OptionKind::Release { contact: field(spec, "contact")? },
        "move_com" => OptionKind::MoveCom { target: vector3(&required(spec, "target")?, "target")? },
        "posture" => OptionKind::Posture { target: DVector::from_vec(vector(&required(spec, "target")?, "target")?) },
        "look_at" => OptionKind::LookAt { frame: field(spec, "frame")?, point: vector3(&required(spec, "point")?, "point")? },
        "lower_pelvis" => OptionKind::LowerPelvis { frame: field(spec, "frame")?, height: field(spec, "height")?, duration: field(spec, "duration")? },
        "recover" => OptionKind::Recover {
            com: vector3(&required(spec, "com")?, "com")?,
            duration: field(spec, "duration")?,
            upright: field(spec, "upright")?,
            release: field(spec, "release")?,
        },
        other => {
            return Err(PyValueError::new_err(format!(
                "option kind '{other}' is not one of reach, release, move_com, posture, look_at, lower_pelvis, recover"
            )))
        }
    };
    Ok((option, field(spec, "priority")?, field(spec, "timeout")?))
}
