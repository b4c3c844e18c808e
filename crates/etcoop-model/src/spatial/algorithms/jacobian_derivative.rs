//! Time derivative of the tool Jacobian, `J̇ (6 × n)`, and the bias acceleration `J̇ q̇`, such that
//! `(p̈_t, ω̇_t) = J q̈ + J̇ q̇` (classical acceleration of the tool point, world axes).
//!
//! Column `j` of `J` is `(â_j × (p_t − p_j), â_j)`. With `ω_j` the angular velocity of body `j`,
//! `d/dt â_j = ω_j × â_j`, `ṗ_j` the velocity of the joint point (a point on the axis moves with
//! the body) and `ṗ_t` that of the tool point, column `j` of `J̇` is
//! `(ω_j × â_j × (p_t − p_j) + â_j × (ṗ_t − ṗ_j), ω_j × â_j)`.
//! Requires [`update_kinematics`](super::forward_kinematics::update_kinematics). No allocation.
use crate::spatial::arm::{SpatialArm, SpatialArmData};
use crate::spatial::se3::Vec3;

/// Fill `data.jac_dot` and `data.jdot_qd` from the current kinematics and `qd`.
pub fn tool_jacobian_derivative(arm: &SpatialArm, data: &mut SpatialArmData, qd: &[f64]) {
    let pt = data.tool_pose.translation;
    let vt = Vec3::new(data.tool_twist[0], data.tool_twist[1], data.tool_twist[2]);
    let mut acc = [0.0; 6];
    let js = data.jac_dot.as_mut_slice();
    for j in 0..arm.dof() {
        let col = &mut js[6 * j..6 * j + 6];
        if !data.on_tool_path[j] {
            col.fill(0.0);
            continue;
        }
        let a = data.axis_w[j];
        let vj = data.v[j];
        let pj = data.body_pose[j].translation;
        let adot = vj.ang.cross(&a);
        let pjdot = vj.point_velocity(&pj);
        let l = adot.cross(&(pt - pj)) + a.cross(&(vt - pjdot));
        let c = [l.x, l.y, l.z, adot.x, adot.y, adot.z];
        col.copy_from_slice(&c);
        for r in 0..6 {
            acc[r] += c[r] * qd[j];
        }
    }
    data.jdot_qd = acc;
}
