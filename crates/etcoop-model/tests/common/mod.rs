//! Shared helpers of the verification suite: a seeded random generator, random arm and system
//! models, an independent reference forward kinematics, and small matrix comparisons.
//!
//! Every test draws its models from [`Rng`] with a fixed seed, so a failure is reproducible by
//! its seed and case index (both are printed in the assertion messages).
#![allow(dead_code)]

pub mod spatial;

use etcoop_model::algorithms::forward_kinematics::forward_kinematics;
use etcoop_model::algorithms::grasp_map::grasp_pose;
use etcoop_model::{ArmModel, Elbow, Grasp, Link, ObjectModel, SystemModel};
use nalgebra::DMatrix;
use std::f64::consts::PI;

/// Number of random cases per property (each case is one model and one state).
pub const CASES: usize = 200;

/// SplitMix64: tiny, deterministic, good enough for test-case generation.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// Generator with a fixed seed.
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    /// Next raw 64-bit value.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [a, b).
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.unit()
    }

    /// Uniform integer in [a, b] (inclusive).
    pub fn int(&mut self, a: usize, b: usize) -> usize {
        a + (self.next_u64() % (b - a + 1) as u64) as usize
    }

    /// Uniform sign.
    pub fn sign(&mut self) -> f64 {
        if self.next_u64() & 1 == 0 {
            1.0
        } else {
            -1.0
        }
    }

    /// A vector with entries uniform in [a, b).
    pub fn vec(&mut self, n: usize, a: f64, b: f64) -> Vec<f64> {
        (0..n).map(|_| self.range(a, b)).collect()
    }
}

/// A random link: length 0.1–0.4 m, mass 0.2–3 kg, centre of mass anywhere along the link with a
/// perpendicular component up to ±0.05 m, inertia 1e-4–0.05 kg m², gear ratio 1–150, rotor
/// inertia 0–1e-5 kg m² (reflected up to ≈0.2 kg m²), viscous friction 0–0.5 N m s, Coulomb friction 0–1 N m with velocity scale 0.01–0.1 rad/s,
/// offset ±π.
pub fn random_link(rng: &mut Rng) -> Link {
    let length = rng.range(0.1, 0.4);
    Link {
        length,
        offset: rng.range(-PI, PI),
        mass: rng.range(0.2, 3.0),
        com: [rng.range(0.0, 1.0) * length, rng.range(-0.05, 0.05)],
        inertia: rng.range(1e-4, 0.05),
        gear_ratio: rng.range(1.0, 150.0),
        rotor_inertia: rng.range(0.0, 1e-5),
        friction: rng.range(0.0, 0.5),
        coulomb: rng.range(0.0, 1.0),
        coulomb_velocity: rng.range(0.01, 0.1),
    }
}

/// A random arm with `n` joints: random links, base anywhere in ±0.5 m, base angle ±π, tool
/// offset (0.05–0.2, ±0.05) m, tool angle ±π.
pub fn random_arm(rng: &mut Rng, n: usize) -> ArmModel {
    ArmModel {
        name: format!("random{n}"),
        base: [rng.range(-0.5, 0.5), rng.range(-0.5, 0.5)],
        base_angle: rng.range(-PI, PI),
        links: (0..n).map(|_| random_link(rng)).collect(),
        tool_offset: [rng.range(0.05, 0.2), rng.range(-0.05, 0.05)],
        tool_angle: rng.range(-PI, PI),
        elbow: if rng.sign() > 0.0 {
            Elbow::Up
        } else {
            Elbow::Down
        },
    }
}

/// A random arm with 2–5 joints.
pub fn random_arm_any(rng: &mut Rng) -> ArmModel {
    let n = rng.int(2, 5);
    random_arm(rng, n)
}

/// A random joint configuration (±π) and velocity (±2 rad/s) and acceleration (±5 rad/s²).
pub fn random_state(rng: &mut Rng, n: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    (
        rng.vec(n, -PI, PI),
        rng.vec(n, -2.0, 2.0),
        rng.vec(n, -5.0, 5.0),
    )
}

/// (joint positions, centre-of-mass positions, absolute link angles, tool pose).
pub type ReferenceFk = (Vec<[f64; 2]>, Vec<[f64; 2]>, Vec<f64>, [f64; 3]);

/// Independent reference forward kinematics (written out from the definitions in `arm.rs`, not
/// from the library's loop): returns (joint positions, centre-of-mass positions, absolute link
/// angles, tool pose).
pub fn reference_fk(arm: &ArmModel, q: &[f64]) -> ReferenceFk {
    let n = arm.dof();
    let mut joints = Vec::with_capacity(n);
    let mut coms = Vec::with_capacity(n);
    let mut thetas = Vec::with_capacity(n);
    let (mut x, mut z) = (arm.base[0], arm.base[1]);
    let mut th = arm.base_angle;
    for (j, l) in arm.links.iter().enumerate() {
        th += l.offset + q[j];
        let (s, c) = th.sin_cos();
        joints.push([x, z]);
        thetas.push(th);
        coms.push([
            x + c * l.com[0] - s * l.com[1],
            z + s * l.com[0] + c * l.com[1],
        ]);
        if j + 1 < n {
            x += l.length * c;
            z += l.length * s;
        }
    }
    let (s, c) = th.sin_cos();
    let t = arm.tool_offset;
    let tool = [
        x + c * t[0] - s * t[1],
        z + s * t[0] + c * t[1],
        th + arm.tool_angle,
    ];
    (joints, coms, thetas, tool)
}

/// Library tool pose at `q` (allocates its own scratch).
pub fn tool_pose(arm: &ArmModel, q: &[f64]) -> [f64; 3] {
    let mut d = arm.data();
    forward_kinematics(arm, &mut d, q);
    d.tool_pose
}

/// `q + h v`.
pub fn axpy(q: &[f64], h: f64, v: &[f64]) -> Vec<f64> {
    q.iter().zip(v).map(|(a, b)| a + h * b).collect()
}

/// Max-abs entry of `a − b`.
pub fn max_abs_diff(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    assert_eq!(a.shape(), b.shape());
    (a - b).abs().max()
}

/// Max-abs entry of `a − b` for slices.
pub fn max_abs_diff_slice(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Max-abs entry of a matrix (at least `floor`, for relative tolerances).
pub fn scale(a: &DMatrix<f64>, floor: f64) -> f64 {
    a.abs().max().max(floor)
}

/// A random system of `k` arms with `n_i` joints each (from `dofs`) holding a random object, in
/// a configuration where every grasp is exactly satisfied: each arm is drawn at a random joint
/// configuration and then its base is placed (rotated and translated) so that its tool pose is
/// the grasp pose of the object at `xo`. Returns the system, `xo` and the stacked `q` it was
/// built at (for 3R arms `grasp_configuration` may return the other elbow branch).
pub fn random_system(rng: &mut Rng, dofs: &[usize]) -> (SystemModel, [f64; 3], Vec<f64>) {
    let xo = [
        rng.range(-0.3, 0.3),
        rng.range(-0.3, 0.3),
        rng.range(-0.5, 0.5),
    ];
    let k = dofs.len();
    let mut arms = Vec::with_capacity(k);
    let mut grasps = Vec::with_capacity(k);
    let mut q_all = Vec::new();
    for (i, &n) in dofs.iter().enumerate() {
        // Grasp points spread around the object centre.
        let ang = 2.0 * PI * i as f64 / k as f64 + rng.range(-0.3, 0.3);
        let r = rng.range(0.1, 0.4);
        let grasp = Grasp {
            point: [r * ang.cos(), r * ang.sin()],
            angle: rng.range(-PI, PI),
        };
        let target = grasp_pose(xo, &grasp);
        loop {
            let mut arm = random_arm(rng, n);
            arm.name = format!("arm{i}");
            // Keep joint 2 (the elbow of a 3R arm) away from the stretched/folded singularity.
            let q: Vec<f64> = (0..n)
                .map(|j| {
                    if j == 1 {
                        rng.sign() * rng.range(0.4, PI - 0.4)
                    } else {
                        rng.range(-PI, PI)
                    }
                })
                .collect();
            // Rotate the whole arm about its base by δ so the tool angle matches, then translate.
            arm.base = [0.0, 0.0];
            arm.base_angle = 0.0;
            let t0 = tool_pose(&arm, &q);
            let delta = target[2] - t0[2];
            arm.base_angle = delta;
            let t1 = tool_pose(&arm, &q);
            arm.base = [target[0] - t1[0], target[1] - t1[1]];
            let t2 = tool_pose(&arm, &q);
            assert!(max_abs_diff_slice(&t2[..2], &target[..2]) < 1e-12);
            // Reject near-singular draws (the closed-chain system needs σ_min(J) well above 0).
            let mut d = arm.data();
            forward_kinematics(&arm, &mut d, &q);
            etcoop_model::algorithms::jacobian::tool_jacobian(&arm, &mut d);
            if etcoop_model::linalg::sigma_min(&d.jac) > 0.05 {
                arms.push(arm);
                q_all.extend_from_slice(&q);
                break;
            }
        }
        grasps.push(grasp);
    }
    let sys = SystemModel {
        arms,
        object: ObjectModel {
            mass: rng.range(0.5, 6.0),
            inertia: rng.range(0.01, 0.3),
            length: 0.5,
            height: 0.05,
        },
        grasps,
        gravity: 9.8,
        baumgarte_kp: 2500.0,
        baumgarte_kd: 100.0,
    };
    sys.validate().expect("random system is valid");
    (sys, xo, q_all)
}
