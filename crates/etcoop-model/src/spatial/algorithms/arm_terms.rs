//! Everything per arm that the spatial plant and the controllers need at one state, in one pass:
//! kinematics, the 6 × n tool Jacobian `J_i`, `J̇_i q̇_i`, the mass matrix `M_i` (CRBA), the bias
//! `h_i = C_i q̇_i + G_i + friction(q̇_i)` (RNEA with q̈ = 0), the grasp blocks `W_iᵀ` and
//! `Ẇ_iᵀ ν_o`, and the grasp errors on SE(3):
//! `ε_i = (p_Ei − p_gi, log(R_Ei R_giᵀ))` with `X_W_gi = X_W_O G_i` the pose the grasp demands,
//! and `ε̇_i = J_i q̇_i − W_iᵀ ν_o` (to first order the derivative of `ε_i`). No allocation.
use super::crba::mass_matrix;
use super::forward_kinematics::update_kinematics;
use super::grasp_map::{grasp_bias, grasp_pose, grasp_transpose};
use super::jacobian::tool_jacobian;
use super::jacobian_derivative::tool_jacobian_derivative;
use super::rnea::rnea_prepared;
use crate::spatial::se3::{so3_log, Pose};
use crate::spatial::system::{SpatialSystem, SpatialSystemData};

/// Fill `ws.arms[*]` (kinematics, `jac`, `jdot_qd`, `mass`, `bias`), `ws.wt`, `ws.grasp_bias`,
/// `ws.eps`, `ws.eps_dot` at state `(q, q̇, X_W_O, ν_o)`.
pub fn arm_terms(
    sys: &SpatialSystem,
    ws: &mut SpatialSystemData,
    q: &[f64],
    qd: &[f64],
    x_o: &Pose,
    nu_o: &[f64; 6],
) {
    let mut off = 0;
    for i in 0..sys.n_arms() {
        let arm = &sys.arms[i];
        let n = arm.dof();
        let qi = &q[off..off + n];
        let qdi = &qd[off..off + n];
        let d = &mut ws.arms[i];
        update_kinematics(arm, d, qi, qdi);
        tool_jacobian(arm, d);
        tool_jacobian_derivative(arm, d, qdi);
        mass_matrix(arm, d);
        // h = rnea(q, q̇, 0): the zero acceleration goes through `d.tmp`.
        let mut zeros = std::mem::take(&mut d.tmp);
        zeros.iter_mut().for_each(|z| *z = 0.0);
        let mut bias = std::mem::take(&mut d.bias);
        rnea_prepared(arm, d, qdi, &zeros, sys.gravity, bias.as_mut_slice());
        d.bias = bias;
        d.tmp = zeros;
        let g = &sys.grasps[i];
        let gp = grasp_pose(x_o, g);
        let wt = grasp_transpose(x_o, g);
        ws.wt[i] = wt;
        ws.grasp_bias[i] = grasp_bias(x_o, nu_o, g);
        let t = &d.tool_pose;
        let ep = t.translation - gp.translation;
        let er = so3_log(&(t.rotation * gp.rotation.transpose()));
        let e = &mut ws.eps[6 * i..6 * i + 6];
        e.copy_from_slice(&[ep.x, ep.y, ep.z, er.x, er.y, er.z]);
        for r in 0..6 {
            let mut ge = 0.0;
            for c in 0..6 {
                ge += wt[(r, c)] * nu_o[c];
            }
            ws.eps_dot[6 * i + r] = d.tool_twist[r] - ge;
        }
        off += n;
    }
}
