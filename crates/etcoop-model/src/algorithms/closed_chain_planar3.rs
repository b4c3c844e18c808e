//! The whole closed-chain evaluation (theory §4) of the paper's shape — two planar arms with three
//! joints each — in one pass on stack arrays: per arm the forward and velocity kinematics, the tool
//! Jacobian and `J̇q̇` (jacobian.rs, jacobian_derivative.rs), the CRBA mass matrix (crba.rs), the
//! RNEA bias with q̈ = 0 (rnea.rs), the grasp errors (arm_terms.rs) and the arm block of
//! closed_chain_fixed.rs, then the two-arm 6 × 6 tail and `q̈`.
//!
//! It performs **every floating-point operation of the component-wise path
//! ([`closed_chain_dynamics_general`](super::closed_chain::closed_chain_dynamics_general)) in the
//! same order**, so its results are bit-identical (checked by `tests/closed_chain_planar3.rs` on
//! random states, field by field, including the scratch data it hands on in `ws.arms`). What it
//! saves is the traffic: the general path walks `Vec`/`DMatrix` storage with a runtime `n` in eight
//! functions, re-reading and re-writing every intermediate; here `n = 3` is a constant, the
//! intermediates live in registers and stack arrays, and the object's sin/cos is taken once
//! instead of once per grasp (the same argument, so the same value). The results are stored once
//! at the end. No allocation.
use super::closed_chain_fixed::{chol, solve};
use crate::arm::{ArmData, ArmModel};
use crate::object::Grasp;
use crate::system::{SystemData, SystemModel};
use crate::wrap_angle;

/// What one arm hands to the two-arm tail.
struct Arm3 {
    /// `M_i⁻¹(τ_i − τ_d,i − h_i)`.
    y: [f64; 3],
    /// `X_i = M_i⁻¹ J_iᵀ`, column `c` = `x[c]`.
    x: [[f64; 3]; 3],
    /// `A_ii = J_i X_i` (row, col).
    a: [[f64; 3]; 3],
    /// Right-hand side rows of this arm.
    rhs: [f64; 3],
    /// `W_iᵀ`.
    wt: [[f64; 3]; 3],
}

/// `d/dt` of a point `r` carried by link `last`: `Σ_{i≤last} q̇_i perp(r − p_i)` (the same sums
/// as `forward_kinematics::point_velocity`).
#[inline(always)]
fn point_velocity(jp: &[[f64; 2]; 3], qd: &[f64; 3], r: [f64; 2], last: usize) -> [f64; 2] {
    let mut v = [0.0, 0.0];
    for i in 0..=last {
        let pp = jp[i];
        let d = [-(r[1] - pp[1]), r[0] - pp[0]];
        v[0] += qd[i] * d[0];
        v[1] += qd[i] * d[1];
    }
    v
}

#[inline(always)]
fn mul3(a: &[[f64; 3]; 3], x: [f64; 3]) -> [f64; 3] {
    [
        a[0][0] * x[0] + a[0][1] * x[1] + a[0][2] * x[2],
        a[1][0] * x[0] + a[1][1] * x[1] + a[1][2] * x[2],
        a[2][0] * x[0] + a[2][1] * x[1] + a[2][2] * x[2],
    ]
}

#[inline(always)]
fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// One arm: kinematics, M, J, J̇q̇, bias, grasp errors, arm block. Writes the scratch data the
/// general path leaves in `d` (and `tmp`, `bias_buf`), `eps`, `eps_dot`, `wt`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn arm3<const FULL: bool>(
    arm: &ArmModel,
    d: &mut ArmData,
    grasp: &Grasp,
    (so, co_o): (f64, f64),
    xo: [f64; 3],
    xod: [f64; 3],
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    tau_d: &[f64],
    g: f64,
    kp: f64,
    kd: f64,
    out: ArmOut,
) -> Result<Arm3, (usize, f64)> {
    let q = [q[0], q[1], q[2]];
    let qd = [qd[0], qd[1], qd[2]];
    let links = &arm.links[..3];
    // Forward kinematics (forward_kinematics.rs).
    let mut th = arm.base_angle;
    let mut p = arm.base;
    let (mut s, mut co) = (0.0, 1.0);
    let mut theta = [0.0; 3];
    let mut jp = [[0.0; 2]; 3];
    let mut cp = [[0.0; 2]; 3];
    for j in 0..3 {
        let l = &links[j];
        th += l.offset + q[j];
        (s, co) = th.sin_cos();
        theta[j] = th;
        jp[j] = p;
        let c = [co * l.com[0] - s * l.com[1], s * l.com[0] + co * l.com[1]];
        cp[j] = [p[0] + c[0], p[1] + c[1]];
        if j + 1 < 3 {
            p = [p[0] + l.length * co, p[1] + l.length * s];
        }
    }
    let to = arm.tool_offset;
    let t = [co * to[0] - s * to[1], s * to[0] + co * to[1]];
    let pn = jp[2];
    let tool_pose = [pn[0] + t[0], pn[1] + t[1], th + arm.tool_angle];
    // Velocities (update_kinematics).
    let mut w = 0.0;
    let mut omega = [0.0; 3];
    let mut jv = [[0.0; 2]; 3];
    let mut cv = [[0.0; 2]; 3];
    for j in 0..3 {
        w += qd[j];
        omega[j] = w;
        jv[j] = if j == 0 {
            [0.0, 0.0]
        } else {
            point_velocity(&jp, &qd, jp[j], j - 1)
        };
        if FULL {
            // The centres of mass' velocities: handed on, not needed for the accelerations.
            cv[j] = point_velocity(&jp, &qd, cp[j], j);
        }
    }
    let vt = point_velocity(&jp, &qd, [tool_pose[0], tool_pose[1]], 2);
    let tool_twist = [vt[0], vt[1], w];
    // Tool Jacobian (jacobian.rs), J(r, i) = jac[i][r].
    let mut jac = [[0.0; 3]; 3];
    for i in 0..3 {
        let pi = jp[i];
        jac[i] = [-(tool_pose[1] - pi[1]), tool_pose[0] - pi[0], 1.0];
    }
    // J̇ and J̇q̇ (jacobian_derivative.rs).
    let mut jdot = [[0.0; 3]; 3];
    let mut acc = [0.0; 3];
    for i in 0..3 {
        let vi = jv[i];
        let dd = [-(tool_twist[1] - vi[1]), tool_twist[0] - vi[0]];
        jdot[i] = [dd[0], dd[1], 0.0];
        acc[0] += dd[0] * qd[i];
        acc[1] += dd[1] * qd[i];
    }
    let jdot_qd = acc;
    // Spatial quantities and CRBA (crba.rs).
    let mut sv = [[0.0; 3]; 3];
    let mut io = [[[0.0; 3]; 3]; 3];
    for j in 0..3 {
        let pj = jp[j];
        sv[j] = [1.0, pj[1], -pj[0]];
        let (m, c, ic) = (links[j].mass, cp[j], links[j].inertia);
        io[j] = [
            [ic + m * (c[0] * c[0] + c[1] * c[1]), -m * c[1], m * c[0]],
            [-m * c[1], m, 0.0],
            [m * c[0], 0.0, m],
        ];
    }
    let mut mass = [[0.0; 3]; 3];
    let mut icomp = [[0.0; 3]; 3];
    for j in (0..3).rev() {
        for r in 0..3 {
            for c in 0..3 {
                icomp[r][c] += io[j][r][c];
            }
        }
        let f = mul3(&icomp, sv[j]);
        for i in 0..=j {
            let mij = dot3(sv[i], f);
            mass[i][j] = mij;
            mass[j][i] = mij;
        }
        mass[j][j] += links[j].reflected_inertia();
    }
    // RNEA with q̈ = 0 (rnea.rs).
    let qdd = [0.0; 3];
    let mut v = [0.0; 3];
    let mut a = [0.0, 0.0, g];
    let mut vs = [[0.0; 3]; 3];
    let mut as_ = [[0.0; 3]; 3];
    let mut fs = [[0.0; 3]; 3];
    for j in 0..3 {
        let sj = sv[j];
        for k in 0..3 {
            v[k] += sj[k] * qd[j];
        }
        let vxs = [
            0.0,
            -v[0] * sj[2] + sj[0] * v[2],
            v[0] * sj[1] - sj[0] * v[1],
        ];
        for k in 0..3 {
            a[k] += sj[k] * qdd[j] + vxs[k] * qd[j];
        }
        vs[j] = v;
        as_[j] = a;
        let ia = mul3(&io[j], a);
        let iv = mul3(&io[j], v);
        let vf = [v[1] * iv[2] - v[2] * iv[1], -v[0] * iv[2], v[0] * iv[1]];
        fs[j] = [ia[0] + vf[0], ia[1] + vf[1], ia[2] + vf[2]];
    }
    let mut bias = [0.0; 3];
    let mut fc = [0.0; 3];
    for j in (0..3).rev() {
        for k in 0..3 {
            fc[k] += fs[j][k];
        }
        let l = &links[j];
        bias[j] = dot3(sv[j], fc) + l.reflected_inertia() * qdd[j] + l.friction_torque(qd[j]);
    }
    // Grasp terms (arm_terms.rs): ρ = R(φ) r with the object's sin/cos taken once.
    let gpnt = grasp.point;
    let r = [co_o * gpnt[0] - so * gpnt[1], so * gpnt[0] + co_o * gpnt[1]];
    let gp = [xo[0] + r[0], xo[1] + r[1], xo[2] + grasp.angle];
    let wt = [[1.0, 0.0, -r[1]], [0.0, 1.0, r[0]], [0.0, 0.0, 1.0]];
    let mut eps = [0.0; 3];
    let mut eps_dot = [0.0; 3];
    for k in 0..3 {
        let e = tool_pose[k] - gp[k];
        eps[k] = if k == 2 { wrap_angle(e) } else { e };
        let ge = wt[k][0] * xod[0] + wt[k][1] * xod[1] + wt[k][2] * xod[2];
        eps_dot[k] = tool_twist[k] - ge;
    }
    out.eps.copy_from_slice(&eps);
    out.eps_dot.copy_from_slice(&eps_dot);
    if FULL {
        d.theta[..3].copy_from_slice(&theta);
        d.joint_pos[..3].copy_from_slice(&jp);
        d.com_pos[..3].copy_from_slice(&cp);
        d.tool_pose = tool_pose;
        d.omega[..3].copy_from_slice(&omega);
        d.joint_vel[..3].copy_from_slice(&jv);
        d.com_vel[..3].copy_from_slice(&cv);
        d.tool_twist = tool_twist;
        d.jac.as_mut_slice()[..9].copy_from_slice(jac.as_flattened());
        d.jac_dot.as_mut_slice()[..9].copy_from_slice(jdot.as_flattened());
        d.jdot_qd = jdot_qd;
        // Column-major storage of the symmetric M: column j = mass[j] (row = column).
        d.mass.as_mut_slice()[..9].copy_from_slice(mass.as_flattened());
        d.bias.as_mut_slice()[..3].copy_from_slice(&bias);
        d.s[..3].copy_from_slice(&sv);
        d.v[..3].copy_from_slice(&vs);
        d.a[..3].copy_from_slice(&as_);
        d.f[..3].copy_from_slice(&fs);
        d.inertia_o[..3].copy_from_slice(&io);
        out.tmp[..3].fill(0.0);
        out.bias_buf[..3].copy_from_slice(&bias);
        *out.wt = wt;
    }
    // Arm block (closed_chain_fixed::arm_block::<3>): M = L Lᵀ, y, X, A_ii, rhs.
    let mut l = mass;
    for i in 0..3 {
        for j in 0..3 {
            l[i][j] = mass[j][i];
        }
    }
    chol(&mut l)?;
    let mut y = [0.0; 3];
    for j in 0..3 {
        y[j] = tau[j] - tau_d[j] - bias[j];
    }
    solve(&l, &mut y);
    let mut x = [[0.0; 3]; 3];
    for c in 0..3 {
        for j in 0..3 {
            x[c][j] = jac[j][c];
        }
        solve(&l, &mut x[c]);
    }
    let mut aii = [[0.0; 3]; 3];
    for c in 0..3 {
        for r in 0..3 {
            let mut s = 0.0;
            for j in 0..3 {
                s += jac[j][r] * x[c][j];
            }
            aii[r][c] = s;
        }
    }
    // Ẇᵀẋ_o from the lever (closed_chain.rs: rx = Wᵀ[1][2], rz = −Wᵀ[0][2]).
    let (rx, rz) = (wt[1][2], -wt[0][2]);
    let w2 = xod[2] * xod[2];
    let gb = [-w2 * rx, -w2 * rz, 0.0];
    let mut rhs = [0.0; 3];
    for r in 0..3 {
        let mut s = 0.0;
        for j in 0..3 {
            s += jac[j][r] * y[j];
        }
        rhs[r] = s + jdot_qd[r] - gb[r] + kd * eps_dot[r] + kp * eps[r];
    }
    Ok(Arm3 {
        y,
        x,
        a: aii,
        rhs,
        wt,
    })
}

/// Per-arm outputs outside `ArmData`.
struct ArmOut<'a> {
    tmp: &'a mut [f64],
    bias_buf: &'a mut [f64],
    wt: &'a mut [[f64; 3]; 3],
    eps: &'a mut [f64],
    eps_dot: &'a mut [f64],
}

/// Whether `sys` has the shape this kernel handles: two arms with three joints each.
pub(crate) fn applies(sys: &SystemModel) -> bool {
    sys.arms.len() == 2 && sys.grasps.len() == 2 && sys.arms.iter().all(|a| a.dof() == 3)
}

/// Which part failed: `Err((0, (row, pivot)))` for an arm mass matrix, `Err((1, …))` for the
/// constraint matrix.
pub(crate) type Failure = (u8, (usize, f64));

/// The evaluation; `sys` must satisfy [`applies`]. With `FULL` it writes what
/// [`closed_chain_dynamics`](super::closed_chain::closed_chain_dynamics) writes; without, only
/// `ws.qdd`, `ws.xodd`, `ws.wrench`, `ws.eps` and `ws.eps_dot` (the same values), for the
/// integrator's stages ([`closed_chain_acceleration`](super::closed_chain::closed_chain_acceleration)).
#[allow(clippy::too_many_arguments)]
pub(crate) fn closed_chain_planar3<const FULL: bool>(
    sys: &SystemModel,
    ws: &mut SystemData,
    q: &[f64],
    qd: &[f64],
    xo: [f64; 3],
    xod: [f64; 3],
    tau: &[f64],
    tau_d: &[f64],
) -> Result<(), Failure> {
    let mo = sys.object.mass_diag();
    let go = sys.object.gravity_wrench(sys.gravity);
    let sc = xo[2].sin_cos();
    let (kp, kd, g) = (sys.baumgarte_kp, sys.baumgarte_kd, sys.gravity);
    let (d0, d1) = ws.arms.split_at_mut(1);
    let (wt0, wt1) = ws.wt.split_at_mut(1);
    let (e0, e1) = ws.eps.split_at_mut(3);
    let (ed0, ed1) = ws.eps_dot.split_at_mut(3);
    let (t0, t1) = ws.tmp.split_at_mut(1);
    let (b0, b1) = ws.bias_buf.split_at_mut(1);
    let arm_a = arm3::<FULL>(
        &sys.arms[0],
        &mut d0[0],
        &sys.grasps[0],
        sc,
        xo,
        xod,
        &q[0..3],
        &qd[0..3],
        &tau[0..3],
        &tau_d[0..3],
        g,
        kp,
        kd,
        ArmOut {
            tmp: &mut t0[0],
            bias_buf: &mut b0[0],
            wt: &mut wt0[0],
            eps: e0,
            eps_dot: ed0,
        },
    )
    .map_err(|e| (0, e))?;
    let arm_b = arm3::<FULL>(
        &sys.arms[1],
        &mut d1[0],
        &sys.grasps[1],
        sc,
        xo,
        xod,
        &q[3..6],
        &qd[3..6],
        &tau[3..6],
        &tau_d[3..6],
        g,
        kp,
        kd,
        ArmOut {
            tmp: &mut t1[0],
            bias_buf: &mut b1[0],
            wt: &mut wt1[0],
            eps: e1,
            eps_dot: ed1,
        },
    )
    .map_err(|e| (0, e))?;
    let arms = [&arm_a, &arm_b];
    if FULL {
        for (i, ar) in arms.iter().enumerate() {
            ws.y[i][..3].copy_from_slice(&ar.y);
            ws.minv_jt[i].as_mut_slice()[..9].copy_from_slice(ar.x.as_flattened());
        }
    }
    // Two-arm tail (closed_chain_fixed::tail_two_arms) on the assembled 6 × 6 matrix.
    let wt = [arm_a.wt, arm_b.wt];
    let inv_mo = [1.0 / mo[0], 1.0 / mo[1], 1.0 / mo[2]];
    let mut a = [[0.0; 6]; 6];
    for (i, ar) in arms.iter().enumerate() {
        for r in 0..3 {
            for c in 0..3 {
                a[3 * i + r][3 * i + c] = ar.a[r][c];
            }
        }
    }
    let mut b = [0.0; 6];
    b[..3].copy_from_slice(&arm_a.rhs);
    b[3..].copy_from_slice(&arm_b.rhs);
    for i in 0..2 {
        let wi = wt[i];
        for r in 0..3 {
            let mut s = 0.0;
            for c in 0..3 {
                s += wi[r][c] * go[c] * inv_mo[c];
            }
            b[3 * i + r] += s;
        }
        for j in 0..2 {
            let wj = wt[j];
            for c in 0..3 {
                for r in 0..3 {
                    let s = wi[r][0] * wj[c][0] * inv_mo[0]
                        + wi[r][1] * wj[c][1] * inv_mo[1]
                        + wi[r][2] * wj[c][2] * inv_mo[2];
                    a[3 * i + r][3 * j + c] += s;
                }
            }
        }
    }
    chol(&mut a).map_err(|e| (1, e))?;
    solve(&a, &mut b);
    ws.wrench[..6].copy_from_slice(&b);
    if FULL {
        // The factor where the general path keeps it (column-major, a[r][c] at r + 6c).
        let st = ws.a.as_mut_slice();
        for c in 0..6 {
            for r in 0..6 {
                st[r + 6 * c] = a[r][c];
            }
        }
    }
    let mut wf = [0.0; 3];
    for i in 0..2 {
        let wi = wt[i];
        for l in 0..3 {
            for r in 0..3 {
                wf[l] += wi[r][l] * b[3 * i + r];
            }
        }
    }
    for l in 0..3 {
        ws.xodd[l] = (wf[l] - go[l]) / mo[l];
    }
    // q̈_i = y_i − X_i F_i.
    for (i, ar) in arms.iter().enumerate() {
        for j in 0..3 {
            let mut s = ar.y[j];
            for c in 0..3 {
                s -= ar.x[c][j] * b[3 * i + c];
            }
            ws.qdd[3 * i + j] = s;
        }
    }
    Ok(())
}
