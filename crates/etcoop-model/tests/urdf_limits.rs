//! The URDF importer on untrusted input:
//! - deep element nesting is refused before the recursive parsers run (20 000 levels overflowed
//!   the stack), at any place in the file, and the limit itself is accepted;
//! - size, links, joints and movable joints are bounded, each error naming the limit;
//! - the import is one walk of the tree: the body order equals the multi-pass order of the
//!   file (kept so exported files keep their body order) for random trees in random file order,
//!   and a child-first chain at the limits imports as the file-ordered one;
//! - every number the model uses is checked (finite, magnitude, physical range), the error
//!   naming the link or joint and the attribute.
use etcoop_model::spatial::se3::Pose;
use etcoop_model::spatial::urdf_import::{
    arm_from_urdf, MAX_URDF_BYTES, MAX_URDF_DEPTH, MAX_URDF_DOF, MAX_URDF_JOINTS, MAX_URDF_LINKS,
};

const INERTIAL: &str = r#"<inertial><origin xyz="0 0 0.1" rpy="0 0 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>"#;

fn link(name: &str, inertial: bool) -> String {
    if inertial {
        format!(r#"<link name="{name}">{INERTIAL}</link>"#)
    } else {
        format!(r#"<link name="{name}"/>"#)
    }
}

fn joint(name: &str, kind: &str, parent: &str, child: &str) -> String {
    format!(
        r#"<joint name="{name}" type="{kind}"><origin xyz="0 0 0.1" rpy="0 0 0"/><parent link="{parent}"/><child link="{child}"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="10" velocity="1"/><dynamics damping="0.1" friction="0.01"/></joint>"#
    )
}

/// A chain `l0 … ln` (tool = `ln`): joint `k` revolute if `k % every == 0`, else fixed; links
/// then joints in file order, or child-first (joints last to first).
fn chain(n: usize, every: usize, child_first: bool) -> String {
    let mut s = String::from("<robot name=\"c\">");
    for k in 0..=n {
        s.push_str(&link(&format!("l{k}"), k > 0));
    }
    let mut joints: Vec<String> = (0..n)
        .map(|k| {
            let kind = if k % every == 0 { "revolute" } else { "fixed" };
            joint(
                &format!("j{k}"),
                kind,
                &format!("l{k}"),
                &format!("l{}", k + 1),
            )
        })
        .collect();
    if child_first {
        joints.reverse();
    }
    s.extend(joints);
    s.push_str("</robot>");
    s
}

fn import(text: &str, tool: &str) -> Result<etcoop_model::spatial::SpatialArm, String> {
    arm_from_urdf(text, "a", tool, Pose::identity()).map_err(|e| e.to_string())
}

fn one_line_error(text: &str, tool: &str, needles: &[&str]) {
    let e = import(text, tool).expect_err("must be rejected");
    assert!(!e.contains('\n'), "{e}");
    for n in needles {
        assert!(e.contains(n), "`{n}` not in: {e}");
    }
}

#[test]
fn deep_nesting_is_refused_before_parsing() {
    let deep = |n: usize| {
        format!(
            "<robot name=\"r\">{}{}</robot>",
            "<x>".repeat(n),
            "</x>".repeat(n)
        )
    };
    let limit = MAX_URDF_DEPTH.to_string();
    one_line_error(&deep(20_000), "tool", &["nest deeper", &limit]);
    // Inside a link's visual (kept by urdf-rs's reordering), in attributes' company, after
    // comments, CDATA and a processing instruction that hold `>` and `</`.
    let good = chain(2, 1, false);
    let nested = good.replacen(
        "<link name=\"l1\">",
        &format!(
            "<link name=\"l1\"><visual a='>' b=\"</x>\">{}",
            "<g k=\"v\">".repeat(30_000)
        ),
        1,
    );
    one_line_error(&nested, "l2", &["nest deeper", &limit]);
    // End tags inside a comment, CDATA, a processing instruction or a quoted attribute value
    // close nothing: 1 + MAX levels.
    let fake = "</x>".repeat(20);
    let hidden = format!(
        "<?xml version=\"1.0\"?><robot name=\"r\">{}<!-- {fake} --><![CDATA[{fake}]]><?pi {fake} ?><y a=\"{fake}\"/>{}{}</robot>",
        "<x>".repeat(10),
        "<x>".repeat(MAX_URDF_DEPTH - 10),
        "</x>".repeat(MAX_URDF_DEPTH)
    );
    one_line_error(&hidden, "tool", &["nest deeper", &limit]);
    // The limit itself passes the scan: `<robot>` is level 1, then 63 more.
    let at_limit = good.replacen(
        "</robot>",
        &format!(
            "<gazebo>{}{}</gazebo></robot>",
            "<x>".repeat(MAX_URDF_DEPTH - 2),
            "</x>".repeat(MAX_URDF_DEPTH - 2)
        ),
        1,
    );
    let arm = import(&at_limit, "l2").unwrap();
    assert_eq!(arm.dof(), 2);
    let over =
        at_limit
            .replacen("<gazebo>", "<gazebo><x>", 1)
            .replacen("</gazebo>", "</x></gazebo>", 1);
    one_line_error(&over, "l2", &["nest deeper", &limit]);
    // Self-closing elements do not nest.
    let flat = good.replacen("</robot>", &format!("{}</robot>", "<x/>".repeat(50_000)), 1);
    assert_eq!(import(&flat, "l2").unwrap().dof(), 2);
}

#[test]
fn size_links_joints_and_dof_are_bounded() {
    let good = chain(2, 1, false);
    let padded = good.replacen(
        "</robot>",
        &format!("<!--{}--></robot>", "x".repeat(MAX_URDF_BYTES)),
        1,
    );
    one_line_error(&padded, "l2", &["size limit", &MAX_URDF_BYTES.to_string()]);
    // Links beyond the limit, in a file well under the size limit.
    let many: String = (0..MAX_URDF_LINKS + 1)
        .map(|k| format!("<link name=\"m{k}\"/>"))
        .collect();
    let t = good.replacen("</robot>", &format!("{many}</robot>"), 1);
    one_line_error(&t, "l2", &["links", &MAX_URDF_LINKS.to_string()]);
    // 20 000 joints listed child-first (the case that took 9.5 s): refused by the scan, for
    // its size; 9 000 terse ones fit in the size limit and are refused for their links.
    let t0 = std::time::Instant::now();
    one_line_error(&chain(20_000, 1, true), "l20000", &["size limit"]);
    eprintln!("20 000 child-first joints refused in {:?}", t0.elapsed());
    let mut terse = String::from("<robot name=\"t\">");
    for k in 0..=9000 {
        terse.push_str(&format!("<link name=\"l{k}\"/>"));
    }
    for k in (0..9000).rev() {
        terse.push_str(&format!(
            "<joint name=\"j{k}\" type=\"fixed\"><parent link=\"l{k}\"/><child link=\"l{}\"/></joint>",
            k + 1
        ));
    }
    terse.push_str("</robot>");
    assert!(terse.len() < MAX_URDF_BYTES);
    let t0 = std::time::Instant::now();
    one_line_error(&terse, "l9000", &[&MAX_URDF_LINKS.to_string(), "links"]);
    eprintln!(
        "9 000 terse child-first joints refused in {:?}",
        t0.elapsed()
    );
    // Joints beyond the limit (links within it).
    let t = chain(MAX_URDF_LINKS - 1, 8, false).replacen(
        "</robot>",
        &format!("{}</robot>", joint("extra", "fixed", "l0", "l1")),
        1,
    );
    one_line_error(&t, "l1", &["joints", &MAX_URDF_JOINTS.to_string()]);
    // Movable joints: the limit is accepted, one more is not.
    let arm = import(&chain(MAX_URDF_DOF, 1, false), &format!("l{MAX_URDF_DOF}")).unwrap();
    assert_eq!(arm.dof(), MAX_URDF_DOF);
    one_line_error(
        &chain(MAX_URDF_DOF + 1, 1, false),
        &format!("l{}", MAX_URDF_DOF + 1),
        &["revolute", &MAX_URDF_DOF.to_string()],
    );
    // The largest tree: 511 joints of which 64 move, child-first, as its file-ordered twin.
    let n = MAX_URDF_JOINTS;
    let every = n.div_ceil(MAX_URDF_DOF);
    let t0 = std::time::Instant::now();
    let a = import(&chain(n, every, true), &format!("l{n}")).unwrap();
    eprintln!("{n} child-first joints imported in {:?}", t0.elapsed());
    let b = import(&chain(n, every, false), &format!("l{n}")).unwrap();
    assert!(a.dof() <= MAX_URDF_DOF && a.dof() > MAX_URDF_DOF / 2);
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
}

/// The body order of the earlier importer: passes over the joints in file order, each joint
/// taken as soon as its parent link is placed.
fn multi_pass_order(joints: &[(String, String, String, bool)], root: &str) -> Vec<String> {
    let mut placed = std::collections::HashSet::from([root.to_string()]);
    let mut pending: Vec<&(String, String, String, bool)> = joints.iter().collect();
    let mut order = Vec::new();
    while !pending.is_empty() {
        let mut rest = Vec::new();
        for j in pending {
            if placed.contains(&j.1) {
                placed.insert(j.2.clone());
                if j.3 {
                    order.push(j.0.clone());
                }
            } else {
                rest.push(j);
            }
        }
        pending = rest;
    }
    order
}

#[test]
fn body_order_is_the_multi_pass_order() {
    let mut s = 0x5EEDu64;
    let mut rand = |n: usize| {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 33) as usize) % n
    };
    for case in 0..200 {
        let n = 1 + rand(40);
        // Joint k attaches link k+1 to a random earlier link; half of them move.
        let mut joints: Vec<(String, String, String, bool)> = (0..n)
            .map(|k| {
                let p = rand(k + 1);
                (
                    format!("j{k}"),
                    format!("l{p}"),
                    format!("l{}", k + 1),
                    k == 0 || rand(2) == 0,
                )
            })
            .collect();
        // Shuffle the file order.
        for k in (1..joints.len()).rev() {
            joints.swap(k, rand(k + 1));
        }
        let mut t = String::from("<robot name=\"t\">");
        for k in 0..=n {
            t.push_str(&link(&format!("l{k}"), k > 0));
        }
        for (name, p, c, moving) in &joints {
            t.push_str(&joint(
                name,
                if *moving { "revolute" } else { "fixed" },
                p,
                c,
            ));
        }
        t.push_str("</robot>");
        // The tool on a moving link's subtree: the first moving joint's child.
        let tool = joints.iter().find(|j| j.3).unwrap().2.clone();
        let arm = import(&t, &tool).unwrap_or_else(|e| panic!("case {case}: {e}\n{t}"));
        let got: Vec<String> = arm.bodies.iter().map(|b| b.joint_name.clone()).collect();
        assert_eq!(got, multi_pass_order(&joints, "l0"), "case {case}\n{t}");
    }
}

/// A two-joint arm with every attribute the model reads; `{NAME}` marks are replaced.
const TEMPLATE: &str = r#"<robot name="t">
<!-- armature (reflected rotor inertia) of j1: {ARM} kg m^2 -->
<link name="base"/>
<link name="upper"><inertial><origin xyz="{IXYZ}" rpy="{IRPY}"/><mass value="{MASS}"/><inertia ixx="{IXX}" ixy="{IXY}" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial></link>
<link name="fore"><inertial><origin xyz="0 0 0.2"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
<link name="tool"/>
<joint name="j1" type="revolute"><origin xyz="{JXYZ}" rpy="{JRPY}"/><parent link="base"/><child link="upper"/><axis xyz="{AXIS}"/><limit lower="{LO}" upper="{HI}" effort="{EFF}" velocity="{VEL}"/><dynamics damping="{DAMP}" friction="{FRIC}"/></joint>
<joint name="j2" type="continuous"><origin xyz="0 0 0.3"/><parent link="upper"/><child link="fore"/><axis xyz="0 1 0"/></joint>
<joint name="tool_joint" type="fixed"><origin xyz="0 0 0.4"/><parent link="fore"/><child link="tool"/></joint>
</robot>"#;

const DEFAULTS: &[(&str, &str)] = &[
    ("ARM", "0.001"),
    ("IXYZ", "0 0 0.1"),
    ("IRPY", "0 0 0"),
    ("MASS", "2"),
    ("IXX", "0.02"),
    ("IXY", "0"),
    ("JXYZ", "0 0 0.1"),
    ("JRPY", "0 0 0"),
    ("AXIS", "0 0 1"),
    ("LO", "-2"),
    ("HI", "2"),
    ("EFF", "10"),
    ("VEL", "1"),
    ("DAMP", "0.1"),
    ("FRIC", "0.01"),
];

fn fill(over: &[(&str, &str)]) -> String {
    let mut t = TEMPLATE.to_string();
    for (k, v) in DEFAULTS {
        let v = over.iter().find(|o| o.0 == *k).map_or(*v, |o| o.1);
        t = t.replace(&format!("{{{k}}}"), v);
    }
    t
}

#[test]
fn every_number_is_checked_and_named() {
    let arm = import(&fill(&[]), "tool").unwrap();
    assert_eq!(arm.dof(), 2);
    assert_eq!(arm.bodies[0].rotor_inertia, 0.001);
    // (mark, bad value, the words the error must hold besides the element's name)
    let cases: &[(&str, &str, &str, &[&str])] = &[
        ("MASS", "1e300", "link `upper`", &["mass", "magnitude"]),
        ("MASS", "-1", "link `upper`", &["mass", "non-negative"]),
        ("MASS", "nan", "link `upper`", &["mass", "finite"]),
        ("MASS", "inf", "link `upper`", &["mass", "finite"]),
        ("MASS", "1e-300", "link `upper`", &["mass", "smallest"]),
        ("IXX", "1e300", "link `upper`", &["ixx", "magnitude"]),
        ("IXX", "nan", "link `upper`", &["ixx", "finite"]),
        ("IXX", "-0.02", "link `upper`", &["ixx", "non-negative"]),
        ("IXX", "1", "link `upper`", &["<inertia>", "triangle"]),
        ("IXY", "nan", "link `upper`", &["ixy", "finite"]),
        ("IXY", "1", "link `upper`", &["<inertia> "]),
        (
            "IXYZ",
            "0 nan 0",
            "link `upper`",
            &["inertial><origin xyz> [1]", "finite"],
        ),
        (
            "IRPY",
            "0 0 1e300",
            "link `upper`",
            &["inertial><origin rpy> [2]", "magnitude"],
        ),
        (
            "JXYZ",
            "1e300 0 0",
            "joint `j1`",
            &["<origin xyz> [0]", "magnitude"],
        ),
        (
            "JRPY",
            "nan 0 0",
            "joint `j1`",
            &["<origin rpy> [0]", "finite"],
        ),
        (
            "AXIS",
            "0 nan 1",
            "joint `j1`",
            &["<axis xyz> [1]", "finite"],
        ),
        ("AXIS", "0 0 0", "joint `j1`", &["axis", "non-zero"]),
        (
            "AXIS",
            "0 0 1e300",
            "joint `j1`",
            &["<axis xyz> [2]", "magnitude"],
        ),
        ("LO", "nan", "joint `j1`", &["<limit lower>", "NaN"]),
        ("HI", "nan", "joint `j1`", &["<limit upper>", "NaN"]),
        (
            "LO",
            "3",
            "joint `j1`",
            &["<limit lower> 3 exceeds <limit upper> 2"],
        ),
        ("LO", "-inf", "joint `j1`", &["<limit lower upper>", "both"]),
        ("HI", "1e300", "joint `j1`", &["<limit upper>", "magnitude"]),
        ("EFF", "nan", "joint `j1`", &["<limit effort>", "finite"]),
        (
            "EFF",
            "-1",
            "joint `j1`",
            &["<limit effort>", "non-negative"],
        ),
        (
            "EFF",
            "1e300",
            "joint `j1`",
            &["<limit effort>", "magnitude"],
        ),
        ("VEL", "nan", "joint `j1`", &["<limit velocity>", "finite"]),
        (
            "VEL",
            "-1",
            "joint `j1`",
            &["<limit velocity>", "non-negative"],
        ),
        (
            "DAMP",
            "1e300",
            "joint `j1`",
            &["<dynamics damping>", "magnitude"],
        ),
        (
            "DAMP",
            "-1",
            "joint `j1`",
            &["<dynamics damping>", "non-negative"],
        ),
        (
            "DAMP",
            "nan",
            "joint `j1`",
            &["<dynamics damping>", "finite"],
        ),
        (
            "FRIC",
            "1e300",
            "joint `j1`",
            &["<dynamics friction>", "magnitude"],
        ),
        (
            "FRIC",
            "-1",
            "joint `j1`",
            &["<dynamics friction>", "non-negative"],
        ),
        ("ARM", "nan", "joint `j1`", &["armature", "finite"]),
        ("ARM", "-1", "joint `j1`", &["armature", "non-negative"]),
        ("ARM", "1e300", "joint `j1`", &["armature", "magnitude"]),
    ];
    for (mark, bad, who, words) in cases {
        let t = fill(&[(mark, bad)]);
        let mut needles = vec![*who];
        needles.extend_from_slice(words);
        one_line_error(&t, "tool", &needles);
        let e = import(&t, "tool").unwrap_err();
        assert!(!e.contains("bodies["), "{mark}={bad}: internal path in {e}");
    }
    // URDF 1.2 rejects NaN itself; both limits omitted mean none there.
    let v12 = fill(&[]).replacen(
        "<robot name=\"t\">",
        "<robot name=\"t\" version=\"1.2\">",
        1,
    );
    one_line_error(
        &v12.replacen("lower=\"-2\"", "lower=\"nan\"", 1),
        "tool",
        &["j1", "lower"],
    );
    let open = import(&v12.replacen("lower=\"-2\" upper=\"2\" ", "", 1), "tool").unwrap();
    assert_eq!(open.bodies[0].limits, None);
    // Exported round-off below 1e-15 in coordinates is accepted.
    let tiny = import(&fill(&[("JXYZ", "6.123233995736766e-17 0 0.1")]), "tool").unwrap();
    assert_eq!(tiny.bodies[0].origin.translation.x, 6.123233995736766e-17);
    // Duplicate names are ambiguous.
    one_line_error(
        &fill(&[]).replacen(
            "<link name=\"tool\"/>",
            "<link name=\"tool\"/><link name=\"fore\"/>",
            1,
        ),
        "tool",
        &["two links", "fore"],
    );
    one_line_error(
        &fill(&[]).replacen("name=\"j2\"", "name=\"j1\"", 1),
        "tool",
        &["two joints", "j1"],
    );
}
