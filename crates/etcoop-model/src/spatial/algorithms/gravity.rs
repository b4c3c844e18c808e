//! Gravity torque `G(q) = ∂V/∂q` of a spatial tree, `V = Σ_k m_k g c_k,z` (gravity along −z):
//! `G_j = g ẑ · (â_j × Σ_{k ∈ subtree(j)} m_k (c_k − p_j))`, since `∂c_k/∂q_j = â_j × (c_k − p_j)`
//! for every body `k` outboard of joint `j` (Siciliano et al., *Robotics*, 2009, §7.2).
//! Subtree sums of `m` and `m c` are accumulated leaves first. Independent of RNEA (which gives
//! the same with q̇ = q̈ = 0). Requires
//! [`forward_kinematics`](super::forward_kinematics::forward_kinematics). O(n). Uses
//! `data.composite` as scratch for the subtree sums.
use crate::spatial::arm::{SpatialArm, SpatialArmData};
use crate::spatial::se3::Vec3;

/// Fill `data.gravity` (n) for gravity `g` (m/s²).
pub fn gravity_torque(arm: &SpatialArm, data: &mut SpatialArmData, g: f64) {
    let n = arm.dof();
    for j in 0..n {
        let m = arm.bodies[j].mass;
        data.composite[j].mass = m;
        data.composite[j].h = data.com_w[j] * m;
    }
    for j in (0..n).rev() {
        if let Some(p) = arm.bodies[j].parent {
            let (m, h) = (data.composite[j].mass, data.composite[j].h);
            data.composite[p].mass += m;
            data.composite[p].h += h;
        }
    }
    for j in 0..n {
        let c = &data.composite[j];
        let lever = c.h - data.body_pose[j].translation * c.mass;
        data.gravity[j] = g * data.axis_w[j].cross(&lever).dot(&Vec3::z());
    }
}
