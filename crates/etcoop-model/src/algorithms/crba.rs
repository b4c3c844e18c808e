//! Composite-rigid-body algorithm (Featherstone, *Rigid Body Dynamics Algorithms*, 2008, §6.2)
//! for the joint-space mass matrix, in planar spatial algebra at the world origin.
//!
//! Planar spatial motion vector `(ω, v_x, v_z)` = angular rate and velocity of the body point
//! at the origin. Joint `j` at `p_j` has motion subspace `S_j = (1, p_{j,z}, −p_{j,x})`.
//! Spatial inertia of body `j` at the origin (mass m, centre of mass c, inertia `I_c`):
//! `I_O = [[I_c + m|c|², −m c_z, m c_x], [−m c_z, m, 0], [m c_x, 0, m]]`.
//! Composite inertia `I^c_j = Σ_{k≥j} I_k` (all in one frame, so a plain sum), and
//! `M_ij = S_iᵀ I^c_{max(i,j)} S_j`, plus the reflected rotor inertia `Ge_j² I_{m,j}` on the
//! diagonal (theory §2). Requires forward kinematics first. O(n²).
use crate::arm::{ArmData, ArmModel};

/// Spatial inertia at the origin of a body with mass `m`, centre of mass `c`, inertia `ic`.
#[inline]
pub(crate) fn spatial_inertia(m: f64, c: [f64; 2], ic: f64) -> [[f64; 3]; 3] {
    [
        [ic + m * (c[0] * c[0] + c[1] * c[1]), -m * c[1], m * c[0]],
        [-m * c[1], m, 0.0],
        [m * c[0], 0.0, m],
    ]
}

#[inline]
pub(crate) fn mul3(a: &[[f64; 3]; 3], x: [f64; 3]) -> [f64; 3] {
    [
        a[0][0] * x[0] + a[0][1] * x[1] + a[0][2] * x[2],
        a[1][0] * x[0] + a[1][1] * x[1] + a[1][2] * x[2],
        a[2][0] * x[0] + a[2][1] * x[1] + a[2][2] * x[2],
    ]
}

#[inline]
pub(crate) fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Fill `data.s` and `data.inertia_o` from the current kinematics.
pub(crate) fn spatial_quantities(model: &ArmModel, data: &mut ArmData) {
    for j in 0..model.dof() {
        let p = data.joint_pos[j];
        data.s[j] = [1.0, p[1], -p[0]];
        let l = &model.links[j];
        data.inertia_o[j] = spatial_inertia(l.mass, data.com_pos[j], l.inertia);
    }
}

/// Fill `data.mass` (n × n, symmetric positive definite).
pub fn mass_matrix(model: &ArmModel, data: &mut ArmData) {
    spatial_quantities(model, data);
    let n = model.dof();
    let mut ic = [[0.0; 3]; 3];
    for j in (0..n).rev() {
        for (r, row) in ic.iter_mut().enumerate() {
            for (c, e) in row.iter_mut().enumerate() {
                *e += data.inertia_o[j][r][c];
            }
        }
        // Column j of rows i ≤ j uses I^c_j.
        let f = mul3(&ic, data.s[j]);
        for i in 0..=j {
            let mij = dot3(data.s[i], f);
            data.mass[(i, j)] = mij;
            data.mass[(j, i)] = mij;
        }
        data.mass[(j, j)] += model.links[j].reflected_inertia();
    }
}
