//! Grasp kinematics (theory §3). With `ρ_i = R(φ) r_i` the grasp pose is
//! `g_i(x_o) = (p + ρ_i, φ + φ_i)` and its velocity `ẋ_{e,i} = W_iᵀ ẋ_o` with
//! `W_iᵀ = [[1, 0, −ρ_{i,z}], [0, 1, ρ_{i,x}], [0, 0, 1]]`. `W = [W_1 … W_k] (3 × 3k)` maps the
//! end-effector wrenches (applied on the object at the grasp points) to the object-centre wrench.
//! `d/dt(W_iᵀ) ẋ_o = (−φ̇² ρ_x, −φ̇² ρ_z, 0)` (centripetal).
use crate::object::Grasp;
use crate::rot;
use nalgebra::DMatrix;

/// `ρ_i = R(φ) r_i`.
#[inline]
pub fn grasp_lever(xo: [f64; 3], g: &Grasp) -> [f64; 2] {
    rot(xo[2], g.point)
}

/// Grasp pose `g_i(x_o)`.
#[inline]
pub fn grasp_pose(xo: [f64; 3], g: &Grasp) -> [f64; 3] {
    let r = grasp_lever(xo, g);
    [xo[0] + r[0], xo[1] + r[1], xo[2] + g.angle]
}

/// `W_iᵀ` (3 × 3, row major).
#[inline]
pub fn grasp_transpose(xo: [f64; 3], g: &Grasp) -> [[f64; 3]; 3] {
    let r = grasp_lever(xo, g);
    [[1.0, 0.0, -r[1]], [0.0, 1.0, r[0]], [0.0, 0.0, 1.0]]
}

/// `Ẇ_iᵀ ẋ_o`.
#[inline]
pub fn grasp_bias(xo: [f64; 3], xod: [f64; 3], g: &Grasp) -> [f64; 3] {
    let r = grasp_lever(xo, g);
    let w2 = xod[2] * xod[2];
    [-w2 * r[0], -w2 * r[1], 0.0]
}

/// Fill `w` (3 × 3k) with the grasp map `W` for all grasps.
pub fn grasp_map(xo: [f64; 3], grasps: &[Grasp], w: &mut DMatrix<f64>) {
    for (i, g) in grasps.iter().enumerate() {
        let wt = grasp_transpose(xo, g);
        for r in 0..3 {
            for c in 0..3 {
                w[(r, 3 * i + c)] = wt[c][r];
            }
        }
    }
}

/// `W† = Wᵀ(WWᵀ)⁻¹` (3k × 3) and the internal-force projector `I − W†W` (3k × 3k).
/// Allocates; controllers keep their own buffers.
pub fn grasp_pseudo_inverse(w: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let wwt = w * w.transpose();
    let inv = wwt
        .try_inverse()
        .expect("W Wᵀ is invertible for any rigid grasp set");
    let wp = w.transpose() * inv;
    let n = w.ncols();
    let proj = DMatrix::identity(n, n) - &wp * w;
    (wp, proj)
}

/// `W v` for a stacked wrench `f` (3k), from the `W_iᵀ` blocks.
pub fn grasp_map_apply(wt: &[[[f64; 3]; 3]], f: &[f64]) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (i, b) in wt.iter().enumerate() {
        for (l, o) in out.iter_mut().enumerate() {
            for r in 0..3 {
                *o += b[r][l] * f[3 * i + r];
            }
        }
    }
    out
}

/// `W† v = Wᵀ (W Wᵀ)⁻¹ v` into `out` (3k), from the `W_iᵀ` blocks. No allocation.
pub fn grasp_pinv_apply(wt: &[[[f64; 3]; 3]], v: [f64; 3], out: &mut [f64]) {
    let mut wwt = nalgebra::Matrix3::zeros();
    for b in wt {
        let m = nalgebra::Matrix3::from_fn(|r, c| b[r][c]);
        wwt += m.transpose() * m;
    }
    let inv = wwt
        .try_inverse()
        .expect("W Wᵀ is invertible for any rigid grasp set");
    let u = inv * nalgebra::Vector3::new(v[0], v[1], v[2]);
    for (i, b) in wt.iter().enumerate() {
        for r in 0..3 {
            out[3 * i + r] = b[r][0] * u[0] + b[r][1] * u[1] + b[r][2] * u[2];
        }
    }
}

/// Internal wrenches `F_I = (I − W†W) F` into `out` (3k). No allocation.
pub fn internal_wrench(wt: &[[[f64; 3]; 3]], f: &[f64], out: &mut [f64]) {
    let wf = grasp_map_apply(wt, f);
    grasp_pinv_apply(wt, wf, out);
    for (o, fi) in out.iter_mut().zip(f) {
        *o = fi - *o;
    }
}
