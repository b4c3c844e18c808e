//! URDF import (urdf-rs): a robot description becomes a [`SpatialArm`] with a named tool frame.
//!
//! - The root link (the one no joint has as child) is the arm's base frame; the scenario places
//!   it in the world.
//! - `revolute` and `continuous` joints become bodies (limits from `<limit lower upper>` for
//!   `revolute`, none for `continuous`; `effort > 0` becomes the effort limit; `<dynamics
//!   damping>` the viscous and `friction` the Coulomb coefficient, smoothed with
//!   `ω_c = 0.1 rad/s`). Other joint types (prismatic, floating, planar) are refused.
//! - `fixed` joints are merged: a fixed child link's inertia is added to its nearest movable
//!   ancestor body (centres of mass combined, tensors moved by the parallel-axis theorem); links
//!   fixed to the base carry no dynamics and are dropped.
//! - The tool frame is the link named by the caller, attached to its nearest movable ancestor.
//! - The armature (reflected rotor inertia) of a joint is read from a comment
//!   `armature … of JOINT: VALUE kg m^2`, as [`spatial_arm_to_urdf`](super::urdf::spatial_arm_to_urdf)
//!   writes it (gear ratio 1, rotor inertia = VALUE); joints without one get 0.
use super::arm::{SpatialArm, SpatialBody, ToolFrame};
use super::se3::{skew, Mat3, Pose, Vec3};
use crate::error::ModelError;
use std::collections::HashMap;

fn pose(p: &urdf_rs::Pose) -> Pose {
    Pose::from_xyz_rpy(*p.xyz, *p.rpy)
}

fn err(msg: String) -> ModelError {
    ModelError::Unsupported(msg)
}

/// `(joint name, armature)` pairs from the comments of a URDF text.
pub fn armature_comments(text: &str) -> HashMap<String, f64> {
    let mut out = HashMap::new();
    let mut rest = text;
    while let Some(i) = rest.find("armature") {
        rest = &rest[i + "armature".len()..];
        let Some(end) = rest.find("kg m^2") else {
            break;
        };
        let seg = &rest[..end];
        if let Some(of) = seg.rfind(" of ") {
            let tail = &seg[of + 4..];
            if let Some(colon) = tail.rfind(':') {
                let name = tail[..colon].trim();
                if let Ok(v) = tail[colon + 1..].trim().parse::<f64>() {
                    if !name.is_empty() && !name.contains(char::is_whitespace) {
                        out.insert(name.to_string(), v);
                    }
                }
            }
        }
        rest = &rest[end..];
    }
    out
}

/// Parts of the inertia of one body: (mass, centre of mass, inertia about it), body frame.
type Part = (f64, Vec3, Mat3);

fn combine(parts: &[Part]) -> Option<Part> {
    let m: f64 = parts.iter().map(|p| p.0).sum();
    if m <= 0.0 {
        return None;
    }
    let c = parts.iter().fold(Vec3::zeros(), |a, p| a + p.1 * p.0) / m;
    let mut i = Mat3::zeros();
    for (mi, ci, ii) in parts {
        let d = skew(&(ci - c));
        i += ii - d * d * *mi;
    }
    Some((m, c, 0.5 * (i + i.transpose())))
}

/// Build an arm named `name` from URDF `text`, with the tool frame at link `tool_link`, placed at
/// `base` in the world.
pub fn arm_from_urdf(
    text: &str,
    name: &str,
    tool_link: &str,
    base: Pose,
) -> Result<SpatialArm, ModelError> {
    let robot =
        urdf_rs::read_from_string(text).map_err(|e| err(format!("not a valid URDF: {e}")))?;
    let armature = armature_comments(text);
    let links: HashMap<&str, &urdf_rs::Link> =
        robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
    let mut children: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
    let mut has_parent: HashMap<&str, ()> = HashMap::new();
    for j in &robot.joints {
        for l in [&j.parent.link, &j.child.link] {
            if !links.contains_key(l.as_str()) {
                return Err(err(format!(
                    "joint `{}` names a link `{l}` that does not exist",
                    j.name
                )));
            }
        }
        if has_parent.insert(j.child.link.as_str(), ()).is_some() {
            return Err(err(format!(
                "link `{}` has two parent joints (not a tree)",
                j.child.link
            )));
        }
        children.entry(j.parent.link.as_str()).or_default().push(j);
    }
    let roots: Vec<&str> = robot
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|l| !has_parent.contains_key(l))
        .collect();
    let [root] = roots.as_slice() else {
        return Err(err(format!(
            "a URDF arm needs exactly one root link, found {} ({})",
            roots.len(),
            roots.join(", ")
        )));
    };
    // Joints in file order, each as soon as its parent link is placed (so an exported file keeps
    // its body order); placed links carry (nearest movable ancestor, X_anc_link).
    let mut bodies: Vec<SpatialBody> = Vec::new();
    let mut parts: Vec<Vec<Part>> = Vec::new();
    let mut placed: HashMap<&str, (Option<usize>, Pose)> = HashMap::new();
    placed.insert(root, (None, Pose::identity()));
    let mut pending: Vec<&urdf_rs::Joint> = robot.joints.iter().collect();
    while !pending.is_empty() {
        let before = pending.len();
        let mut rest = Vec::new();
        for j in pending {
            let Some(&(anc, x_al)) = placed.get(j.parent.link.as_str()) else {
                rest.push(j);
                continue;
            };
            let origin = x_al.compose(&pose(&j.origin));
            let (child_anc, child_x) = match j.joint_type {
                urdf_rs::JointType::Fixed => (anc, origin),
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                    let a = Vec3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
                    let an = a.norm();
                    if !(an.is_finite() && an > 0.0) {
                        return Err(err(format!("joint `{}`: axis must be non-zero", j.name)));
                    }
                    let limits = if j.joint_type == urdf_rs::JointType::Revolute {
                        let (lo, hi) = (j.limit.lower, j.limit.upper);
                        (lo.is_finite() && hi.is_finite()).then_some([lo, hi])
                    } else {
                        None
                    };
                    let dynamics = j.dynamics.clone().unwrap_or(urdf_rs::Dynamics {
                        damping: 0.0,
                        friction: 0.0,
                    });
                    bodies.push(SpatialBody {
                        name: j.child.link.clone(),
                        joint_name: j.name.clone(),
                        parent: anc,
                        origin,
                        axis: a / an,
                        mass: 0.0,
                        com: Vec3::zeros(),
                        inertia: Mat3::zeros(),
                        gear_ratio: 1.0,
                        rotor_inertia: armature.get(&j.name).copied().unwrap_or(0.0),
                        friction: dynamics.damping,
                        coulomb: dynamics.friction,
                        coulomb_velocity: 0.1,
                        limits,
                        effort_limit: (j.limit.effort.is_finite() && j.limit.effort > 0.0)
                            .then_some(j.limit.effort),
                    });
                    parts.push(Vec::new());
                    (Some(bodies.len() - 1), Pose::identity())
                }
                ref other => {
                    return Err(err(format!(
                        "joint `{}` is {other:?}: only revolute, continuous and fixed joints are supported",
                        j.name
                    )))
                }
            };
            let child = j.child.link.as_str();
            placed.insert(child, (child_anc, child_x));
            if let Some(b) = child_anc {
                let inert = &links[child].inertial;
                if inert.mass.value > 0.0 {
                    let x_ai = child_x.compose(&pose(&inert.origin));
                    let i = &inert.inertia;
                    let ii = Mat3::new(
                        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
                    );
                    let r = x_ai.rotation;
                    parts[b].push((inert.mass.value, x_ai.translation, r * ii * r.transpose()));
                }
            }
        }
        if rest.len() == before {
            return Err(err(format!(
                "joint `{}` is not connected to the root link `{root}`",
                rest[0].name
            )));
        }
        pending = rest;
    }
    if bodies.is_empty() {
        return Err(err("the URDF has no revolute or continuous joint".into()));
    }
    for (b, p) in bodies.iter_mut().zip(&parts) {
        let Some((m, c, i)) = combine(p) else {
            return Err(err(format!(
                "link `{}` (with the links fixed to it) has no mass: every moving body needs one",
                b.name
            )));
        };
        b.mass = m;
        b.com = c;
        b.inertia = i;
    }
    let (anc, placement) = placed.get(tool_link).copied().ok_or_else(|| {
        err(format!(
            "tool frame `{tool_link}` is not a link of the URDF (links: {})",
            robot
                .links
                .iter()
                .map(|l| l.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ))
    })?;
    let Some(body) = anc else {
        return Err(err(format!(
            "tool frame `{tool_link}` is fixed to the base: it must sit on a moving link"
        )));
    };
    Ok(SpatialArm {
        name: name.to_string(),
        base,
        bodies,
        tool: ToolFrame {
            name: tool_link.to_string(),
            body,
            placement,
        },
    })
}
