//! URDF export of one planar arm, so other tools (Pinocchio, MuJoCo, RViz) can load it and
//! reproduce `M`, `C`, `G`.
//!
//! Mapping of the planar x–z model to URDF's 3-D frames: the world x–z plane is URDF's x–z plane;
//! our positive angle (from +x towards +z) is a rotation about URDF's **−y** axis, so every joint
//! has `axis xyz="0 -1 0"` and gravity must be set along −z in the loading tool. The base link is
//! fixed at `(base_x, 0, base_z)`. Link `j`'s frame sits at joint `j`; joint `j+1` is at
//! `(length_j, 0, 0)` in it; the inertial origin is the centre of mass `(com_x, 0, com_z)`; the
//! in-plane rotational inertia goes to `iyy` (and, so the matrix is a valid 3-D inertia, `ixx =
//! izz = iyy/2` are placeholders that do not enter the planar dynamics; off-diagonals are 0). Joint
//! offsets go into the joint origin's pitch. The reflected rotor inertia `Ge² I_m` is exported as
//! the joint's `<dynamics>`-adjacent `<transmission>`-free convention used by Pinocchio's
//! `armature`: a comment and the `etcoop:armature` attribute-free element is not standard, so it is
//! written as an XML comment with the value; tools that model rotor inertia (MuJoCo `armature`,
//! Pinocchio `model.armature`) must set it from there. Viscous friction goes to `<dynamics damping>`, the Coulomb level `f_c` to `<dynamics friction>`
//! (etcoop smooths it as `f_c tanh(q̇/ω_c)`; URDF consumers typically use the unsmoothed level).
//! The tool point is a fixed `tool` link.
//!
//! MuJoCo requires each inertia to satisfy the triangle inequality (`ixx + iyy ≥ izz` and its
//! permutations): with `ixx = izz = iyy/2` every one holds (two with equality). Numbers are
//! written with Rust's shortest round-trip `Display` (no exponent, no `-0`), names are
//! XML-escaped. Checked against Pinocchio and MuJoCo by `tools/urdf-check/check_urdf.py`.
use crate::arm::ArmModel;
use std::fmt::Write;

use crate::urdf_text::{num, xml_escape};

/// URDF text of `arm` (robot name = arm name).
pub fn arm_to_urdf(arm: &ArmModel) -> String {
    let mut s = String::new();
    let name = xml_escape(if arm.name.is_empty() {
        "arm"
    } else {
        arm.name.as_str()
    });
    let _ = writeln!(s, r#"<?xml version="1.0"?>"#);
    let _ = writeln!(
        s,
        r#"<!-- Exported by etcoop: planar x–z arm; joint axes are -y (angles from +x towards +z); gravity along -z. -->"#
    );
    let _ = writeln!(s, r#"<robot name="{name}">"#);
    let _ = writeln!(s, r#"  <link name="world"/>"#);
    let _ = writeln!(s, r#"  <link name="base"/>"#);
    let _ = writeln!(
        s,
        r#"  <joint name="base_fixed" type="fixed"><parent link="world"/><child link="base"/><origin xyz="{} 0 {}" rpy="0 {} 0"/></joint>"#,
        num(arm.base[0]),
        num(arm.base[1]),
        num(-arm.base_angle)
    );
    let mut parent = "base".to_string();
    let mut prev_len = 0.0;
    for (j, l) in arm.links.iter().enumerate() {
        let link = format!("link{}", j + 1);
        let iyy = l.inertia;
        let _ = writeln!(s, r#"  <link name="{link}">"#);
        let _ = writeln!(s, r#"    <inertial>"#);
        let _ = writeln!(
            s,
            r#"      <origin xyz="{} 0 {}" rpy="0 0 0"/>"#,
            num(l.com[0]),
            num(l.com[1])
        );
        let _ = writeln!(s, r#"      <mass value="{}"/>"#, l.mass);
        let _ = writeln!(
            s,
            r#"      <inertia ixx="{}" ixy="0" ixz="0" iyy="{}" iyz="0" izz="{}"/>"#,
            iyy / 2.0,
            iyy,
            iyy / 2.0
        );
        let _ = writeln!(s, r#"    </inertial>"#);
        let _ = writeln!(
            s,
            r#"    <visual><origin xyz="{} 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.01" length="{}"/></geometry></visual>"#,
            l.length / 2.0,
            l.length
        );
        let _ = writeln!(s, r#"  </link>"#);
        let _ = writeln!(
            s,
            r#"  <!-- armature (reflected rotor inertia Ge^2 Im) of joint{}: {} kg m^2 -->"#,
            j + 1,
            l.reflected_inertia()
        );
        let _ = writeln!(
            s,
            r#"  <joint name="joint{}" type="continuous"><parent link="{parent}"/><child link="{link}"/><origin xyz="{} 0 0" rpy="0 {} 0"/><axis xyz="0 -1 0"/><dynamics damping="{}" friction="{}"/></joint>"#,
            j + 1,
            num(prev_len),
            num(-l.offset),
            num(l.friction),
            num(l.coulomb)
        );
        parent = link;
        prev_len = l.length;
    }
    let _ = writeln!(s, r#"  <link name="tool"/>"#);
    let _ = writeln!(
        s,
        r#"  <joint name="tool_fixed" type="fixed"><parent link="{parent}"/><child link="tool"/><origin xyz="{} 0 {}" rpy="0 {} 0"/></joint>"#,
        num(arm.tool_offset[0]),
        num(arm.tool_offset[1]),
        num(-arm.tool_angle)
    );
    let _ = writeln!(s, "</robot>");
    s
}
