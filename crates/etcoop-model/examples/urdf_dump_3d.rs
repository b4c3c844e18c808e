//! Writes URDF files of spatial arms (the paper-3d SCORBOT-ER VPlus arms and seeded random
//! trees with full inertia tensors, random joint axes and origins, armature and damping) and, for
//! each, etcoop's `M`, `C`, `C q̇`, `G`, tool pose, 6 × n tool Jacobian and `J̇q̇` at a few
//! configurations, as JSON. `tools/urdf-check/check_urdf.py compare-3d` loads the URDFs in
//! Pinocchio (and MuJoCo) and compares.
//!
//! Usage: `cargo run -p etcoop-model --example urdf_dump_3d -- [OUT_DIR]` (default
//! `target/urdf-check-3d`); writes `OUT_DIR/<arm>.urdf` and `OUT_DIR/manifest.json`.
use etcoop_model::spatial::algorithms::coriolis::coriolis_matrix;
use etcoop_model::spatial::algorithms::crba::mass_matrix;
use etcoop_model::spatial::algorithms::forward_kinematics::update_kinematics;
use etcoop_model::spatial::algorithms::gravity::gravity_torque;
use etcoop_model::spatial::algorithms::jacobian::tool_jacobian;
use etcoop_model::spatial::algorithms::jacobian_derivative::tool_jacobian_derivative;
use etcoop_model::spatial::presets::paper_3d_system;
use etcoop_model::spatial::se3::{rpy_to_rotation, Mat3, Pose, Vec3};
use etcoop_model::spatial::urdf::spatial_arm_to_urdf;
use etcoop_model::spatial::{SpatialArm, SpatialBody, ToolFrame};
use nalgebra::{DMatrix, DVector};
use serde_json::{json, Value};
use std::f64::consts::PI;

/// SplitMix64 (deterministic).
struct Rng(u64);
impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.unit()
    }
    fn rot(&mut self) -> Mat3 {
        rpy_to_rotation([
            self.range(-PI, PI),
            self.range(-1.5, 1.5),
            self.range(-PI, PI),
        ])
    }
    fn vec(&mut self, a: f64) -> Vec3 {
        Vec3::new(self.range(-a, a), self.range(-a, a), self.range(-a, a))
    }
}

/// A random tree: body j's parent is j − 1 except every third body, which hangs off body 0.
fn random_tree(rng: &mut Rng, n: usize, k: usize) -> SpatialArm {
    let bodies = (0..n)
        .map(|j| {
            let m = rng.range(0.2, 3.0);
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
            let r = rng.rot();
            let i = r * d * r.transpose();
            let axis = rng.vec(1.0).normalize();
            SpatialBody {
                name: format!("link{}", j + 1),
                joint_name: format!("joint{}", j + 1),
                parent: match j {
                    0 => None,
                    _ if j % 3 == 0 => Some(0),
                    _ => Some(j - 1),
                },
                origin: Pose::new(rng.rot(), rng.vec(0.3)),
                axis,
                mass: m,
                com: rng.vec(0.1),
                inertia: 0.5 * (i + i.transpose()),
                gear_ratio: rng.range(1.0, 150.0),
                rotor_inertia: rng.range(0.0, 1e-5),
                friction: rng.range(0.0, 0.5),
                coulomb: 0.0,
                coulomb_velocity: 0.1,
                limits: if j % 2 == 0 { Some([-2.5, 2.5]) } else { None },
                effort_limit: Some(10.0),
            }
        })
        .collect();
    SpatialArm {
        name: format!("tree{k}_{n}"),
        base: Pose::new(rng.rot(), rng.vec(0.5)),
        bodies,
        tool: ToolFrame {
            name: "tool".into(),
            body: n - 1,
            placement: Pose::new(rng.rot(), rng.vec(0.2)),
        },
    }
}

fn mat(m: &DMatrix<f64>) -> Value {
    json!((0..m.nrows())
        .map(|r| (0..m.ncols()).map(|c| m[(r, c)]).collect::<Vec<_>>())
        .collect::<Vec<_>>())
}

fn main() -> std::io::Result<()> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "target/urdf-check-3d".into());
    std::fs::create_dir_all(&out)?;
    let sys = paper_3d_system();
    let g = sys.gravity;
    let mut rng = Rng(0x3D3D);
    let mut arms = sys.arms.clone();
    for (k, n) in [2usize, 4, 5, 7].into_iter().enumerate() {
        arms.push(random_tree(&mut rng, n, k));
    }
    let mut entries = Vec::new();
    for arm in &arms {
        arm.validate("arm").expect("valid arm");
        let n = arm.dof();
        let file = format!("{}.urdf", arm.name);
        std::fs::write(format!("{out}/{file}"), spatial_arm_to_urdf(arm))?;
        let mut configs = Vec::new();
        for c in 0..6 {
            let (q, v): (Vec<f64>, Vec<f64>) = if c == 0 {
                (vec![0.0; n], vec![0.0; n])
            } else {
                (
                    arm.bodies
                        .iter()
                        .map(|b| match b.limits {
                            Some([lo, hi]) => rng.range(lo, hi),
                            None => rng.range(-PI, PI),
                        })
                        .collect(),
                    (0..n).map(|_| rng.range(-2.0, 2.0)).collect(),
                )
            };
            let mut d = arm.data();
            update_kinematics(arm, &mut d, &q, &v);
            tool_jacobian(arm, &mut d);
            tool_jacobian_derivative(arm, &mut d, &v);
            mass_matrix(arm, &mut d);
            coriolis_matrix(arm, &mut d);
            gravity_torque(arm, &mut d, g);
            let cv = &d.coriolis * DVector::from_column_slice(&v);
            let t = d.tool_pose;
            let r = t.rotation;
            configs.push(json!({
                "q": q, "v": v,
                "M": mat(&d.mass), "C": mat(&d.coriolis),
                "Cv": cv.as_slice(), "G": d.gravity.as_slice(),
                "tool_position": [t.translation.x, t.translation.y, t.translation.z],
                "tool_rotation": (0..3).map(|i| (0..3).map(|j| r[(i, j)]).collect::<Vec<_>>()).collect::<Vec<_>>(),
                "J": mat(&d.jac), "Jdot_qd": d.jdot_qd,
            }));
        }
        entries.push(json!({
            "name": arm.name, "urdf": file, "dof": n, "gravity": g, "tool": arm.tool.name,
            "joints": arm.bodies.iter().map(|b| b.joint_name.clone()).collect::<Vec<_>>(),
            "armature": arm.bodies.iter().map(|b| b.reflected_inertia()).collect::<Vec<_>>(),
            "damping": arm.bodies.iter().map(|b| b.friction).collect::<Vec<_>>(),
            "configs": configs,
        }));
    }
    let manifest = json!({ "gravity": g, "arms": entries });
    std::fs::write(
        format!("{out}/manifest.json"),
        serde_json::to_string_pretty(&manifest).unwrap(),
    )?;
    println!("wrote {} arms to {out}", arms.len());
    Ok(())
}
