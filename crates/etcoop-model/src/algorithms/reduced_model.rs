//! The controllers' reduced (object-space) model (theory §5).
//!
//! With `q̇ = η ẋ_o`, `η = J⁻¹ Wᵀ` (stacked per arm, `η_i = J_i⁻¹ W_iᵀ`) and
//! `q̈ = η ẍ_o + q̈_0`, `q̈_0 = J⁻¹(Ẇᵀ ẋ_o − J̇ q̇)` (= `η̇ ẋ_o`), the arm equations with
//! `F = W†(M_o ẍ_o + G_o) + F_I` premultiplied by `ηᵀ` (using `ηᵀJᵀ = W`, `W W† = I`,
//! `W F_I = 0`) give
//! `M̄ ẍ_o = ηᵀ(τ − τ_d − h_t)`, `M̄ = ηᵀ M_r η + M_o`, `h_t = M_r q̈_0 + h + Jᵀ W† G_o`,
//! where `h = C_r q̇ + G_r + B_r(q̇)`. This is an independent formulation of the object motion: it
//! must agree with [`closed_chain_dynamics`](super::closed_chain::closed_chain_dynamics) at any
//! state that satisfies the grasp constraints. Needs square arm Jacobians (n_i = 3); the
//! singularity-robust inverse may replace `J_i⁻¹`.
use super::sr_inverse::SrInverse;
use crate::error::ModelError;
use crate::system::{SystemData, SystemModel};
use nalgebra::{DMatrix, DVector, Matrix3};

/// Buffers and results of the reduced model.
#[derive(Clone, Debug)]
pub struct ReducedData {
    /// `η` (Σn × 3).
    pub eta: DMatrix<f64>,
    /// Per-arm `J_i⁻¹` (or `J_i^#`).
    pub j_inv: Vec<Matrix3<f64>>,
    /// Smallest singular value of each `J_i`.
    pub sigma_min: Vec<f64>,
    /// `W†` (3k × 3).
    pub w_pinv: DMatrix<f64>,
    /// `M̄ = ηᵀ M_r η + M_o`.
    pub mbar: Matrix3<f64>,
    /// `q̈_0 = J⁻¹(Ẇᵀẋ_o − J̇q̇)` (Σn).
    pub qdd0: DVector<f64>,
    /// `h_t = M_r q̈_0 + h + Jᵀ W† G_o` (Σn).
    pub h_t: DVector<f64>,
}

impl ReducedData {
    /// Allocate for `sys`.
    pub fn new(sys: &SystemModel) -> Self {
        let nj = sys.n_joints();
        let k = sys.n_arms();
        ReducedData {
            eta: DMatrix::zeros(nj, 3),
            j_inv: vec![Matrix3::zeros(); k],
            sigma_min: vec![0.0; k],
            w_pinv: DMatrix::zeros(3 * k, 3),
            mbar: Matrix3::zeros(),
            qdd0: DVector::zeros(nj),
            h_t: DVector::zeros(nj),
        }
    }
}

/// Fill `rd` from the per-arm quantities already in `ws` (kinematics, `J`, `J̇q̇`, `M`, bias: e.g.
/// after [`closed_chain_dynamics`](super::closed_chain::closed_chain_dynamics) or
/// [`arm_terms`](super::arm_terms::arm_terms)) at object state `(xo, xod)`. `sr = None` uses the exact inverse.
pub fn reduced_model(
    sys: &SystemModel,
    ws: &SystemData,
    rd: &mut ReducedData,
    xod: [f64; 3],
    sr: Option<&SrInverse>,
) -> Result<(), ModelError> {
    let k = sys.n_arms();
    // W† = Wᵀ (W Wᵀ)⁻¹ from the per-arm W_iᵀ blocks.
    let mut wwt = Matrix3::zeros();
    for i in 0..k {
        let wt = Matrix3::from_fn(|r, c| ws.wt[i][r][c]);
        wwt += wt.transpose() * wt;
    }
    let wwt_inv = wwt
        .try_inverse()
        .ok_or_else(|| ModelError::Unsupported("W Wᵀ is singular".into()))?;
    let go = sys.object.gravity_wrench(sys.gravity);
    let mo = sys.object.mass_diag();
    rd.mbar = Matrix3::from_diagonal(&nalgebra::Vector3::new(mo[0], mo[1], mo[2]));
    let mut off = 0;
    for i in 0..k {
        let arm = &sys.arms[i];
        let n = arm.dof();
        if n != 3 {
            return Err(ModelError::Unsupported(format!(
                "arm {i}: the reduced model needs square Jacobians (3 joints), this arm has {n}"
            )));
        }
        let d = &ws.arms[i];
        let j = Matrix3::from_fn(|r, c| d.jac[(r, c)]);
        let (jinv, smin) = match sr {
            Some(s) => s.invert3(&j),
            None => {
                let smin = j.singular_values().min();
                (
                    j.try_inverse().ok_or(ModelError::Singular {
                        arm: i,
                        sigma_min: smin,
                        limit: 0.0,
                    })?,
                    smin,
                )
            }
        };
        rd.j_inv[i] = jinv;
        rd.sigma_min[i] = smin;
        let wt = Matrix3::from_fn(|r, c| ws.wt[i][r][c]);
        let eta_i = jinv * wt;
        let wp_i = wt * wwt_inv; // (W_i)ᵀ block of Wᵀ (WWᵀ)⁻¹
        for r in 0..3 {
            for c in 0..3 {
                rd.eta[(off + r, c)] = eta_i[(r, c)];
                rd.w_pinv[(3 * i + r, c)] = wp_i[(r, c)];
            }
        }
        // q̈_0 = J⁻¹(Ẇᵀẋ − J̇q̇); Ẇᵀẋ from the grasp lever.
        // ρ_i from W_iᵀ: W_iᵀ[0][2] = −ρ_z, W_iᵀ[1][2] = ρ_x.
        let xo_phi_lever = [ws.wt[i][1][2], -ws.wt[i][0][2]];
        let w2 = xod[2] * xod[2];
        let gb = nalgebra::Vector3::new(-w2 * xo_phi_lever[0], -w2 * xo_phi_lever[1], 0.0);
        let jdqd = nalgebra::Vector3::new(d.jdot_qd[0], d.jdot_qd[1], d.jdot_qd[2]);
        let qdd0 = jinv * (gb - jdqd);
        let m = Matrix3::from_fn(|r, c| d.mass[(r, c)]);
        let wpg = wp_i * nalgebra::Vector3::new(go[0], go[1], go[2]);
        let ht = m * qdd0
            + nalgebra::Vector3::new(d.bias[0], d.bias[1], d.bias[2])
            + j.transpose() * wpg;
        for r in 0..3 {
            rd.qdd0[off + r] = qdd0[r];
            rd.h_t[off + r] = ht[r];
        }
        rd.mbar += eta_i.transpose() * m * eta_i;
        off += n;
    }
    Ok(())
}

/// Object acceleration of the reduced model, `ẍ_o = M̄⁻¹ ηᵀ(τ − τ_d − h_t)`.
pub fn reduced_object_acceleration(
    rd: &ReducedData,
    tau: &[f64],
    tau_d: &[f64],
) -> Result<[f64; 3], ModelError> {
    let mut rhs = nalgebra::Vector3::zeros();
    for r in 0..rd.eta.nrows() {
        let u = tau[r] - tau_d[r] - rd.h_t[r];
        for c in 0..3 {
            rhs[c] += rd.eta[(r, c)] * u;
        }
    }
    let chol = rd.mbar.cholesky().ok_or(ModelError::NotPositiveDefinite {
        what: "reduced mass matrix M̄",
        row: 0,
        pivot: 0.0,
    })?;
    let x = chol.solve(&rhs);
    Ok([x[0], x[1], x[2]])
}
