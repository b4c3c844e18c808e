//! Christoffel-consistent Coriolis/centrifugal matrix `C(q, q̇)` (n × n).
//!
//! `M = Σ_k (m_k J_{c,k}ᵀ J_{c,k} + I_k J_{ω,k}ᵀ J_{ω,k}) + diag(Ge² I_m)`. In the plane the
//! angular Jacobians `J_{ω,k}` are constant rows of ones and the rotor term is constant, so
//! `C = Σ_k m_k J_{c,k}ᵀ J̇_{c,k}`. This is the Christoffel matrix: `J̇_{c,k}(q̇) y =
//! Σ_{ij} ∂²c_k/∂q_i∂q_j q̇_i y_j` is symmetric in `(q̇, y)`, which together with the correct
//! quadratic form `q̇ᵀC q̇` fixes `C` uniquely. Hence `Ṁ − 2C = Σ m (J̇ᵀJ − JᵀJ̇)` is skew.
//! Column `i` of `J_{c,k}` (i ≤ k) is `perp(c_k − p_i)`, of `J̇_{c,k}` `perp(ċ_k − ṗ_i)`.
//! Requires [`update_kinematics`](super::forward_kinematics::update_kinematics). O(n³).
use crate::arm::{ArmData, ArmModel};
use crate::perp;

/// Fill `data.coriolis`.
pub fn coriolis_matrix(model: &ArmModel, data: &mut ArmData) {
    let n = model.dof();
    data.coriolis.fill(0.0);
    for k in 0..n {
        let m = model.links[k].mass;
        let c = data.com_pos[k];
        let cv = data.com_vel[k];
        for i in 0..=k {
            let pi = data.joint_pos[i];
            let ji = perp([c[0] - pi[0], c[1] - pi[1]]);
            for j in 0..=k {
                let vj = data.joint_vel[j];
                let jd = perp([cv[0] - vj[0], cv[1] - vj[1]]);
                data.coriolis[(i, j)] += m * (ji[0] * jd[0] + ji[1] * jd[1]);
            }
        }
    }
}
