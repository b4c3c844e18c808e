//! Random spatial trees and systems for the spatial witnesses, plus an independent forward
//! kinematics by the product of exponentials (Murray, Li, Sastry 1994, §3.2), written out from
//! the definitions rather than from the library's recursion.
use super::Rng;
use etcoop_model::spatial::algorithms::forward_kinematics::forward_kinematics;
use etcoop_model::spatial::algorithms::grasp_map::grasp_pose;
use etcoop_model::spatial::algorithms::jacobian::tool_jacobian;
use etcoop_model::spatial::se3::{rpy_to_rotation, so3_exp, Mat3, Pose, Vec3};
use etcoop_model::spatial::{
    SpatialArm, SpatialBody, SpatialGrasp, SpatialObject, SpatialSystem, ToolFrame,
};
use std::f64::consts::PI;

/// A random rotation (uniform enough for tests: random rpy).
pub fn random_rotation(rng: &mut Rng) -> Mat3 {
    rpy_to_rotation([
        rng.range(-PI, PI),
        rng.range(-PI / 2.0, PI / 2.0),
        rng.range(-PI, PI),
    ])
}

/// A random unit vector.
pub fn random_unit(rng: &mut Rng) -> Vec3 {
    loop {
        let v = Vec3::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
        );
        let n = v.norm();
        if n > 0.2 && n < 1.0 {
            return v / n;
        }
    }
}

/// A random physical inertia tensor: a box of sides 0.02–0.3 m of mass `m`, randomly rotated.
pub fn random_inertia(rng: &mut Rng, m: f64) -> Mat3 {
    let (a, b, c) = (
        rng.range(0.02, 0.3),
        rng.range(0.02, 0.3),
        rng.range(0.02, 0.3),
    );
    let d = Mat3::from_diagonal(&Vec3::new(
        m / 12.0 * (b * b + c * c),
        m / 12.0 * (a * a + c * c),
        m / 12.0 * (a * a + b * b),
    ));
    let r = random_rotation(rng);
    let i = r * d * r.transpose();
    0.5 * (i + i.transpose())
}

/// A random tree of `n` revolute bodies: parent of body j uniform among the earlier bodies (or the
/// base, with probability 1/(j+1)); random joint origins (rotation, translation ≤ 0.3 m), axes,
/// masses 0.2–3 kg, centres of mass ±0.1 m, full inertia tensors, gear 1–150, rotor inertia
/// 0–1e-5, viscous friction 0–0.5, Coulomb friction 0–0.3 N·m (smoothing 0.05 rad/s) on every
/// third joint; the tool on a random body at a random placement; random base pose.
pub fn random_tree(rng: &mut Rng, n: usize) -> SpatialArm {
    let mut bodies = Vec::with_capacity(n);
    for j in 0..n {
        let parent = if j == 0 {
            None
        } else {
            let p = rng.int(0, j);
            if p == j {
                None
            } else {
                Some(p)
            }
        };
        let mass = rng.range(0.2, 3.0);
        bodies.push(SpatialBody {
            name: format!("b{j}"),
            joint_name: format!("j{j}"),
            parent,
            origin: Pose::new(
                random_rotation(rng),
                Vec3::new(
                    rng.range(-0.3, 0.3),
                    rng.range(-0.3, 0.3),
                    rng.range(-0.3, 0.3),
                ),
            ),
            axis: random_unit(rng),
            mass,
            com: Vec3::new(
                rng.range(-0.1, 0.1),
                rng.range(-0.1, 0.1),
                rng.range(-0.1, 0.1),
            ),
            inertia: random_inertia(rng, mass),
            gear_ratio: rng.range(1.0, 150.0),
            rotor_inertia: rng.range(0.0, 1e-5),
            friction: rng.range(0.0, 0.5),
            coulomb: if j % 3 == 2 { rng.range(0.0, 0.3) } else { 0.0 },
            coulomb_velocity: 0.05,
            limits: None,
            effort_limit: None,
        });
    }
    SpatialArm {
        name: format!("tree{n}"),
        base: Pose::new(
            random_rotation(rng),
            Vec3::new(
                rng.range(-0.5, 0.5),
                rng.range(-0.5, 0.5),
                rng.range(-0.5, 0.5),
            ),
        ),
        bodies,
        tool: ToolFrame {
            name: "tool".into(),
            body: rng.int(0, n - 1),
            placement: Pose::new(
                random_rotation(rng),
                Vec3::new(
                    rng.range(-0.2, 0.2),
                    rng.range(-0.2, 0.2),
                    rng.range(-0.2, 0.2),
                ),
            ),
        },
    }
}

/// A random serial chain (parent = previous body) with the tool on the last body.
pub fn random_chain(rng: &mut Rng, n: usize) -> SpatialArm {
    let mut a = random_tree(rng, n);
    for j in 0..n {
        a.bodies[j].parent = if j == 0 { None } else { Some(j - 1) };
    }
    a.tool.body = n - 1;
    a
}

/// Trees with 1–7 bodies (serial chains every other case) plus the SCORBOT preset.
pub fn random_spatial_arm(rng: &mut Rng, case: usize) -> SpatialArm {
    if case.is_multiple_of(10) {
        return etcoop_model::spatial::presets::scorbot_er_vplus(
            "scorbot",
            Pose::new(random_rotation(rng), Vec3::new(0.1, -0.2, 0.3)),
        );
    }
    let n = rng.int(1, 7);
    if case.is_multiple_of(2) {
        random_chain(rng, n)
    } else {
        random_tree(rng, n)
    }
}

/// Independent forward kinematics by the product of exponentials: with the zero-configuration
/// world poses `X_j(0)` of every joint frame, the world twist of joint j is
/// `ξ_j = (−â_j × p_j, â_j)` and `X_Bj(q) = Π_{i ∈ path(j)} exp(ξ_i q_i) · X_j(0)`. Returns the
/// body poses and the tool pose.
pub fn poe_fk(arm: &SpatialArm, q: &[f64]) -> (Vec<Pose>, Pose) {
    let n = arm.dof();
    // Zero-configuration poses by plain composition of origins (no joint rotation).
    let mut zero = Vec::with_capacity(n);
    for b in &arm.bodies {
        let parent: Pose = match b.parent {
            Some(p) => zero[p],
            None => arm.base,
        };
        zero.push(parent.compose(&b.origin));
    }
    let exp_twist = |j: usize, th: f64| -> Pose {
        let x0: &Pose = &zero[j];
        let a = x0.rotation * arm.bodies[j].axis;
        let p = x0.translation;
        let r = so3_exp(&(a * th));
        // Rotation by th about the line through p along a: x ↦ R (x − p) + p.
        Pose::new(r, p - r * p)
    };
    let mut poses = Vec::with_capacity(n);
    for j in 0..n {
        let mut path = vec![j];
        let mut k = arm.bodies[j].parent;
        while let Some(p) = k {
            path.push(p);
            k = arm.bodies[p].parent;
        }
        let mut x = Pose::identity();
        for &i in path.iter().rev() {
            x = x.compose(&exp_twist(i, q[i]));
        }
        poses.push(x.compose(&zero[j]));
    }
    let tool = poses[arm.tool.body].compose(&arm.tool.placement);
    (poses, tool)
}

/// Tool pose of a spatial arm from the library.
pub fn tool_pose3(arm: &SpatialArm, q: &[f64]) -> Pose {
    let mut d = arm.data();
    forward_kinematics(arm, &mut d, q);
    d.tool_pose
}

/// A random system of `k` random serial chains with `dofs[i]` joints holding a random object,
/// at a configuration where every grasp holds exactly: each arm is drawn at a random q, and its
/// grasp offset is *defined* as `G_i = X_W_O⁻¹ X_W_Ei(q)`. Rejects arms with σ_min(J) < 0.05.
/// Returns the system, the object pose and q.
pub fn random_spatial_system(rng: &mut Rng, dofs: &[usize]) -> (SpatialSystem, Pose, Vec<f64>) {
    let x_o = Pose::new(
        random_rotation(rng),
        Vec3::new(
            rng.range(-0.3, 0.3),
            rng.range(-0.3, 0.3),
            rng.range(-0.3, 0.3),
        ),
    );
    let mut arms = Vec::new();
    let mut grasps = Vec::new();
    let mut q_all = Vec::new();
    for (i, &n) in dofs.iter().enumerate() {
        loop {
            let mut arm = random_chain(rng, n);
            arm.name = format!("arm{i}");
            let q = rng.vec(n, -PI, PI);
            let mut d = arm.data();
            forward_kinematics(&arm, &mut d, &q);
            tool_jacobian(&arm, &mut d);
            if etcoop_model::linalg::sigma_min(&d.jac) < 0.05 {
                continue;
            }
            let g = SpatialGrasp {
                offset: x_o.inverse().compose(&d.tool_pose),
            };
            let back = grasp_pose(&x_o, &g);
            assert!((back.translation - d.tool_pose.translation).norm() < 1e-12);
            arms.push(arm);
            grasps.push(g);
            q_all.extend_from_slice(&q);
            break;
        }
    }
    let mass = rng.range(0.5, 6.0);
    let sys = SpatialSystem {
        arms,
        object: SpatialObject {
            mass,
            inertia: random_inertia(rng, mass) + Mat3::identity() * 1e-3,
            size: [0.5, 0.1, 0.05],
        },
        grasps,
        gravity: 9.8,
        baumgarte_kp: 2500.0,
        baumgarte_kd: 100.0,
    };
    sys.validate().expect("random spatial system is valid");
    (sys, x_o, q_all)
}
