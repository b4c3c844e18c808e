//! Time derivative of the tool Jacobian, `J̇ (3 × n)`, and the bias acceleration `J̇ q̇`.
//! Column `i` of `J` is `(perp(p_t − p_i), 1)`, so column `i` of `J̇` is
//! `(perp(ṗ_t − ṗ_i), 0)`. Then `p̈_t = J q̈ + J̇ q̇`.
//! Requires [`update_kinematics`](super::forward_kinematics::update_kinematics) first.
use crate::arm::{ArmData, ArmModel};
use crate::perp;

/// Fill `data.jac_dot` and `data.jdot_qd` from the current kinematics and `qd`.
pub fn tool_jacobian_derivative(model: &ArmModel, data: &mut ArmData, qd: &[f64]) {
    let vt = [data.tool_twist[0], data.tool_twist[1]];
    let mut acc = [0.0; 3];
    for i in 0..model.dof() {
        let vi = data.joint_vel[i];
        let d = perp([vt[0] - vi[0], vt[1] - vi[1]]);
        data.jac_dot[(0, i)] = d[0];
        data.jac_dot[(1, i)] = d[1];
        data.jac_dot[(2, i)] = 0.0;
        acc[0] += d[0] * qd[i];
        acc[1] += d[1] * qd[i];
    }
    data.jdot_qd = acc;
}
