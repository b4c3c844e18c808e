//! Recursive Newton–Euler inverse dynamics (Featherstone, *Rigid Body Dynamics Algorithms*, 2008,
//! §5.3, Table 5.1) of a spatial tree, in world coordinates at the origin (linear first):
//! `τ = M(q) q̈ + C(q, q̇) q̇ + G(q) + B(q̇)`.
//!
//! Forward pass (parents first): `v_j = v_λ + s_j q̇_j`,
//! `a_j = a_λ + s_j q̈_j + (v_j × s_j) q̇_j` (since `ṡ_j = v_j × s_j` in a fixed frame), with the
//! base acceleration `a_0 = (0, 0, g, 0, 0, 0)` standing in for gravity along −z;
//! `f_j = I_j a_j + v_j ×* I_j v_j`. Backward pass (children first): `f_λ += f_j`,
//! `τ_j = s_jᵀ f_j + Ge_j² I_m,j q̈_j + b_j q̇_j + f_c,j tanh(q̇_j/ω_c,j)`.
//! Requires [`forward_kinematics`](super::forward_kinematics::forward_kinematics). O(n).
//! No allocation.
use super::crba::body_inertias;
use crate::spatial::algebra::Motion;
use crate::spatial::arm::{SpatialArm, SpatialArmData};
use crate::spatial::se3::Vec3;

/// Joint torques `tau` (n) for `(q̇, q̈)` at the configuration of the last forward kinematics,
/// under gravity `g` (m/s², along −z). Overwrites `data.v`, `data.a`, `data.f`, `data.inertia_w`.
pub fn rnea(
    arm: &SpatialArm,
    data: &mut SpatialArmData,
    qd: &[f64],
    qdd: &[f64],
    g: f64,
    tau: &mut [f64],
) {
    body_inertias(arm, data);
    rnea_prepared(arm, data, qd, qdd, g, tau);
}

/// [`rnea`] when `data.inertia_w` is already up to date (right after
/// [`mass_matrix`](super::crba::mass_matrix) at the same configuration).
pub(crate) fn rnea_prepared(
    arm: &SpatialArm,
    data: &mut SpatialArmData,
    qd: &[f64],
    qdd: &[f64],
    g: f64,
    tau: &mut [f64],
) {
    let n = arm.dof();
    let a0 = Motion::new(Vec3::new(0.0, 0.0, g), Vec3::zeros());
    for j in 0..n {
        let (vp, ap) = match arm.bodies[j].parent {
            Some(p) => (data.v[p], data.a[p]),
            None => (Motion::zero(), a0),
        };
        let s = data.s[j];
        let v = vp.add_scaled(&s, qd[j]);
        let a = ap.add_scaled(&s, qdd[j]).add_scaled(&v.cross(&s), qd[j]);
        let iw = &data.inertia_w[j];
        let f = iw.apply(&a).add(&v.cross_force(&iw.apply(&v)));
        data.v[j] = v;
        data.a[j] = a;
        data.f[j] = f;
    }
    for j in (0..n).rev() {
        let b = &arm.bodies[j];
        let fj = data.f[j];
        tau[j] = data.s[j].dot(&fj) + b.reflected_inertia() * qdd[j] + b.friction_torque(qd[j]);
        if let Some(p) = b.parent {
            data.f[p] = data.f[p].add(&fj);
        }
    }
}
