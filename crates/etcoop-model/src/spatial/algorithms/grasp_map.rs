//! 6-D grasp kinematics (theory §12). Grasp `i` is the constant offset `G_i = X_O_Ei`, so the tool
//! pose of arm `i` is `X_W_Ei = X_W_O · G_i`. With the lever `ρ_i = R_o r_i` from the object's
//! centre of mass to the tool point (world axes), the tool twist (tool point velocity, angular
//! velocity) is `ν_Ei = W_iᵀ ν_o` with
//! `W_iᵀ = [[1, −[ρ_i]×], [0, 1]]` (6 × 6), and `d/dt(W_iᵀ) ν_o = (ω × (ω × ρ_i), 0)`.
//! `W = [W_1 … W_k]` (6 × 6k), `W_i = [[1, 0], [[ρ_i]×, 1]]`, maps the end-effector wrenches
//! `F_i = (f_i, n_i)` (applied on the object at the tool points) to the wrench about the centre of
//! mass `Σ (f_i, n_i + ρ_i × f_i)`. `W† = Wᵀ(W Wᵀ)⁻¹` (6k × 6) and the internal-wrench projector
//! `I − W†W` (`W (I − W†W) = 0`). Reference: Murray, Li, Sastry (1994), §5.2 (grasp map).
use crate::spatial::object::SpatialGrasp;
use crate::spatial::se3::{skew, Pose, Vec3};
use nalgebra::{DMatrix, Matrix6, Vector6};

/// Grasp pose `X_W_O · G_i`.
#[inline]
pub fn grasp_pose(x_o: &Pose, g: &SpatialGrasp) -> Pose {
    x_o.compose(&g.offset)
}

/// Lever `ρ_i = R_o r_i` (world axes).
#[inline]
pub fn grasp_lever(x_o: &Pose, g: &SpatialGrasp) -> Vec3 {
    x_o.rotation * g.offset.translation
}

/// `W_iᵀ` (6 × 6) for the lever `ρ`.
#[inline]
pub fn grasp_transpose_from_lever(rho: &Vec3) -> Matrix6<f64> {
    let mut m = Matrix6::identity();
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-skew(rho)));
    m
}

/// `W_iᵀ` (6 × 6).
#[inline]
pub fn grasp_transpose(x_o: &Pose, g: &SpatialGrasp) -> Matrix6<f64> {
    grasp_transpose_from_lever(&grasp_lever(x_o, g))
}

/// `Ẇ_iᵀ ν_o = (ω × (ω × ρ_i), 0)`.
#[inline]
pub fn grasp_bias(x_o: &Pose, nu_o: &[f64; 6], g: &SpatialGrasp) -> [f64; 6] {
    let rho = grasp_lever(x_o, g);
    let w = Vec3::new(nu_o[3], nu_o[4], nu_o[5]);
    let a = w.cross(&w.cross(&rho));
    [a.x, a.y, a.z, 0.0, 0.0, 0.0]
}

/// `W` (6 × 6k) from the `W_iᵀ` blocks into `w`.
pub fn grasp_map(wt: &[Matrix6<f64>], w: &mut DMatrix<f64>) {
    for (i, b) in wt.iter().enumerate() {
        for r in 0..6 {
            for c in 0..6 {
                w[(r, 6 * i + c)] = b[(c, r)];
            }
        }
    }
}

/// `W F` (6) for a stacked wrench `F` (6k), from the `W_iᵀ` blocks. No allocation.
pub fn grasp_map_apply(wt: &[Matrix6<f64>], f: &[f64]) -> [f64; 6] {
    let mut out = Vector6::zeros();
    for (i, b) in wt.iter().enumerate() {
        let fi = Vector6::from_column_slice(&f[6 * i..6 * i + 6]);
        out += b.transpose() * fi;
    }
    [out[0], out[1], out[2], out[3], out[4], out[5]]
}

/// `W† v = Wᵀ (W Wᵀ)⁻¹ v` into `out` (6k). No allocation. `W Wᵀ = Σ W_i W_iᵀ` is positive
/// definite for any grasp set (each `W_i` is invertible).
pub fn grasp_pinv_apply(wt: &[Matrix6<f64>], v: &[f64; 6], out: &mut [f64]) {
    let mut wwt = Matrix6::zeros();
    for b in wt {
        wwt += b.transpose() * b;
    }
    let u = wwt
        .cholesky()
        .expect("W Wᵀ is positive definite for any rigid grasp set")
        .solve(&Vector6::from_column_slice(v));
    for (i, b) in wt.iter().enumerate() {
        let o = b * u;
        out[6 * i..6 * i + 6].copy_from_slice(o.as_slice());
    }
}

/// Internal wrenches `F_I = (I − W†W) F` into `out` (6k). No allocation.
pub fn internal_wrench(wt: &[Matrix6<f64>], f: &[f64], out: &mut [f64]) {
    let wf = grasp_map_apply(wt, f);
    grasp_pinv_apply(wt, &wf, out);
    for (o, fi) in out.iter_mut().zip(f) {
        *o = fi - *o;
    }
}

/// `W†` (6k × 6) and the internal-wrench projector `I − W†W` (6k × 6k). Allocates.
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
