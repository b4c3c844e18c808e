//! Closed-chain witnesses (theory §4–5):
//! - the solution of `closed_chain_dynamics` satisfies every equation it was derived from, each
//!   re-evaluated independently (full RNEA for the arms, the grasp kinematics for the constraint);
//! - the controllers' reduced model gives the same object acceleration (independent formulation);
//! - Properties 1 and 2 of the reduced model (`M̄` SPD, `d/dt M̄ − 2ηᵀC_t` skew);
//! - gravity compensation of the paper preset holds the object still with equal shares.
mod common;

use common::*;
use etcoop_model::algorithms::arm_terms::arm_terms;
use etcoop_model::algorithms::closed_chain::closed_chain_dynamics;
use etcoop_model::algorithms::coriolis::coriolis_matrix;
use etcoop_model::algorithms::forward_kinematics::{forward_kinematics, update_kinematics};
use etcoop_model::algorithms::grasp_map::{
    grasp_bias, grasp_map, grasp_pseudo_inverse, grasp_transpose,
};
use etcoop_model::algorithms::gravity::gravity_torque;
use etcoop_model::algorithms::jacobian::tool_jacobian;
use etcoop_model::algorithms::reduced_model::{
    reduced_model, reduced_object_acceleration, ReducedData,
};
use etcoop_model::algorithms::rnea::rnea;
use etcoop_model::presets::paper_system;
use etcoop_model::SystemModel;
use nalgebra::{DMatrix, DVector};

/// (system, q, q̇, x_o, ẋ_o, τ, τ_d): one consistent state with its inputs.
type State = (
    SystemModel,
    Vec<f64>,
    Vec<f64>,
    [f64; 3],
    [f64; 3],
    Vec<f64>,
    Vec<f64>,
);

/// Residuals of the equations the closed-chain solution must satisfy, each relative to the size
/// of its largest term: (constraint at acceleration level, arm equations, object equation).
fn residuals(
    sys: &SystemModel,
    q: &[f64],
    qd: &[f64],
    xo: [f64; 3],
    xod: [f64; 3],
    tau: &[f64],
    tau_d: &[f64],
) -> ([f64; 3], [f64; 3]) {
    let mut ws = sys.data();
    closed_chain_dynamics(sys, &mut ws, q, qd, xo, xod, tau, tau_d).expect("closed chain solves");
    let f = ws.wrench.clone();
    let xodd = ws.xodd;
    let qdd = ws.qdd.clone();
    let (mut r_con, mut r_arm) = (0.0_f64, 0.0_f64);
    let mut s_con = 1.0_f64;
    let mut s_arm = 1.0_f64;
    for (i, arm) in sys.arms.iter().enumerate() {
        let o = sys.offset(i);
        let n = arm.dof();
        let (qi, qdi, qddi) = (&q[o..o + n], &qd[o..o + n], &qdd[o..o + n]);
        let mut d = arm.data();
        update_kinematics(arm, &mut d, qi, qdi);
        tool_jacobian(arm, &mut d);
        // Acceleration-level constraint: J q̈ + J̇ q̇ = Wᵀ ẍ_o + Ẇᵀ ẋ_o. J̇ q̇ from a central
        // difference of J along q̇ would cost accuracy; use J̇ q̇ = d/dt(J) q̇ recomputed from the
        // tool-point velocities: ṗ_t − ṗ_i (independent of jacobian_derivative.rs).
        let vt = [d.tool_twist[0], d.tool_twist[1]];
        let mut jdqd = [0.0; 3];
        for j in 0..n {
            let vj = d.joint_vel[j];
            let dv = etcoop_model::perp([vt[0] - vj[0], vt[1] - vj[1]]);
            jdqd[0] += dv[0] * qdi[j];
            jdqd[1] += dv[1] * qdi[j];
        }
        let wt = grasp_transpose(xo, &sys.grasps[i]);
        let gb = grasp_bias(xo, xod, &sys.grasps[i]);
        for r in 0..3 {
            let lhs: f64 = (0..n).map(|j| d.jac[(r, j)] * qddi[j]).sum::<f64>() + jdqd[r];
            let rhs: f64 = (0..3).map(|c| wt[r][c] * xodd[c]).sum::<f64>() + gb[r];
            s_con = s_con.max(lhs.abs()).max(rhs.abs());
            r_con = r_con.max((lhs - rhs).abs());
        }
        // Arm equations with the full RNEA: rnea(q, q̇, q̈) + τ_d = τ − Jᵀ F.
        let mut tau_id = vec![0.0; n];
        rnea(arm, &mut d, qdi, qddi, sys.gravity, &mut tau_id);
        for j in 0..n {
            let jtf: f64 = (0..3).map(|r| d.jac[(r, j)] * f[3 * i + r]).sum();
            let lhs = tau_id[j] + tau_d[o + j];
            let rhs = tau[o + j] - jtf;
            s_arm = s_arm.max(lhs.abs()).max(jtf.abs());
            r_arm = r_arm.max((lhs - rhs).abs());
        }
    }
    // Object: M_o ẍ_o + G_o = W F.
    let mut w = DMatrix::zeros(3, 3 * sys.n_arms());
    grasp_map(xo, &sys.grasps, &mut w);
    let wf = &w * DVector::from_vec(f.clone());
    let mo = sys.object.mass_diag();
    let go = sys.object.gravity_wrench(sys.gravity);
    let mut r_obj = 0.0_f64;
    let mut s_obj = 1.0_f64;
    for l in 0..3 {
        let lhs = mo[l] * xodd[l] + go[l];
        s_obj = s_obj.max(lhs.abs()).max(wf[l].abs());
        r_obj = r_obj.max((lhs - wf[l]).abs());
    }
    ([r_con / s_con, r_arm / s_arm, r_obj / s_obj], xodd)
}

/// Reduced-model object acceleration at the same state.
fn reduced_xodd(
    sys: &SystemModel,
    q: &[f64],
    qd: &[f64],
    xo: [f64; 3],
    xod: [f64; 3],
    tau: &[f64],
    tau_d: &[f64],
) -> [f64; 3] {
    let mut ws = sys.data();
    arm_terms(sys, &mut ws, q, qd, xo, xod);
    let mut rd = ReducedData::new(sys);
    reduced_model(sys, &ws, &mut rd, xod, None).expect("non-singular");
    reduced_object_acceleration(&rd, tau, tau_d).expect("M̄ SPD")
}

/// States of the paper preset: x_o = (0.1 ± 0.05, 0.1 ± 0.05, ±0.1), q from
/// `grasp_configuration`, q̇ from `grasp_velocity` with random ẋ_o, random τ (±5 N m) and τ_d (±1 N m).
fn paper_states(n: usize) -> Vec<State> {
    let mut rng = Rng::new(0x9A9E);
    let sys = paper_system();
    (0..n)
        .map(|_| {
            let xo = [
                0.1 + rng.range(-0.05, 0.05),
                0.1 + rng.range(-0.05, 0.05),
                rng.range(-0.1, 0.1),
            ];
            let xod = [
                rng.range(-0.5, 0.5),
                rng.range(-0.5, 0.5),
                rng.range(-1.0, 1.0),
            ];
            let q = sys.grasp_configuration(xo).expect("reachable");
            let qd = sys.grasp_velocity(&q, xo, xod);
            let nj = sys.n_joints();
            let tau = rng.vec(nj, -5.0, 5.0);
            let tau_d = rng.vec(nj, -1.0, 1.0);
            (
                sys.clone(),
                q.as_slice().to_vec(),
                qd.as_slice().to_vec(),
                xo,
                xod,
                tau,
                tau_d,
            )
        })
        .collect()
}

/// Random systems: k = 2–3 arms with 3 or 4 joints each (4 = redundant), random object and
/// grasps, exact grasp configuration, q̇ = J⁺Wᵀẋ_o, random τ and τ_d.
fn random_states(n: usize, allow_redundant: bool) -> Vec<State> {
    let mut rng = Rng::new(if allow_redundant { 0x4ED } else { 0x3D });
    (0..n)
        .map(|_| {
            let k = rng.int(2, 3);
            let dofs: Vec<usize> = (0..k)
                .map(|_| if allow_redundant { rng.int(3, 4) } else { 3 })
                .collect();
            let (sys, xo, q) = random_system(&mut rng, &dofs);
            let xod = [
                rng.range(-0.5, 0.5),
                rng.range(-0.5, 0.5),
                rng.range(-1.0, 1.0),
            ];
            let qd = sys.grasp_velocity(&DVector::from_vec(q.clone()), xo, xod);
            let nj = sys.n_joints();
            let tau = rng.vec(nj, -5.0, 5.0);
            let tau_d = rng.vec(nj, -1.0, 1.0);
            (sys, q, qd.as_slice().to_vec(), xo, xod, tau, tau_d)
        })
        .collect()
}

/// At consistent states (ε = ε̇ = 0) the solution satisfies the acceleration-level constraint,
/// the arm equations (full RNEA) and the object equation, each to 1e-10 relative to its
/// largest term (a 3k×3k Cholesky solve plus per-arm n×n solves on well-conditioned systems:
/// cond(A) < 1e6 here, so ~1e-12 is expected). Paper preset and random systems incl. n = 4 arms.
#[test]
fn closed_chain_solution_satisfies_its_equations() {
    let mut worst = [0.0_f64; 3];
    let mut worst_eps: f64 = 0.0;
    let states: Vec<_> = paper_states(CASES)
        .into_iter()
        .chain(random_states(CASES, true))
        .collect();
    for (case, (sys, q, qd, xo, xod, tau, tau_d)) in states.iter().enumerate() {
        // The state is consistent: ε, ε̇ vanish (to round-off).
        let mut ws = sys.data();
        arm_terms(sys, &mut ws, q, qd, *xo, *xod);
        let e = ws
            .eps
            .iter()
            .chain(&ws.eps_dot)
            .fold(0.0_f64, |a, v| a.max(v.abs()));
        worst_eps = worst_eps.max(e);
        assert!(
            e < 1e-11,
            "case {case}: inconsistent state, |ε|,|ε̇| = {e:e}"
        );
        // w_from agrees with grasp_map.
        let mut w = DMatrix::zeros(3, 3 * sys.n_arms());
        grasp_map(*xo, &sys.grasps, &mut w);
        assert_eq!(ws.w_from(), w);
        let (r, _) = residuals(sys, q, qd, *xo, *xod, tau, tau_d);
        for l in 0..3 {
            worst[l] = worst[l].max(r[l]);
        }
        assert!(
            r.iter().all(|v| *v < 1e-10),
            "case {case}: residuals (constraint, arms, object) = {r:?}"
        );
    }
    println!("closed chain residuals (rel): constraint {:e}, arms {:e}, object {:e}; state |ε|,|ε̇| ≤ {worst_eps:e}", worst[0], worst[1], worst[2]);
}

/// Required acceptance figure: the reduced model's `ẍ_o` equals the closed chain's to ≤ 1e-9
/// (absolute, m/s² and rad/s²; |ẍ_o| is O(1–100) here). Paper preset and random 3R systems.
#[test]
fn reduced_model_matches_closed_chain() {
    let mut worst: f64 = 0.0;
    let mut worst_paper: f64 = 0.0;
    let paper = paper_states(CASES);
    let n_paper = paper.len();
    let states: Vec<_> = paper
        .into_iter()
        .chain(random_states(CASES, false))
        .collect();
    for (case, (sys, q, qd, xo, xod, tau, tau_d)) in states.iter().enumerate() {
        let (_, xodd) = residuals(sys, q, qd, *xo, *xod, tau, tau_d);
        let red = reduced_xodd(sys, q, qd, *xo, *xod, tau, tau_d);
        let e = max_abs_diff_slice(&xodd, &red);
        worst = worst.max(e);
        if case < n_paper {
            worst_paper = worst_paper.max(e);
        }
        assert!(
            e <= 1e-9,
            "case {case}: |ẍ_o(closed) − ẍ_o(reduced)| = {e:e} (closed {xodd:?}, reduced {red:?})"
        );
    }
    println!("reduced vs closed chain: max |Δẍ_o| = {worst:e} (paper preset: {worst_paper:e})");
}

/// Property 1: `M̄ = ηᵀM_rη + M_o` is symmetric positive definite, and `ηᵀJᵀ = W` (so `ηᵀJᵀF_I = 0`)
/// to 1e-12 relative. Property 2: `d/dt M̄ − 2ηᵀC_t` is skew-symmetric with `C_t = M_r η̇ + C_r η`
/// (C_o = 0), `η̇` and `d/dt M̄` by central differences (h = 1e-6) along `x_o(t) = x_o + t ẋ_o`,
/// `q(t) = grasp_configuration(x_o(t))`; tolerance 1e-6 relative to max|M̄| (FD round-off
/// ~ε|M̄|/h ≈ 1e-10 relative, IK round-off amplified by 1/h ≈ 1e-9).
#[test]
fn reduced_model_properties() {
    let h = 1e-6;
    let (mut worst_p1, mut worst_p2): (f64, f64) = (0.0, 0.0);
    for (case, (sys, _, _, xo, xod, _, _)) in paper_states(CASES).into_iter().enumerate() {
        let eval = |x: [f64; 3]| -> (ReducedData, Vec<DMatrix<f64>>, DMatrix<f64>) {
            let q = sys.grasp_configuration(x).unwrap();
            let qd = sys.grasp_velocity(&q, x, xod);
            let mut ws = sys.data();
            arm_terms(&sys, &mut ws, q.as_slice(), qd.as_slice(), x, xod);
            let mut rd = ReducedData::new(&sys);
            reduced_model(&sys, &ws, &mut rd, xod, None).unwrap();
            let mut cs = Vec::new();
            for (i, arm) in sys.arms.iter().enumerate() {
                let mut d = arm.data();
                let o = sys.offset(i);
                update_kinematics(
                    arm,
                    &mut d,
                    &q.as_slice()[o..o + 3],
                    &qd.as_slice()[o..o + 3],
                );
                coriolis_matrix(arm, &mut d);
                cs.push(d.coriolis.clone());
            }
            let mut jt = DMatrix::zeros(sys.n_joints(), 3 * sys.n_arms());
            for i in 0..sys.n_arms() {
                jt.view_mut((3 * i, 3 * i), (3, 3))
                    .copy_from(&ws.arms[i].jac.transpose());
            }
            (rd, cs, jt)
        };
        let (rd, cs, jt) = eval(xo);
        let mb = DMatrix::from_fn(3, 3, |r, c| rd.mbar[(r, c)]);
        let s = mb.abs().max();
        // Property 1.
        let e_sym = max_abs_diff(&mb, &mb.transpose()) / s;
        assert!(e_sym < 1e-12, "case {case}: M̄ not symmetric ({e_sym:e})");
        assert!(mb.clone().cholesky().is_some(), "case {case}: M̄ not PD");
        let mut w = DMatrix::zeros(3, 6);
        grasp_map(xo, &sys.grasps, &mut w);
        let e_w = max_abs_diff(&(rd.eta.transpose() * &jt), &w) / w.abs().max();
        worst_p1 = worst_p1.max(e_sym).max(e_w);
        assert!(e_w < 1e-12, "case {case}: |ηᵀJᵀ − W| = {e_w:e}");
        // Property 2.
        let xp = [xo[0] + h * xod[0], xo[1] + h * xod[1], xo[2] + h * xod[2]];
        let xm = [xo[0] - h * xod[0], xo[1] - h * xod[1], xo[2] - h * xod[2]];
        let (rp, _, _) = eval(xp);
        let (rm, _, _) = eval(xm);
        let mbar_dot =
            DMatrix::from_fn(3, 3, |r, c| (rp.mbar[(r, c)] - rm.mbar[(r, c)]) / (2.0 * h));
        let eta_dot = (&rp.eta - &rm.eta) / (2.0 * h);
        let mut ct = DMatrix::zeros(6, 3);
        let mut ws = sys.data();
        let q = sys.grasp_configuration(xo).unwrap();
        arm_terms(
            &sys,
            &mut ws,
            q.as_slice(),
            sys.grasp_velocity(&q, xo, xod).as_slice(),
            xo,
            xod,
        );
        for i in 0..2 {
            let m = &ws.arms[i].mass;
            let blk = m * eta_dot.rows(3 * i, 3) + &cs[i] * rd.eta.rows(3 * i, 3);
            ct.rows_mut(3 * i, 3).copy_from(&blk);
        }
        let n_mat = mbar_dot - 2.0 * rd.eta.transpose() * ct;
        let e = (&n_mat + n_mat.transpose()).abs().max() / s;
        worst_p2 = worst_p2.max(e);
        assert!(e < 1e-6, "case {case}: d/dt M̄ − 2ηᵀC_t not skew ({e:e})");
    }
    println!("reduced model: Property 1 max rel = {worst_p1:e}, Property 2 max rel = {worst_p2:e}");
}

/// Gravity compensation on the paper preset at x_o = (0.15, 0.10, 0): τ = G_r + JᵀW†G_o holds the
/// object still (|ẍ_o| < 1e-9, |q̈| < 1e-9) and each arm carries F_i = (0, m_o g / 2, 0) =
/// (0, 24.5 N, 0) to 1e-9 N (F ~ 25 N, solve round-off ~1e-13; the IK state has ε ~ 1e-16 m,
/// amplified by K_p = 2500 to ~1e-12).
#[test]
fn gravity_compensation_holds_the_paper_object() {
    let sys = paper_system();
    let xo = [0.15, 0.10, 0.0];
    let q = sys.grasp_configuration(xo).unwrap();
    let mut ws = sys.data();
    let mut w = DMatrix::zeros(3, 6);
    grasp_map(xo, &sys.grasps, &mut w);
    let (wp, _) = grasp_pseudo_inverse(&w);
    let go = DVector::from_row_slice(&sys.object.gravity_wrench(sys.gravity));
    let fo = &wp * &go;
    let mut tau = vec![0.0; 6];
    for i in 0..2 {
        let arm = &sys.arms[i];
        let d = &mut ws.arms[i];
        forward_kinematics(arm, d, &q.as_slice()[3 * i..3 * i + 3]);
        tool_jacobian(arm, d);
        gravity_torque(arm, d, sys.gravity);
        let t = &d.gravity + d.jac.transpose() * fo.rows(3 * i, 3);
        tau[3 * i..3 * i + 3].copy_from_slice(t.as_slice());
    }
    let zero = vec![0.0; 6];
    closed_chain_dynamics(
        &sys,
        &mut ws,
        q.as_slice(),
        &zero,
        xo,
        [0.0; 3],
        &tau,
        &zero,
    )
    .unwrap();
    let a = ws.xodd.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let qa = ws.qdd.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let mut fe: f64 = 0.0;
    for i in 0..2 {
        fe = fe.max(max_abs_diff_slice(
            &ws.wrench[3 * i..3 * i + 3],
            &[0.0, 24.5, 0.0],
        ));
    }
    println!(
        "gravity compensation: |ẍ_o| = {a:e}, |q̈| = {qa:e}, max |F_i − (0, 24.5, 0)| = {fe:e} N"
    );
    assert!(
        a < 1e-9 && qa < 1e-9,
        "object/arms accelerate: {:?} {:?}",
        ws.xodd,
        ws.qdd
    );
    assert!(fe < 1e-9, "F = {:?}", ws.wrench);
}
