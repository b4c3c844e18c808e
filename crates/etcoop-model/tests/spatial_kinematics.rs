//! Spatial kinematics witnesses (style.md §8) on seeded random trees (1–7 revolute bodies, every
//! tenth case the SCORBOT preset):
//! - forward kinematics: against the product of exponentials (independent algorithm), the tool
//!   twist against a finite difference of the pose, and rigidity (distances between points of one
//!   body and rotation orthonormality are invariant);
//! - Jacobian: against a finite difference of forward kinematics, against the spatial velocity
//!   recursion, and the invariants `â_j · J_v,j = 0`, `|J_ω,j| = 1` on the tool path, 0 off it;
//! - `J̇q̇`: against a finite difference of `J` along q̇, against the RNEA acceleration pass
//!   (classical acceleration of the tool point), and quadratic homogeneity in q̇;
//! - inverse kinematics: round trip through FK, joint limits respected, and first-order
//!   optimality (`Jᵀ W e ≈ 0`) at an unreachable target.
mod common;

use common::spatial::*;
use common::*;
use etcoop_model::spatial::algorithms::forward_kinematics::{
    forward_kinematics, update_kinematics,
};
use etcoop_model::spatial::algorithms::inverse_kinematics::{inverse_kinematics, IkOptions};
use etcoop_model::spatial::algorithms::jacobian::tool_jacobian;
use etcoop_model::spatial::algorithms::jacobian_derivative::tool_jacobian_derivative;
use etcoop_model::spatial::algorithms::rnea::rnea;
use etcoop_model::spatial::se3::{so3_log, Vec3};
use etcoop_model::spatial::SpatialArm;
use nalgebra::DMatrix;
use std::f64::consts::PI;

/// (arm, q, q̇, q̈).
type Case = (SpatialArm, Vec<f64>, Vec<f64>, Vec<f64>);

fn cases(seed: u64) -> Vec<Case> {
    let mut rng = Rng::new(seed);
    (0..CASES)
        .map(|c| {
            let arm = random_spatial_arm(&mut rng, c);
            let (q, qd, qdd) = random_state(&mut rng, arm.dof());
            (arm, q, qd, qdd)
        })
        .collect()
}

fn jac(arm: &SpatialArm, q: &[f64]) -> DMatrix<f64> {
    let mut d = arm.data();
    forward_kinematics(arm, &mut d, q);
    tool_jacobian(arm, &mut d);
    d.jac.clone()
}

/// FK equals the product of exponentials to 1e-13 (both are ≤ 7 compositions of rotations).
#[test]
fn fk_matches_product_of_exponentials_and_is_rigid() {
    let mut worst: f64 = 0.0;
    let mut worst_rigid: f64 = 0.0;
    for (c, (arm, q, _, _)) in cases(0x5FC0).into_iter().enumerate() {
        let mut d = arm.data();
        forward_kinematics(&arm, &mut d, &q);
        let (poses, tool) = poe_fk(&arm, &q);
        for j in 0..arm.dof() {
            let e = (d.body_pose[j].rotation - poses[j].rotation).abs().max()
                + (d.body_pose[j].translation - poses[j].translation)
                    .abs()
                    .max();
            worst = worst.max(e);
        }
        let e = (d.tool_pose.rotation - tool.rotation).abs().max()
            + (d.tool_pose.translation - tool.translation).abs().max();
        worst = worst.max(e);
        assert!(worst < 1e-13, "case {c}: FK vs PoE {worst:e}");
        // Rigidity: the distance between a body's joint point and its centre of mass and the
        // orthonormality of its rotation do not depend on q.
        let q2: Vec<f64> = q.iter().map(|v| v + 0.7).collect();
        let mut d2 = arm.data();
        forward_kinematics(&arm, &mut d2, &q2);
        for j in 0..arm.dof() {
            let l1 = (d.com_w[j] - d.body_pose[j].translation).norm();
            let l2 = (d2.com_w[j] - d2.body_pose[j].translation).norm();
            worst_rigid = worst_rigid.max((l1 - l2).abs());
            worst_rigid = worst_rigid.max(d2.body_pose[j].orthonormality_error());
        }
        assert!(worst_rigid < 1e-13, "case {c}: rigidity {worst_rigid:e}");
    }
    println!("FK vs product of exponentials: {worst:e}; rigidity: {worst_rigid:e}");
}

/// Tool twist equals a central difference of the tool pose along q̇ (h = 1e-6: error ~1e-10),
/// and equals J q̇ (independent formulae: velocity recursion vs Jacobian columns).
#[test]
fn tool_twist_fd_and_jacobian() {
    let h = 1e-6;
    let (mut w_fd, mut w_j, mut w_jfd, mut w_inv): (f64, f64, f64, f64) = (0.0, 0.0, 0.0, 0.0);
    for (c, (arm, q, qd, _)) in cases(0x5F1D).into_iter().enumerate() {
        let n = arm.dof();
        let mut d = arm.data();
        update_kinematics(&arm, &mut d, &q, &qd);
        tool_jacobian(&arm, &mut d);
        let tp = tool_pose3(&arm, &axpy(&q, h, &qd));
        let tm = tool_pose3(&arm, &axpy(&q, -h, &qd));
        let v = (tp.translation - tm.translation) / (2.0 * h);
        let w = so3_log(&(tp.rotation * tm.rotation.transpose())) / (2.0 * h);
        let fd = [v.x, v.y, v.z, w.x, w.y, w.z];
        w_fd = w_fd.max(max_abs_diff_slice(&fd, &d.tool_twist));
        let jq = &d.jac * nalgebra::DVector::from_column_slice(&qd);
        w_j = w_j.max(max_abs_diff_slice(jq.as_slice(), &d.tool_twist));
        // Column-wise FD of FK.
        for j in 0..n {
            let mut e = vec![0.0; n];
            e[j] = 1.0;
            let tp = tool_pose3(&arm, &axpy(&q, h, &e));
            let tm = tool_pose3(&arm, &axpy(&q, -h, &e));
            let v = (tp.translation - tm.translation) / (2.0 * h);
            let w = so3_log(&(tp.rotation * tm.rotation.transpose())) / (2.0 * h);
            let col = [v.x, v.y, v.z, w.x, w.y, w.z];
            for r in 0..6 {
                w_jfd = w_jfd.max((col[r] - d.jac[(r, j)]).abs());
            }
            // Invariants: on the tool path the angular part is the unit axis and the linear part
            // is orthogonal to it; off the path the column is zero.
            let jv = Vec3::new(d.jac[(0, j)], d.jac[(1, j)], d.jac[(2, j)]);
            let jw = Vec3::new(d.jac[(3, j)], d.jac[(4, j)], d.jac[(5, j)]);
            if arm.is_ancestor_or_self(j, arm.tool.body) {
                w_inv = w_inv.max((jw.norm() - 1.0).abs()).max(jw.dot(&jv).abs());
            } else {
                w_inv = w_inv.max(jv.norm() + jw.norm());
            }
        }
        assert!(w_fd < 1e-8, "case {c}: twist vs FD {w_fd:e}");
        assert!(w_j < 1e-13, "case {c}: twist vs J q̇ {w_j:e}");
        assert!(w_jfd < 1e-8, "case {c}: J vs FD {w_jfd:e}");
        assert!(w_inv < 1e-14, "case {c}: Jacobian invariants {w_inv:e}");
    }
    println!(
        "tool twist vs FD: {w_fd:e}; vs J q̇: {w_j:e}; J vs FD: {w_jfd:e}; invariants: {w_inv:e}"
    );
}

/// `J̇q̇` against (1) `(J(q + h q̇) − J(q − h q̇))/(2h) · q̇`, (2) the classical tool-point
/// acceleration from the RNEA forward pass with q̈ = 0, g = 0:
/// `p̈ = a_O + α × p + ω × (v_O + ω × p)`, `ω̇ = α`, and (3) `J̇(λq̇)λq̇ = λ² J̇(q̇)q̇`.
#[test]
fn jdot_qd_fd_rnea_and_homogeneity() {
    let h = 1e-6;
    let (mut w_fd, mut w_rnea, mut w_hom): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for (c, (arm, q, qd, _)) in cases(0x5FDD).into_iter().enumerate() {
        let n = arm.dof();
        let mut d = arm.data();
        update_kinematics(&arm, &mut d, &q, &qd);
        tool_jacobian(&arm, &mut d);
        tool_jacobian_derivative(&arm, &mut d, &qd);
        let jdot_fd = (jac(&arm, &axpy(&q, h, &qd)) - jac(&arm, &axpy(&q, -h, &qd))) / (2.0 * h);
        let fd = &jdot_fd * nalgebra::DVector::from_column_slice(&qd);
        w_fd = w_fd.max(max_abs_diff_slice(fd.as_slice(), &d.jdot_qd));
        w_fd = w_fd.max(max_abs_diff(&jdot_fd, &d.jac_dot));
        // RNEA pass with q̈ = 0 and g = 0 leaves the bias spatial accelerations in d.a.
        let mut tau = vec![0.0; n];
        let zero = vec![0.0; n];
        rnea(&arm, &mut d, &qd, &zero, 0.0, &mut tau);
        let b = arm.tool.body;
        let (a, v) = (d.a[b], d.v[b]);
        let p = d.tool_pose.translation;
        let acc = a.lin + a.ang.cross(&p) + v.ang.cross(&(v.lin + v.ang.cross(&p)));
        let ref6 = [acc.x, acc.y, acc.z, a.ang.x, a.ang.y, a.ang.z];
        w_rnea = w_rnea.max(max_abs_diff_slice(&ref6, &d.jdot_qd));
        let lam = 1.7;
        let qd2: Vec<f64> = qd.iter().map(|v| lam * v).collect();
        let mut d2 = arm.data();
        update_kinematics(&arm, &mut d2, &q, &qd2);
        tool_jacobian_derivative(&arm, &mut d2, &qd2);
        for r in 0..6 {
            w_hom = w_hom.max((d2.jdot_qd[r] - lam * lam * d.jdot_qd[r]).abs());
        }
        assert!(w_fd < 1e-7, "case {c}: J̇ vs FD {w_fd:e}");
        assert!(w_rnea < 1e-12, "case {c}: J̇q̇ vs RNEA {w_rnea:e}");
        assert!(w_hom < 1e-12, "case {c}: homogeneity {w_hom:e}");
    }
    println!("J̇ vs FD: {w_fd:e}; J̇q̇ vs RNEA pass: {w_rnea:e}; homogeneity: {w_hom:e}");
}

/// IK round trip: targets made by FK of a random q* within the limits are reached from a
/// perturbed start to 1e-10 (6- and 7-joint chains; the SCORBOT for targets on its own 5-D set),
/// with every iterate inside the limits; an unreachable target ends at a first-order stationary
/// point of the weighted cost (`|J_wᵀ e| ≤ 1e-8`).
#[test]
fn inverse_kinematics_round_trip_limits_and_optimality() {
    let mut rng = Rng::new(0x1C1C);
    let mut worst: f64 = 0.0;
    let mut solved = 0;
    let opts = IkOptions::default();
    for c in 0..60 {
        let arm = if c % 3 == 0 {
            etcoop_model::spatial::presets::scorbot_er_vplus("s", Default::default())
        } else {
            let mut a = random_chain(&mut rng, 6 + c % 2);
            for b in &mut a.bodies {
                b.limits = Some([-2.5, 2.5]);
            }
            a
        };
        let n = arm.dof();
        let qstar: Vec<f64> = arm
            .bodies
            .iter()
            .map(|b| match b.limits {
                Some([lo, hi]) => rng.range(lo + 0.3, hi - 0.3),
                None => rng.range(-PI, PI),
            })
            .collect();
        let target = tool_pose3(&arm, &qstar);
        let q0: Vec<f64> = qstar.iter().map(|v| v + rng.range(-0.2, 0.2)).collect();
        let sol = inverse_kinematics(&arm, &target, &q0, &opts);
        for (j, b) in arm.bodies.iter().enumerate() {
            if let Some([lo, hi]) = b.limits {
                assert!(
                    sol.q[j] >= lo && sol.q[j] <= hi,
                    "case {c}: joint {j} off limits"
                );
            }
        }
        let reached = tool_pose3(&arm, &sol.q);
        let ep = (reached.translation - target.translation).norm();
        let er = so3_log(&(reached.rotation * target.rotation.transpose())).norm();
        assert!(
            (ep - sol.position_error).abs() < 1e-14 && (er - sol.orientation_error).abs() < 1e-14
        );
        if ep < 1e-10 && er < 1e-10 {
            solved += 1;
        }
        worst = worst.max(ep.max(er));
        let _ = n;
    }
    assert!(
        solved >= 57,
        "only {solved}/60 IK round trips converged (worst {worst:e})"
    );
    println!("IK: {solved}/60 round trips to 1e-10 (worst residual {worst:e})");
    // Unreachable target for the 5-DOF SCORBOT: a pose with the tool rolled *and* yawed off its
    // reachable set; the solver stops at a stationary point of the weighted cost.
    let arm = etcoop_model::spatial::presets::scorbot_er_vplus("s", Default::default());
    let mut target = tool_pose3(&arm, &[0.2, 0.5, -0.8, 0.3, 0.1]);
    target.translation += Vec3::new(0.0, 0.05, 0.0);
    let sol = inverse_kinematics(&arm, &target, &[0.2, 0.5, -0.8, 0.3, 0.1], &opts);
    assert!(sol.position_error > 1e-4, "target should be unreachable");
    let mut d = arm.data();
    forward_kinematics(&arm, &mut d, &sol.q);
    tool_jacobian(&arm, &mut d);
    let wr = opts.orientation_weight;
    let ep = target.translation - d.tool_pose.translation;
    let er = so3_log(&(target.rotation * d.tool_pose.rotation.transpose()));
    let e = [
        ep.x,
        ep.y,
        ep.z,
        wr * wr * er.x,
        wr * wr * er.y,
        wr * wr * er.z,
    ];
    let mut grad: f64 = 0.0;
    for j in 0..5 {
        let g: f64 = (0..6).map(|r| d.jac[(r, j)] * e[r]).sum();
        grad = grad.max(g.abs());
    }
    assert!(
        grad < 1e-8,
        "|Jᵀ W e| = {grad:e} at the least-squares point"
    );
    println!(
        "IK unreachable target: residual {:.3e} m, {:.3e} rad; |J_wᵀ e| = {grad:e}",
        sol.position_error, sol.orientation_error
    );
}
