//! Every term of a whole-body control tick from one pass of the kinematics
//! (Pinocchio's `computeAllTerms`): the placements and velocities are computed
//! once, where [`rnea::nle`], [`crba::crba`], [`com::com_jacobian_and_centroidal`]
//! and [`kinematics::forward_kinematics_bias`] would each redo them.
//!
//! [`rnea::nle`]: crate::rnea::nle
//! [`crba::crba`]: crate::crba::crba
//! [`com::com_jacobian_and_centroidal`]: crate::com::com_jacobian_and_centroidal
//! [`kinematics::forward_kinematics_bias`]: crate::kinematics::forward_kinematics_bias

use crate::check;
use crate::data::Data;
use crate::error::Result;
use crate::kinematics::{check_configuration, placements, velocities};
use crate::model::Model;

/// At `(q, v)`, into `data`: the nonlinear effects `h(q, v)` in `data.tau`,
/// the mass matrix `M(q)` in `data.mass_matrix`, the CoM, its Jacobian and
/// the centroidal matrix (`data.com`, `data.com_jacobian`, `data.ag`), and the
/// placements, velocities and bias accelerations (zero `a`, no gravity) from
/// which [`crate::jacobian::drift_from_data`] and
/// [`crate::com::com_drift_from_data`] read the `Jdot v` terms.
pub fn all_terms(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> Result<()> {
    check_configuration(model, q)?;
    check::vector("v", v, model.nv)?;
    placements(model, data, q);
    velocities(model, data, v);
    crate::rnea::bias_accelerations(model, data, v, &crate::rnea::gravity_offset(model));
    crate::rnea::backward(model, data, None);
    crate::crba::composite_inertias(model, data);
    crate::crba::mass_matrix_from_composites(model, data);
    crate::com::centroidal_from_composites(model, data);
    crate::jacobian::zero_acceleration_kinematics(model, data, v);
    Ok(())
}
