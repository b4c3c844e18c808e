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
//! saves is the traffic and the instruction count: the general path walks `Vec`/`DMatrix` storage
//! with a runtime `n` in eight functions, re-reading and re-writing every intermediate; here
//! `n = 3` is a constant and the two arms run side by side in the two lanes of [`F2`] (one
//! packed IEEE operation per pair of identical scalar operations: the same correctly rounded
//! result in each lane), the intermediates live in registers and stack arrays, and the object's
//! sin/cos is taken once instead of once per grasp (the same argument, so the same value).
//! The results are stored once at the end. No allocation.
use crate::arm::Link;
use crate::system::{SystemData, SystemModel};
use crate::wrap_angle;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Two `f64` lanes (arm 0, arm 1); every operation is the scalar one in each lane.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(16))]
struct F2([f64; 2]);

impl F2 {
    #[inline(always)]
    fn splat(v: f64) -> F2 {
        F2([v, v])
    }
    #[inline(always)]
    fn lane(self, l: usize) -> f64 {
        self.0[l]
    }
    #[inline(always)]
    fn map(self, f: impl Fn(usize, f64) -> f64) -> F2 {
        F2([f(0, self.0[0]), f(1, self.0[1])])
    }
    #[inline(always)]
    fn sin_cos(self) -> (F2, F2) {
        let (s0, c0) = self.0[0].sin_cos();
        let (s1, c1) = self.0[1].sin_cos();
        (F2([s0, s1]), F2([c0, c1]))
    }
    #[inline(always)]
    fn sqrt(self) -> F2 {
        F2([self.0[0].sqrt(), self.0[1].sqrt()])
    }
}

macro_rules! lanewise {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for F2 {
            type Output = F2;
            #[inline(always)]
            fn $f(self, o: F2) -> F2 {
                F2([self.0[0] $op o.0[0], self.0[1] $op o.0[1]])
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

impl Neg for F2 {
    type Output = F2;
    #[inline(always)]
    fn neg(self) -> F2 {
        F2([-self.0[0], -self.0[1]])
    }
}

const Z: F2 = F2([0.0, 0.0]);

/// What the two arms hand to the tail (lane = arm).
struct Arms {
    /// `M_i⁻¹(τ_i − τ_d,i − h_i)`.
    y: [F2; 3],
    /// `X_i = M_i⁻¹ J_iᵀ`, column `c` = `x[c]`.
    x: [[F2; 3]; 3],
    /// `A_ii = J_i X_i` (row, col).
    a: [[F2; 3]; 3],
    /// Right-hand side rows.
    rhs: [F2; 3],
    /// `W_iᵀ`.
    wt: [[F2; 3]; 3],
}

/// `d/dt` of a point `r` carried by link `last`: `Σ_{i≤last} q̇_i perp(r − p_i)` (the same sums
/// as `forward_kinematics::point_velocity`).
#[inline(always)]
fn point_velocity(jp: &[[F2; 2]; 3], qd: &[F2; 3], r: [F2; 2], last: usize) -> [F2; 2] {
    let mut v = [Z, Z];
    for i in 0..=last {
        let pp = jp[i];
        let d = [-(r[1] - pp[1]), r[0] - pp[0]];
        v[0] = v[0] + qd[i] * d[0];
        v[1] = v[1] + qd[i] * d[1];
    }
    v
}

#[inline(always)]
fn mul3(a: &[[F2; 3]; 3], x: [F2; 3]) -> [F2; 3] {
    [
        a[0][0] * x[0] + a[0][1] * x[1] + a[0][2] * x[2],
        a[1][0] * x[0] + a[1][1] * x[1] + a[1][2] * x[2],
        a[2][0] * x[0] + a[2][1] * x[1] + a[2][2] * x[2],
    ]
}

#[inline(always)]
fn dot3(a: [F2; 3], b: [F2; 3]) -> F2 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Whether a Cholesky pivot fails the general kernel's test in either lane.
#[inline(always)]
fn bad_pivot(d: F2) -> bool {
    let bad = |d: f64| d.is_nan() || d <= 0.0 || !d.is_finite();
    bad(d.0[0]) | bad(d.0[1])
}

/// `closed_chain_fixed::chol` in both lanes (`Err`: a pivot failed in some lane).
#[inline(always)]
fn chol2(a: &mut [[F2; 3]; 3]) -> Result<(), ()> {
    for j in 0..3 {
        let mut d = a[j][j];
        for k in 0..j {
            let v = a[j][k];
            d = d - v * v;
        }
        if bad_pivot(d) {
            return Err(());
        }
        let d = d.sqrt();
        a[j][j] = d;
        let inv = F2::splat(1.0) / d;
        for i in (j + 1)..3 {
            let mut v = a[i][j];
            for k in 0..j {
                v = v - a[i][k] * a[j][k];
            }
            a[i][j] = v * inv;
        }
    }
    Ok(())
}

/// `closed_chain_fixed::solve` in both lanes.
#[inline(always)]
fn solve2(l: &[[F2; 3]; 3], b: &mut [F2; 3]) {
    for k in 0..3 {
        let yk = b[k] / l[k][k];
        b[k] = yk;
        for i in (k + 1)..3 {
            b[i] = b[i] - l[i][k] * yk;
        }
    }
    for i in (0..3).rev() {
        let mut v = b[i];
        for k in (i + 1)..3 {
            v = v - l[k][i] * b[k];
        }
        b[i] = v / l[i][i];
    }
}

/// Both arms: kinematics, M, J, J̇q̇, bias, grasp errors, arm blocks. With `FULL` writes the
/// scratch data the general path leaves in `ws.arms` (and `tmp`, `bias_buf`, `wt`); always
/// `ws.eps`, `ws.eps_dot`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn arms<const FULL: bool>(
    sys: &SystemModel,
    ws: &mut SystemData,
    (so, co_o): (f64, f64),
    xo: [f64; 3],
    xod: [f64; 3],
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    tau_d: &[f64],
    out: &mut Arms,
) -> Result<(), ()> {
    let (a0, a1) = (&sys.arms[0], &sys.arms[1]);
    let ls: [&[Link]; 2] = [&a0.links[..3], &a1.links[..3]];
    let link = |j: usize, f: fn(&Link) -> f64| F2([f(&ls[0][j]), f(&ls[1][j])]);
    let q: [F2; 3] = std::array::from_fn(|j| F2([q[j], q[3 + j]]));
    let qd: [F2; 3] = std::array::from_fn(|j| F2([qd[j], qd[3 + j]]));
    // Forward kinematics (forward_kinematics.rs).
    let mut th = F2([a0.base_angle, a1.base_angle]);
    let mut p = [F2([a0.base[0], a1.base[0]]), F2([a0.base[1], a1.base[1]])];
    let (mut s, mut co) = (Z, F2::splat(1.0));
    let mut theta = [Z; 3];
    let mut jp = [[Z; 2]; 3];
    let mut cp = [[Z; 2]; 3];
    for j in 0..3 {
        let (off, len) = (link(j, |l| l.offset), link(j, |l| l.length));
        let com = [link(j, |l| l.com[0]), link(j, |l| l.com[1])];
        th = th + (off + q[j]);
        (s, co) = th.sin_cos();
        theta[j] = th;
        jp[j] = p;
        let c = [co * com[0] - s * com[1], s * com[0] + co * com[1]];
        cp[j] = [p[0] + c[0], p[1] + c[1]];
        if j + 1 < 3 {
            p = [p[0] + len * co, p[1] + len * s];
        }
    }
    let to = [
        F2([a0.tool_offset[0], a1.tool_offset[0]]),
        F2([a0.tool_offset[1], a1.tool_offset[1]]),
    ];
    let t = [co * to[0] - s * to[1], s * to[0] + co * to[1]];
    let pn = jp[2];
    let tool_pose = [
        pn[0] + t[0],
        pn[1] + t[1],
        th + F2([a0.tool_angle, a1.tool_angle]),
    ];
    // Velocities (update_kinematics).
    let mut w = Z;
    let mut omega = [Z; 3];
    let mut jv = [[Z; 2]; 3];
    let mut cv = [[Z; 2]; 3];
    for j in 0..3 {
        w = w + qd[j];
        omega[j] = w;
        jv[j] = if j == 0 {
            [Z, Z]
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
    let one = F2::splat(1.0);
    let mut jac = [[Z; 3]; 3];
    for i in 0..3 {
        let pi = jp[i];
        jac[i] = [-(tool_pose[1] - pi[1]), tool_pose[0] - pi[0], one];
    }
    // J̇ and J̇q̇ (jacobian_derivative.rs).
    let mut jdot = [[Z; 3]; 3];
    let mut acc = [Z; 3];
    for i in 0..3 {
        let vi = jv[i];
        let dd = [-(tool_twist[1] - vi[1]), tool_twist[0] - vi[0]];
        jdot[i] = [dd[0], dd[1], Z];
        acc[0] = acc[0] + dd[0] * qd[i];
        acc[1] = acc[1] + dd[1] * qd[i];
    }
    let jdot_qd = acc;
    // Spatial quantities and CRBA (crba.rs).
    let mut sv = [[Z; 3]; 3];
    let mut io = [[[Z; 3]; 3]; 3];
    let mut refl = [Z; 3];
    for j in 0..3 {
        let pj = jp[j];
        sv[j] = [one, pj[1], -pj[0]];
        let (m, c, ic) = (link(j, |l| l.mass), cp[j], link(j, |l| l.inertia));
        io[j] = [
            [ic + m * (c[0] * c[0] + c[1] * c[1]), -m * c[1], m * c[0]],
            [-m * c[1], m, Z],
            [m * c[0], Z, m],
        ];
        refl[j] = link(j, Link::reflected_inertia);
    }
    let mut mass = [[Z; 3]; 3];
    let mut icomp = [[Z; 3]; 3];
    for j in (0..3).rev() {
        for r in 0..3 {
            for c in 0..3 {
                icomp[r][c] = icomp[r][c] + io[j][r][c];
            }
        }
        let f = mul3(&icomp, sv[j]);
        for i in 0..=j {
            let mij = dot3(sv[i], f);
            mass[i][j] = mij;
            mass[j][i] = mij;
        }
        mass[j][j] = mass[j][j] + refl[j];
    }
    // RNEA with q̈ = 0 (rnea.rs).
    let qdd = [Z; 3];
    let mut v = [Z; 3];
    let mut a = [Z, Z, F2::splat(sys.gravity)];
    let mut vs = [[Z; 3]; 3];
    let mut as_ = [[Z; 3]; 3];
    let mut fs = [[Z; 3]; 3];
    for j in 0..3 {
        let sj = sv[j];
        for k in 0..3 {
            v[k] = v[k] + sj[k] * qd[j];
        }
        let vxs = [Z, -v[0] * sj[2] + sj[0] * v[2], v[0] * sj[1] - sj[0] * v[1]];
        for k in 0..3 {
            a[k] = a[k] + (sj[k] * qdd[j] + vxs[k] * qd[j]);
        }
        vs[j] = v;
        as_[j] = a;
        let ia = mul3(&io[j], a);
        let iv = mul3(&io[j], v);
        let vf = [v[1] * iv[2] - v[2] * iv[1], -v[0] * iv[2], v[0] * iv[1]];
        fs[j] = [ia[0] + vf[0], ia[1] + vf[1], ia[2] + vf[2]];
    }
    let mut bias = [Z; 3];
    let mut fc = [Z; 3];
    for j in (0..3).rev() {
        for k in 0..3 {
            fc[k] = fc[k] + fs[j][k];
        }
        let fr = qd[j].map(|l, v| ls[l][j].friction_torque(v));
        bias[j] = dot3(sv[j], fc) + refl[j] * qdd[j] + fr;
    }
    // Grasp terms (arm_terms.rs): ρ = R(φ) r with the object's sin/cos taken once.
    let (g0, g1) = (&sys.grasps[0], &sys.grasps[1]);
    let gpnt = [
        F2([g0.point[0], g1.point[0]]),
        F2([g0.point[1], g1.point[1]]),
    ];
    let (so, co_o) = (F2::splat(so), F2::splat(co_o));
    let r = [co_o * gpnt[0] - so * gpnt[1], so * gpnt[0] + co_o * gpnt[1]];
    let xo2 = xo.map(F2::splat);
    let xod2 = xod.map(F2::splat);
    let gp = [
        xo2[0] + r[0],
        xo2[1] + r[1],
        xo2[2] + F2([g0.angle, g1.angle]),
    ];
    let wt = [[one, Z, -r[1]], [Z, one, r[0]], [Z, Z, one]];
    let mut eps = [Z; 3];
    let mut eps_dot = [Z; 3];
    for k in 0..3 {
        let e = tool_pose[k] - gp[k];
        eps[k] = if k == 2 {
            e.map(|_, v| wrap_angle(v))
        } else {
            e
        };
        let ge = wt[k][0] * xod2[0] + wt[k][1] * xod2[1] + wt[k][2] * xod2[2];
        eps_dot[k] = tool_twist[k] - ge;
    }
    for l in 0..2 {
        for k in 0..3 {
            ws.eps[3 * l + k] = eps[k].lane(l);
            ws.eps_dot[3 * l + k] = eps_dot[k].lane(l);
        }
    }
    if FULL {
        for l in 0..2 {
            let d = &mut ws.arms[l];
            let p2 = |v: [F2; 2]| [v[0].lane(l), v[1].lane(l)];
            let p3 = |v: [F2; 3]| [v[0].lane(l), v[1].lane(l), v[2].lane(l)];
            for j in 0..3 {
                d.theta[j] = theta[j].lane(l);
                d.joint_pos[j] = p2(jp[j]);
                d.com_pos[j] = p2(cp[j]);
                d.omega[j] = omega[j].lane(l);
                d.joint_vel[j] = p2(jv[j]);
                d.com_vel[j] = p2(cv[j]);
                d.s[j] = p3(sv[j]);
                d.v[j] = p3(vs[j]);
                d.a[j] = p3(as_[j]);
                d.f[j] = p3(fs[j]);
                d.inertia_o[j] = io[j].map(p3);
                d.bias[j] = bias[j].lane(l);
            }
            d.tool_pose = p3(tool_pose);
            d.tool_twist = p3(tool_twist);
            d.jdot_qd = p3(jdot_qd);
            // Column-major J (3 × 3): J(r, i) at r + 3i = jac[i][r]; M symmetric.
            let (js, jds, ms) = (
                d.jac.as_mut_slice(),
                d.jac_dot.as_mut_slice(),
                d.mass.as_mut_slice(),
            );
            for i in 0..3 {
                for r in 0..3 {
                    js[r + 3 * i] = jac[i][r].lane(l);
                    jds[r + 3 * i] = jdot[i][r].lane(l);
                    ms[r + 3 * i] = mass[i][r].lane(l);
                }
            }
            ws.tmp[l][..3].fill(0.0);
            ws.bias_buf[l][..3].copy_from_slice(&p3(bias));
            ws.wt[l] = wt.map(p3);
        }
    }
    // Arm blocks (closed_chain_fixed::arm_block::<3>): M = L Lᵀ, y, X, A_ii, rhs.
    // M is symmetric bit for bit (both triangles are the same `mij`), so it is its own copy
    // in the kernel's row/column convention; factor it in place (it is no longer needed).
    let lf = &mut mass;
    chol2(lf)?;
    let mut y = [Z; 3];
    for j in 0..3 {
        y[j] = F2([tau[j], tau[3 + j]]) - F2([tau_d[j], tau_d[3 + j]]) - bias[j];
    }
    solve2(lf, &mut y);
    let x = &mut out.x;
    for c in 0..3 {
        for j in 0..3 {
            x[c][j] = jac[j][c];
        }
        solve2(lf, &mut x[c]);
    }
    let aii = &mut out.a;
    for c in 0..3 {
        for r in 0..3 {
            let mut s = Z;
            for j in 0..3 {
                s = s + jac[j][r] * x[c][j];
            }
            aii[r][c] = s;
        }
    }
    // Ẇᵀẋ_o from the lever (closed_chain.rs: rx = Wᵀ[1][2], rz = −Wᵀ[0][2]).
    let (rx, rz) = (wt[1][2], -wt[0][2]);
    let w2 = xod2[2] * xod2[2];
    let gb = [-w2 * rx, -w2 * rz, Z];
    let (kp, kd) = (F2::splat(sys.baumgarte_kp), F2::splat(sys.baumgarte_kd));
    let rhs = &mut out.rhs;
    for r in 0..3 {
        let mut s = Z;
        for j in 0..3 {
            s = s + jac[j][r] * y[j];
        }
        rhs[r] = s + jdot_qd[r] - gb[r] + kd * eps_dot[r] + kp * eps[r];
    }
    out.y = y;
    out.wt = wt;
    Ok(())
}

/// Whether `sys` has the shape this kernel handles: two arms with three joints each.
pub(crate) fn applies(sys: &SystemModel) -> bool {
    sys.arms.len() == 2 && sys.grasps.len() == 2 && sys.arms.iter().all(|a| a.dof() == 3)
}

/// The evaluation; `sys` must satisfy [`applies`]. With `FULL` it writes what
/// [`closed_chain_dynamics`](super::closed_chain::closed_chain_dynamics) writes; without, only
/// `ws.qdd`, `ws.xodd`, `ws.wrench`, `ws.eps` and `ws.eps_dot` (the same values), for the
/// integrator's stages ([`closed_chain_acceleration`](super::closed_chain::closed_chain_acceleration)).
/// `Err(())` when a Cholesky pivot fails: the caller re-runs the general path, which names the
/// failing matrix, row and pivot.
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
) -> Result<(), ()> {
    let mo = sys.object.mass_diag();
    let go = sys.object.gravity_wrench(sys.gravity);
    let sc = xo[2].sin_cos();
    let mut ar = Arms {
        y: [Z; 3],
        x: [[Z; 3]; 3],
        a: [[Z; 3]; 3],
        rhs: [Z; 3],
        wt: [[Z; 3]; 3],
    };
    arms::<FULL>(sys, ws, sc, xo, xod, q, qd, tau, tau_d, &mut ar)?;
    let ar = &ar;
    if FULL {
        for i in 0..2 {
            for j in 0..3 {
                ws.y[i][j] = ar.y[j].lane(i);
            }
            let xs = ws.minv_jt[i].as_mut_slice();
            for c in 0..3 {
                for j in 0..3 {
                    xs[3 * c + j] = ar.x[c][j].lane(i);
                }
            }
        }
    }
    // Two-arm tail (closed_chain_fixed::tail_two_arms) on the assembled 6 × 6 matrix.
    let mut wt = [[[0.0; 3]; 3]; 2];
    for i in 0..2 {
        for r in 0..3 {
            for c in 0..3 {
                wt[i][r][c] = ar.wt[r][c].lane(i);
            }
        }
    }
    let inv_mo = [1.0 / mo[0], 1.0 / mo[1], 1.0 / mo[2]];
    let mut a = [[0.0; 6]; 6];
    let mut b = [0.0; 6];
    for i in 0..2 {
        for r in 0..3 {
            for c in 0..3 {
                a[3 * i + r][3 * i + c] = ar.a[r][c].lane(i);
            }
            b[3 * i + r] = ar.rhs[r].lane(i);
        }
    }
    super::closed_chain_fixed::couple_two_arms(&wt, inv_mo, go, &mut a, &mut b);
    super::closed_chain_fixed::chol(&mut a).map_err(|_| ())?;
    super::closed_chain_fixed::solve(&a, &mut b);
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
    ws.xodd = super::closed_chain_fixed::object_acceleration(&wt, &b, mo, go);
    // q̈_i = y_i − X_i F_i.
    for i in 0..2 {
        for j in 0..3 {
            let mut s = ar.y[j].lane(i);
            for c in 0..3 {
                s -= ar.x[c][j].lane(i) * b[3 * i + c];
            }
            ws.qdd[3 * i + j] = s;
        }
    }
    Ok(())
}
