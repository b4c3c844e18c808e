//! URDF export of one spatial arm, so Pinocchio, MuJoCo or RViz can load it unchanged and
//! reproduce `M`, `C`, `G`, the tool pose and the tool Jacobian (checked by
//! `tools/urdf-check/check_urdf.py compare-3d`).
//!
//! Mapping (the model is URDF-shaped, so it is one to one): a `world` link; a fixed joint to the
//! `base_link` at the base pose; per body a link (inertial: `origin` = centre of mass, `rpy = 0`,
//! mass, the full inertia tensor in the body frame) and its joint (`revolute` with
//! `<limit lower upper effort velocity>` when the joint has position limits, else `continuous`
//! with `<limit effort velocity>`; `origin` = the joint frame in the parent's frame; `axis`;
//! `<dynamics damping = viscous friction, friction = Coulomb level>`); the tool frame as a fixed
//! joint to a massless link named after it. Effort limits absent in the model are written as 0
//! (URDF's "no information"); we model no velocity limit and write `velocity="0"`.
//!
//! The reflected rotor inertia `Ge² I_m` has no URDF element: as for the planar export it is
//! written as an XML comment next to the joint, `armature (reflected rotor inertia Ge^2 Im) of
//! NAME: VALUE kg m^2`; tools that model it (Pinocchio `model.armature`, MuJoCo `dof_armature`)
//! must set it from there, and `urdf_import::arm_from_urdf` (feature `urdf-import`) reads it
//! back. Numbers are Rust's shortest round-trip decimals, so export → import is exact up to the
//! `rpy` round trip of rotations (≈ 1e-16).
use super::arm::SpatialArm;
use super::se3::Pose;
use crate::urdf_text::{num, xml_escape};
use std::fmt::Write;

fn origin(x: &Pose) -> String {
    let (t, r) = x.xyz_rpy();
    format!(
        r#"<origin xyz="{} {} {}" rpy="{} {} {}"/>"#,
        num(t[0]),
        num(t[1]),
        num(t[2]),
        num(r[0]),
        num(r[1]),
        num(r[2])
    )
}

/// URDF text of `arm` (robot name = arm name). Link and joint names come from the model
/// (XML-escaped; the armature comments need joint names without white space, which the
/// scenario compiler guarantees).
pub fn spatial_arm_to_urdf(arm: &SpatialArm) -> String {
    let mut s = String::new();
    let name = xml_escape(if arm.name.is_empty() {
        "arm"
    } else {
        arm.name.as_str()
    });
    let _ = writeln!(s, r#"<?xml version="1.0"?>"#);
    let _ = writeln!(
        s,
        r#"<!-- Exported by etcoop: spatial arm; gravity along -z; armature (reflected rotor inertia) per joint in the comments below. -->"#
    );
    let _ = writeln!(s, r#"<robot name="{name}">"#);
    let _ = writeln!(s, r#"  <link name="world"/>"#);
    let _ = writeln!(s, r#"  <link name="base_link"/>"#);
    let _ = writeln!(
        s,
        r#"  <joint name="base_fixed" type="fixed"><parent link="world"/><child link="base_link"/>{}</joint>"#,
        origin(&arm.base)
    );
    for b in &arm.bodies {
        let link = xml_escape(&b.name);
        let i = &b.inertia;
        let _ = writeln!(s, r#"  <link name="{link}">"#);
        let _ = writeln!(
            s,
            r#"    <inertial><origin xyz="{} {} {}" rpy="0 0 0"/><mass value="{}"/><inertia ixx="{}" ixy="{}" ixz="{}" iyy="{}" iyz="{}" izz="{}"/></inertial>"#,
            num(b.com.x),
            num(b.com.y),
            num(b.com.z),
            b.mass,
            num(i[(0, 0)]),
            num(i[(0, 1)]),
            num(i[(0, 2)]),
            num(i[(1, 1)]),
            num(i[(1, 2)]),
            num(i[(2, 2)])
        );
        let _ = writeln!(s, r#"  </link>"#);
        let joint = xml_escape(&b.joint_name);
        let _ = writeln!(
            s,
            r#"  <!-- armature (reflected rotor inertia Ge^2 Im) of {joint}: {} kg m^2 -->"#,
            b.reflected_inertia()
        );
        let parent = match b.parent {
            Some(p) => xml_escape(&arm.bodies[p].name),
            None => "base_link".to_string(),
        };
        let effort = b.effort_limit.unwrap_or(0.0);
        let (kind, limit) = match b.limits {
            Some([lo, hi]) => (
                "revolute",
                format!(
                    r#"<limit lower="{}" upper="{}" effort="{}" velocity="0"/>"#,
                    num(lo),
                    num(hi),
                    effort
                ),
            ),
            None => (
                "continuous",
                format!(r#"<limit effort="{effort}" velocity="0"/>"#),
            ),
        };
        let _ = writeln!(
            s,
            r#"  <joint name="{joint}" type="{kind}"><parent link="{parent}"/><child link="{link}"/>{}<axis xyz="{} {} {}"/>{limit}<dynamics damping="{}" friction="{}"/></joint>"#,
            origin(&b.origin),
            num(b.axis.x),
            num(b.axis.y),
            num(b.axis.z),
            num(b.friction),
            num(b.coulomb)
        );
    }
    let tool = xml_escape(&arm.tool.name);
    let _ = writeln!(s, r#"  <link name="{tool}"/>"#);
    let _ = writeln!(
        s,
        r#"  <joint name="{tool}_fixed" type="fixed"><parent link="{}"/><child link="{tool}"/>{}</joint>"#,
        xml_escape(&arm.bodies[arm.tool.body].name),
        origin(&arm.tool.placement)
    );
    let _ = writeln!(s, "</robot>");
    s
}
