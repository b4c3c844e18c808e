//! The URDF importer (`arms[].urdf`, docs/scenarios.md): text → urdf-rs → [`arm_from_urdf`].
//!
//! Input: UTF-8 (lossy) text, the URDF itself with the tool frame at link `tool`, or a
//! generator line `%%gen KIND A B` followed by a fragment, which builds a large file from two
//! numbers the mutator changes:
//!
//! - `deep A`: `A` nested elements (after the fragment) inside `<robot>`;
//! - `deepvisual A`: `A` nested elements inside a link's `<visual>` of a valid arm;
//! - `chain A B` / `rchain A B`: a chain of `A` joints, every `B`-th revolute and the rest fixed,
//!   in file order / child-first, the fragment inside every joint (`<dynamics damping="nan"/>`);
//! - `star A B`: `A` links on the root, every `B`-th joint continuous;
//! - `links A`: a valid arm and `A` more empty links.
//!
//! `A` is capped at 200 000 and `B` is at least 1 (the generated files run past every limit of
//! docs/cli.md). Oracle: no panic (a stack overflow aborts the run); a rejected input gives a
//! one-line error of at most 1000 bytes; an accepted arm passes the model's validation, has at
//! most [`MAX_URDF_DOF`] joints, every parameter finite and every copied attribute within
//! [`MAX_MAGNITUDE`], and finite dynamics (mass matrix, gravity torque) at `q = 0`.
use crate::{Outcome, Target};
use etcoop_model::spatial::algorithms::crba::mass_matrix;
use etcoop_model::spatial::algorithms::forward_kinematics::forward_kinematics;
use etcoop_model::spatial::algorithms::gravity::gravity_torque;
use etcoop_model::spatial::presets::scorbot_er_vplus;
use etcoop_model::spatial::se3::Pose;
use etcoop_model::spatial::urdf::spatial_arm_to_urdf;
use etcoop_model::spatial::urdf_import::{arm_from_urdf, MAX_MAGNITUDE, MAX_URDF_DOF};
use etcoop_model::spatial::SpatialArm;
use std::fmt::Write;

/// The target.
pub const TARGET: Target = Target {
    name: "urdf",
    seeds,
    dictionary: DICTIONARY,
    run,
};

const DICTIONARY: &[&str] = &[
    "<",
    ">",
    "/>",
    "</",
    "\"",
    "'",
    "=",
    " ",
    "<x>",
    "</x>",
    "<!--",
    "-->",
    "<![CDATA[",
    "]]>",
    "<?xml version=\"1.0\"?>",
    "<!DOCTYPE robot>",
    "&amp;",
    "&#10;",
    "&lt;",
    "<robot name=\"r\">",
    "<robot name=\"r\" version=\"1.2\">",
    "</robot>",
    "<link name=\"tool\"/>",
    "<link name=\"a\">",
    "</link>",
    "<inertial>",
    "</inertial>",
    "<mass value=\"1e300\"/>",
    "<inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/>",
    "<origin xyz=\"0 0 nan\" rpy=\"0 0 0\"/>",
    "<origin quat_xyzw=\"0 0 0 nan\"/>",
    "<joint name=\"j\" type=\"revolute\">",
    "<joint name=\"j\" type=\"continuous\">",
    "<joint name=\"j\" type=\"fixed\">",
    "<joint name=\"j\" type=\"prismatic\">",
    "</joint>",
    "<parent link=\"a\"/>",
    "<child link=\"tool\"/>",
    "<axis xyz=\"0 0 0\"/>",
    "<limit lower=\"nan\" upper=\"1\" effort=\"1\" velocity=\"1\"/>",
    "<limit lower=\"-inf\" upper=\"inf\" effort=\"inf\" velocity=\"1\"/>",
    "<dynamics damping=\"1e300\" friction=\"-1\"/>",
    "<mimic joint=\"j\"/>",
    "<visual><geometry><box size=\"1 1 1\"/></geometry></visual>",
    "armature (reflected rotor inertia) of j: nan kg m^2",
    "%%gen deep 20000 0\n",
    "%%gen deepvisual 100 0\n",
    "%%gen chain 3000 1\n",
    "%%gen rchain 20000 1\n",
    "%%gen star 600 2\n",
    "%%gen links 600 0\n",
    "\u{0}",
    "\u{feff}",
    "é",
    "\r\n",
];

fn seeds() -> Vec<Vec<u8>> {
    let arm = scorbot_er_vplus("arm1", Pose::identity());
    let text = spatial_arm_to_urdf(&arm);
    let mut v = vec![text.into_bytes()];
    for g in [
        "%%gen deep 20000 0\n",
        "%%gen deep 63 0\n",
        "%%gen deepvisual 59 0\n",
        "%%gen deepvisual 30000 0\n",
        "%%gen chain 3000 1\n",
        "%%gen chain 64 1\n<dynamics damping=\"0.1\" friction=\"0.01\"/>",
        "%%gen chain 511 8\n",
        "%%gen rchain 20000 1\n",
        "%%gen rchain 511 8\n<limit lower=\"-1\" upper=\"1\" effort=\"5\" velocity=\"1\"/>",
        "%%gen rchain 40 3\n<dynamics damping=\"nan\"/>",
        "%%gen star 600 2\n",
        "%%gen star 60 1\n",
        "%%gen links 509 0\n",
        "%%gen links 600 0\n",
    ] {
        v.push(g.as_bytes().to_vec());
    }
    v
}

const INERTIAL: &str = r#"<inertial><origin xyz="0 0 0.1" rpy="0 0 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>"#;

/// Link `k` of a generated file (`tool` for the last one).
fn link_name(k: usize, last: usize) -> String {
    if k == last {
        "tool".into()
    } else {
        format!("l{k}")
    }
}

fn joint(s: &mut String, k: usize, kind: &str, parent: &str, child: &str, fragment: &str) {
    let _ = write!(
        s,
        r#"<joint name="j{k}" type="{kind}"><origin xyz="0 0 0.1"/><parent link="{parent}"/><child link="{child}"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="10" velocity="1"/>{fragment}</joint>"#
    );
}

/// Largest text a generator builds (bytes): four times the importer's size limit, so the size
/// check is exercised while a large `A` times a large fragment cannot make the harness itself
/// build gigabytes (which the watchdog would report as a hang of the importer).
const GEN_CAP: usize = 4 << 20;

/// Expand a `%%gen` input; `None` if the input is plain text.
fn generate(text: &str) -> Option<String> {
    let rest = text.strip_prefix("%%gen ")?;
    let (head, fragment) = rest.split_once('\n').unwrap_or((rest, ""));
    let mut words = head.split_whitespace();
    let kind = words.next().unwrap_or("");
    let mut num = || {
        words
            .next()
            .and_then(|w| w.parse::<u64>().ok())
            .unwrap_or(1)
            .min(200_000) as usize
    };
    let (a, b) = (num(), num().max(1));
    let mut s = String::from("<robot name=\"gen\">");
    match kind {
        "deep" => {
            s.push_str(fragment);
            s.push_str(&"<x>".repeat(a));
            s.push_str(&"</x>".repeat(a));
        }
        "deepvisual" => {
            let _ = write!(
                s,
                r#"<link name="base"/><link name="tool">{INERTIAL}<visual><geometry><box size="1 1 1"/></geometry>{}{fragment}{}</visual></link>"#,
                "<v>".repeat(a),
                "</v>".repeat(a)
            );
            joint(&mut s, 0, "revolute", "base", "tool", "");
        }
        "chain" | "rchain" => {
            for k in 0..=a {
                if s.len() > GEN_CAP {
                    break;
                }
                let name = link_name(k, a);
                if k == 0 {
                    let _ = write!(s, r#"<link name="{name}"/>"#);
                } else {
                    let _ = write!(s, r#"<link name="{name}">{INERTIAL}</link>"#);
                }
            }
            let order: Box<dyn Iterator<Item = usize>> = if kind == "chain" {
                Box::new(0..a)
            } else {
                Box::new((0..a).rev())
            };
            for k in order {
                if s.len() > GEN_CAP {
                    break;
                }
                let kind = if k % b == 0 { "revolute" } else { "fixed" };
                let (p, c) = (link_name(k, a), link_name(k + 1, a));
                joint(&mut s, k, kind, &p, &c, fragment);
            }
        }
        "star" => {
            s.push_str(r#"<link name="base"/>"#);
            for k in 0..a.max(1) {
                if s.len() > GEN_CAP {
                    break;
                }
                let name = if k == 0 {
                    "tool".into()
                } else {
                    format!("l{k}")
                };
                let _ = write!(s, r#"<link name="{name}">{INERTIAL}</link>"#);
                let kind = if k % b == 0 { "continuous" } else { "fixed" };
                joint(&mut s, k, kind, "base", &name, fragment);
            }
        }
        "links" => {
            let _ = write!(
                s,
                r#"<link name="base"/><link name="tool">{INERTIAL}</link>"#
            );
            joint(&mut s, 0, "revolute", "base", "tool", fragment);
            for k in 0..a {
                if s.len() > GEN_CAP {
                    break;
                }
                let _ = write!(s, r#"<link name="x{k}"/>"#);
            }
        }
        _ => s.push_str(fragment),
    }
    s.push_str("</robot>");
    Some(s)
}

/// What an accepted arm must satisfy; `Err` names the broken promise.
fn check_arm(arm: &SpatialArm) -> Result<(), String> {
    arm.validate("arm")
        .map_err(|e| format!("accepted an arm the model rejects: {e}"))?;
    if arm.dof() == 0 || arm.dof() > MAX_URDF_DOF {
        return Err(format!("accepted {} movable joints", arm.dof()));
    }
    for b in &arm.bodies {
        let mut all = vec![b.mass, b.rotor_inertia, b.friction, b.coulomb, b.gear_ratio];
        all.extend(b.com.iter().chain(b.inertia.iter()).chain(b.axis.iter()));
        all.extend(b.origin.rotation.iter().chain(b.origin.translation.iter()));
        all.extend(b.limits.into_iter().flatten());
        all.extend(b.effort_limit);
        if let Some(v) = all.iter().find(|v| !v.is_finite()) {
            return Err(format!("body `{}` has a non-finite parameter {v}", b.name));
        }
        let copied = [b.rotor_inertia, b.friction, b.coulomb]
            .into_iter()
            .chain(b.limits.into_iter().flatten())
            .chain(b.effort_limit);
        for v in copied {
            if v.abs() > MAX_MAGNITUDE {
                return Err(format!(
                    "body `{}` has {v:e} beyond the magnitude limit",
                    b.name
                ));
            }
        }
    }
    let mut d = arm.data();
    let q = vec![0.0; arm.dof()];
    forward_kinematics(arm, &mut d, &q);
    mass_matrix(arm, &mut d);
    gravity_torque(arm, &mut d, 9.81);
    if d.mass
        .iter()
        .chain(d.gravity.iter())
        .any(|v| !v.is_finite())
    {
        return Err("non-finite mass matrix or gravity torque at q = 0".into());
    }
    Ok(())
}

fn run(input: &[u8]) -> Result<Outcome, String> {
    let raw = String::from_utf8_lossy(input);
    let text = generate(&raw).unwrap_or_else(|| raw.into_owned());
    match arm_from_urdf(&text, "fuzz", "tool", Pose::identity()) {
        Err(e) => {
            let m = e.to_string();
            if m.is_empty() || m.contains('\n') || m.len() > 1000 {
                return Err(format!("bad error message: {m:?}"));
            }
            Ok(Outcome::Rejected)
        }
        Ok(arm) => check_arm(&arm).map(|()| Outcome::Accepted),
    }
}
