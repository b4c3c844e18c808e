//! Closed-chain forward dynamics of `k` arms rigidly holding one object (theory §4).
//!
//! Unknowns `q̈, ẍ_o, F`. Equations:
//! - arms: `M_r q̈ + h + τ_d = τ − Jᵀ F`, `h = C_r q̇ + G_r + B_r(q̇)` (RNEA with q̈ = 0; `B_r` viscous + smoothed Coulomb);
//! - object: `M_o ẍ_o + G_o = W F`;
//! - grasp constraint with Baumgarte stabilisation: `ε̈ + K_d ε̇ + K_p ε = 0`, i.e.
//!   `J q̈ + J̇ q̇ − Wᵀ ẍ_o − Ẇᵀ ẋ_o = −K_d ε̇ − K_p ε`.
//!
//! Eliminating `q̈` and `ẍ_o` leaves the SPD system
//! `(J M_r⁻¹ Jᵀ + Wᵀ M_o⁻¹ W) F = J M_r⁻¹(τ − τ_d − h) + J̇q̇ + Wᵀ M_o⁻¹ G_o − Ẇᵀẋ_o + K_d ε̇ + K_p ε`,
//! solved by Cholesky; then `q̈ = M_r⁻¹(τ − τ_d − h − JᵀF)` and `ẍ_o = M_o⁻¹(W F − G_o)`.
//! `J M_r⁻¹ Jᵀ` is block diagonal (one 3×3 block per arm); `Wᵀ M_o⁻¹ W` couples all arms.
//! Valid for redundant arms (n_i > 3) too. Arms with n = 3 use the fixed-size kernel of
//! `closed_chain_fixed.rs` (same arithmetic, bit-identical). No allocation.
use super::arm_terms::arm_terms;
use super::grasp_map::grasp_bias;
use crate::error::ModelError;
use crate::linalg::{cholesky_in_place, cholesky_solve_in_place};
use crate::system::{SystemData, SystemModel};

/// Evaluate the closed-chain dynamics at state `(q, q̇, x_o, ẋ_o)` with applied joint torques
/// `tau` and joint disturbances `tau_d` (both Σn). Results in `ws.qdd`, `ws.xodd`, `ws.wrench`,
/// `ws.eps`, `ws.eps_dot`; per-arm kinematics, `M`, `J`, `J̇q̇` and bias stay in `ws.arms`.
///
/// Two arms with three joints each (the paper's shape) take the one-pass two-lane kernel of
/// `closed_chain_planar3.rs`, bit-identical to [`closed_chain_dynamics_general`].
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn closed_chain_dynamics(
    sys: &SystemModel,
    ws: &mut SystemData,
    q: &[f64],
    qd: &[f64],
    xo: [f64; 3],
    xod: [f64; 3],
    tau: &[f64],
    tau_d: &[f64],
) -> Result<(), ModelError> {
    if super::closed_chain_planar3::applies(sys)
        && super::closed_chain_planar3::closed_chain_planar3::<true>(
            sys, ws, q, qd, xo, xod, tau, tau_d,
        )
        .is_ok()
    {
        return Ok(());
    }
    // Other shapes, or a failed Cholesky pivot (the general path names matrix, row and pivot).
    closed_chain_dynamics_general(sys, ws, q, qd, xo, xod, tau, tau_d)
}

/// [`closed_chain_dynamics`] for an integrator stage: afterwards only `ws.qdd`, `ws.xodd`,
/// `ws.wrench`, `ws.eps` and `ws.eps_dot` are guaranteed to describe this state (with the same
/// bits as [`closed_chain_dynamics`]); the per-arm scratch data, `ws.wt` and `ws.a` may hold an
/// earlier state. The paper's shape skips storing them and the centres of mass' velocities;
/// other shapes run the full evaluation.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn closed_chain_acceleration(
    sys: &SystemModel,
    ws: &mut SystemData,
    q: &[f64],
    qd: &[f64],
    xo: [f64; 3],
    xod: [f64; 3],
    tau: &[f64],
    tau_d: &[f64],
) -> Result<(), ModelError> {
    if super::closed_chain_planar3::applies(sys)
        && super::closed_chain_planar3::closed_chain_planar3::<false>(
            sys, ws, q, qd, xo, xod, tau, tau_d,
        )
        .is_ok()
    {
        return Ok(());
    }
    closed_chain_dynamics_general(sys, ws, q, qd, xo, xod, tau, tau_d)
}

/// [`closed_chain_dynamics`] component by component (`arm_terms`, then the per-arm blocks and
/// the coupled tail) for any number of arms and joints: the reference the one-pass kernel is
/// checked against bit for bit.
#[allow(clippy::too_many_arguments)]
pub fn closed_chain_dynamics_general(
    sys: &SystemModel,
    ws: &mut SystemData,
    q: &[f64],
    qd: &[f64],
    xo: [f64; 3],
    xod: [f64; 3],
    tau: &[f64],
    tau_d: &[f64],
) -> Result<(), ModelError> {
    let k = sys.n_arms();
    let mo = sys.object.mass_diag();
    let go = sys.object.gravity_wrench(sys.gravity);
    arm_terms(sys, ws, q, qd, xo, xod);
    let nk = 3 * k;
    ws.a.as_mut_slice().fill(0.0);
    let mut off = 0;
    for i in 0..k {
        let n = sys.arms[i].dof();
        if n == 3 {
            // Fixed-size kernel, bit-identical to the loop below (closed_chain_fixed.rs).
            // Ẇ_iᵀẋ_o from the lever in W_iᵀ (W_iᵀ[1][2] = ρ_x, W_iᵀ[0][2] = −ρ_z): no sin/cos.
            let (rx, rz) = (ws.wt[i][1][2], -ws.wt[i][0][2]);
            let w2 = xod[2] * xod[2];
            let gb = [-w2 * rx, -w2 * rz, 0.0];
            super::closed_chain_fixed::arm_block::<3>(super::closed_chain_fixed::ArmBlock {
                d: &ws.arms[i],
                y: &mut ws.y[i],
                minv_jt: &mut ws.minv_jt[i],
                tau: &tau[off..off + 3],
                tau_d: &tau_d[off..off + 3],
                a: ws.a.as_mut_slice(),
                nk,
                i,
                rhs: &mut ws.wrench[3 * i..3 * i + 3],
                gb,
                eps: &ws.eps[3 * i..3 * i + 3],
                eps_dot: &ws.eps_dot[3 * i..3 * i + 3],
                kp: sys.baumgarte_kp,
                kd: sys.baumgarte_kd,
            })
            .map_err(|(row, pivot)| ModelError::NotPositiveDefinite {
                what: "arm mass matrix",
                row,
                pivot,
            })?;
            off += n;
            continue;
        }
        let d = &ws.arms[i];
        // Cholesky of M_i.
        let l = &mut ws.chol[i];
        l.copy_from(&d.mass);
        cholesky_in_place(l, n).map_err(|(row, pivot)| ModelError::NotPositiveDefinite {
            what: "arm mass matrix",
            row,
            pivot,
        })?;
        // y = M⁻¹(τ − τ_d − h)
        let y = &mut ws.y[i];
        for j in 0..n {
            y[j] = tau[off + j] - tau_d[off + j] - d.bias[j];
        }
        cholesky_solve_in_place(l, n, y);
        // X = M⁻¹ Jᵀ, column by column (slices of the column-major storage: J(r, j) = js[r + 3j],
        // X(j, c) = xs[j + n c]).
        let js = d.jac.as_slice();
        let xs = ws.minv_jt[i].as_mut_slice();
        for c in 0..3 {
            let col = &mut xs[c * n..(c + 1) * n];
            for j in 0..n {
                col[j] = js[c + 3 * j];
            }
            cholesky_solve_in_place(l, n, col);
        }
        // Block A_ii = J X, rhs_i = J y + J̇q̇ − Ẇᵀẋ_o + K_d ε̇ + K_p ε.
        let a = ws.a.as_mut_slice();
        for c in 0..3 {
            let xc = &xs[c * n..(c + 1) * n];
            for r in 0..3 {
                let mut s = 0.0;
                for j in 0..n {
                    s += js[r + 3 * j] * xc[j];
                }
                a[(3 * i + r) + nk * (3 * i + c)] = s;
            }
        }
        let gb = grasp_bias(xo, xod, &sys.grasps[i]);
        for r in 0..3 {
            let mut s = 0.0;
            for j in 0..n {
                s += js[r + 3 * j] * y[j];
            }
            ws.wrench[3 * i + r] = s + d.jdot_qd[r] - gb[r]
                + sys.baumgarte_kd * ws.eps_dot[3 * i + r]
                + sys.baumgarte_kp * ws.eps[3 * i + r];
        }
        off += n;
    }
    if k == 2 {
        // Fixed-size 6 × 6 tail, bit-identical to the generic one below (closed_chain_fixed.rs).
        super::closed_chain_fixed::tail_two_arms(
            &ws.wt,
            mo,
            go,
            ws.a.as_mut_slice(),
            &mut ws.wrench,
            &mut ws.xodd,
        )
        .map_err(|(row, pivot)| ModelError::NotPositiveDefinite {
            what: "closed-chain constraint matrix J M⁻¹ Jᵀ + Wᵀ M_o⁻¹ W",
            row,
            pivot,
        })?;
    } else {
        // Object coupling: A_ij += W_iᵀ M_o⁻¹ W_j ; rhs_i += W_iᵀ M_o⁻¹ G_o.
        let inv_mo = [1.0 / mo[0], 1.0 / mo[1], 1.0 / mo[2]];
        let a = ws.a.as_mut_slice();
        for i in 0..k {
            let wi = ws.wt[i];
            for r in 0..3 {
                let mut s = 0.0;
                for c in 0..3 {
                    s += wi[r][c] * go[c] * inv_mo[c];
                }
                ws.wrench[3 * i + r] += s;
            }
            for j in 0..k {
                let wj = ws.wt[j];
                for c in 0..3 {
                    for r in 0..3 {
                        // (W_iᵀ M_o⁻¹ W_j)_{rc} = Σ_l W_iᵀ[r][l] W_jᵀ[c][l] / m_l
                        let s = wi[r][0] * wj[c][0] * inv_mo[0]
                            + wi[r][1] * wj[c][1] * inv_mo[1]
                            + wi[r][2] * wj[c][2] * inv_mo[2];
                        a[(3 * i + r) + nk * (3 * j + c)] += s;
                    }
                }
            }
        }
        cholesky_in_place(&mut ws.a, nk).map_err(|(row, pivot)| {
            ModelError::NotPositiveDefinite {
                what: "closed-chain constraint matrix J M⁻¹ Jᵀ + Wᵀ M_o⁻¹ W",
                row,
                pivot,
            }
        })?;
        cholesky_solve_in_place(&ws.a, nk, &mut ws.wrench);
        // Object acceleration.
        let mut wf = [0.0; 3];
        for i in 0..k {
            let wi = ws.wt[i];
            for l in 0..3 {
                // (W F)_l = Σ_i Σ_r W_i[l][r] F_i[r] = Σ_r W_iᵀ[r][l] F_i[r]
                for r in 0..3 {
                    wf[l] += wi[r][l] * ws.wrench[3 * i + r];
                }
            }
        }
        for l in 0..3 {
            ws.xodd[l] = (wf[l] - go[l]) / mo[l];
        }
    }
    // Joint accelerations q̈_i = y_i − X_i F_i.
    let mut off = 0;
    for i in 0..k {
        let n = sys.arms[i].dof();
        let xs = ws.minv_jt[i].as_slice();
        for j in 0..n {
            let mut s = ws.y[i][j];
            for c in 0..3 {
                s -= xs[j + n * c] * ws.wrench[3 * i + c];
            }
            ws.qdd[off + j] = s;
        }
        off += n;
    }
    Ok(())
}
