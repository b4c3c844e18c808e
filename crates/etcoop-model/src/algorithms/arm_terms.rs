//! Everything per arm that the plant and the controllers need at one state, in one pass:
//! kinematics, tool Jacobian `J_i`, `J̇_i q̇_i`, mass matrix `M_i` (CRBA), bias
//! `h_i = C_i q̇_i + G_i + B_i(q̇_i)` (RNEA with q̈ = 0), the grasp blocks `W_iᵀ`, and the grasp
//! errors `ε_i = x_{e,i} − g_i(x_o)` (angle wrapped), `ε̇_i = J_i q̇_i − W_iᵀ ẋ_o`. No allocation.
use super::crba::mass_matrix;
use super::forward_kinematics::update_kinematics;
use super::grasp_map::grasp_lever;
use super::jacobian::tool_jacobian;
use super::jacobian_derivative::tool_jacobian_derivative;
use super::rnea::rnea_prepared;
use crate::system::{SystemData, SystemModel};
use crate::wrap_angle;

/// Fill `ws.arms[*]` (kinematics, `jac`, `jdot_qd`, `mass`, `bias`), `ws.wt`, `ws.eps`,
/// `ws.eps_dot` at state `(q, q̇, x_o, ẋ_o)`.
pub fn arm_terms(
    sys: &SystemModel,
    ws: &mut SystemData,
    q: &[f64],
    qd: &[f64],
    xo: [f64; 3],
    xod: [f64; 3],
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
        let zeros = &mut ws.tmp[i];
        zeros.iter_mut().for_each(|z| *z = 0.0);
        let bias = &mut ws.bias_buf[i];
        // mass_matrix just computed the spatial quantities at this configuration.
        rnea_prepared(arm, d, qdi, zeros, sys.gravity, bias);
        for j in 0..n {
            d.bias[j] = bias[j];
        }
        let g = &sys.grasps[i];
        // grasp_pose and grasp_transpose from one lever (one sin/cos; the same values).
        let r = grasp_lever(xo, g);
        let gp = [xo[0] + r[0], xo[1] + r[1], xo[2] + g.angle];
        let wt = [[1.0, 0.0, -r[1]], [0.0, 1.0, r[0]], [0.0, 0.0, 1.0]];
        ws.wt[i] = wt;
        for r in 0..3 {
            let e = d.tool_pose[r] - gp[r];
            ws.eps[3 * i + r] = if r == 2 { wrap_angle(e) } else { e };
            let ge = wt[r][0] * xod[0] + wt[r][1] * xod[1] + wt[r][2] * xod[2];
            ws.eps_dot[3 * i + r] = d.tool_twist[r] - ge;
        }
        off += n;
    }
}
