//! Witnesses of the spatial regressor and of the reduced model on the chain's motion manifold
//! (theory §12, style.md §8):
//! - regressor: `Y θ = M q̈_r + C q̇_r + G` with CRBA, the Christoffel `C` and the gravity
//!   routine (independent algorithms), on seeded random trees and the SCORBOT; `Y θ = RNEA` at
//!   `q̇_r = q̇`, `q̈_r = q̈` (independent algorithm);
//! - reduced model of the paper's 3-D chain along a passive closed-chain trajectory: `η`, `S`
//!   satisfy the grasp constraints and `T S = 1`, `η_i = J_i⁺W_iᵀS`, `S` spans `ker A`
//!   (`A = [n_iᵀW_iᵀ]`, `n_i` the left null vector of `J_i`) and the mobility is 4 with `p_y`
//!   and yaw fixed; the drift `(η̇v, Ṡv)` against a central finite difference of `η`, `S` along
//!   the motion; `M̄` symmetric positive definite and `d/dt M̄ − 2C̄` skew (invariants); and the
//!   reduced dynamics `M̄ξ̈ + C̄ξ̇ + Ḡ = ηᵀτ` against the closed-chain forward dynamics
//!   (independent algorithm).
mod common;

use common::spatial::*;
use common::*;
use etcoop_model::spatial::algorithms::arm_terms::arm_terms;
use etcoop_model::spatial::algorithms::closed_chain::closed_chain_dynamics;
use etcoop_model::spatial::algorithms::coriolis::coriolis_matrix;
use etcoop_model::spatial::algorithms::crba::mass_matrix;
use etcoop_model::spatial::algorithms::forward_kinematics::update_kinematics;
use etcoop_model::spatial::algorithms::gravity::gravity_torque;
use etcoop_model::spatial::algorithms::reduced_model::{
    spatial_reduced_model, SpatialReducedData, TaskChart,
};
use etcoop_model::spatial::algorithms::regressor::{arm_regressor, body_parameters, BODY_PARAMS};
use etcoop_model::spatial::algorithms::rnea::rnea;
use etcoop_model::spatial::presets::{paper_3d_ik_guess, paper_3d_system};
use etcoop_model::spatial::se3::{skew, so3_exp, Pose, Vec3};
use etcoop_model::spatial::{SpatialArm, SpatialSystem, SpatialSystemData};
use nalgebra::{DMatrix, DVector, Matrix6, Vector6};

const G: f64 = 9.8;

fn theta(arm: &SpatialArm) -> DVector<f64> {
    DVector::from_iterator(
        BODY_PARAMS * arm.dof(),
        arm.bodies
            .iter()
            .flat_map(|b| body_parameters(b).into_iter()),
    )
}

/// Friction-free copy (the regressor has no friction columns).
fn frictionless(arm: &SpatialArm) -> SpatialArm {
    let mut a = arm.clone();
    for b in &mut a.bodies {
        b.friction = 0.0;
        b.coulomb = 0.0;
    }
    a
}

#[test]
fn regressor_matches_crba_christoffel_gravity_and_rnea() {
    let mut rng = Rng::new(0x5E6E);
    let (mut w1, mut w2): (f64, f64) = (0.0, 0.0);
    let mut arms: Vec<SpatialArm> = (0..60)
        .map(|c| frictionless(&random_spatial_arm(&mut rng, c)))
        .collect();
    arms.push(paper_3d_system().arms[0].clone());
    for arm in &arms {
        let n = arm.dof();
        let (q, qd, qdd) = random_state(&mut rng, n);
        let qd_r = rng.vec(n, -1.5, 1.5);
        let qdd_r = rng.vec(n, -3.0, 3.0);
        let mut d = arm.data();
        update_kinematics(arm, &mut d, &q, &qd);
        let mut y = DMatrix::zeros(n, BODY_PARAMS * n);
        arm_regressor(arm, &mut d, &qd_r, &qdd_r, G, &mut y, 0, 0);
        let tau = &y * theta(arm);
        // Independent: M q̈_r + C(q, q̇) q̇_r + G.
        let mut d2 = arm.data();
        update_kinematics(arm, &mut d2, &q, &qd);
        mass_matrix(arm, &mut d2);
        coriolis_matrix(arm, &mut d2);
        gravity_torque(arm, &mut d2, G);
        let expect = &d2.mass * DVector::from_column_slice(&qdd_r)
            + &d2.coriolis * DVector::from_column_slice(&qd_r)
            + &d2.gravity;
        let s = expect.abs().max().max(1.0);
        w1 = w1.max((&tau - &expect).abs().max() / s);
        // Independent: at q̇_r = q̇, q̈_r = q̈ it is inverse dynamics.
        let mut y2 = DMatrix::zeros(n, BODY_PARAMS * n);
        update_kinematics(arm, &mut d, &q, &qd);
        arm_regressor(arm, &mut d, &qd, &qdd, G, &mut y2, 0, 0);
        let mut id = vec![0.0; n];
        let mut d3 = arm.data();
        update_kinematics(arm, &mut d3, &q, &qd);
        rnea(arm, &mut d3, &qd, &qdd, G, &mut id);
        let id = DVector::from_vec(id);
        w2 = w2.max((&y2 * theta(arm) - &id).abs().max() / id.abs().max().max(1.0));
    }
    println!("regressor: |Yθ − (Mq̈_r + Cq̇_r + G)| ≤ {w1:.2e} rel, |Yθ − RNEA| ≤ {w2:.2e} rel");
    assert!(w1 < 1e-11 && w2 < 1e-11, "{w1:e} {w2:e}");
}

/// Object pose after twist `ν` for time `h`.
fn advance(x: &Pose, nu: &[f64; 6], h: f64) -> Pose {
    let v = Vec3::new(nu[0], nu[1], nu[2]);
    let w = Vec3::new(nu[3], nu[4], nu[5]);
    Pose::new(so3_exp(&(w * h)) * x.rotation, x.translation + v * h)
}

struct Eval {
    ws: SpatialSystemData,
    rd: SpatialReducedData,
}

fn eval(sys: &SpatialSystem, q: &[f64], qd: &[f64], x: &Pose, nu: &[f64; 6]) -> Eval {
    let mut ws = sys.data();
    arm_terms(sys, &mut ws, q, qd, x, nu);
    let mut rd = SpatialReducedData::new(sys, TaskChart::XzPitchRoll, vec![true; sys.n_joints()]);
    spatial_reduced_model(sys, &ws, &mut rd, x, nu).expect("reduced model");
    Eval { ws, rd }
}

/// Left null vector of a 6 × 5 Jacobian.
fn left_null(j: &DMatrix<f64>) -> DVector<f64> {
    let e = (j * j.transpose()).symmetric_eigen();
    let i = e.eigenvalues.imin();
    e.eigenvectors.column(i).into_owned()
}

/// `C̄ = ηᵀ(M_rη̇ + C_rη) + Sᵀ(M_oṠ + C_oS)` column by column from the drift.
fn cbar(
    sys: &SpatialSystem,
    e: &mut Eval,
    q: &[f64],
    qd: &[f64],
    x: &Pose,
    nu: &[f64; 6],
) -> DMatrix<f64> {
    let nj = sys.n_joints();
    let m = 4;
    let mut mr = DMatrix::zeros(nj, nj);
    let mut cr = DMatrix::zeros(nj, nj);
    for i in 0..sys.n_arms() {
        let o = sys.offset(i);
        let n = sys.arms[i].dof();
        let mut d = sys.arms[i].data();
        update_kinematics(&sys.arms[i], &mut d, &q[o..o + n], &qd[o..o + n]);
        mass_matrix(&sys.arms[i], &mut d);
        coriolis_matrix(&sys.arms[i], &mut d);
        mr.view_mut((o, o), (n, n)).copy_from(&d.mass);
        cr.view_mut((o, o), (n, n)).copy_from(&d.coriolis);
    }
    let r = x.rotation;
    let iw = r * sys.object.inertia * r.transpose();
    let mut mo = Matrix6::zeros();
    for c in 0..3 {
        mo[(c, c)] = sys.object.mass;
    }
    mo.fixed_view_mut::<3, 3>(3, 3).copy_from(&iw);
    let w = Vec3::new(nu[3], nu[4], nu[5]);
    let mut co = Matrix6::zeros();
    co.fixed_view_mut::<3, 3>(3, 3).copy_from(&(skew(&w) * iw));
    let eta = e.rd.eta.clone();
    let s = DMatrix::from_fn(6, m, |a, b| e.rd.s[(a, b)]);
    let mut etad = DMatrix::zeros(nj, m);
    let mut sd = DMatrix::zeros(6, m);
    for c in 0..m {
        let mut v = [0.0; 4];
        v[c] = 1.0;
        let mut col = vec![0.0; nj];
        let snu = e.rd.drift(&e.ws, &v, &mut col);
        etad.column_mut(c).copy_from_slice(&col);
        sd.column_mut(c).copy_from_slice(&snu);
    }
    let mo = DMatrix::from_fn(6, 6, |a, b| mo[(a, b)]);
    let co = DMatrix::from_fn(6, 6, |a, b| co[(a, b)]);
    eta.transpose() * (&mr * etad + &cr * &eta) + s.transpose() * (mo * sd + co * &s)
}

#[test]
fn reduced_model_on_the_paper_chain() {
    let mut sys = paper_3d_system();
    for a in &mut sys.arms {
        for b in &mut a.bodies {
            b.effort_limit = None;
        }
    }
    let x0 = Pose::from_translation([0.15, 0.0, 0.1]);
    let q0 = sys
        .grasp_configuration(&x0, &paper_3d_ik_guess())
        .expect("start pose");
    let nj = sys.n_joints();
    // Admissible motion with ξ̇ = v0 at the start.
    let v0 = [0.05, -0.03, 0.2, 0.3];
    let e0 = eval(&sys, q0.as_slice(), &vec![0.0; nj], &x0, &[0.0; 6]);
    let mut qd0 = vec![0.0; nj];
    e0.rd.eta_mul(&v0, &mut qd0);
    let nu0 = e0.rd.s_mul(&v0);
    // A short passive closed-chain trajectory with a torque that keeps it moving: states along it
    // are on the manifold (Baumgarte keeps the residual at 1e-10 m).
    let mut y_q = q0.as_slice().to_vec();
    let mut y_qd = qd0.clone();
    let mut x = x0;
    let mut nu = nu0;
    let h_int = 1e-4;
    let mut ws = sys.data();
    let tau: Vec<f64> = {
        // gravity-compensating-ish constant torque: G_r at the start plus the object's share.
        let mut t = vec![0.0; nj];
        arm_terms(&sys, &mut ws, &y_q, &vec![0.0; nj], &x, &[0.0; 6]);
        for i in 0..2 {
            let o = sys.offset(i);
            for j in 0..5 {
                t[o + j] = ws.arms[i].bias[j];
            }
        }
        t
    };
    let (
        mut w_con,
        mut w_ts,
        mut w_pinv,
        mut w_kera,
        mut w_fd,
        mut w_fds,
        mut w_sym,
        mut w_skew,
        mut w_dyn,
    ): (f64, f64, f64, f64, f64, f64, f64, f64, f64) =
        (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let mut min_eig = f64::INFINITY;
    for step in 0..400 {
        if step % 40 == 0 {
            let mut e = eval(&sys, &y_q, &y_qd, &x, &nu);
            let s = DMatrix::from_fn(6, 4, |a, b| e.rd.s[(a, b)]);
            // Constraints and T S = 1.
            for i in 0..2 {
                let o = sys.offset(i);
                let ji = &e.ws.arms[i].jac;
                let wt = DMatrix::from_fn(6, 6, |a, b| e.ws.wt[i][(a, b)]);
                let eta_i = e.rd.eta.rows(o, 5).into_owned();
                w_con = w_con.max((ji * &eta_i - &wt * &s).abs().max());
                let pinv = ji.clone().pseudo_inverse(1e-14).unwrap();
                w_pinv = w_pinv.max((&pinv * &wt * &s - &eta_i).abs().max());
                let n = left_null(ji);
                w_kera = w_kera.max((n.transpose() * &wt * &s).abs().max());
            }
            let phi = x.rotation[(2, 0)].atan2(x.rotation[(0, 0)]);
            let t = DMatrix::from_row_slice(
                4,
                6,
                &[
                    1.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    1.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    -1.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    phi.cos(),
                    0.0,
                    phi.sin(),
                ],
            );
            w_ts = w_ts.max((&t * &s - DMatrix::identity(4, 4)).abs().max());
            // p_y and yaw are fixed: S has no v_y, ω_z rows in the world frame at yaw = 0.
            w_kera = w_kera.max(s.row(1).abs().max());
            // Drift against a central finite difference along the motion.
            let v = [0.4, -0.2, 0.7, -0.5];
            let mut dq = vec![0.0; nj];
            let dnu = e.rd.drift(&e.ws, &v, &mut dq);
            let h = 1e-6;
            let qdd = {
                let mut ws2 = sys.data();
                closed_chain_dynamics(&sys, &mut ws2, &y_q, &y_qd, &x, &nu, &tau, &vec![0.0; nj])
                    .unwrap();
                ws2.qdd.clone()
            };
            let _ = qdd;
            let qp: Vec<f64> = y_q.iter().zip(&y_qd).map(|(a, b)| a + h * b).collect();
            let qm: Vec<f64> = y_q.iter().zip(&y_qd).map(|(a, b)| a - h * b).collect();
            let ep = eval(&sys, &qp, &y_qd, &advance(&x, &nu, h), &nu);
            let em = eval(&sys, &qm, &y_qd, &advance(&x, &nu, -h), &nu);
            let vv = DVector::from_column_slice(&v);
            let fd_q = (&ep.rd.eta * &vv - &em.rd.eta * &vv) / (2.0 * h);
            let fd_s = (&ep.rd.s * &vv - &em.rd.s * &vv) / (2.0 * h);
            w_fd = w_fd.max((fd_q - DVector::from_vec(dq)).abs().max());
            w_fds = w_fds.max((fd_s - DVector::from_column_slice(&dnu)).abs().max());
            // M̄ SPD, symmetric; d/dt M̄ − 2C̄ skew.
            let mbar = e.rd.mbar.clone();
            w_sym = w_sym.max((&mbar - mbar.transpose()).abs().max());
            min_eig = min_eig.min(mbar.clone().symmetric_eigen().eigenvalues.min());
            let mdot = (&ep.rd.mbar - &em.rd.mbar) / (2.0 * h);
            let cb = cbar(&sys, &mut e, &y_q, &y_qd, &x, &nu);
            let n = &mdot - 2.0 * &cb;
            w_skew = w_skew.max((&n + n.transpose()).abs().max() / mdot.abs().max().max(1.0));
            // Reduced dynamics vs the closed chain: ξ̈ from ν̇_o (ξ̈ = Tν̇ + Ṫν).
            let mut ws2 = sys.data();
            closed_chain_dynamics(&sys, &mut ws2, &y_q, &y_qd, &x, &nu, &tau, &vec![0.0; nj])
                .unwrap();
            let a = ws2.xodd;
            let xi_dd = DVector::from_column_slice(&[
                a[0],
                a[2],
                -a[4],
                phi.cos() * a[3]
                    + phi.sin() * a[5]
                    + (-nu[4]) * (-phi.sin() * nu[3] + phi.cos() * nu[5]),
            ]);
            let xi_d = DVector::from_column_slice(&[
                nu[0],
                nu[2],
                -nu[4],
                phi.cos() * nu[3] + phi.sin() * nu[5],
            ]);
            // Ḡ = ηᵀG_r + SᵀG_o.
            let mut gr = DVector::zeros(nj);
            for i in 0..2 {
                let o = sys.offset(i);
                let mut d = sys.arms[i].data();
                update_kinematics(&sys.arms[i], &mut d, &y_q[o..o + 5], &y_qd[o..o + 5]);
                gravity_torque(&sys.arms[i], &mut d, sys.gravity);
                gr.rows_mut(o, 5).copy_from(&d.gravity);
            }
            let go = DVector::from_column_slice(&[
                0.0,
                0.0,
                sys.object.mass * sys.gravity,
                0.0,
                0.0,
                0.0,
            ]);
            let gbar = e.rd.eta.transpose() * gr + s.transpose() * go;
            let lhs = &e.rd.mbar * xi_dd + &cb * xi_d + gbar;
            let rhs = e.rd.eta.transpose() * DVector::from_column_slice(&tau);
            w_dyn = w_dyn.max((lhs - &rhs).abs().max() / rhs.abs().max());
        }
        // RK2 (midpoint) step of the closed chain.
        let mut ws2 = sys.data();
        closed_chain_dynamics(&sys, &mut ws2, &y_q, &y_qd, &x, &nu, &tau, &vec![0.0; nj]).unwrap();
        let qm: Vec<f64> = y_q
            .iter()
            .zip(&y_qd)
            .map(|(a, b)| a + 0.5 * h_int * b)
            .collect();
        let qdm: Vec<f64> = y_qd
            .iter()
            .zip(&ws2.qdd)
            .map(|(a, b)| a + 0.5 * h_int * b)
            .collect();
        let xm = advance(&x, &nu, 0.5 * h_int);
        let num: [f64; 6] = std::array::from_fn(|c| nu[c] + 0.5 * h_int * ws2.xodd[c]);
        closed_chain_dynamics(&sys, &mut ws2, &qm, &qdm, &xm, &num, &tau, &vec![0.0; nj]).unwrap();
        y_q = y_q.iter().zip(&qdm).map(|(a, b)| a + h_int * b).collect();
        y_qd = y_qd
            .iter()
            .zip(&ws2.qdd)
            .map(|(a, b)| a + h_int * b)
            .collect();
        x = advance(&x, &num, h_int);
        nu = std::array::from_fn(|c| nu[c] + h_int * ws2.xodd[c]);
        let _ = Vector6::<f64>::zeros();
    }
    println!(
        "reduced model: |Jη − WᵀS| {w_con:.1e}, |TS − 1| {w_ts:.1e}, |J⁺WᵀS − η| {w_pinv:.1e}, |AS|, |S_vy| {w_kera:.1e}, drift vs FD (η̇v {w_fd:.1e}, Ṡv {w_fds:.1e}), |M̄ − M̄ᵀ| {w_sym:.1e}, λ_min(M̄) {min_eig:.3}, skew(Ṁ̄ − 2C̄) {w_skew:.1e}, reduced vs closed-chain dynamics {w_dyn:.1e} rel"
    );
    assert!(w_con < 1e-10 && w_ts < 1e-12 && w_pinv < 1e-9 && w_kera < 1e-8);
    assert!(
        w_fd < 1e-5 && w_fds < 1e-5,
        "drift vs FD: {w_fd:e} {w_fds:e}"
    );
    assert!(w_sym < 1e-12 && min_eig > 0.0);
    assert!(w_skew < 1e-5, "skew {w_skew:e}");
    assert!(w_dyn < 1e-6, "reduced dynamics {w_dyn:e}");
}
