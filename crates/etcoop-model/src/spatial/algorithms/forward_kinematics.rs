//! Forward kinematics of a spatial tree: body poses on SE(3), joint axes, centres of mass, the
//! tool pose, and (with [`update_kinematics`]) the body spatial velocities and the tool twist.
//!
//! Positions (parents before children, one Rodrigues rotation per joint):
//! `X_W_Bj = X_W_parent · X_origin,j · Rot(a_j, q_j)` with `X_W_parent = X_W_base` for a root body;
//! the world joint axis is `â_j = R_Bj a_j` (a rotation about `a_j` leaves it fixed) through the
//! joint point `p_j` (translation of `X_W_Bj`); the centre of mass is `c_j = X_W_Bj c_j^B`; the
//! tool pose is `X_W_tool = X_W_Bt · X_Bt_tool`.
//! Velocities (Featherstone 2008, §4.1, world frame at the origin, linear first):
//! `s_j = (p_j × â_j, â_j)`, `v_j = v_parent + s_j q̇_j` (`v_root-parent = 0`). The tool twist is
//! `(v_t + ω_t × p_t, ω_t)` from the spatial velocity `(v_t, ω_t)` of the tool's body.
//! O(n). No allocation.
use crate::spatial::algebra::Motion;
use crate::spatial::arm::{SpatialArm, SpatialArmData};
use crate::spatial::se3::{axis_angle, Pose};

/// Fill `body_pose`, `axis_w`, `com_w`, `s` and `tool_pose` from `q` (n).
pub fn forward_kinematics(arm: &SpatialArm, data: &mut SpatialArmData, q: &[f64]) {
    for (j, b) in arm.bodies.iter().enumerate() {
        let parent = match b.parent {
            Some(p) => data.body_pose[p],
            None => arm.base,
        };
        let joint = parent.compose(&b.origin);
        let rot = axis_angle(&b.axis, q[j]);
        let pose = Pose::new(joint.rotation * rot, joint.translation);
        let a = joint.rotation * b.axis;
        data.axis_w[j] = a;
        data.com_w[j] = pose.transform_point(&b.com);
        data.s[j] = Motion::new(pose.translation.cross(&a), a);
        data.body_pose[j] = pose;
    }
    data.tool_pose = data.body_pose[arm.tool.body].compose(&arm.tool.placement);
}

/// [`forward_kinematics`] plus the body spatial velocities `v` and the tool twist.
pub fn update_kinematics(arm: &SpatialArm, data: &mut SpatialArmData, q: &[f64], qd: &[f64]) {
    forward_kinematics(arm, data, q);
    for (j, b) in arm.bodies.iter().enumerate() {
        let vp = match b.parent {
            Some(p) => data.v[p],
            None => Motion::zero(),
        };
        data.v[j] = vp.add_scaled(&data.s[j], qd[j]);
    }
    let vt = data.v[arm.tool.body];
    let pt = data.tool_pose.translation;
    let lin = vt.point_velocity(&pt);
    data.tool_twist = [lin.x, lin.y, lin.z, vt.ang.x, vt.ang.y, vt.ang.z];
}
