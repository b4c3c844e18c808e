//! Writes URDF files of a few arms (the paper preset's two arms and seeded random arms with 2–5
//! joints, non-zero perpendicular centre of mass, link offsets, base angle, tool offset, friction)
//! and, for each, etcoop's `M`, `C`, `C q̇`, `G`, tool pose and tool Jacobian at a few
//! configurations, as JSON. `tools/urdf-check/check_urdf.py` loads the URDFs in Pinocchio and
//! compares.
//!
//! Usage: `cargo run -p etcoop-model --example urdf_dump -- [OUT_DIR]` (default
//! `target/urdf-check`); writes `OUT_DIR/<arm>.urdf` and `OUT_DIR/manifest.json`.
use etcoop_model::algorithms::coriolis::coriolis_matrix;
use etcoop_model::algorithms::crba::mass_matrix;
use etcoop_model::algorithms::forward_kinematics::update_kinematics;
use etcoop_model::algorithms::gravity::gravity_torque;
use etcoop_model::algorithms::jacobian::tool_jacobian;
use etcoop_model::presets::paper_system;
use etcoop_model::urdf::arm_to_urdf;
use etcoop_model::{ArmModel, Elbow, Link};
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
}

fn random_arm(rng: &mut Rng, n: usize) -> ArmModel {
    let links = (0..n)
        .map(|_| {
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
                coulomb: 0.0,
                coulomb_velocity: etcoop_model::arm::DEFAULT_COULOMB_VELOCITY,
            }
        })
        .collect();
    ArmModel {
        name: format!("random{n}"),
        base: [rng.range(-0.5, 0.5), rng.range(-0.5, 0.5)],
        base_angle: rng.range(-PI, PI),
        links,
        tool_offset: [rng.range(0.05, 0.2), rng.range(-0.05, 0.05)],
        tool_angle: rng.range(-PI, PI),
        elbow: Elbow::Up,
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
        .unwrap_or_else(|| "target/urdf-check".into());
    std::fs::create_dir_all(&out)?;
    let sys = paper_system();
    let g = sys.gravity;
    let mut rng = Rng(0x0DF);
    let mut arms = sys.arms.clone();
    for n in 2..=5 {
        arms.push(random_arm(&mut rng, n));
    }
    let mut entries = Vec::new();
    for arm in &arms {
        arm.validate("arm").expect("valid arm");
        let n = arm.dof();
        let file = format!("{}.urdf", arm.name);
        std::fs::write(format!("{out}/{file}"), arm_to_urdf(arm))?;
        let mut configs = Vec::new();
        for c in 0..5 {
            let (q, v): (Vec<f64>, Vec<f64>) = if c == 0 {
                (vec![0.0; n], vec![0.0; n])
            } else {
                (
                    (0..n).map(|_| rng.range(-PI, PI)).collect(),
                    (0..n).map(|_| rng.range(-2.0, 2.0)).collect(),
                )
            };
            let mut d = arm.data();
            update_kinematics(arm, &mut d, &q, &v);
            tool_jacobian(arm, &mut d);
            mass_matrix(arm, &mut d);
            coriolis_matrix(arm, &mut d);
            gravity_torque(arm, &mut d, g);
            let cv = &d.coriolis * DVector::from_column_slice(&v);
            configs.push(json!({
                "q": q, "v": v,
                "M": mat(&d.mass), "C": mat(&d.coriolis),
                "Cv": cv.as_slice(), "G": d.gravity.as_slice(),
                "tool_pose": d.tool_pose, "J": mat(&d.jac),
            }));
        }
        entries.push(json!({
            "name": arm.name, "urdf": file, "dof": n, "gravity": g,
            "armature": arm.links.iter().map(|l| l.reflected_inertia()).collect::<Vec<_>>(),
            "damping": arm.links.iter().map(|l| l.friction).collect::<Vec<_>>(),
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
