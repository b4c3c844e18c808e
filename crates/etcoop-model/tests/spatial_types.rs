//! The spatial model types: validation names the offending field, the presets are valid, and the
//! SE(3) / SO(3) / quaternion helpers are mutually consistent (round trips, group laws).
use etcoop_model::spatial::presets::{paper_3d_ik_guess, paper_3d_system, scorbot_er_vplus};
use etcoop_model::spatial::se3::*;
use etcoop_model::spatial::Pose;
use etcoop_model::{CooperativeSystem, ModelError};

fn field_of(e: ModelError) -> String {
    match e {
        ModelError::InvalidParameter { field, .. } => field,
        other => panic!("expected InvalidParameter, got {other:?}"),
    }
}

#[test]
fn presets_are_valid_and_spatial() {
    let sys = paper_3d_system();
    sys.validate().expect("paper-3d system validates");
    assert_eq!(sys.task_dim(), 6);
    assert_eq!(sys.n_joints(), 10);
    let any = CooperativeSystem::Spatial(sys.clone());
    assert_eq!(any.task_dim(), 6);
    assert_eq!(any.dofs(), vec![5, 5]);
    let planar = CooperativeSystem::Planar(etcoop_model::presets::paper_system());
    assert_eq!(planar.task_dim(), 3);
    let arm = scorbot_er_vplus("a", Pose::identity());
    assert_eq!(arm.dof(), 5);
    let limits: Vec<_> = arm.bodies.iter().map(|b| b.effort_limit.unwrap()).collect();
    assert!((limits[0] - 13.4726).abs() < 1e-3 && (limits[4] - 6.943).abs() < 1e-3);
}

#[test]
fn paper_3d_start_pose_is_reachable_within_limits() {
    let sys = paper_3d_system();
    let xo = Pose::from_translation([0.15, 0.0, 0.1]);
    let q = sys
        .grasp_configuration(&xo, &paper_3d_ik_guess())
        .expect("start pose reachable");
    for (i, arm) in sys.arms.iter().enumerate() {
        for (j, b) in arm.bodies.iter().enumerate() {
            if let Some([lo, hi]) = b.limits {
                let v = q[5 * i + j];
                assert!(
                    v >= lo && v <= hi,
                    "arm {i} joint {j}: {v} outside [{lo}, {hi}]"
                );
            }
        }
    }
    let s = sys.jacobian_sigma_min(q.as_slice());
    assert!(s.iter().all(|v| *v > 0.05), "σ_min = {s:?}");
    // A pose off the chain's 4-DOF manifold: the bar shifted 5 cm along y with its orientation
    // kept needs both tools displaced sideways without turning, which a 5-DOF SCORBOT cannot do.
    let off = Pose::from_translation([0.15, 0.05, 0.1]);
    let err = sys
        .grasp_configuration(&off, &paper_3d_ik_guess())
        .unwrap_err();
    assert!(
        matches!(err, ModelError::Unsupported(ref m) if m.contains("not reachable")),
        "{err}"
    );
}

#[test]
fn validation_names_the_field() {
    let mut sys = paper_3d_system();
    sys.arms[1].bodies[2].mass = -1.0;
    assert_eq!(
        field_of(sys.validate().unwrap_err()),
        "arms[1].bodies[2].mass"
    );
    let mut sys = paper_3d_system();
    sys.arms[0].bodies[1].inertia[(0, 0)] = 1.0; // violates the triangle inequality
    assert_eq!(
        field_of(sys.validate().unwrap_err()),
        "arms[0].bodies[1].inertia"
    );
    let mut sys = paper_3d_system();
    sys.arms[0].bodies[1].inertia[(0, 1)] = 0.5; // not symmetric
    assert_eq!(
        field_of(sys.validate().unwrap_err()),
        "arms[0].bodies[1].inertia"
    );
    let mut sys = paper_3d_system();
    sys.arms[0].bodies[3].axis *= 2.0;
    assert_eq!(
        field_of(sys.validate().unwrap_err()),
        "arms[0].bodies[3].axis"
    );
    let mut sys = paper_3d_system();
    sys.arms[0].bodies[2].parent = Some(3);
    assert_eq!(
        field_of(sys.validate().unwrap_err()),
        "arms[0].bodies[2].parent"
    );
    let mut sys = paper_3d_system();
    sys.arms[0].bodies[2].limits = Some([1.0, -1.0]);
    assert_eq!(
        field_of(sys.validate().unwrap_err()),
        "arms[0].bodies[2].limits"
    );
    let mut sys = paper_3d_system();
    sys.arms[1].tool.body = 7;
    assert_eq!(field_of(sys.validate().unwrap_err()), "arms[1].tool.body");
    let mut sys = paper_3d_system();
    sys.grasps[0].offset.rotation[(0, 0)] = 2.0;
    assert_eq!(
        field_of(sys.validate().unwrap_err()),
        "arms[0].grasp.offset.rotation"
    );
    let mut sys = paper_3d_system();
    sys.object.inertia = Mat3::zeros();
    assert_eq!(field_of(sys.validate().unwrap_err()), "object.inertia");
    let mut sys = paper_3d_system();
    sys.arms[0].bodies[0].effort_limit = Some(0.0);
    assert_eq!(
        field_of(sys.validate().unwrap_err()),
        "arms[0].bodies[0].effort_limit"
    );
}

/// Seeded SplitMix64 values in [-1, 1).
fn rand(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *seed;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    2.0 * ((z >> 11) as f64 / (1u64 << 53) as f64) - 1.0
}

#[test]
fn rotation_helpers_round_trip() {
    let mut s = 7u64;
    let mut worst: f64 = 0.0;
    for _ in 0..500 {
        let rpy = [3.0 * rand(&mut s), 1.5 * rand(&mut s), 3.0 * rand(&mut s)];
        let r = rpy_to_rotation(rpy);
        let back = rpy_to_rotation(rotation_to_rpy(&r));
        worst = worst.max((r - back).abs().max());
        let q = rotation_to_quat(&r);
        worst = worst.max((quat_to_rotation(q) - r).abs().max());
        let w = Vec3::new(rand(&mut s), rand(&mut s), rand(&mut s)) * 3.0;
        let e = so3_exp(&w);
        worst = worst.max((so3_exp(&so3_log(&e)) - e).abs().max());
        // Rodrigues equals the exponential.
        let th = w.norm();
        worst = worst.max((axis_angle(&(w / th), th) - e).abs().max());
        // Pose group laws.
        let x = Pose::new(r, Vec3::new(rand(&mut s), rand(&mut s), rand(&mut s)));
        let id = x.compose(&x.inverse());
        worst = worst.max((id.rotation - Mat3::identity()).abs().max());
        worst = worst.max(id.translation.abs().max());
    }
    assert!(worst < 1e-12, "round-trip error {worst:e}");
    // Quaternion product matches rotation composition, and the quaternion rate matches a finite
    // difference of exp(ω h) q.
    let a = rotation_to_quat(&rpy_to_rotation([0.3, -0.2, 1.1]));
    let b = rotation_to_quat(&rpy_to_rotation([-1.0, 0.4, 0.2]));
    let ab = quat_to_rotation(quat_mul(a, b));
    let rab = quat_to_rotation(a) * quat_to_rotation(b);
    assert!((ab - rab).abs().max() < 1e-14);
    let w = [0.7, -0.3, 1.9];
    let h = 1e-6;
    let dq = rotation_to_quat(&so3_exp(&(Vec3::new(w[0], w[1], w[2]) * h)));
    let qp = quat_mul(dq, a);
    let dqm = rotation_to_quat(&so3_exp(&(Vec3::new(w[0], w[1], w[2]) * -h)));
    let qm = quat_mul(dqm, a);
    let rate = quat_rate(a, w);
    for c in 0..4 {
        let fd = (qp[c] - qm[c]) / (2.0 * h);
        assert!(
            (fd - rate[c]).abs() < 1e-8,
            "quat rate {c}: {fd} vs {}",
            rate[c]
        );
    }
}
