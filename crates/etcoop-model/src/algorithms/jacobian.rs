//! Tool-point Jacobian `J (3 × n)` of a planar chain in world coordinates, such that
//! `(ṗ_x, ṗ_z, φ̇) = J q̇`. Column `i`: `(perp(p_t − p_i), 1)` with `perp(r) = (−r_z, r_x)`.
//! Requires [`forward_kinematics`](super::forward_kinematics::forward_kinematics) first.
use crate::arm::{ArmData, ArmModel};
use crate::perp;

/// Fill `data.jac` from the current kinematics.
pub fn tool_jacobian(model: &ArmModel, data: &mut ArmData) {
    let tp = [data.tool_pose[0], data.tool_pose[1]];
    for i in 0..model.dof() {
        let p = data.joint_pos[i];
        let d = perp([tp[0] - p[0], tp[1] - p[1]]);
        data.jac[(0, i)] = d[0];
        data.jac[(1, i)] = d[1];
        data.jac[(2, i)] = 1.0;
    }
}
