//! Kinematics witnesses: forward kinematics against an independent reference, the tool Jacobian
//! and its time derivative against central finite differences, and the closed-form 3R inverse
//! kinematics round trip (both elbow branches, branch geometry, unreachable targets).
mod common;

use common::*;
use etcoop_model::algorithms::forward_kinematics::{forward_kinematics, update_kinematics};
use etcoop_model::algorithms::inverse_kinematics::inverse_kinematics_3r;
use etcoop_model::algorithms::jacobian::tool_jacobian;
use etcoop_model::algorithms::jacobian_derivative::tool_jacobian_derivative;
use etcoop_model::presets::paper_system;
use etcoop_model::{wrap_angle, ArmModel, Elbow, ModelError};
use nalgebra::DMatrix;

fn jacobian(arm: &ArmModel, q: &[f64]) -> DMatrix<f64> {
    let mut d = arm.data();
    forward_kinematics(arm, &mut d, q);
    tool_jacobian(arm, &mut d);
    d.jac.clone()
}

/// Forward kinematics (positions and velocities) equals an independent reference.
/// Tolerance 1e-13 m: both evaluate the same closed-form sums of ≤ 6 terms of size ≤ 1 m, so
/// they may differ only by a few ulps.
#[test]
fn forward_kinematics_matches_reference() {
    let mut rng = Rng::new(0xF0);
    let mut worst: f64 = 0.0;
    for case in 0..CASES {
        let arm = random_arm_any(&mut rng);
        let (q, qd, _) = random_state(&mut rng, arm.dof());
        let mut d = arm.data();
        update_kinematics(&arm, &mut d, &q, &qd);
        let (joints, coms, thetas, tool) = reference_fk(&arm, &q);
        for j in 0..arm.dof() {
            worst = worst.max(max_abs_diff_slice(&d.joint_pos[j], &joints[j]));
            worst = worst.max(max_abs_diff_slice(&d.com_pos[j], &coms[j]));
            worst = worst.max((d.theta[j] - thetas[j]).abs());
            // Angular rates are partial sums of q̇.
            let w: f64 = qd[..=j].iter().sum();
            worst = worst.max((d.omega[j] - w).abs());
        }
        worst = worst.max(max_abs_diff_slice(&d.tool_pose, &tool));
        assert!(
            worst < 1e-13,
            "case {case}: FK differs from reference by {worst:e}"
        );
    }
    println!("FK vs reference: max |Δ| = {worst:e}");
}

/// `J` against the central difference of the tool pose, h = 1e-6.
/// Truncation error ~h²·|∂³x/∂q³|/6 ≈ 1e-13, round-off ~ε·|x|/h ≈ 2e-10; tolerance 1e-7 relative
/// to max(|J|, 1) leaves > 100× margin.
#[test]
fn jacobian_matches_finite_difference() {
    let mut rng = Rng::new(0x1AC);
    let h = 1e-6;
    let mut worst: f64 = 0.0;
    for case in 0..CASES {
        let arm = random_arm_any(&mut rng);
        let n = arm.dof();
        let (q, qd, _) = random_state(&mut rng, n);
        let j = jacobian(&arm, &q);
        let mut fd = DMatrix::zeros(3, n);
        for c in 0..n {
            let mut e = vec![0.0; n];
            e[c] = 1.0;
            let xp = tool_pose(&arm, &axpy(&q, h, &e));
            let xm = tool_pose(&arm, &axpy(&q, -h, &e));
            for r in 0..3 {
                fd[(r, c)] = (xp[r] - xm[r]) / (2.0 * h);
            }
        }
        let err = max_abs_diff(&j, &fd) / scale(&j, 1.0);
        worst = worst.max(err);
        assert!(err < 1e-7, "case {case}: |J − FD| rel = {err:e}");
        // The tool twist of update_kinematics is J q̇.
        let mut d = arm.data();
        update_kinematics(&arm, &mut d, &q, &qd);
        let jq = &j * nalgebra::DVector::from_column_slice(&qd);
        assert!(
            max_abs_diff_slice(&d.tool_twist, jq.as_slice()) < 1e-13,
            "case {case}: twist ≠ J q̇"
        );
    }
    println!("Jacobian vs FD: max relative error = {worst:e}");
}

/// `J̇` against the central difference of `J(q + t q̇)` in t, and `J̇ q̇` against `J̇ · q̇`;
/// also `ẍ_tool = J q̈ + J̇ q̇` against the second central difference of the tool pose along
/// `q(t) = q + t q̇ + ½ t² q̈`.
/// Tolerances: first difference of J (|J| ≤ 2 m, |q̇| ≤ 2): h = 1e-6, error ≈ 4e-10, tol 1e-7
/// relative to max(|J̇|, 1); second difference of the pose, h = 1e-4: truncation h²|x⁗|/12 ≈ 1e-8,
/// round-off 4ε|x|/h² ≈ 1e-7, tol 1e-5 relative to max(|ẍ|, 1).
#[test]
fn jacobian_derivative_matches_finite_difference() {
    let mut rng = Rng::new(0xDD);
    let mut worst_jd: f64 = 0.0;
    let mut worst_acc: f64 = 0.0;
    for case in 0..CASES {
        let arm = random_arm_any(&mut rng);
        let n = arm.dof();
        let (q, qd, qdd) = random_state(&mut rng, n);
        let mut d = arm.data();
        update_kinematics(&arm, &mut d, &q, &qd);
        tool_jacobian(&arm, &mut d);
        tool_jacobian_derivative(&arm, &mut d, &qd);
        let h = 1e-6;
        let fd =
            (jacobian(&arm, &axpy(&q, h, &qd)) - jacobian(&arm, &axpy(&q, -h, &qd))) / (2.0 * h);
        let err = max_abs_diff(&d.jac_dot, &fd) / scale(&fd, 1.0);
        worst_jd = worst_jd.max(err);
        assert!(err < 1e-7, "case {case}: |J̇ − FD| rel = {err:e}");
        let jdqd = &d.jac_dot * nalgebra::DVector::from_column_slice(&qd);
        assert!(
            max_abs_diff_slice(&d.jdot_qd, jdqd.as_slice()) < 1e-13,
            "case {case}: jdot_qd ≠ J̇ q̇"
        );

        let h = 1e-4;
        let path = |t: f64| -> Vec<f64> {
            (0..n)
                .map(|i| q[i] + t * qd[i] + 0.5 * t * t * qdd[i])
                .collect()
        };
        let (xp, x0, xm) = (
            tool_pose(&arm, &path(h)),
            tool_pose(&arm, &path(0.0)),
            tool_pose(&arm, &path(-h)),
        );
        let acc_fd: Vec<f64> = (0..3)
            .map(|r| (xp[r] - 2.0 * x0[r] + xm[r]) / (h * h))
            .collect();
        let acc = &d.jac * nalgebra::DVector::from_column_slice(&qdd) + jdqd;
        let s = acc.abs().max().max(1.0);
        let err = max_abs_diff_slice(acc.as_slice(), &acc_fd) / s;
        worst_acc = worst_acc.max(err);
        assert!(err < 1e-5, "case {case}: |J q̈ + J̇ q̇ − FD²| rel = {err:e}");
    }
    println!("J̇ vs FD: max rel = {worst_jd:e}; tool acceleration vs FD²: max rel = {worst_acc:e}");
}

fn elbow_z(arm: &ArmModel, q: &[f64]) -> f64 {
    let mut d = arm.data();
    forward_kinematics(arm, &mut d, q);
    d.joint_pos[1][1]
}

/// IK round trip on random 3R arms: a pose reached by a random q is solved by both branches,
/// each reproduces the pose to 1e-12 (closed-form trig on values ≤ 1 m: a few hundred ulps
/// at most near the acos edge), `Up` has the higher elbow, and the two branches are mirror
/// images about the shoulder–wrist line (same wrist point, same tool angle).
#[test]
fn inverse_kinematics_round_trip() {
    let mut rng = Rng::new(0x1C);
    let mut worst: f64 = 0.0;
    let mut cases = 0;
    while cases < CASES {
        let mut arm = random_arm(&mut rng, 3);
        let (q0, _, _) = random_state(&mut rng, 3);
        // Stay off the stretched/folded elbow, where the branches coincide and acos is ill-conditioned.
        let beta = wrap_angle(q0[1] + arm.links[1].offset);
        if beta.abs() < 0.05 || (std::f64::consts::PI - beta.abs()) < 0.05 {
            continue;
        }
        cases += 1;
        let target = tool_pose(&arm, &q0);
        let mut zs = [0.0; 2];
        for (b, elbow) in [Elbow::Up, Elbow::Down].into_iter().enumerate() {
            arm.elbow = elbow;
            let q = inverse_kinematics_3r(&arm, 0, target).expect("reachable by construction");
            let x = tool_pose(&arm, &q);
            let err = (x[0] - target[0])
                .abs()
                .max((x[1] - target[1]).abs())
                .max(wrap_angle(x[2] - target[2]).abs());
            worst = worst.max(err);
            assert!(
                err < 1e-12,
                "case {cases} {elbow:?}: |FK(IK(x)) − x| = {err:e}"
            );
            assert!(
                q.iter().all(|v| v.abs() <= std::f64::consts::PI),
                "angles wrapped"
            );
            zs[b] = elbow_z(&arm, &q);
        }
        assert!(
            zs[0] >= zs[1],
            "case {cases}: Up elbow z {} < Down elbow z {}",
            zs[0],
            zs[1]
        );
        // One of the two branches is the configuration we started from.
        let z0 = elbow_z(&arm, &q0);
        assert!(
            (z0 - zs[0]).abs() < 1e-9 || (z0 - zs[1]).abs() < 1e-9,
            "case {cases}: start branch not found"
        );
    }
    println!("IK round trip: max pose error = {worst:e}");
}

/// The paper preset holds the object with both arms' elbows on the chosen branch, and a far
/// target is `Unreachable` (with the right arm index and reach); a 2R chain is `Unsupported`.
#[test]
fn inverse_kinematics_errors_and_paper_preset() {
    let sys = paper_system();
    let arm = &sys.arms[0];
    let far = [arm.base[0] + 2.0, arm.base[1], 0.0];
    match inverse_kinematics_3r(arm, 7, far) {
        Err(ModelError::Unreachable {
            arm: 7,
            reach,
            dist,
            ..
        }) => {
            assert!((reach - 0.442).abs() < 1e-12);
            assert!(dist > reach);
        }
        other => panic!("expected Unreachable, got {other:?}"),
    }
    let mut rng = Rng::new(3);
    let two = random_arm(&mut rng, 2);
    assert!(matches!(
        inverse_kinematics_3r(&two, 0, [0.0; 3]),
        Err(ModelError::Unsupported(_))
    ));
    // The preset's grasp configuration reproduces the grasp poses.
    let xo = [0.15, 0.10, 0.0];
    let q = sys.grasp_configuration(xo).unwrap();
    for i in 0..2 {
        let qi = &q.as_slice()[3 * i..3 * i + 3];
        let x = tool_pose(&sys.arms[i], qi);
        let g = etcoop_model::algorithms::grasp_map::grasp_pose(xo, &sys.grasps[i]);
        assert!((x[0] - g[0]).abs() < 1e-12 && (x[1] - g[1]).abs() < 1e-12);
        assert!(wrap_angle(x[2] - g[2]).abs() < 1e-12);
    }
    // Unreachable object pose for the preset.
    assert!(matches!(
        sys.grasp_configuration([0.1, 2.0, 0.0]),
        Err(ModelError::Unreachable { .. })
    ));
}
