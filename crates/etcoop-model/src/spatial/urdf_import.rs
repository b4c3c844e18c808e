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
//!
//! A URDF is untrusted input. Before urdf-rs sees it, a linear scan bounds its size
//! ([`MAX_URDF_BYTES`]), its element nesting ([`MAX_URDF_DEPTH`]: urdf-rs and its XML crates
//! recurse once per level, so a deep file overflowed the stack) and its links and joints
//! ([`MAX_URDF_LINKS`], [`MAX_URDF_JOINTS`]); the movable joints are at most [`MAX_URDF_DOF`].
//! Every number the model uses is checked like a scenario number (finite, magnitude at most
//! [`MAX_MAGNITUDE`]; masses, moments, damping, friction, effort, velocity and armature 0 or at
//! least [`MIN_MAGNITUDE`]) and for its physical range, and an error names the link or joint and
//! the attribute. The tree is walked once, so the import is linear in the number of joints.
use super::arm::{check_inertia, SpatialArm, SpatialBody, ToolFrame};
use super::se3::{skew, Mat3, Pose, Vec3};
use crate::error::ModelError;
use std::collections::HashMap;

/// Largest URDF file, bytes (the scenario file's limit).
pub const MAX_URDF_BYTES: usize = 1 << 20;
/// Deepest element nesting of a URDF (`<robot>` is level 1; a real URDF needs about 6).
pub const MAX_URDF_DEPTH: usize = 64;
/// Most `<link>` elements of a URDF.
pub const MAX_URDF_LINKS: usize = 512;
/// Most `<joint>` elements of a URDF (a tree of [`MAX_URDF_LINKS`] links has one fewer).
pub const MAX_URDF_JOINTS: usize = MAX_URDF_LINKS - 1;
/// Most movable (revolute or continuous) joints of a URDF arm.
pub const MAX_URDF_DOF: usize = 64;
/// Largest magnitude of a URDF number (SI units; the scenario's limit).
pub const MAX_MAGNITUDE: f64 = 1e12;
/// Smallest non-zero magnitude of a URDF mass, moment of inertia, damping, friction, effort,
/// velocity or armature (the scenario's limit; coordinates may be smaller, as round-off like
/// `6.1e-17` in exported files is).
pub const MIN_MAGNITUDE: f64 = 1e-15;

fn pose(p: &urdf_rs::Pose) -> Pose {
    Pose::from_xyz_rpy(*p.xyz, *p.rpy)
}

fn err(msg: String) -> ModelError {
    ModelError::Unsupported(msg)
}

/// A name from the file for a message: control characters escaped, cut to 60 characters (an
/// error stays one short line whatever the file holds).
fn nm(s: &str) -> String {
    clip(s, 60)
}

/// `s` with control characters escaped, cut to `n` characters.
fn clip(s: &str, n: usize) -> String {
    let mut out = String::new();
    for (k, c) in s.chars().enumerate() {
        if k == n {
            out.push('…');
            break;
        }
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// Find `pat` in `b` from `from`; the index just past it.
fn past(b: &[u8], from: usize, pat: &[u8]) -> Option<usize> {
    b.get(from..)?
        .windows(pat.len())
        .position(|w| w == pat)
        .map(|i| from + i + pat.len())
}

/// The linear pre-scan: size, nesting depth and the number of links and joints (direct children
/// of the root element), before the recursive parsers run. It follows the XML parser's
/// tokenisation (comments end at `-->`, CDATA at `]]>`, processing instructions at `?>`, a
/// `<!DOCTYPE` at the first `>`, quoted attribute values may hold `>`) and errs towards counting
/// deeper: anything it cannot close is an error.
fn prescan(text: &str) -> Result<(), ModelError> {
    if text.len() > MAX_URDF_BYTES {
        return Err(err(format!(
            "{} bytes exceed the URDF size limit of {MAX_URDF_BYTES} bytes",
            text.len()
        )));
    }
    let b = text.as_bytes();
    let unterminated = |what: &str| err(format!("not a valid URDF: unterminated {what}"));
    let (mut depth, mut links, mut joints) = (0usize, 0usize, 0usize);
    let mut i = 0;
    while let Some(off) = b[i..].iter().position(|&c| c == b'<') {
        let s = i + off;
        let rest = &b[s..];
        if rest.starts_with(b"<!--") {
            i = past(b, s + 4, b"-->").ok_or_else(|| unterminated("comment"))?;
            continue;
        }
        if rest.starts_with(b"<![") {
            i = past(b, s + 3, b"]]>").ok_or_else(|| unterminated("CDATA section"))?;
            continue;
        }
        if rest.starts_with(b"<?") {
            i = past(b, s + 2, b"?>").ok_or_else(|| unterminated("processing instruction"))?;
            continue;
        }
        if rest.starts_with(b"<!") {
            i = past(b, s + 2, b">").ok_or_else(|| unterminated("declaration"))?;
            continue;
        }
        if rest.starts_with(b"</") {
            depth = depth.saturating_sub(1);
            i = past(b, s + 2, b">").ok_or_else(|| unterminated("end tag"))?;
            continue;
        }
        // A start tag: up to the first `>` outside quotes.
        let mut k = s + 1;
        let mut quote = None;
        loop {
            let Some(&c) = b.get(k) else {
                return Err(unterminated("tag"));
            };
            match quote {
                Some(q) if c == q => quote = None,
                Some(_) => {}
                None if c == b'"' || c == b'\'' => quote = Some(c),
                None if c == b'>' => break,
                None => {}
            }
            k += 1;
        }
        if depth == 1 {
            let name_end = b[s + 1..k]
                .iter()
                .position(|c| c.is_ascii_whitespace() || *c == b'/')
                .map_or(k, |n| s + 1 + n);
            match &b[s + 1..name_end] {
                b"link" => links += 1,
                b"joint" => joints += 1,
                _ => {}
            }
            count_limits(links, joints)?;
        }
        if b[k - 1] != b'/' {
            depth += 1;
            if depth > MAX_URDF_DEPTH {
                return Err(err(format!(
                    "elements nest deeper than the URDF limit of {MAX_URDF_DEPTH} levels"
                )));
            }
        }
        i = k + 1;
    }
    Ok(())
}

fn count_limits(links: usize, joints: usize) -> Result<(), ModelError> {
    if links > MAX_URDF_LINKS {
        return Err(err(format!(
            "more than {MAX_URDF_LINKS} links (the URDF limit)"
        )));
    }
    if joints > MAX_URDF_JOINTS {
        return Err(err(format!(
            "more than {MAX_URDF_JOINTS} joints (the URDF limit)"
        )));
    }
    Ok(())
}

/// What a URDF number must be.
#[derive(Clone, Copy, PartialEq)]
enum Range {
    /// A coordinate: finite, magnitude ≤ [`MAX_MAGNITUDE`].
    Coordinate,
    /// A non-negative physical magnitude: 0 or in [[`MIN_MAGNITUDE`], [`MAX_MAGNITUDE`]].
    NonNegative,
}

/// Check one number; `what` names the element and `attr` the attribute.
fn check(what: &str, attr: &str, v: f64, range: Range) -> Result<(), ModelError> {
    let bad = |why: String| err(format!("{what}: {attr} {why}"));
    if !v.is_finite() {
        return Err(bad(format!("must be finite, got {v}")));
    }
    if v.abs() > MAX_MAGNITUDE {
        return Err(bad(format!(
            "{v:e} exceeds the magnitude limit {MAX_MAGNITUDE:e}"
        )));
    }
    if range == Range::Coordinate {
        return Ok(());
    }
    if v < 0.0 {
        return Err(bad(format!("must be non-negative, got {v}")));
    }
    if v != 0.0 && v < MIN_MAGNITUDE {
        return Err(bad(format!(
            "{v:e} is below the smallest non-zero magnitude {MIN_MAGNITUDE:e} (use 0 or a larger value)"
        )));
    }
    Ok(())
}

fn check_pose(what: &str, elem: &str, p: &urdf_rs::Pose) -> Result<(), ModelError> {
    for (k, v) in p.xyz.iter().enumerate() {
        check(what, &format!("<{elem} xyz> [{k}]"), *v, Range::Coordinate)?;
    }
    for (k, v) in p.rpy.iter().enumerate() {
        check(what, &format!("<{elem} rpy> [{k}]"), *v, Range::Coordinate)?;
    }
    Ok(())
}

fn check_link(l: &urdf_rs::Link) -> Result<(), ModelError> {
    let what = format!("link `{}`", nm(&l.name));
    let inert = &l.inertial;
    check_pose(&what, "inertial><origin", &inert.origin)?;
    check(&what, "<mass value>", inert.mass.value, Range::NonNegative)?;
    let i = &inert.inertia;
    for (n, v, r) in [
        ("ixx", i.ixx, Range::NonNegative),
        ("iyy", i.iyy, Range::NonNegative),
        ("izz", i.izz, Range::NonNegative),
        ("ixy", i.ixy, Range::Coordinate),
        ("ixz", i.ixz, Range::Coordinate),
        ("iyz", i.iyz, Range::Coordinate),
    ] {
        check(&what, &format!("<inertia {n}>"), v, r)?;
    }
    let ii = Mat3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    );
    check_inertia(&ii, "").map_err(|e| match e {
        ModelError::InvalidParameter { reason, value, .. } => {
            err(format!("{what}: <inertia> {reason}, got {value}"))
        }
        other => other,
    })
}

fn check_joint(j: &urdf_rs::Joint, movable: bool) -> Result<(), ModelError> {
    let what = format!("joint `{}`", nm(&j.name));
    check_pose(&what, "origin", &j.origin)?;
    if !movable {
        return Ok(());
    }
    for (k, v) in j.axis.xyz.iter().enumerate() {
        check(&what, &format!("<axis xyz> [{k}]"), *v, Range::Coordinate)?;
    }
    let l = &j.limit;
    for (n, v) in [("lower", l.lower), ("upper", l.upper)] {
        if v.is_nan() {
            return Err(err(format!(
                "{what}: <limit {n}> must be a number, got NaN"
            )));
        }
    }
    if j.joint_type == urdf_rs::JointType::Revolute {
        match (l.lower.is_finite(), l.upper.is_finite()) {
            (true, true) => {
                check(&what, "<limit lower>", l.lower, Range::Coordinate)?;
                check(&what, "<limit upper>", l.upper, Range::Coordinate)?;
                if l.lower > l.upper {
                    return Err(err(format!(
                        "{what}: <limit lower> {} exceeds <limit upper> {}",
                        l.lower, l.upper
                    )));
                }
            }
            // URDF 1.2: omitted limits are infinite, which means none.
            (false, false) if l.lower < 0.0 && l.upper > 0.0 => {}
            _ => {
                return Err(err(format!(
                    "{what}: <limit lower upper> must both be finite (or both omitted, URDF 1.2), got {} and {}",
                    l.lower, l.upper
                )))
            }
        }
    }
    // `inf` (URDF 1.2's default when omitted) means no limit.
    for (n, v) in [("effort", l.effort), ("velocity", l.velocity)] {
        if v != f64::INFINITY {
            check(&what, &format!("<limit {n}>"), v, Range::NonNegative)?;
        }
    }
    if let Some(d) = &j.dynamics {
        check(&what, "<dynamics damping>", d.damping, Range::NonNegative)?;
        check(&what, "<dynamics friction>", d.friction, Range::NonNegative)?;
    }
    Ok(())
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

/// Up to 10 names, then how many more.
fn some_names<'a>(names: impl ExactSizeIterator<Item = &'a str>) -> String {
    let n = names.len();
    let mut s = names.take(10).map(nm).collect::<Vec<_>>().join(", ");
    if n > 10 {
        s.push_str(&format!(", … ({} more)", n - 10));
    }
    s
}

/// The model's check of the built arm, its error named after the URDF's joints and links.
fn validate_built(arm: &SpatialArm) -> Result<(), ModelError> {
    arm.validate("").map_err(|e| match e {
        ModelError::InvalidParameter {
            field,
            reason,
            value,
        } => {
            let what = field
                .strip_prefix(".bodies[")
                .and_then(|r| r.split_once(']'))
                .and_then(|(j, attr)| Some((arm.bodies.get(j.parse::<usize>().ok()?)?, attr)))
                .map(|(b, attr)| {
                    format!(
                        "joint `{}` (link `{}` with the links fixed to it): {}",
                        nm(&b.joint_name),
                        nm(&b.name),
                        attr.trim_start_matches('.')
                    )
                })
                .unwrap_or_else(|| match field.strip_prefix(".tool") {
                    Some(attr) => format!(
                        "tool frame `{}`: {}",
                        nm(&arm.tool.name),
                        attr.trim_start_matches('.')
                    ),
                    None => field.trim_start_matches('.').to_string(),
                });
            err(format!("{what} {reason}, got {value}"))
        }
        other => other,
    })
}

/// Build an arm named `name` from URDF `text`, with the tool frame at link `tool_link`, placed at
/// `base` in the world. Linear in the size of `text`; see the module doc for the limits.
pub fn arm_from_urdf(
    text: &str,
    name: &str,
    tool_link: &str,
    base: Pose,
) -> Result<SpatialArm, ModelError> {
    prescan(text)?;
    // The parser's message quotes the file (an attribute may hold a newline): escaped and
    // cut, so that the error stays one short line.
    let robot = urdf_rs::read_from_string(text)
        .map_err(|e| err(format!("not a valid URDF: {}", clip(&e.to_string(), 300))))?;
    count_limits(robot.links.len(), robot.joints.len())?;
    let armature = armature_comments(text);
    let mut link_index: HashMap<&str, usize> = HashMap::with_capacity(robot.links.len());
    for (k, l) in robot.links.iter().enumerate() {
        if link_index.insert(l.name.as_str(), k).is_some() {
            return Err(err(format!("two links are named `{}`", nm(&l.name))));
        }
        check_link(l)?;
    }
    let mut joint_names: HashMap<&str, ()> = HashMap::with_capacity(robot.joints.len());
    // Per link: the joint that has it as child, and the joints that have it as parent (in file
    // order).
    let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
    let mut child_joints: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    let mut ends: Vec<(usize, usize)> = Vec::with_capacity(robot.joints.len());
    let mut dof = 0usize;
    for (k, j) in robot.joints.iter().enumerate() {
        if joint_names.insert(j.name.as_str(), ()).is_some() {
            return Err(err(format!("two joints are named `{}`", nm(&j.name))));
        }
        let mut idx = [0usize; 2];
        for (slot, l) in idx.iter_mut().zip([&j.parent.link, &j.child.link]) {
            *slot = *link_index.get(l.as_str()).ok_or_else(|| {
                err(format!(
                    "joint `{}` names a link `{}` that does not exist",
                    nm(&j.name),
                    nm(l)
                ))
            })?;
        }
        let [p, c] = idx;
        if parent_joint[c].replace(k).is_some() {
            return Err(err(format!(
                "link `{}` has two parent joints (not a tree)",
                nm(&j.child.link)
            )));
        }
        child_joints[p].push(k);
        ends.push((p, c));
        let movable = match j.joint_type {
            urdf_rs::JointType::Fixed => false,
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => true,
            ref other => {
                return Err(err(format!(
                "joint `{}` is {other:?}: only revolute, continuous and fixed joints are supported",
                nm(&j.name)
            )))
            }
        };
        check_joint(j, movable)?;
        if movable {
            dof += 1;
            if dof > MAX_URDF_DOF {
                return Err(err(format!(
                    "more than {MAX_URDF_DOF} revolute and continuous joints (the URDF arm limit)"
                )));
            }
            if let Some(&a) = armature.get(&j.name) {
                check(
                    &format!("joint `{}`", nm(&j.name)),
                    "armature comment",
                    a,
                    Range::NonNegative,
                )?;
            }
        }
    }
    let roots: Vec<&str> = robot
        .links
        .iter()
        .zip(&parent_joint)
        .filter(|(_, p)| p.is_none())
        .map(|(l, _)| l.name.as_str())
        .collect();
    let [root] = roots.as_slice() else {
        return Err(err(format!(
            "a URDF arm needs exactly one root link, found {} ({})",
            roots.len(),
            some_names(roots.iter().copied())
        )));
    };
    let root_index = link_index[root];
    // Body order: joints in file order, each as soon as its parent link is placed, repeating
    // passes over the file (so an exported file keeps its body order). One walk of the tree
    // gives each joint its pass: its parent joint's, or one more if that comes later in the
    // file; sorting by (pass, file position) is the order of the passes.
    let mut pass = vec![0usize; robot.joints.len()];
    let mut stack: Vec<usize> = child_joints[root_index].clone();
    for &k in &stack {
        pass[k] = 1;
    }
    while let Some(k) = stack.pop() {
        for &next in &child_joints[ends[k].1] {
            pass[next] = pass[k] + usize::from(next < k);
            stack.push(next);
        }
    }
    if let Some(k) = pass.iter().position(|&p| p == 0) {
        return Err(err(format!(
            "joint `{}` is not connected to the root link `{}`",
            nm(&robot.joints[k].name),
            nm(root)
        )));
    }
    let mut order: Vec<usize> = (0..robot.joints.len()).collect();
    order.sort_unstable_by_key(|&k| (pass[k], k));
    // Placed links carry (nearest movable ancestor, X_anc_link).
    let mut bodies: Vec<SpatialBody> = Vec::with_capacity(dof);
    let mut parts: Vec<Vec<Part>> = Vec::with_capacity(dof);
    let mut placed: Vec<Option<(Option<usize>, Pose)>> = vec![None; robot.links.len()];
    placed[root_index] = Some((None, Pose::identity()));
    for k in order {
        let j = &robot.joints[k];
        let (p, c) = ends[k];
        let Some((anc, x_al)) = placed[p] else {
            return Err(err(format!(
                "joint `{}` is not connected to the root link `{}`",
                nm(&j.name),
                nm(root)
            )));
        };
        let origin = x_al.compose(&pose(&j.origin));
        let (child_anc, child_x) = if j.joint_type == urdf_rs::JointType::Fixed {
            (anc, origin)
        } else {
            let a = Vec3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
            let an = a.norm();
            if !(an.is_finite() && an > 0.0) {
                return Err(err(format!(
                    "joint `{}`: axis must be non-zero",
                    nm(&j.name)
                )));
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
        };
        placed[c] = Some((child_anc, child_x));
        if let Some(b) = child_anc {
            let inert = &robot.links[c].inertial;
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
    if bodies.is_empty() {
        return Err(err("the URDF has no revolute or continuous joint".into()));
    }
    for (b, p) in bodies.iter_mut().zip(&parts) {
        let Some((m, c, i)) = combine(p) else {
            return Err(err(format!(
                "link `{}` (with the links fixed to it) has no mass: every moving body needs one",
                nm(&b.name)
            )));
        };
        b.mass = m;
        b.com = c;
        b.inertia = i;
    }
    let Some((anc, placement)) = link_index.get(tool_link).and_then(|&k| placed[k]) else {
        return Err(err(format!(
            "tool frame `{}` is not a link of the URDF (links: {})",
            nm(tool_link),
            some_names(robot.links.iter().map(|l| l.name.as_str()))
        )));
    };
    let Some(body) = anc else {
        return Err(err(format!(
            "tool frame `{}` is fixed to the base: it must sit on a moving link",
            nm(tool_link)
        )));
    };
    let arm = SpatialArm {
        name: name.to_string(),
        base,
        bodies,
        tool: ToolFrame {
            name: tool_link.to_string(),
            body,
            placement,
        },
    };
    validate_built(&arm)?;
    Ok(arm)
}
