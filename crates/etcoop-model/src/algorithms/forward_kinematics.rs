//! Forward kinematics and velocity kinematics of a planar serial chain.
//!
//! `θ_j = base_angle + Σ_{i≤j} (offset_i + q_i)`, `p_1 = base`, `p_{j+1} = p_j + l_j u(θ_j)` with
//! `u(θ) = (cos θ, sin θ)`; centre of mass `c_j = p_j + R(θ_j) com_j`; tool point
//! `p_t = p_n + R(θ_n) tool_offset`, tool angle `φ_t = θ_n + tool_angle`.
//! Velocities: `ω_j = Σ_{i≤j} q̇_i`; a point `r` carried by link `j` moves with
//! `ṙ = Σ_{i≤j} q̇_i perp(r − p_i)`. All in world coordinates. O(n) for positions, O(n²) for the
//! point velocities (n is small).
use crate::arm::{ArmData, ArmModel};
use crate::perp;

/// Fill `data.theta`, `joint_pos`, `com_pos`, `tool_pose` from `q` (n).
pub fn forward_kinematics(model: &ArmModel, data: &mut ArmData, q: &[f64]) {
    let n = model.dof();
    let mut th = model.base_angle;
    let mut p = model.base;
    let (mut s, mut co) = (0.0, 1.0);
    for j in 0..n {
        let l = &model.links[j];
        th += l.offset + q[j];
        // One sin/cos per link serves the centre of mass, the next joint and the tool.
        (s, co) = th.sin_cos();
        data.theta[j] = th;
        data.joint_pos[j] = p;
        let c = [co * l.com[0] - s * l.com[1], s * l.com[0] + co * l.com[1]];
        data.com_pos[j] = [p[0] + c[0], p[1] + c[1]];
        if j + 1 < n {
            p = [p[0] + l.length * co, p[1] + l.length * s];
        }
    }
    let to = model.tool_offset;
    let t = [co * to[0] - s * to[1], s * to[0] + co * to[1]];
    let pn = data.joint_pos[n - 1];
    data.tool_pose = [pn[0] + t[0], pn[1] + t[1], th + model.tool_angle];
}

/// Velocity of point `r` carried by link `last` (0-based), given joint positions in `data`.
#[inline]
pub(crate) fn point_velocity(data: &ArmData, qd: &[f64], r: [f64; 2], last: usize) -> [f64; 2] {
    let mut v = [0.0, 0.0];
    for i in 0..=last {
        let pp = data.joint_pos[i];
        let d = perp([r[0] - pp[0], r[1] - pp[1]]);
        v[0] += qd[i] * d[0];
        v[1] += qd[i] * d[1];
    }
    v
}

/// [`forward_kinematics`] plus velocities: `omega`, `joint_vel`, `com_vel`, `tool_twist`.
pub fn update_kinematics(model: &ArmModel, data: &mut ArmData, q: &[f64], qd: &[f64]) {
    forward_kinematics(model, data, q);
    let n = model.dof();
    let mut w = 0.0;
    for j in 0..n {
        w += qd[j];
        data.omega[j] = w;
        data.joint_vel[j] = if j == 0 {
            [0.0, 0.0]
        } else {
            point_velocity(data, qd, data.joint_pos[j], j - 1)
        };
        data.com_vel[j] = point_velocity(data, qd, data.com_pos[j], j);
    }
    let tp = [data.tool_pose[0], data.tool_pose[1]];
    let vt = point_velocity(data, qd, tp, n - 1);
    data.tool_twist = [vt[0], vt[1], w];
}
