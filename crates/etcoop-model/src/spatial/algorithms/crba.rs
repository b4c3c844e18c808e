//! Composite-rigid-body algorithm (Featherstone, *Rigid Body Dynamics Algorithms*, 2008, §6.2)
//! for the joint-space mass matrix of a spatial tree, in world coordinates at the origin.
//!
//! Body inertias `I_j` at the origin (world axes, see [`algebra`](crate::spatial::algebra)) from
//! `R_Bj I_c,j R_Bjᵀ` and `c_j`. Composite inertias `I^c_j = I_j + Σ_{children} I^c_child`
//! (all in one frame, so plain sums, accumulated leaves first). For `i` on the path from the root
//! to `j` (i ≤ j): `M_ij = M_ji = s_iᵀ I^c_j s_j`; other entries (different branches) are 0. The
//! reflected rotor inertia `Ge_j² I_m,j` (armature) is added on the diagonal (theory §2).
//! Requires [`forward_kinematics`](super::forward_kinematics::forward_kinematics). O(n·depth).
//! No allocation.
use crate::spatial::algebra::Inertia;
use crate::spatial::arm::{SpatialArm, SpatialArmData};

/// Fill `data.inertia_w` (world-frame body inertias at the origin).
pub(crate) fn body_inertias(arm: &SpatialArm, data: &mut SpatialArmData) {
    for (j, b) in arm.bodies.iter().enumerate() {
        let r = data.body_pose[j].rotation;
        let ic = r * b.inertia * r.transpose();
        data.inertia_w[j] = Inertia::from_body(b.mass, &data.com_w[j], &ic);
    }
}

/// Fill `data.mass` (n × n, symmetric positive definite) and `data.inertia_w`, `data.composite`.
pub fn mass_matrix(arm: &SpatialArm, data: &mut SpatialArmData) {
    body_inertias(arm, data);
    let n = arm.dof();
    data.mass.fill(0.0);
    for j in 0..n {
        data.composite[j] = data.inertia_w[j];
    }
    for j in (0..n).rev() {
        if let Some(p) = arm.bodies[j].parent {
            let cj = data.composite[j];
            data.composite[p].add_assign(&cj);
        }
    }
    for j in 0..n {
        let f = data.composite[j].apply(&data.s[j]);
        let mut i = Some(j);
        while let Some(k) = i {
            let mkj = data.s[k].dot(&f);
            data.mass[(k, j)] = mkj;
            data.mass[(j, k)] = mkj;
            i = arm.bodies[k].parent;
        }
        data.mass[(j, j)] += arm.bodies[j].reflected_inertia();
    }
}
