//! Christoffel-consistent Coriolis/centrifugal matrix `C(q, q̇)` (n × n) of a spatial tree
//! (Echeandia & Wensing, "Numerical methods to compute the Coriolis matrix and Christoffel symbols
//! for rigid-body systems", J. Comput. Nonlinear Dynam. 16(9), 2021, Alg. 1).
//!
//! With the body spatial Jacobians `J_k` (columns `s_j` for the joints on the path to body `k`),
//! `v_k = J_k q̇` and `J̇_k` (columns `ṡ_j = v_j × s_j`):
//! `C = Σ_k J_kᵀ (I_k J̇_k + B_k J_k)`, `B(I, v) = ½[(v×*) I + (I v)×̄ − I (v×)]`,
//! where `(f×̄) m = m ×* f`. This `C` is the one built from the Christoffel symbols of `M`
//! (`C_ij = Σ_k ½(∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i) q̇_k`): the derivation substitutes
//! `∂J/∂q_k` into the Christoffel sum (docs/theory.md, spatial model), so `Ṁ − 2C` is skew.
//! With composite sums `I^c_j`, `B^c_j` over the subtree of `j`: for `i` on the path to `j`,
//! `C_ij = s_iᵀ(I^c_j ṡ_j + B^c_j s_j)` and, for `i ≠ j`, `C_ji = s_jᵀ(I^c_j ṡ_i + B^c_j s_i)`.
//! The armature is constant and adds nothing. Requires
//! [`update_kinematics`](super::forward_kinematics::update_kinematics). O(n·depth) 6 × 6 products.
//! No allocation.
use super::crba::body_inertias;
use crate::spatial::algebra::{force_cross_bar_matrix, motion_cross_matrix, motion_vec};
use crate::spatial::arm::{SpatialArm, SpatialArmData};
use nalgebra::Matrix6;

/// Fill `data.coriolis` (and `data.inertia_w`).
pub fn coriolis_matrix(arm: &SpatialArm, data: &mut SpatialArmData) {
    body_inertias(arm, data);
    let n = arm.dof();
    for j in 0..n {
        let v = data.v[j];
        let im = data.inertia_w[j].matrix();
        let iv = data.inertia_w[j].apply(&v);
        let vxm = motion_cross_matrix(&v);
        // (v×*) = −(v×)ᵀ
        let b: Matrix6<f64> =
            0.5 * (-(vxm.transpose()) * im + force_cross_bar_matrix(&iv) - im * vxm);
        data.i_comp[j] = im;
        data.b_comp[j] = b;
        data.sdot[j] = v.cross(&data.s[j]);
    }
    for j in (0..n).rev() {
        if let Some(p) = arm.bodies[j].parent {
            let (ic, bc) = (data.i_comp[j], data.b_comp[j]);
            data.i_comp[p] += ic;
            data.b_comp[p] += bc;
        }
    }
    data.coriolis.fill(0.0);
    for j in 0..n {
        let ic = &data.i_comp[j];
        let bc = &data.b_comp[j];
        let sj = motion_vec(&data.s[j]);
        let sdj = motion_vec(&data.sdot[j]);
        let f1 = ic * sdj + bc * sj;
        // B^c_jᵀ s_j for the transposed entries: C_ji = s_jᵀ(I^c ṡ_i + B^c s_i)
        //   = (I^c s_j)ᵀ ṡ_i + (B^cᵀ s_j)ᵀ s_i.
        let f2 = ic * sj;
        let f3 = bc.transpose() * sj;
        let mut i = Some(j);
        while let Some(k) = i {
            let sk = motion_vec(&data.s[k]);
            data.coriolis[(k, j)] = sk.dot(&f1);
            if k != j {
                let sdk = motion_vec(&data.sdot[k]);
                data.coriolis[(j, k)] = f2.dot(&sdk) + f3.dot(&sk);
            }
            i = arm.bodies[k].parent;
        }
    }
}
