//! Built-in parameter sets (paper-scenario.md).
//!
//! `scorbot_planar_3r`: SCORBOT-ER geometry (public ER-4u data) reduced to the shoulder–elbow–
//! wrist-pitch plane: link lengths (0.221, 0.221, 0.145) m; **assumed** masses (1.5, 1.2, 0.5) kg,
//! centre of mass at mid-link, uniform-rod inertia `m l²/12`; gear ratios (127.1, 127.1, 65.5);
//! **assumed** rotor inertia 1.0e-6 kg·m²; no friction. The paper's Table I is missing, so the
//! masses and rotor inertias are assumptions (every one is a scenario parameter).
use crate::arm::{ArmModel, Elbow, Link};
use crate::object::{Grasp, ObjectModel};
use crate::system::SystemModel;

/// Link parameters of the planar SCORBOT preset.
pub fn scorbot_planar_links() -> Vec<Link> {
    vec![
        Link::rod(0.221, 1.5, 127.1, 1.0e-6),
        Link::rod(0.221, 1.2, 127.1, 1.0e-6),
        Link::rod(0.145, 0.5, 65.5, 1.0e-6),
    ]
}

/// A planar SCORBOT-based 3R arm with its base at `(x, z)`.
pub fn scorbot_planar_3r(name: &str, base: [f64; 2], elbow: Elbow) -> ArmModel {
    ArmModel {
        name: name.to_string(),
        base,
        base_angle: 0.0,
        links: scorbot_planar_links(),
        tool_offset: [0.145, 0.0],
        tool_angle: 0.0,
        elbow,
    }
}

/// The paper's two-arm system: bases at x = −1.0 m and x = +1.2 m, a 1.5 m, 5 kg bar
/// (I = 0.1 kg·m²) held at its ends, arm 1 tool pointing +x (elbow up), arm 2 tool pointing −x
/// (elbow down), g = 9.8 m/s², Baumgarte gains `K_p = 2500`, `K_d = 100` (critically damped at 50 rad/s).
pub fn paper_system() -> SystemModel {
    SystemModel {
        arms: vec![
            scorbot_planar_3r("arm1", [-1.0, 0.0], Elbow::Down),
            scorbot_planar_3r("arm2", [1.2, 0.0], Elbow::Down),
        ],
        object: ObjectModel {
            mass: 5.0,
            inertia: 0.1,
            length: 1.5,
            height: 0.05,
        },
        grasps: vec![
            Grasp {
                point: [-0.75, 0.0],
                angle: 0.0,
            },
            Grasp {
                point: [0.75, 0.0],
                angle: std::f64::consts::PI,
            },
        ],
        gravity: 9.8,
        baumgarte_kp: 2500.0,
        baumgarte_kd: 100.0,
    }
}
