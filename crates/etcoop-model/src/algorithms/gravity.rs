//! Gravity torque `G(q)`: the potential-energy gradient, `G_j = Σ_{k≥j} m_k g (c_k − p_j)_x`
//! (the moment about joint `j` of the weights of the links outboard of it; gravity along −z).
//! Requires forward kinematics first. Independent of RNEA (which gives the same with q̇ = q̈ = 0).
use crate::arm::{ArmData, ArmModel};

/// Fill `data.gravity` (n) for gravity `g` (m/s²).
pub fn gravity_torque(model: &ArmModel, data: &mut ArmData, g: f64) {
    let n = model.dof();
    for j in 0..n {
        let pj = data.joint_pos[j];
        let mut s = 0.0;
        for k in j..n {
            s += model.links[k].mass * (data.com_pos[k][0] - pj[0]);
        }
        data.gravity[j] = g * s;
    }
}
