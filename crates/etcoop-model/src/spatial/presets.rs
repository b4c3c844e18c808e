//! The SCORBOT-ER VPlus preset (5 DOF) and the paper's 3-D two-arm system.
//!
//! Every value is marked in docs/theory.md ("spatial model") as **sourced** or **assumed**:
//! - geometry (sourced): standard DH of the ER-4u / ER-V (`kutzer/ScorBotToolbox`,
//!   `ScorDHtable.m`; Intelitek `ROB_4u.INI`): base height 0.349 m, joint-1 offset 0.016 m,
//!   shoulder and elbow links 0.221 m, wrist pitch axis to tool point 0.145125 m. Written here
//!   in URDF form: joint 1 about +z at the base; joints 2–4 about −y (positive angles lift the arm
//!   from +x towards +z, as in the planar model); joint 5 (roll) about the tool axis +x. At q = 0
//!   the arm is stretched horizontally along its base's +x.
//! - joint ranges (sourced, manual): base ±155°, shoulder −35°…+130°, elbow ±130°, pitch ±130°,
//!   roll continuous.
//! - gears (sourced) 127.1 (axes 1–3), 65.5 (axes 4–5); effort limits (sourced, derived) from the
//!   0.106 N·m motor stall torque: 13.47 N·m and 6.94 N·m.
//! - masses (sourced) from the SolidWorks-exported ER-V-plus URDF (`juandvergara/scorbot_ws`):
//!   body 4.641, upper arm 2.249, forearm 1.1913, wrist 0.634, roll 0.449 kg; full inertia
//!   tensors of body, upper arm and forearm from the same file, with the exported frames mapped
//!   to ours (assumed: that file's inertial axes have the link's long axis along x and the joint
//!   axis along z, so `(x, y, z)_here = (x, z, y)_there`); centre-of-mass distances along the
//!   links from that file, cross offsets of a few mm dropped (assumed).
//! - wrist and roll inertias (assumed): that file has 1e-4 placeholders; uniform boxes of
//!   0.06 × 0.07 × 0.05 m and 0.10 × 0.06 × 0.04 m instead, centres of mass 0.02 m and 0.05 m
//!   along the tool axis.
//! - rotor inertia (assumed) 1.0e-6 kg·m² per motor, as in the planar preset; no friction.
use super::arm::{SpatialArm, SpatialBody, ToolFrame};
use super::object::{SpatialGrasp, SpatialObject};
use super::se3::{rpy_to_rotation, Mat3, Pose, Vec3};
use super::system::SpatialSystem;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Motor stall torque of the SCORBOT's 12 V DC motors, N·m (sourced).
pub const SCORBOT_STALL_TORQUE: f64 = 0.106;

fn box_inertia(m: f64, a: f64, b: f64, c: f64) -> Mat3 {
    let k = m / 12.0;
    Mat3::from_diagonal(&Vec3::new(
        k * (b * b + c * c),
        k * (a * a + c * c),
        k * (a * a + b * b),
    ))
}

/// Symmetric tensor from `(ixx, iyy, izz, ixy, ixz, iyz)`.
pub fn inertia_tensor(ixx: f64, iyy: f64, izz: f64, ixy: f64, ixz: f64, iyz: f64) -> Mat3 {
    Mat3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz)
}

#[allow(clippy::too_many_arguments)]
fn body(
    name: &str,
    joint: &str,
    parent: Option<usize>,
    origin: [f64; 3],
    axis: [f64; 3],
    mass: f64,
    com: [f64; 3],
    inertia: Mat3,
    gear: f64,
    limits: Option<[f64; 2]>,
) -> SpatialBody {
    SpatialBody {
        name: name.into(),
        joint_name: joint.into(),
        parent,
        origin: Pose::from_translation(origin),
        axis: Vec3::new(axis[0], axis[1], axis[2]),
        mass,
        com: Vec3::new(com[0], com[1], com[2]),
        inertia,
        gear_ratio: gear,
        rotor_inertia: 1.0e-6,
        friction: 0.0,
        coulomb: 0.0,
        coulomb_velocity: 0.01,
        limits,
        effort_limit: Some(SCORBOT_STALL_TORQUE * gear),
    }
}

/// The 5 bodies of the SCORBOT-ER VPlus (see the module doc for sources).
pub fn scorbot_er_vplus_bodies() -> Vec<SpatialBody> {
    let down = [0.0, -1.0, 0.0];
    vec![
        body(
            "body",
            "base",
            None,
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 1.0],
            4.641,
            [0.00907, -0.00106, 0.349 - 0.07918],
            inertia_tensor(
                0.058098396,
                0.058851358,
                0.031538128,
                -0.000241802,
                -0.000720646,
                0.000820705,
            ),
            127.1,
            Some([-155.0 * DEG, 155.0 * DEG]),
        ),
        body(
            "upper_arm",
            "shoulder",
            Some(0),
            [0.016, 0.0, 0.349],
            down,
            2.249,
            [0.1205, 0.0, 0.0],
            inertia_tensor(
                0.009020476,
                0.051409972,
                0.058795509,
                -0.002680841,
                0.001152136,
                -0.000000956,
            ),
            127.1,
            Some([-35.0 * DEG, 130.0 * DEG]),
        ),
        body(
            "forearm",
            "elbow",
            Some(1),
            [0.221, 0.0, 0.0],
            down,
            1.1913,
            [0.14132, 0.0, 0.0],
            inertia_tensor(
                0.005713218,
                0.051303852,
                0.055765142,
                -0.000002235,
                0.00060436,
                0.0,
            ),
            127.1,
            Some([-130.0 * DEG, 130.0 * DEG]),
        ),
        body(
            "wrist",
            "pitch",
            Some(2),
            [0.221, 0.0, 0.0],
            down,
            0.634,
            [0.02, 0.0, 0.0],
            box_inertia(0.634, 0.06, 0.07, 0.05),
            65.5,
            Some([-130.0 * DEG, 130.0 * DEG]),
        ),
        body(
            "gripper",
            "roll",
            Some(3),
            [0.0185, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            0.449,
            [0.05, 0.0, 0.0],
            box_inertia(0.449, 0.10, 0.06, 0.04),
            65.5,
            None,
        ),
    ]
}

/// Distance from the wrist pitch axis to the tool point, m (DH d5, sourced).
pub const SCORBOT_TOOL_LENGTH: f64 = 0.145125;

/// A SCORBOT-ER VPlus with its base at `base` (the floor point under joint 1).
pub fn scorbot_er_vplus(name: &str, base: Pose) -> SpatialArm {
    SpatialArm {
        name: name.into(),
        base,
        bodies: scorbot_er_vplus_bodies(),
        tool: ToolFrame {
            name: "tool".into(),
            body: 4,
            placement: Pose::from_translation([SCORBOT_TOOL_LENGTH - 0.0185, 0.0, 0.0]),
        },
    }
}

/// The paper's 3-D system: two SCORBOT-ER VPlus arms facing each other along x with their
/// shoulders at x = −1.1 m and x = +1.3 m, z = 0 (symmetric about the lemniscate's centre
/// x = 0.1 m, so each arm reaches 0.4–0.5 m along the path; the planar model's −1.0/+1.2 m would
/// need arm 2's elbow beyond its ±130° range at the start; the bases sit 0.349 m lower and
/// 0.016 m further out), the 5 kg bar 1.5 × 0.1 × 0.05 m with
/// `I = diag(0.00521, 0.1, 0.1)` kg·m² (I_yy = 0.1 given, I_xx of the uniform bar, I_zz assumed
/// equal to I_yy), grasped at its ends (arm 1's tool along +x, arm 2's along −x), g = 9.8 m/s²,
/// Baumgarte `K_p = 2500`, `K_d = 100`.
pub fn paper_3d_system() -> SpatialSystem {
    let arm1 = scorbot_er_vplus("arm1", Pose::from_translation([-1.116, 0.0, -0.349]));
    let arm2 = scorbot_er_vplus(
        "arm2",
        Pose::new(
            rpy_to_rotation([0.0, 0.0, std::f64::consts::PI]),
            Vec3::new(1.316, 0.0, -0.349),
        ),
    );
    let mass = 5.0;
    let size = [1.5, 0.1, 0.05];
    let ixx = mass / 12.0 * (size[1] * size[1] + size[2] * size[2]);
    SpatialSystem {
        arms: vec![arm1, arm2],
        object: SpatialObject {
            mass,
            inertia: Mat3::from_diagonal(&Vec3::new(ixx, 0.1, 0.1)),
            size,
        },
        grasps: vec![
            SpatialGrasp {
                offset: Pose::from_translation([-0.75, 0.0, 0.0]),
            },
            SpatialGrasp {
                offset: Pose::new(
                    rpy_to_rotation([0.0, 0.0, std::f64::consts::PI]),
                    Vec3::new(0.75, 0.0, 0.0),
                ),
            },
        ],
        gravity: 9.8,
        baumgarte_kp: 2500.0,
        baumgarte_kd: 100.0,
    }
}

/// Joint-angle guess for inverse kinematics of the paper's 3-D start pose `(0.15, 0, 0.1)`, elbow
/// up: arm 1 (reach 0.5 m) shoulder 49°, elbow −67°, pitch 18°; arm 2 (reach 0.4 m) 73°, −103°,
/// 30°; base and roll 0.
pub fn paper_3d_ik_guess() -> Vec<f64> {
    [
        0.0,
        49.0 * DEG,
        -67.0 * DEG,
        18.0 * DEG,
        0.0,
        0.0,
        73.0 * DEG,
        -103.0 * DEG,
        30.0 * DEG,
        0.0,
    ]
    .to_vec()
}
