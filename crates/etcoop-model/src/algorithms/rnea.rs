//! Recursive Newton–Euler inverse dynamics (Featherstone 2008, §5.3) in planar spatial algebra at
//! the world origin: `τ = M(q) q̈ + C(q, q̇) q̇ + G(q) + B(q̇)`, `B_j(q̇) = b_j q̇_j + f_c,j tanh(q̇_j/ω_c,j)`.
//!
//! Forward pass: `v_j = v_{j−1} + S_j q̇_j`, `a_j = a_{j−1} + S_j q̈_j + (v_j ×ₘ S_j) q̇_j`,
//! with `a_0 = (0, 0, g)` (the base accelerates upwards to represent gravity along −z).
//! Body force `f_j = I_j a_j + v_j ×_f (I_j v_j)`. Backward pass: `f^c_j = f_j + f^c_{j+1}`,
//! `τ_j = S_jᵀ f^c_j + Ge_j² I_{m,j} q̈_j + B_j(q̇_j)`.
//! Planar cross products (motion `m = (ω, v)`, force `F = (n, f)`):
//! `m ×ₘ m' = (0, −ω v'_z + ω' v_z, ω v'_x − ω' v_x)`, `m ×_f F = (v_x f_z − v_z f_x, −ω f_z, ω f_x)`.
//! Requires forward kinematics first. O(n).
use super::crba::{dot3, mul3, spatial_quantities};
use crate::arm::{ArmData, ArmModel};

#[inline]
fn cross_m(m: [f64; 3], mp: [f64; 3]) -> [f64; 3] {
    [
        0.0,
        -m[0] * mp[2] + mp[0] * m[2],
        m[0] * mp[1] - mp[0] * m[1],
    ]
}

#[inline]
fn cross_f(m: [f64; 3], f: [f64; 3]) -> [f64; 3] {
    [m[1] * f[2] - m[2] * f[1], -m[0] * f[2], m[0] * f[1]]
}

/// Joint torques `tau` (n) for `(q̇, q̈)` at the configuration of the last forward kinematics,
/// under gravity `g` (m/s², along −z).
pub fn rnea(
    model: &ArmModel,
    data: &mut ArmData,
    qd: &[f64],
    qdd: &[f64],
    g: f64,
    tau: &mut [f64],
) {
    spatial_quantities(model, data);
    rnea_prepared(model, data, qd, qdd, g, tau);
}

/// [`rnea`] when `data.s` and `data.inertia_o` are already up to date (e.g. right after
/// [`mass_matrix`](super::crba::mass_matrix) at the same configuration).
pub(crate) fn rnea_prepared(
    model: &ArmModel,
    data: &mut ArmData,
    qd: &[f64],
    qdd: &[f64],
    g: f64,
    tau: &mut [f64],
) {
    let n = model.dof();
    let mut v = [0.0; 3];
    let mut a = [0.0, 0.0, g];
    for j in 0..n {
        let s = data.s[j];
        for k in 0..3 {
            v[k] += s[k] * qd[j];
        }
        let vxs = cross_m(v, s);
        for k in 0..3 {
            a[k] += s[k] * qdd[j] + vxs[k] * qd[j];
        }
        data.v[j] = v;
        data.a[j] = a;
        let ia = mul3(&data.inertia_o[j], a);
        let iv = mul3(&data.inertia_o[j], v);
        let vf = cross_f(v, iv);
        data.f[j] = [ia[0] + vf[0], ia[1] + vf[1], ia[2] + vf[2]];
    }
    let mut fc = [0.0; 3];
    for j in (0..n).rev() {
        for k in 0..3 {
            fc[k] += data.f[j][k];
        }
        let l = &model.links[j];
        tau[j] = dot3(data.s[j], fc) + l.reflected_inertia() * qdd[j] + l.friction_torque(qd[j]);
    }
}
