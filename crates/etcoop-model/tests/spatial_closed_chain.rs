//! Spatial grasp and closed-chain witnesses (theory §4 in 3-D, §12):
//! - grasp map: `W_iᵀ ν_o` and `Ẇ_iᵀ ν_o` against finite differences of the grasp pose, `W_iᵀ`
//!   against the body-frame adjoint `Ad_{G_i⁻¹}` (independent), and the invariants `W W† = 1`,
//!   `W (1 − W†W) = 0`, virtual-work duality;
//! - closed chain (two 5-DOF arms: deficient; 7-DOF arms: redundant; three mixed arms): the
//!   solution satisfies every equation it was eliminated from, re-evaluated independently (full
//!   RNEA, Newton–Euler of the object, the constraint at acceleration level); it equals the
//!   null-space (reduced-coordinate) solution on the constraint manifold (independent
//!   algorithm); and g = 0 coasting of the paper's 3-D chain conserves kinetic energy to 1e-8
//!   over 5 s with the grasp residual ≤ 1e-8 m (invariant; quaternion RK4 with renormalisation).
mod common;

use common::spatial::*;
use common::*;
use etcoop_model::spatial::algorithms::closed_chain::closed_chain_dynamics;
use etcoop_model::spatial::algorithms::forward_kinematics::forward_kinematics;
use etcoop_model::spatial::algorithms::grasp_map::*;
use etcoop_model::spatial::algorithms::jacobian::tool_jacobian;
use etcoop_model::spatial::algorithms::rnea::rnea;
use etcoop_model::spatial::presets::{paper_3d_ik_guess, paper_3d_system};
use etcoop_model::spatial::se3::*;
use etcoop_model::spatial::{SpatialGrasp, SpatialSystem};
use nalgebra::{DMatrix, DVector, Matrix6, Vector6};

fn v6(a: &[f64]) -> Vector6<f64> {
    Vector6::from_column_slice(a)
}

/// Object pose after moving with twist `ν` for time `h` (world-frame ω: `R(h) = exp(h ω) R`).
fn advance(x: &Pose, nu: &[f64; 6], h: f64) -> Pose {
    let v = Vec3::new(nu[0], nu[1], nu[2]);
    let w = Vec3::new(nu[3], nu[4], nu[5]);
    Pose::new(so3_exp(&(w * h)) * x.rotation, x.translation + v * h)
}

#[test]
fn grasp_map_fd_adjoint_and_invariants() {
    let mut rng = Rng::new(0x6A5B);
    let h = 1e-6;
    let (mut w_fd, mut w_bias, mut w_ad, mut w_inv): (f64, f64, f64, f64) = (0.0, 0.0, 0.0, 0.0);
    for c in 0..CASES {
        let x = Pose::new(
            random_rotation(&mut rng),
            Vec3::new(rng.range(-1.0, 1.0), 0.3, -0.2),
        );
        let k = 1 + c % 3;
        let grasps: Vec<SpatialGrasp> = (0..k)
            .map(|_| SpatialGrasp {
                offset: Pose::new(
                    random_rotation(&mut rng),
                    Vec3::new(
                        rng.range(-0.8, 0.8),
                        rng.range(-0.3, 0.3),
                        rng.range(-0.3, 0.3),
                    ),
                ),
            })
            .collect();
        let nu: [f64; 6] = std::array::from_fn(|_| rng.range(-2.0, 2.0));
        for g in &grasps {
            let wt = grasp_transpose(&x, g);
            let (gp, gm) = (
                grasp_pose(&advance(&x, &nu, h), g),
                grasp_pose(&advance(&x, &nu, -h), g),
            );
            let v = (gp.translation - gm.translation) / (2.0 * h);
            let w = so3_log(&(gp.rotation * gm.rotation.transpose())) / (2.0 * h);
            let fd = [v.x, v.y, v.z, w.x, w.y, w.z];
            let ana = wt * v6(&nu);
            w_fd = w_fd.max(max_abs_diff_slice(&fd, ana.as_slice()));
            // d/dt(W_iᵀ) ν at fixed ν.
            let wtp = grasp_transpose(&advance(&x, &nu, h), g);
            let wtm = grasp_transpose(&advance(&x, &nu, -h), g);
            let bias_fd = (wtp - wtm) / (2.0 * h) * v6(&nu);
            w_bias = w_bias.max(max_abs_diff_slice(
                bias_fd.as_slice(),
                &grasp_bias(&x, &nu, g),
            ));
            // Body-frame adjoint: V_E = Ad_{G⁻¹} V_O (body twists, (v, ω) order), then to the
            // world-aligned tool twist.
            let ginv = g.offset.inverse();
            let mut ad = Matrix6::zeros();
            ad.fixed_view_mut::<3, 3>(0, 0).copy_from(&ginv.rotation);
            ad.fixed_view_mut::<3, 3>(0, 3)
                .copy_from(&(skew(&ginv.translation) * ginv.rotation));
            ad.fixed_view_mut::<3, 3>(3, 3).copy_from(&ginv.rotation);
            let rt = x.rotation.transpose();
            let vb = Vector6::from_iterator(
                (rt * Vec3::new(nu[0], nu[1], nu[2]))
                    .iter()
                    .chain((rt * Vec3::new(nu[3], nu[4], nu[5])).iter())
                    .copied(),
            );
            let ve = ad * vb;
            let re = grasp_pose(&x, g).rotation;
            let lin = re * Vec3::new(ve[0], ve[1], ve[2]);
            let ang = re * Vec3::new(ve[3], ve[4], ve[5]);
            let via_ad = [lin.x, lin.y, lin.z, ang.x, ang.y, ang.z];
            w_ad = w_ad.max(max_abs_diff_slice(&via_ad, ana.as_slice()));
        }
        let wts: Vec<Matrix6<f64>> = grasps.iter().map(|g| grasp_transpose(&x, g)).collect();
        let mut w = DMatrix::zeros(6, 6 * k);
        grasp_map(&wts, &mut w);
        let (wp, proj) = grasp_pseudo_inverse(&w);
        w_inv = w_inv.max((&w * &wp - DMatrix::identity(6, 6)).abs().max());
        w_inv = w_inv.max((&w * &proj).abs().max());
        let f: Vec<f64> = (0..6 * k).map(|_| rng.range(-10.0, 10.0)).collect();
        let mut fi = vec![0.0; 6 * k];
        internal_wrench(&wts, &f, &mut fi);
        let wfi = grasp_map_apply(&wts, &fi);
        w_inv = w_inv.max(wfi.iter().fold(0.0, |a: f64, v| a.max(v.abs())) / 10.0);
        let mut fp = vec![0.0; 6 * k];
        grasp_pinv_apply(&wts, &[1.0, -2.0, 0.5, 0.3, 0.1, -0.7], &mut fp);
        let back = &wp * DVector::from_column_slice(&[1.0, -2.0, 0.5, 0.3, 0.1, -0.7]);
        w_inv = w_inv.max(max_abs_diff_slice(&fp, back.as_slice()));
        // Duality: νᵀ (W F) = Σ (W_iᵀ ν)ᵀ F_i.
        let wf = grasp_map_apply(&wts, &f);
        let lhs: f64 = (0..6).map(|r| nu[r] * wf[r]).sum();
        let rhs: f64 = (0..k)
            .map(|i| (wts[i] * v6(&nu)).dot(&v6(&f[6 * i..6 * i + 6])))
            .sum();
        w_inv = w_inv.max((lhs - rhs).abs() / lhs.abs().max(1.0));
    }
    assert!(
        w_fd < 1e-8 && w_bias < 1e-7 && w_ad < 1e-13 && w_inv < 1e-12,
        "{w_fd:e} {w_bias:e} {w_ad:e} {w_inv:e}"
    );
    println!("grasp: Wᵀν vs FD {w_fd:e}; Ẇᵀν vs FD {w_bias:e}; vs adjoint {w_ad:e}; invariants {w_inv:e}");
}

/// Stacked constraint Jacobian `Φ = [J, −Wᵀ]` (6k × (Σn + 6)) at `(q, X_o)`.
fn constraint_jacobian(sys: &SpatialSystem, q: &[f64], x: &Pose) -> DMatrix<f64> {
    let nj = sys.n_joints();
    let k = sys.n_arms();
    let mut phi = DMatrix::zeros(6 * k, nj + 6);
    for (i, arm) in sys.arms.iter().enumerate() {
        let o = sys.offset(i);
        let n = arm.dof();
        let mut d = arm.data();
        forward_kinematics(arm, &mut d, &q[o..o + n]);
        tool_jacobian(arm, &mut d);
        phi.view_mut((6 * i, o), (6, n)).copy_from(&d.jac);
        let wt = grasp_transpose(x, &sys.grasps[i]);
        for r in 0..6 {
            for c in 0..6 {
                phi[(6 * i + r, nj + c)] = -wt[(r, c)];
            }
        }
    }
    phi
}

/// Orthonormal basis of ker Φ by SVD.
fn null_space(phi: &DMatrix<f64>) -> DMatrix<f64> {
    let n = phi.ncols();
    let svd = (phi.transpose() * phi).symmetric_eigen();
    let cols: Vec<usize> = (0..n)
        .filter(|&i| svd.eigenvalues[i] < 1e-18_f64.max(1e-12 * svd.eigenvalues.max()))
        .collect();
    DMatrix::from_fn(n, cols.len(), |r, c| svd.eigenvectors[(r, cols[c])])
}

/// An admissible velocity `(q̇, ν_o) ∈ ker Φ` from random coefficients.
fn admissible_velocity(
    sys: &SpatialSystem,
    q: &[f64],
    x: &Pose,
    rng: &mut Rng,
    amp: f64,
) -> (Vec<f64>, [f64; 6]) {
    let z = null_space(&constraint_jacobian(sys, q, x));
    let coef = DVector::from_iterator(z.ncols(), (0..z.ncols()).map(|_| rng.range(-amp, amp)));
    let u = z * coef;
    let nj = sys.n_joints();
    (
        u.rows(0, nj).iter().copied().collect(),
        std::array::from_fn(|c| u[nj + c]),
    )
}

struct Sol {
    qdd: Vec<f64>,
    xodd: [f64; 6],
    f: Vec<f64>,
}

#[allow(clippy::too_many_arguments)]
fn solve(
    sys: &SpatialSystem,
    q: &[f64],
    qd: &[f64],
    x: &Pose,
    nu: &[f64; 6],
    tau: &[f64],
    tau_d: &[f64],
) -> Sol {
    let mut ws = sys.data();
    closed_chain_dynamics(sys, &mut ws, q, qd, x, nu, tau, tau_d).expect("closed chain solves");
    Sol {
        qdd: ws.qdd.clone(),
        xodd: ws.xodd,
        f: ws.wrench.clone(),
    }
}

fn systems(seed: u64) -> Vec<(SpatialSystem, Pose, Vec<f64>)> {
    let mut rng = Rng::new(seed);
    let mut out = Vec::new();
    let sys = paper_3d_system();
    let x = Pose::from_translation([0.15, 0.0, 0.1]);
    let q = sys.grasp_configuration(&x, &paper_3d_ik_guess()).unwrap();
    out.push((sys, x, q.as_slice().to_vec()));
    for c in 0..60 {
        let dofs: &[usize] = match c % 3 {
            0 => &[5, 5],
            1 => &[7, 7],
            _ => &[6, 5, 7],
        };
        out.push(random_spatial_system(&mut rng, dofs));
    }
    out
}

#[test]
fn closed_chain_satisfies_its_equations_and_matches_the_null_space_method() {
    let mut rng = Rng::new(0x6CC0);
    let (mut w_arm, mut w_obj, mut w_con, mut w_ns): (f64, f64, f64, f64) = (0.0, 0.0, 0.0, 0.0);
    for (c, (sys, x, q)) in systems(0x6CC1).into_iter().enumerate() {
        let nj = sys.n_joints();
        let (qd, nu) = admissible_velocity(&sys, &q, &x, &mut rng, 0.5);
        let tau: Vec<f64> = (0..nj).map(|_| rng.range(-3.0, 3.0)).collect();
        let tau_d: Vec<f64> = (0..nj).map(|_| rng.range(-0.5, 0.5)).collect();
        let s = solve(&sys, &q, &qd, &x, &nu, &tau, &tau_d);
        // 1. Arm equations by full RNEA: rnea(q, q̇, q̈) + τ_d = τ − Jᵀ F.
        let mut acc_con = vec![0.0; 6 * sys.n_arms()];
        for (i, arm) in sys.arms.iter().enumerate() {
            let o = sys.offset(i);
            let n = arm.dof();
            let mut d = arm.data();
            etcoop_model::spatial::algorithms::forward_kinematics::update_kinematics(
                arm,
                &mut d,
                &q[o..o + n],
                &qd[o..o + n],
            );
            tool_jacobian(arm, &mut d);
            etcoop_model::spatial::algorithms::jacobian_derivative::tool_jacobian_derivative(
                arm,
                &mut d,
                &qd[o..o + n],
            );
            let mut t = vec![0.0; n];
            rnea(
                arm,
                &mut d,
                &qd[o..o + n],
                &s.qdd[o..o + n],
                sys.gravity,
                &mut t,
            );
            let jtf = d.jac.transpose() * DVector::from_column_slice(&s.f[6 * i..6 * i + 6]);
            let sc = tau[o..o + n]
                .iter()
                .chain(t.iter())
                .fold(1.0_f64, |a, v| a.max(v.abs()));
            for j in 0..n {
                w_arm = w_arm.max((t[j] + tau_d[o + j] - tau[o + j] + jtf[j]).abs() / sc);
            }
            // Constraint at acceleration level: J q̈ + J̇ q̇ = Wᵀ ν̇ + Ẇᵀ ν (ε = ε̇ = 0 here).
            let jq = &d.jac * DVector::from_column_slice(&s.qdd[o..o + n]);
            let wt = grasp_transpose(&x, &sys.grasps[i]);
            let rhs = wt * v6(&s.xodd) + v6(&grasp_bias(&x, &nu, &sys.grasps[i]));
            for r in 0..6 {
                acc_con[6 * i + r] = jq[r] + d.jdot_qd[r] - rhs[r];
            }
        }
        let sc = s
            .qdd
            .iter()
            .chain(s.xodd.iter())
            .fold(1.0_f64, |a, v| a.max(v.abs()));
        w_con = w_con.max(acc_con.iter().fold(0.0_f64, |a, v| a.max(v.abs())) / sc);
        // 2. Object Newton–Euler: m v̇ = Σ f − m g ẑ, I_W ω̇ + ω × I_W ω = Σ (n_i + ρ_i × f_i).
        let m = sys.object.mass;
        let iw = x.rotation * sys.object.inertia * x.rotation.transpose();
        let w = Vec3::new(nu[3], nu[4], nu[5]);
        let (mut fsum, mut nsum) = (Vec3::zeros(), Vec3::zeros());
        for (i, g) in sys.grasps.iter().enumerate() {
            let f = Vec3::new(s.f[6 * i], s.f[6 * i + 1], s.f[6 * i + 2]);
            let n = Vec3::new(s.f[6 * i + 3], s.f[6 * i + 4], s.f[6 * i + 5]);
            fsum += f;
            nsum += n + grasp_lever(&x, g).cross(&f);
        }
        let lin = Vec3::new(s.xodd[0], s.xodd[1], s.xodd[2]) * m - fsum
            + Vec3::new(0.0, 0.0, m * sys.gravity);
        let ang = iw * Vec3::new(s.xodd[3], s.xodd[4], s.xodd[5]) + w.cross(&(iw * w)) - nsum;
        let scf = s.f.iter().fold(1.0_f64, |a, v| a.max(v.abs()));
        w_obj = w_obj.max(lin.abs().max().max(ang.abs().max()) / scf);
        // 3. Null-space method: ü = ü_p + Z z with Φ ü_p = −(J̇q̇ − Ẇᵀν) and
        //    Zᵀ H Z z = Zᵀ (Q − H ü_p), H = diag(M, M_o), Q = (τ − τ_d − h, −b_o).
        let phi = constraint_jacobian(&sys, &q, &x);
        let z = null_space(&phi);
        let nn = nj + 6;
        let mut hbig = DMatrix::zeros(nn, nn);
        let mut qv = DVector::zeros(nn);
        let mut bvec = DVector::zeros(6 * sys.n_arms());
        for (i, arm) in sys.arms.iter().enumerate() {
            let o = sys.offset(i);
            let n = arm.dof();
            let mut d = arm.data();
            etcoop_model::spatial::algorithms::forward_kinematics::update_kinematics(
                arm,
                &mut d,
                &q[o..o + n],
                &qd[o..o + n],
            );
            etcoop_model::spatial::algorithms::crba::mass_matrix(arm, &mut d);
            tool_jacobian(arm, &mut d);
            etcoop_model::spatial::algorithms::jacobian_derivative::tool_jacobian_derivative(
                arm,
                &mut d,
                &qd[o..o + n],
            );
            hbig.view_mut((o, o), (n, n)).copy_from(&d.mass);
            let mut hb = vec![0.0; n];
            rnea(
                arm,
                &mut d,
                &qd[o..o + n],
                &vec![0.0; n],
                sys.gravity,
                &mut hb,
            );
            for j in 0..n {
                qv[o + j] = tau[o + j] - tau_d[o + j] - hb[j];
            }
            let gb = grasp_bias(&x, &nu, &sys.grasps[i]);
            for r in 0..6 {
                bvec[6 * i + r] = -(d.jdot_qd[r] - gb[r]);
            }
        }
        for r in 0..3 {
            hbig[(nj + r, nj + r)] = m;
        }
        hbig.view_mut((nj + 3, nj + 3), (3, 3))
            .copy_from(&DMatrix::from_fn(3, 3, |a, b| iw[(a, b)]));
        let gyro = w.cross(&(iw * w));
        qv[nj + 2] = -m * sys.gravity;
        for r in 0..3 {
            qv[nj + 3 + r] = -gyro[r];
        }
        let up = phi.clone().pseudo_inverse(1e-13).unwrap() * bvec;
        let zhz = z.transpose() * &hbig * &z;
        let zz = zhz
            .cholesky()
            .unwrap()
            .solve(&(z.transpose() * (qv - &hbig * &up)));
        let u = up + &z * zz;
        let kkt: Vec<f64> = s.qdd.iter().chain(s.xodd.iter()).copied().collect();
        w_ns = w_ns.max(max_abs_diff_slice(u.as_slice(), &kkt) / sc);
        assert!(
            w_arm < 1e-11 && w_con < 1e-10 && w_obj < 1e-11 && w_ns < 1e-8,
            "case {c}: arm {w_arm:e} constraint {w_con:e} object {w_obj:e} null-space {w_ns:e}"
        );
    }
    println!("closed chain (61 systems): arm eq {w_arm:e}, constraint {w_con:e}, object NE {w_obj:e}, vs null-space method {w_ns:e} (relative)");
}

/// Flat state `y = [q, q̇, p_o, quat_o (w,x,y,z), ν_o]` derivative through the closed chain.
fn derivative(
    sys: &SpatialSystem,
    ws: &mut etcoop_model::spatial::SpatialSystemData,
    y: &[f64],
    dy: &mut [f64],
) {
    let nj = sys.n_joints();
    let (q, rest) = y.split_at(nj);
    let (qd, rest) = rest.split_at(nj);
    let p = Vec3::new(rest[0], rest[1], rest[2]);
    let quat = [rest[3], rest[4], rest[5], rest[6]];
    let nu: [f64; 6] = std::array::from_fn(|c| rest[7 + c]);
    let x = Pose::new(quat_to_rotation(quat), p);
    let zero = vec![0.0; nj];
    closed_chain_dynamics(sys, ws, q, qd, &x, &nu, &zero, &zero).unwrap();
    dy[..nj].copy_from_slice(qd);
    dy[nj..2 * nj].copy_from_slice(&ws.qdd);
    dy[2 * nj..2 * nj + 3].copy_from_slice(&nu[..3]);
    let qr = quat_rate(quat_normalise(quat), [nu[3], nu[4], nu[5]]);
    dy[2 * nj + 3..2 * nj + 7].copy_from_slice(&qr);
    dy[2 * nj + 7..].copy_from_slice(&ws.xodd);
}

#[test]
fn coasting_conserves_energy_and_the_constraint() {
    let mut sys = paper_3d_system();
    sys.gravity = 0.0;
    let x = Pose::from_translation([0.15, 0.0, 0.1]);
    let q = sys.grasp_configuration(&x, &paper_3d_ik_guess()).unwrap();
    let q = q.as_slice().to_vec();
    let mut rng = Rng::new(0xC0A5);
    let (qd, nu) = admissible_velocity(&sys, &q, &x, &mut rng, 3.0);
    let nj = sys.n_joints();
    let mut y: Vec<f64> = q.iter().chain(qd.iter()).copied().collect();
    y.extend_from_slice(&[x.translation.x, x.translation.y, x.translation.z]);
    y.extend_from_slice(&rotation_to_quat(&x.rotation));
    y.extend_from_slice(&nu);
    let mut ws = sys.data();
    let energy = |ws: &mut etcoop_model::spatial::SpatialSystemData, y: &[f64]| {
        let mut dy = vec![0.0; y.len()];
        derivative(&sys, ws, y, &mut dy);
        let mut e = 0.0;
        let mut o = 0;
        for d in &ws.arms {
            let n = d.mass.nrows();
            let v = DVector::from_column_slice(&y[nj + o..nj + o + n]);
            e += 0.5 * (v.transpose() * &d.mass * &v)[0];
            o += n;
        }
        let nu: Vec<f64> = y[2 * nj + 7..].to_vec();
        let r = quat_to_rotation([y[2 * nj + 3], y[2 * nj + 4], y[2 * nj + 5], y[2 * nj + 6]]);
        let iw = r * sys.object.inertia * r.transpose();
        let w = Vec3::new(nu[3], nu[4], nu[5]);
        let v = Vec3::new(nu[0], nu[1], nu[2]);
        let res = ws
            .eps
            .chunks(6)
            .map(|e| (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt())
            .fold(0.0, f64::max);
        (
            e + 0.5 * sys.object.mass * v.norm_squared() + 0.5 * w.dot(&(iw * w)),
            res,
        )
    };
    let (e0, _) = energy(&mut ws, &y);
    assert!(e0 > 0.1, "initial kinetic energy {e0}");
    let h = 1e-3;
    let len = y.len();
    let (mut k1, mut k2, mut k3, mut k4, mut tmp) = (
        vec![0.0; len],
        vec![0.0; len],
        vec![0.0; len],
        vec![0.0; len],
        vec![0.0; len],
    );
    let (mut worst_e, mut worst_r): (f64, f64) = (0.0, 0.0);
    let mut moved: f64 = 0.0;
    for step in 0..5000 {
        derivative(&sys, &mut ws, &y, &mut k1);
        for i in 0..len {
            tmp[i] = y[i] + 0.5 * h * k1[i];
        }
        derivative(&sys, &mut ws, &tmp, &mut k2);
        for i in 0..len {
            tmp[i] = y[i] + 0.5 * h * k2[i];
        }
        derivative(&sys, &mut ws, &tmp, &mut k3);
        for i in 0..len {
            tmp[i] = y[i] + h * k3[i];
        }
        derivative(&sys, &mut ws, &tmp, &mut k4);
        for i in 0..len {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        let qn = quat_normalise([y[2 * nj + 3], y[2 * nj + 4], y[2 * nj + 5], y[2 * nj + 6]]);
        y[2 * nj + 3..2 * nj + 7].copy_from_slice(&qn);
        if step % 10 == 9 {
            let (e, r) = energy(&mut ws, &y);
            worst_e = worst_e.max((e - e0).abs() / e0);
            worst_r = worst_r.max(r);
            moved = moved
                .max((Vec3::new(y[2 * nj], y[2 * nj + 1], y[2 * nj + 2]) - x.translation).norm());
        }
    }
    println!("g = 0 coasting, 5 s at 1 ms: kinetic energy drift {worst_e:e} (relative, E0 = {e0:.4} J), grasp residual {worst_r:e} m, object moved up to {moved:.3} m");
    assert!(moved > 0.05, "the chain should move (moved {moved})");
    assert!(worst_e < 1e-8, "energy drift {worst_e:e}");
    assert!(worst_r < 1e-8, "constraint residual {worst_r:e}");
}

/// The planar model as a spatial one with 5-DOF arms: a base yaw joint about world z, the planar
/// joints about −y (link frames and centres of mass in the x–z plane, the planar inertia about y,
/// I_xx = I_zz = I/2 which planar motion never excites), and a roll joint about the tool axis.
/// The yaw and roll bodies are massless to 1e-12 kg (they only need armature 0.01 kg·m² for a
/// regular M): in-plane motion exerts no moment about either axis, so they stay at rest and the
/// chain moves exactly as the planar one. The object gets I_yy = I_o.
fn spatial_from_planar(p: &etcoop_model::SystemModel) -> SpatialSystem {
    use etcoop_model::spatial::{SpatialArm, SpatialBody, SpatialObject, ToolFrame};
    let ry = |th: f64| rpy_to_rotation([0.0, -th, 0.0]);
    let tiny = |name: &str, parent: Option<usize>, origin: Pose, axis: Vec3| SpatialBody {
        name: name.into(),
        joint_name: name.into(),
        parent,
        origin,
        axis,
        mass: 1e-12,
        com: Vec3::zeros(),
        inertia: Mat3::identity() * 1e-15,
        gear_ratio: 1.0,
        rotor_inertia: 0.01,
        friction: 0.0,
        coulomb: 0.0,
        coulomb_velocity: 0.01,
        limits: None,
        effort_limit: None,
    };
    let arms = p
        .arms
        .iter()
        .map(|a| {
            let mut bodies = vec![tiny("yaw", None, Pose::identity(), Vec3::z())];
            let mut prev = 0.0;
            for (j, l) in a.links.iter().enumerate() {
                let rot = if j == 0 {
                    ry(a.base_angle + l.offset)
                } else {
                    ry(l.offset)
                };
                bodies.push(SpatialBody {
                    name: format!("link{}", j + 1),
                    joint_name: format!("joint{}", j + 1),
                    parent: Some(j),
                    origin: Pose::new(rot, Vec3::new(prev, 0.0, 0.0)),
                    axis: Vec3::new(0.0, -1.0, 0.0),
                    mass: l.mass,
                    com: Vec3::new(l.com[0], 0.0, l.com[1]),
                    inertia: Mat3::from_diagonal(&Vec3::new(
                        l.inertia / 2.0,
                        l.inertia,
                        l.inertia / 2.0,
                    )),
                    gear_ratio: l.gear_ratio,
                    rotor_inertia: l.rotor_inertia,
                    friction: l.friction,
                    coulomb: 0.0,
                    coulomb_velocity: 0.01,
                    limits: None,
                    effort_limit: None,
                });
                prev = l.length;
            }
            let n = a.dof();
            bodies.push(tiny(
                "roll",
                Some(n),
                Pose::new(
                    ry(a.tool_angle),
                    Vec3::new(a.tool_offset[0], 0.0, a.tool_offset[1]),
                ),
                Vec3::x(),
            ));
            SpatialArm {
                name: a.name.clone(),
                base: Pose::from_translation([a.base[0], 0.0, a.base[1]]),
                bodies,
                tool: ToolFrame {
                    name: "tool".into(),
                    body: n + 1,
                    placement: Pose::identity(),
                },
            }
        })
        .collect();
    let io = p.object.inertia;
    SpatialSystem {
        arms,
        object: SpatialObject {
            mass: p.object.mass,
            inertia: Mat3::from_diagonal(&Vec3::new(io / 2.0, io, io / 2.0)),
            size: [p.object.length, 0.1, p.object.height],
        },
        grasps: p
            .grasps
            .iter()
            .map(|g| SpatialGrasp {
                offset: Pose::new(ry(g.angle), Vec3::new(g.point[0], 0.0, g.point[1])),
            })
            .collect(),
        gravity: p.gravity,
        baumgarte_kp: p.baumgarte_kp,
        baumgarte_kd: p.baumgarte_kd,
    }
}

/// Independent algorithm, whole chain: the paper's planar system run passively for 1 s by the
/// planar code and by the spatial code (as a spatial system in the x–z plane) with the same RK4
/// at 1 ms: the object trajectories agree to 1e-9 (m, rad), and the spatial run stays in the
/// plane (|p_y|, out-of-plane rotation ≤ 1e-12).
#[test]
fn planar_paper_equals_its_spatial_embedding() {
    use etcoop_model::algorithms::closed_chain::closed_chain_dynamics as planar_dynamics;
    let p = etcoop_model::presets::paper_system();
    let s = spatial_from_planar(&p);
    s.validate().unwrap();
    let xo = [0.15, 0.10, 0.0];
    let q = p.grasp_configuration(xo).unwrap();
    let q = q.as_slice().to_vec();
    let nj = 6;
    // Planar state and derivative.
    let mut pw = p.data();
    let fp = |pw: &mut etcoop_model::SystemData, y: &[f64], dy: &mut [f64]| {
        let zero = vec![0.0; nj];
        let x = [y[12], y[13], y[14]];
        let v = [y[15], y[16], y[17]];
        planar_dynamics(&p, pw, &y[..6], &y[6..12], x, v, &zero, &zero).unwrap();
        dy[..6].copy_from_slice(&y[6..12]);
        dy[6..12].copy_from_slice(&pw.qdd);
        dy[12..15].copy_from_slice(&v);
        dy[15..].copy_from_slice(&pw.xodd);
    };
    let mut yp: Vec<f64> = q
        .iter()
        .copied()
        .chain([0.0; 6])
        .chain(xo)
        .chain([0.0; 3])
        .collect();
    let x0 = Pose::new(
        rpy_to_rotation([0.0, 0.0, 0.0]),
        Vec3::new(xo[0], 0.0, xo[1]),
    );
    let qs: Vec<f64> = vec![0.0, q[0], q[1], q[2], 0.0, 0.0, q[3], q[4], q[5], 0.0];
    let mut ys: Vec<f64> = qs.iter().copied().chain([0.0; 10]).collect();
    ys.extend_from_slice(&[x0.translation.x, x0.translation.y, x0.translation.z]);
    ys.extend_from_slice(&rotation_to_quat(&x0.rotation));
    ys.extend_from_slice(&[0.0; 6]);
    let mut sw = s.data();
    let rk4 = |y: &mut Vec<f64>, f: &mut dyn FnMut(&[f64], &mut [f64]), h: f64| {
        let n = y.len();
        let (mut k1, mut k2, mut k3, mut k4) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        f(y, &mut k1);
        let t: Vec<f64> = (0..n).map(|i| y[i] + 0.5 * h * k1[i]).collect();
        f(&t, &mut k2);
        let t: Vec<f64> = (0..n).map(|i| y[i] + 0.5 * h * k2[i]).collect();
        f(&t, &mut k3);
        let t: Vec<f64> = (0..n).map(|i| y[i] + h * k3[i]).collect();
        f(&t, &mut k4);
        for i in 0..n {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    };
    let (mut worst, mut off_plane): (f64, f64) = (0.0, 0.0);
    let mut drop: f64 = 0.0;
    for _ in 0..1000 {
        rk4(&mut yp, &mut |y, dy| fp(&mut pw, y, dy), 1e-3);
        rk4(&mut ys, &mut |y, dy| derivative(&s, &mut sw, y, dy), 1e-3);
        let qn = quat_normalise([ys[23], ys[24], ys[25], ys[26]]);
        ys[23..27].copy_from_slice(&qn);
        let r = quat_to_rotation(qn);
        // Planar φ (from +x towards +z) is a rotation about −y: R = R_y(−φ), φ = atan2(R_zx, R_xx).
        let phi = r[(2, 0)].atan2(r[(0, 0)]);
        let d = [ys[20] - yp[12], ys[22] - yp[13], phi - yp[14]];
        worst = worst.max(d.iter().fold(0.0_f64, |a, v| a.max(v.abs())));
        for (js, jp) in [(1, 0), (2, 1), (3, 2), (6, 3), (7, 4), (8, 5)] {
            worst = worst.max((ys[js] - yp[jp]).abs());
        }
        off_plane = off_plane
            .max(ys[21].abs())
            .max(r[(1, 0)].abs())
            .max(r[(1, 2)].abs());
        for j in [0, 4, 5, 9] {
            off_plane = off_plane.max(ys[j].abs());
        }
        drop = drop.max((yp[13] - xo[1]).abs());
    }
    println!("planar vs spatial embedding, passive 1 s: max |Δ(x, z, φ, q)| = {worst:e}; off-plane {off_plane:e}; bar moved {drop:.3} m");
    assert!(drop > 0.05, "the passive chain should fall");
    assert!(worst < 1e-9, "planar and spatial differ by {worst:e}");
    assert!(
        off_plane < 1e-12,
        "spatial run left the plane: {off_plane:e}"
    );
}
