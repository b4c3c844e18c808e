//! Closed-chain forward dynamics of `k` spatial arms rigidly holding one 6-DOF object (theory §4
//! in 3-D, §12): the KKT system with Baumgarte stabilisation, eliminated to the wrenches.
//!
//! Unknowns `q̈` (Σn), `ν̇_o` (6), `F` (6k). Equations:
//! - arms: `M_r q̈ + h + τ_d = τ − Jᵀ F`, `h = C_r q̇ + G_r + friction(q̇)`;
//! - object: `M_o ν̇_o + b_o = W F`, `b_o = C_o ν_o + G_o = (0, 0, m g, ω × I_W ω)`;
//! - grasps with Baumgarte stabilisation: `ε̈ + K_d ε̇ + K_p ε = 0`, i.e.
//!   `J q̈ + J̇ q̇ − Wᵀ ν̇_o − Ẇᵀ ν_o = −K_d ε̇ − K_p ε` (12 rows for two arms).
//!
//! Eliminating `q̈` and `ν̇_o`:
//! `(J M_r⁻¹ Jᵀ + Wᵀ M_o⁻¹ W) F = J M_r⁻¹(τ − τ_d − h) + J̇q̇ + Wᵀ M_o⁻¹ b_o − Ẇᵀν_o + K_d ε̇ + K_p ε`,
//! solved by Cholesky; then `q̈ = M_r⁻¹(τ − τ_d − h − JᵀF)`, `ν̇_o = M_o⁻¹(W F − b_o)`.
//! The 6k × 6k matrix is `[J, −Wᵀ] diag(M_r, M_o)⁻¹ [J, −Wᵀ]ᵀ`: symmetric positive definite
//! exactly when the stacked constraint Jacobian `[J, −Wᵀ]` has full row rank 6k. That holds for
//! deficient arms (two 5-DOF arms: 12 constraints on 16 coordinates, a 4-DOF chain) away from
//! singular configurations, and for redundant arms (n_i > 6). `J M_r⁻¹ Jᵀ` is block diagonal
//! (one 6 × 6 block per arm). No allocation.
use super::arm_terms::arm_terms;
use crate::error::ModelError;
use crate::linalg::{cholesky_in_place, cholesky_solve_in_place};
use crate::spatial::se3::{Pose, Vec3};
use crate::spatial::system::{SpatialSystem, SpatialSystemData};
use nalgebra::{Matrix6, Vector6};

/// Evaluate the closed-chain dynamics at state `(q, q̇, X_W_O, ν_o)` with applied joint torques
/// `tau` and joint disturbances `tau_d` (both Σn). Results in `ws.qdd`, `ws.xodd`, `ws.wrench`,
/// `ws.eps`, `ws.eps_dot`; per-arm kinematics, `M`, `J`, `J̇q̇` and bias stay in `ws.arms`.
#[allow(clippy::too_many_arguments)]
pub fn closed_chain_dynamics(
    sys: &SpatialSystem,
    ws: &mut SpatialSystemData,
    q: &[f64],
    qd: &[f64],
    x_o: &Pose,
    nu_o: &[f64; 6],
    tau: &[f64],
    tau_d: &[f64],
) -> Result<(), ModelError> {
    let k = sys.n_arms();
    arm_terms(sys, ws, q, qd, x_o, nu_o);
    // Object: M_o⁻¹ = diag(1/m, R I_B⁻¹ Rᵀ), b_o = (0, 0, m g, ω × I_W ω).
    let m = sys.object.mass;
    let r = x_o.rotation;
    let i_w = r * sys.object.inertia * r.transpose();
    let i_w_inv = r * ws.inertia_body_inv * r.transpose();
    let w = Vec3::new(nu_o[3], nu_o[4], nu_o[5]);
    let gyro = w.cross(&(i_w * w));
    let bo = [0.0, 0.0, m * sys.gravity, gyro.x, gyro.y, gyro.z];
    ws.object_bias = bo;
    let mut mo_inv = Matrix6::zeros();
    for c in 0..3 {
        mo_inv[(c, c)] = 1.0 / m;
    }
    mo_inv.fixed_view_mut::<3, 3>(3, 3).copy_from(&i_w_inv);
    ws.mo_inv = mo_inv;
    let minv_bo = mo_inv * Vector6::from_column_slice(&bo);
    let nk = 6 * k;
    ws.a.fill(0.0);
    let mut off = 0;
    for i in 0..k {
        let n = sys.arms[i].dof();
        let d = &ws.arms[i];
        let l = &mut ws.chol[i];
        l.copy_from(&d.mass);
        cholesky_in_place(l, n).map_err(|(row, pivot)| ModelError::NotPositiveDefinite {
            what: "arm mass matrix",
            row,
            pivot,
        })?;
        let y = &mut ws.y[i];
        for j in 0..n {
            y[j] = tau[off + j] - tau_d[off + j] - d.bias[j];
        }
        cholesky_solve_in_place(l, n, y);
        // X = M⁻¹ Jᵀ column by column (J(r, j) = js[r + 6j], X(j, c) = xs[j + n c]).
        let js = d.jac.as_slice();
        let xs = ws.minv_jt[i].as_mut_slice();
        for c in 0..6 {
            let col = &mut xs[c * n..(c + 1) * n];
            for j in 0..n {
                col[j] = js[c + 6 * j];
            }
            cholesky_solve_in_place(l, n, col);
        }
        let a = ws.a.as_mut_slice();
        for c in 0..6 {
            let xc = &xs[c * n..(c + 1) * n];
            for rr in 0..6 {
                let mut s = 0.0;
                for j in 0..n {
                    s += js[rr + 6 * j] * xc[j];
                }
                a[(6 * i + rr) + nk * (6 * i + c)] = s;
            }
        }
        let wt = &ws.wt[i];
        let gb = &ws.grasp_bias[i];
        for rr in 0..6 {
            let mut s = 0.0;
            for j in 0..n {
                s += js[rr + 6 * j] * y[j];
            }
            let mut wb = 0.0;
            for c in 0..6 {
                wb += wt[(rr, c)] * minv_bo[c];
            }
            ws.wrench[6 * i + rr] = s + d.jdot_qd[rr] + wb - gb[rr]
                + sys.baumgarte_kd * ws.eps_dot[6 * i + rr]
                + sys.baumgarte_kp * ws.eps[6 * i + rr];
        }
        off += n;
    }
    // Object coupling: A_ij += W_iᵀ M_o⁻¹ W_j.
    let a = ws.a.as_mut_slice();
    for i in 0..k {
        let left = ws.wt[i] * mo_inv;
        for j in 0..k {
            let blk = left * ws.wt[j].transpose();
            for c in 0..6 {
                for rr in 0..6 {
                    a[(6 * i + rr) + nk * (6 * j + c)] += blk[(rr, c)];
                }
            }
        }
    }
    cholesky_in_place(&mut ws.a, nk).map_err(|(row, pivot)| ModelError::NotPositiveDefinite {
        what: "closed-chain constraint matrix J M⁻¹ Jᵀ + Wᵀ M_o⁻¹ W",
        row,
        pivot,
    })?;
    cholesky_solve_in_place(&ws.a, nk, &mut ws.wrench);
    // ν̇_o = M_o⁻¹ (W F − b_o).
    let mut wf = Vector6::zeros();
    for i in 0..k {
        let fi = Vector6::from_column_slice(&ws.wrench[6 * i..6 * i + 6]);
        wf += ws.wt[i].transpose() * fi;
    }
    let acc = mo_inv * (wf - Vector6::from_column_slice(&bo));
    ws.xodd.copy_from_slice(acc.as_slice());
    // q̈_i = y_i − X_i F_i.
    let mut off = 0;
    for i in 0..k {
        let n = sys.arms[i].dof();
        let xs = ws.minv_jt[i].as_slice();
        for j in 0..n {
            let mut s = ws.y[i][j];
            for c in 0..6 {
                s -= xs[j + n * c] * ws.wrench[6 * i + c];
            }
            ws.qdd[off + j] = s;
        }
        off += n;
    }
    Ok(())
}
