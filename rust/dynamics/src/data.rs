//! The mutable workspace of the tangent-space algorithms (Pinocchio's `Data`).
//! Allocated once per model; no algorithm allocates afterwards.

use nalgebra::{DMatrix, DVector, Matrix6, Vector3, Vector6};

use crate::model::Model;
use crate::spatial::{Force, Inertia, Motion, Se3};

/// Workspace and outputs of the algorithms. Quantities prefixed `o` are in
/// world axes, spatial vectors taken at the world origin.
#[derive(Clone, Debug)]
pub struct Data {
    /// World placement of each body frame.
    pub omi: Vec<Se3>,
    /// World spatial velocity of each body.
    pub ov: Vec<Motion>,
    /// World spatial acceleration of each body (last kinematics call).
    pub oa: Vec<Motion>,
    /// World wrench transmitted by each body's joint (RNEA).
    pub of: Vec<Force>,
    /// World inertia of each body.
    pub oinertia: Vec<Inertia>,
    /// World composite (subtree) inertia of each body.
    pub oycrb: Vec<Inertia>,
    /// World spatial Jacobian column of every degree of freedom (`nv` of them).
    pub jcol: Vec<Motion>,
    /// Generalized forces (RNEA, nle, gravity).
    pub tau: DVector<f64>,
    /// Generalized accelerations (ABA).
    pub ddq: DVector<f64>,
    /// Joint-space inertia matrix (CRBA), full symmetric.
    pub mass_matrix: DMatrix<f64>,
    /// Centroidal momentum matrix `A_g`, 6 x nv (`[linear; angular about the CoM]`).
    pub ag: DMatrix<f64>,
    /// CoM Jacobian, 3 x nv (world axes).
    pub com_jacobian: DMatrix<f64>,
    /// Centre of mass in world axes.
    pub com: Vector3<f64>,
    /// A frame Jacobian, 6 x nv.
    pub frame_jacobian: DMatrix<f64>,
    pub(crate) aba_ia: Vec<Matrix6<f64>>,
    pub(crate) aba_pa: Vec<Force>,
    pub(crate) aba_u: Vec<Vector6<f64>>,
    pub(crate) aba_d: Vec<f64>,
    pub(crate) aba_uu: Vec<f64>,
    pub(crate) aba_c: Vec<Motion>,
}

impl Data {
    /// Allocates the workspace for `model`.
    pub fn new(model: &Model) -> Data {
        let nb = model.nbodies();
        let nv = model.nv;
        Data {
            omi: vec![Se3::identity(); nb],
            ov: vec![Motion::zero(); nb],
            oa: vec![Motion::zero(); nb],
            of: vec![Force::zero(); nb],
            oinertia: vec![Inertia::zero(); nb],
            oycrb: vec![Inertia::zero(); nb],
            jcol: vec![Motion::zero(); nv],
            tau: DVector::zeros(nv),
            ddq: DVector::zeros(nv),
            mass_matrix: DMatrix::zeros(nv, nv),
            ag: DMatrix::zeros(6, nv),
            com_jacobian: DMatrix::zeros(3, nv),
            com: Vector3::zeros(),
            frame_jacobian: DMatrix::zeros(6, nv),
            aba_ia: vec![Matrix6::zeros(); nb],
            aba_pa: vec![Force::zero(); nb],
            aba_u: vec![Vector6::zeros(); nb],
            aba_d: vec![0.0; nb],
            aba_uu: vec![0.0; nb],
            aba_c: vec![Motion::zero(); nb],
        }
    }
}
