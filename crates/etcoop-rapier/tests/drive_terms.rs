//! The model's drive terms map onto rapier correctly, each checked against the exact model
//! (etcoop-model's spatial algorithms) on single steps where rapier's integrator is exact to
//! round-off (one substep from rest: `q̇⁺ = dt · (M + diag(armature))⁻¹ Q`):
//! - gravity: the SCORBOT arms held by the model's gravity torque `G(q)` stay put, and released
//!   they accelerate at `−M⁻¹G`;
//! - armature: with a large rotor inertia the acceleration is `(M_rb + diag(Ge² I_m))⁻¹ τ` (the
//!   model's `M`), not `M_rb⁻¹ τ`;
//! - effort limits: commands beyond `τ_max` are clamped;
//! - viscous friction: rapier's implicit joint damping reaches the model's terminal speed `τ/b`
//!   and follows `τ/b (1 − e^{−b t/I})`;
//! - Coulomb friction: rapier's dry friction holds below `f_c` (where the model's smooth
//!   `f_c tanh(q̇/ω_c)` creeps) and gives `(τ − f_c)/I` above it;
//! - engine options and inconsistent start configurations give errors naming the field.
mod common;

use common::paper_3d_passive;
use etcoop_model::spatial::algorithms::crba::mass_matrix;
use etcoop_model::spatial::algorithms::forward_kinematics::forward_kinematics;
use etcoop_model::spatial::algorithms::gravity::gravity_torque;
use etcoop_model::spatial::se3::{Mat3, Pose, Vec3};
use etcoop_model::spatial::{SpatialArm, SpatialBody, SpatialSystem, ToolFrame};
use etcoop_rapier::{RapierError, RapierOptions, RapierPlant, Weld};
use nalgebra::DVector;

/// One substep per step: rapier's step from rest is then `q̇⁺ = dt M⁻¹ Q` exactly.
fn one_substep(dt: f64) -> RapierOptions {
    RapierOptions {
        dt,
        solver_iterations: 1,
        pgs_iterations: 1,
        weld: Weld::Multibody,
    }
}

/// Per arm: the model's `M` (with armature) and `G` at `q`.
fn model_terms(sys: &SpatialSystem, q: &[f64]) -> Vec<(nalgebra::DMatrix<f64>, DVector<f64>)> {
    sys.arms
        .iter()
        .enumerate()
        .map(|(i, arm)| {
            let o = sys.offset(i);
            let mut d = arm.data();
            forward_kinematics(arm, &mut d, &q[o..o + arm.dof()]);
            mass_matrix(arm, &mut d);
            gravity_torque(arm, &mut d, sys.gravity);
            (d.mass.clone(), d.gravity.clone())
        })
        .collect()
}

fn max_rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

#[test]
fn gravity_hold_and_release_match_the_model() {
    let (sys, q0) = paper_3d_passive();
    let terms = model_terms(&sys, &q0);
    let g: Vec<f64> = terms.iter().flat_map(|(_, g)| g.iter().copied()).collect();
    let nj = sys.n_joints();
    let zero = vec![0.0; nj];
    // Held by G(q): no drift over 0.2 s (200 steps, 20 substeps each).
    let mut r = RapierPlant::arms_only(&sys, &q0, &RapierOptions::default()).unwrap();
    r.advance(&g, &zero, 200).unwrap();
    let drift = max_rel(r.q(), &q0) * q0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let speed = r.qd().iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(
        drift < 1e-9 && speed < 1e-8,
        "drift {drift:e} rad, speed {speed:e} rad/s"
    );
    // Released: q̇⁺ / dt = −M⁻¹ G.
    let dt = 1e-4;
    let mut r = RapierPlant::arms_only(&sys, &q0, &one_substep(dt)).unwrap();
    r.step(&zero, &zero).unwrap();
    let mut want = Vec::new();
    for (m, gi) in &terms {
        want.extend((m.clone().lu().solve(&(-gi)).unwrap()).iter().copied());
    }
    let got: Vec<f64> = r.qd().iter().map(|v| v / dt).collect();
    let e = max_rel(&got, &want);
    // Without the gravity torque the test must fail: the accelerations are O(10) rad/s².
    assert!(want.iter().any(|v| v.abs() > 1.0));
    assert!(e < 1e-9, "release: relative error {e:e}");
    println!("gravity: hold drift {drift:.1e} rad, release q̈ vs −M⁻¹G {e:.1e} (relative)");
}

#[test]
fn armature_adds_to_the_mass_matrix_diagonal() {
    let (mut sys, q0) = paper_3d_passive();
    sys.gravity = 0.0;
    for arm in &mut sys.arms {
        for b in &mut arm.bodies {
            b.rotor_inertia = 2e-5; // reflected 127.1² · 2e-5 ≈ 0.32 kg·m², comparable to M
        }
    }
    let terms = model_terms(&sys, &q0);
    let tau: Vec<f64> = (0..sys.n_joints()).map(|k| 0.5 + 0.1 * k as f64).collect();
    let dt = 1e-4;
    let mut r = RapierPlant::arms_only(&sys, &q0, &one_substep(dt)).unwrap();
    r.step(&tau, &vec![0.0; tau.len()]).unwrap();
    let got: Vec<f64> = r.qd().iter().map(|v| v / dt).collect();
    let (mut want, mut without) = (Vec::new(), Vec::new());
    for (i, (m, _)) in terms.iter().enumerate() {
        let o = sys.offset(i);
        let t = DVector::from_column_slice(&tau[o..o + 5]);
        want.extend(m.clone().lu().solve(&t).unwrap().iter().copied());
        let mut m_rb = m.clone();
        for (j, b) in sys.arms[i].bodies.iter().enumerate() {
            m_rb[(j, j)] -= b.reflected_inertia();
        }
        without.extend(m_rb.lu().solve(&t).unwrap().iter().copied());
    }
    let e = max_rel(&got, &want);
    let e_without = max_rel(&got, &without);
    assert!(e < 1e-9, "q̈ vs (M + diag(armature))⁻¹τ: {e:e}");
    assert!(e_without > 0.1, "armature has no effect? {e_without:e}");
    println!("armature: q̈ vs model {e:.1e}; vs the rigid-body M alone {e_without:.2}");
}

#[test]
fn effort_limits_clamp_the_command() {
    let (mut sys, q0) = paper_3d_passive();
    sys.gravity = 0.0;
    let terms = model_terms(&sys, &q0);
    let limits: Vec<f64> = sys
        .arms
        .iter()
        .flat_map(|a| a.bodies.iter().map(|b| b.effort_limit.unwrap()))
        .collect();
    let cmd: Vec<f64> = limits
        .iter()
        .enumerate()
        .map(|(k, l)| if k % 2 == 0 { 10.0 * l } else { -3.0 * l })
        .collect();
    let want_tau: Vec<f64> = limits
        .iter()
        .enumerate()
        .map(|(k, l)| if k % 2 == 0 { *l } else { -l })
        .collect();
    let dt = 1e-4;
    let mut r = RapierPlant::arms_only(&sys, &q0, &one_substep(dt)).unwrap();
    r.step(&cmd, &vec![0.0; cmd.len()]).unwrap();
    assert_eq!(r.applied_torque(), &want_tau[..]);
    let got: Vec<f64> = r.qd().iter().map(|v| v / dt).collect();
    let mut want = Vec::new();
    for (i, (m, _)) in terms.iter().enumerate() {
        let o = sys.offset(i);
        let t = DVector::from_column_slice(&want_tau[o..o + 5]);
        want.extend(m.clone().lu().solve(&t).unwrap().iter().copied());
    }
    let e = max_rel(&got, &want);
    assert!(e < 1e-9, "q̈ under clamped torque: {e:e}");
}

/// One link turning about the vertical axis (no gravity torque), inertia `I` about the axis.
fn turntable(friction: f64, coulomb: f64) -> (SpatialSystem, f64) {
    let (m, r) = (2.0, 0.2);
    let ic = Mat3::from_diagonal(&Vec3::new(0.004, 0.01, 0.01));
    let body = SpatialBody {
        name: "disc".into(),
        joint_name: "yaw".into(),
        parent: None,
        origin: Pose::identity(),
        axis: Vec3::z(),
        mass: m,
        com: Vec3::new(r, 0.0, 0.0),
        inertia: ic,
        gear_ratio: 1.0,
        rotor_inertia: 0.0,
        friction,
        coulomb,
        coulomb_velocity: 0.01,
        limits: None,
        effort_limit: None,
    };
    let arm = SpatialArm {
        name: "turntable".into(),
        base: Pose::identity(),
        bodies: vec![body],
        tool: ToolFrame {
            name: "tool".into(),
            body: 0,
            placement: Pose::identity(),
        },
    };
    let (mut sys, _) = paper_3d_passive();
    sys.arms = vec![arm];
    sys.grasps.truncate(1);
    sys.validate().unwrap();
    (sys, 0.01 + m * r * r)
}

#[test]
fn viscous_friction_is_rapier_joint_damping() {
    let (b, tau) = (0.5, 0.2);
    let (sys, inertia) = turntable(b, 0.0);
    let mut r = RapierPlant::arms_only(&sys, &[0.0], &RapierOptions::default()).unwrap();
    // Time constant I/b = 0.18 s: after 0.18 s the speed is (1 − 1/e) of τ/b.
    let tc = inertia / b;
    let n = (tc / 1e-3).round() as usize;
    r.advance(&[tau], &[0.0], n).unwrap();
    let t = r.time();
    let exact = tau / b * (1.0 - (-b * t / inertia).exp());
    let e_mid = (r.qd()[0] - exact).abs() / exact;
    r.advance(&[tau], &[0.0], 3000).unwrap();
    let e_end = (r.qd()[0] - tau / b).abs() / (tau / b);
    // Without damping the speed would be τ t / I = 0.4 rad/s at t = I/b instead of 0.25.
    assert!(
        e_mid < 1e-3,
        "speed at t = I/b: {} vs {exact} ({e_mid:e})",
        r.qd()[0]
    );
    assert!(
        e_end < 1e-6,
        "terminal speed {} vs {} ({e_end:e})",
        r.qd()[0],
        tau / b
    );
    println!("viscous: at t = I/b rel. error {e_mid:.1e}; terminal speed {e_end:.1e}");
}

#[test]
fn coulomb_friction_is_rapier_dry_friction() {
    let fc = 0.3;
    let (sys, inertia) = turntable(0.0, fc);
    // Below f_c: stuck (the model's smooth law would creep at ω_c atanh(τ/f_c) ≈ 5.5e-3 rad/s).
    let mut r = RapierPlant::arms_only(&sys, &[0.0], &RapierOptions::default()).unwrap();
    // The friction row is solved iteratively (PGS): stuck to ≈ 1e-9 rad/s, where the free joint
    // would turn at (τ/I) t = 0.5 rad/s after 0.3 s.
    r.advance(&[0.5 * fc], &[0.0], 300).unwrap();
    assert!(r.qd()[0].abs() < 1e-6, "stuck joint moves at {}", r.qd()[0]);
    assert!(r.q()[0].abs() < 1e-6);
    println!(
        "coulomb: stuck below f_c at |q̇| = {:.1e} rad/s",
        r.qd()[0].abs()
    );
    // Above f_c: q̈ = (τ − f_c)/I.
    let tau = 2.0 * fc;
    let mut r = RapierPlant::arms_only(&sys, &[0.0], &RapierOptions::default()).unwrap();
    r.advance(&[tau], &[0.0], 300).unwrap();
    let want = (tau - fc) / inertia * r.time();
    let e = (r.qd()[0] - want).abs() / want;
    assert!(e < 1e-6, "sliding speed {} vs {want} ({e:e})", r.qd()[0]);
}

#[test]
fn options_and_start_errors_name_the_field() {
    let field = |e: RapierError| match e {
        RapierError::InvalidOption { field, .. } => field,
        other => panic!("expected InvalidOption, got {other:?}"),
    };
    let base = RapierOptions::default();
    base.validate("plant.rapier").unwrap();
    let bad_dt = RapierOptions {
        dt: 0.0,
        ..base.clone()
    };
    assert_eq!(
        field(bad_dt.validate("plant.rapier").unwrap_err()),
        "plant.rapier.dt"
    );
    let big_dt = RapierOptions {
        dt: 2e-3,
        ..base.clone()
    };
    assert_eq!(
        field(big_dt.validate("plant.rapier").unwrap_err()),
        "plant.rapier.dt"
    );
    big_dt.validate_basic("plant.rapier").unwrap();
    let no_it = RapierOptions {
        solver_iterations: 0,
        ..base.clone()
    };
    assert_eq!(
        field(no_it.validate("plant.rapier").unwrap_err()),
        "plant.rapier.solver_iterations"
    );
    let no_pgs = RapierOptions {
        pgs_iterations: 0,
        ..base.clone()
    };
    assert_eq!(field(no_pgs.validate("x").unwrap_err()), "x.pgs_iterations");
    // Arm 2 off its grasp.
    let (sys, mut q0) = paper_3d_passive();
    q0[6] += 0.01;
    let e = RapierPlant::new(&sys, &q0, &base).unwrap_err();
    assert!(
        matches!(&e, RapierError::Build(m) if m.contains("arm 2") && m.contains("off its grasp")),
        "{e}"
    );
    let e = RapierPlant::new(&sys, &q0[..9], &base).unwrap_err();
    assert!(
        matches!(&e, RapierError::Build(m) if m.contains("9 initial joint angles")),
        "{e}"
    );
}
