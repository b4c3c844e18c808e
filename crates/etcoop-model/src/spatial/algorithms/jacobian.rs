//! Tool Jacobian `J (6 × n)` of a spatial tree in world axes at the tool point, such that
//! `(ṗ_t, ω_t) = J q̇` (rows `v_x, v_y, v_z, ω_x, ω_y, ω_z`; Pinocchio's `LOCAL_WORLD_ALIGNED`).
//! Column `j` for a joint on the base–tool path: `(â_j × (p_t − p_j), â_j)`; zero otherwise
//! (Murray, Li, Sastry 1994, §3.4; Featherstone 2008, §4.2).
//! Requires [`forward_kinematics`](super::forward_kinematics::forward_kinematics). No allocation.
use crate::spatial::arm::{SpatialArm, SpatialArmData};

/// Fill `data.jac` from the current kinematics.
pub fn tool_jacobian(arm: &SpatialArm, data: &mut SpatialArmData) {
    let pt = data.tool_pose.translation;
    let js = data.jac.as_mut_slice();
    for j in 0..arm.dof() {
        let col = &mut js[6 * j..6 * j + 6];
        if data.on_tool_path[j] {
            let a = data.axis_w[j];
            let l = a.cross(&(pt - data.body_pose[j].translation));
            col.copy_from_slice(&[l.x, l.y, l.z, a.x, a.y, a.z]);
        } else {
            col.fill(0.0);
        }
    }
}
