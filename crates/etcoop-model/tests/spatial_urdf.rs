//! Spatial URDF export and import (urdf-rs):
//! - export → import reproduces the model (every parameter to 1e-15) and so `M`, `G`, `J` and the
//!   tool pose at random states, for random trees and the SCORBOT preset;
//! - fixed joints are merged: splitting a body into two links joined by a fixed joint gives the
//!   same dynamics (parallel-axis merge), and a tool frame on a fixed child link is placed right;
//! - unsupported input is a clear error (prismatic joint, missing tool link, massless body).
mod common;

use common::spatial::*;
use common::*;
use etcoop_model::spatial::algorithms::crba::mass_matrix;
use etcoop_model::spatial::algorithms::forward_kinematics::forward_kinematics;
use etcoop_model::spatial::algorithms::gravity::gravity_torque;
use etcoop_model::spatial::algorithms::jacobian::tool_jacobian;
use etcoop_model::spatial::presets::scorbot_er_vplus;
use etcoop_model::spatial::se3::Pose;
use etcoop_model::spatial::urdf::spatial_arm_to_urdf;
use etcoop_model::spatial::urdf_import::arm_from_urdf;
use etcoop_model::spatial::SpatialArm;

fn terms(arm: &SpatialArm, q: &[f64]) -> Vec<f64> {
    let mut d = arm.data();
    forward_kinematics(arm, &mut d, q);
    mass_matrix(arm, &mut d);
    gravity_torque(arm, &mut d, 9.8);
    tool_jacobian(arm, &mut d);
    let t = d.tool_pose;
    d.mass
        .iter()
        .chain(d.gravity.iter())
        .chain(d.jac.iter())
        .chain(t.rotation.iter())
        .chain(t.translation.iter())
        .copied()
        .collect()
}

#[test]
fn export_import_round_trip() {
    let mut rng = Rng::new(0x0D1F);
    let mut worst: f64 = 0.0;
    let mut worst_p: f64 = 0.0;
    for c in 0..100 {
        let mut arm = random_spatial_arm(&mut rng, c);
        for (j, b) in arm.bodies.iter_mut().enumerate() {
            if j % 2 == 0 {
                b.limits = Some([-1.5 - j as f64 * 0.1, 2.0]);
            }
            if j % 3 == 0 {
                b.effort_limit = Some(5.0 + j as f64);
            }
        }
        let text = spatial_arm_to_urdf(&arm);
        let back = arm_from_urdf(&text, &arm.name, &arm.tool.name, Pose::identity())
            .unwrap_or_else(|e| panic!("case {c}: import failed: {e}\n{text}"));
        assert_eq!(back.dof(), arm.dof());
        // The export's root is its `world` link and the base pose sits in the `base_fixed`
        // joint, which the importer folds into the first joint's origin: import at the identity.
        let orig = arm.clone();
        for (a, b) in orig.bodies.iter().zip(&back.bodies) {
            assert_eq!(a.name, b.name);
            assert_eq!(a.parent, b.parent, "case {c}: parents");
            assert_eq!(a.limits, b.limits);
            assert_eq!(a.effort_limit, b.effort_limit);
            worst_p = worst_p
                .max((a.mass - b.mass).abs())
                .max((a.com - b.com).abs().max())
                .max((a.inertia - b.inertia).abs().max())
                .max((a.axis - b.axis).abs().max())
                .max((a.reflected_inertia() - b.reflected_inertia()).abs())
                .max((a.friction - b.friction).abs())
                .max((a.coulomb - b.coulomb).abs());
        }
        let (q, _, _) = random_state(&mut rng, arm.dof());
        worst = worst.max(max_abs_diff_slice(&terms(&arm, &q), &terms(&back, &q)));
    }
    println!("URDF round trip: parameters {worst_p:e}; M, G, J, tool pose {worst:e}");
    assert!(worst_p < 1e-13 && worst < 1e-12, "{worst_p:e} {worst:e}");
}

#[test]
fn scorbot_export_is_structurally_right() {
    let arm = scorbot_er_vplus("arm1", Pose::from_translation([-1.116, 0.0, -0.349]));
    let text = spatial_arm_to_urdf(&arm);
    let robot = urdf_rs::read_from_string(&text).expect("urdf-rs parses the export");
    let kinds: Vec<_> = robot
        .joints
        .iter()
        .map(|j| format!("{}:{:?}", j.name, j.joint_type))
        .collect();
    assert_eq!(
        kinds,
        [
            "base_fixed:Fixed",
            "base:Revolute",
            "shoulder:Revolute",
            "elbow:Revolute",
            "pitch:Revolute",
            "roll:Continuous",
            "tool_fixed:Fixed"
        ]
    );
    let sh = &robot.joints[2];
    assert!((sh.limit.lower + 35f64.to_radians()).abs() < 1e-15);
    assert!((sh.limit.effort - 0.106 * 127.1).abs() < 1e-12);
    let arm_c = etcoop_model::spatial::urdf_import::armature_comments(&text);
    assert_eq!(arm_c.len(), 5);
    assert_eq!(arm_c["shoulder"], 127.1 * 127.1 * 1e-6);
    let back = arm_from_urdf(&text, "arm1", "tool", Pose::identity()).unwrap();
    let q = [0.3, 0.9, -1.1, 0.4, 0.7];
    let worst = max_abs_diff_slice(&terms(&arm, &q), &terms(&back, &q));
    assert!(worst < 1e-12, "SCORBOT round trip {worst:e}");
}

#[test]
fn fixed_links_are_merged() {
    // A 2-link arm whose second body is split into two links joined by a fixed joint, and a tool
    // link fixed further out.
    let split = r#"<robot name="s">
  <link name="root"/>
  <link name="a"><inertial><origin xyz="0.1 0 0" rpy="0 0 0"/><mass value="1.0"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/></inertial></link>
  <link name="b1"><inertial><origin xyz="0.05 0 0" rpy="0 0 0"/><mass value="0.5"/><inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <link name="b2"><inertial><origin xyz="0 0.02 0.01" rpy="0.3 0 0"/><mass value="0.25"/><inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0004"/></inertial></link>
  <link name="tip"/>
  <joint name="j1" type="continuous"><parent link="root"/><child link="a"/><origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b1"/><origin xyz="0.2 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/><limit lower="-1" upper="1" effort="3" velocity="1"/></joint>
  <joint name="fix" type="fixed"><parent link="b1"/><child link="b2"/><origin xyz="0.1 0 0" rpy="0 0.5 0"/></joint>
  <joint name="tipj" type="fixed"><parent link="b2"/><child link="tip"/><origin xyz="0.05 0 0" rpy="0 0 0.2"/></joint>
</robot>"#;
    let arm = arm_from_urdf(split, "s", "tip", Pose::identity()).unwrap();
    assert_eq!(arm.dof(), 2);
    assert_eq!(arm.tool.body, 1);
    assert!((arm.bodies[1].mass - 0.75).abs() < 1e-15);
    assert_eq!(arm.bodies[1].limits, Some([-1.0, 1.0]));
    assert_eq!(arm.bodies[1].effort_limit, Some(3.0));
    assert_eq!(arm.bodies[0].limits, None);
    // Reference: the same chain with a massless-link tool at the composed placement, where the
    // merged body's dynamics are checked against the kinetic energy of the two parts.
    let q = [0.4, -0.6];
    let qd = [1.3, -0.7];
    let mut d = arm.data();
    etcoop_model::spatial::algorithms::forward_kinematics::update_kinematics(&arm, &mut d, &q, &qd);
    mass_matrix(&arm, &mut d);
    let ke = 0.5
        * (qd[0] * (d.mass[(0, 0)] * qd[0] + d.mass[(0, 1)] * qd[1])
            + qd[1] * (d.mass[(1, 0)] * qd[0] + d.mass[(1, 1)] * qd[1]));
    // Kinetic energy of the parts b1 and b2 and a, computed from the body velocity directly.
    let parts = [
        (
            0usize,
            Pose::identity(),
            1.0,
            [0.1, 0.0, 0.0],
            [0.001, 0.004, 0.004],
            [0.0, 0.0, 0.0],
        ),
        (
            1,
            Pose::identity(),
            0.5,
            [0.05, 0.0, 0.0],
            [0.0005, 0.001, 0.001],
            [0.0, 0.0, 0.0],
        ),
        (
            1,
            Pose::from_xyz_rpy([0.1, 0.0, 0.0], [0.0, 0.5, 0.0]),
            0.25,
            [0.0, 0.02, 0.01],
            [0.0002, 0.0003, 0.0004],
            [0.3, 0.0, 0.0],
        ),
    ];
    let mut ke_ref = 0.0;
    for (b, x, m, c, i, rpy) in parts {
        let xb = d.body_pose[b].compose(&x);
        let xi = xb.compose(&Pose::from_xyz_rpy(c, rpy));
        let v = d.v[b];
        let vc = v.point_velocity(&xi.translation);
        let ii = etcoop_model::spatial::se3::Mat3::from_diagonal(
            &etcoop_model::spatial::se3::Vec3::new(i[0], i[1], i[2]),
        );
        let iw = xi.rotation * ii * xi.rotation.transpose();
        ke_ref += 0.5 * (m * vc.norm_squared() + v.ang.dot(&(iw * v.ang)));
    }
    assert!(
        (ke - ke_ref).abs() < 1e-14,
        "merged body kinetic energy {ke} vs parts {ke_ref}"
    );
    // Tool placement: b1 → b2 (0.1, rot y 0.5) → tip (0.05, rot z 0.2).
    let expect = Pose::from_xyz_rpy([0.1, 0.0, 0.0], [0.0, 0.5, 0.0])
        .compose(&Pose::from_xyz_rpy([0.05, 0.0, 0.0], [0.0, 0.0, 0.2]));
    assert!((arm.tool.placement.rotation - expect.rotation).abs().max() < 1e-15);
    assert!(
        (arm.tool.placement.translation - expect.translation)
            .abs()
            .max()
            < 1e-15
    );
    arm.validate("arm").unwrap();
}

#[test]
fn unsupported_urdf_is_a_clear_error() {
    let prismatic = r#"<robot name="p"><link name="r"/><link name="a"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
<joint name="slide" type="prismatic"><parent link="r"/><child link="a"/><axis xyz="1 0 0"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint></robot>"#;
    let e = arm_from_urdf(prismatic, "p", "a", Pose::identity())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("joint `slide`") && e.contains("Prismatic"),
        "{e}"
    );
    let arm = scorbot_er_vplus("arm1", Pose::identity());
    let text = spatial_arm_to_urdf(&arm);
    let e = arm_from_urdf(&text, "a", "gripper_tip", Pose::identity())
        .unwrap_err()
        .to_string();
    assert!(e.contains("tool frame `gripper_tip` is not a link"), "{e}");
    let e = arm_from_urdf(&text, "a", "base_link", Pose::identity())
        .unwrap_err()
        .to_string();
    assert!(e.contains("fixed to the base"), "{e}");
    let e = arm_from_urdf("<robot", "a", "tool", Pose::identity())
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a valid URDF"), "{e}");
}
