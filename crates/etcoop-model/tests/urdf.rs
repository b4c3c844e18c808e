//! URDF export (`arm_to_urdf`) without Python: the text is well-formed XML (balanced tags,
//! quoted attributes, legal comments), the URDF tree is valid (unique links, every joint names
//! existing links, one root, every other link has exactly one parent joint), inertias satisfy
//! MuJoCo's triangle inequality, the armature comments and damping carry `Ge² I_m` and the
//! friction, and a 3-D evaluation of the parsed file (rpy origins, joint axes, inertial frames)
//! reproduces etcoop's tool pose, mass matrix and gravity torque.
//! The full cross-check against Pinocchio and MuJoCo is `tools/urdf-check/check_urdf.py`.
mod common;

use common::*;
use etcoop_model::algorithms::crba::mass_matrix;
use etcoop_model::algorithms::forward_kinematics::forward_kinematics;
use etcoop_model::algorithms::gravity::gravity_torque;
use etcoop_model::presets::paper_system;
use etcoop_model::urdf::arm_to_urdf;
use etcoop_model::{wrap_angle, ArmModel};
use nalgebra::{DMatrix, Matrix3, Vector3};
use std::collections::HashMap;

/// One XML element.
#[derive(Debug, Clone)]
struct Elem {
    name: String,
    attrs: HashMap<String, String>,
    children: Vec<Elem>,
}

impl Elem {
    fn attr(&self, k: &str) -> &str {
        self.attrs
            .get(k)
            .unwrap_or_else(|| panic!("<{}> lacks attribute {k}", self.name))
    }
    fn child(&self, name: &str) -> Option<&Elem> {
        self.children.iter().find(|c| c.name == name)
    }
    fn floats(&self, k: &str) -> Vec<f64> {
        self.attr(k)
            .split_whitespace()
            .map(|t| {
                let v: f64 = t
                    .parse()
                    .unwrap_or_else(|_| panic!("<{}> {k}: not a number: {t}", self.name));
                assert!(v.is_finite(), "<{}> {k}: not finite", self.name);
                v
            })
            .collect()
    }
}

fn is_name_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == ':' || c == '.'
}

/// Parse the inside of a tag (`name a="1" b="2"`).
fn parse_tag(body: &str) -> (String, HashMap<String, String>) {
    let body = body.trim();
    let end = body.find(|c: char| c.is_whitespace()).unwrap_or(body.len());
    let name = body[..end].to_string();
    assert!(
        !name.is_empty() && name.chars().all(is_name_char),
        "bad tag name {name:?}"
    );
    let mut attrs = HashMap::new();
    let mut rest = body[end..].trim_start();
    while !rest.is_empty() {
        let eq = rest
            .find('=')
            .unwrap_or_else(|| panic!("<{name}>: attribute without value in {rest:?}"));
        let key = rest[..eq].trim().to_string();
        assert!(
            !key.is_empty() && key.chars().all(is_name_char),
            "<{name}>: bad attribute name {key:?}"
        );
        let after = rest[eq + 1..].trim_start();
        assert!(after.starts_with('"'), "<{name}> {key}: unquoted value");
        let close = after[1..]
            .find('"')
            .unwrap_or_else(|| panic!("<{name}> {key}: unterminated value"));
        let value = &after[1..1 + close];
        assert!(!value.contains('<'), "<{name}> {key}: raw '<' in value");
        for (i, _) in value.match_indices('&') {
            let ent = &value[i..];
            assert!(
                ["&amp;", "&lt;", "&gt;", "&quot;", "&apos;"]
                    .iter()
                    .any(|e| ent.starts_with(e)),
                "<{name}> {key}: raw '&' in value"
            );
        }
        assert!(
            attrs.insert(key.clone(), value.to_string()).is_none(),
            "<{name}>: duplicate attribute {key}"
        );
        rest = after[close + 2..].trim_start();
    }
    (name, attrs)
}

/// Minimal well-formedness check and parser: prolog, comments (no `--` inside), balanced tags,
/// no text content, exactly one root element. Returns the root and the comments' texts.
fn parse_xml(text: &str) -> (Elem, Vec<String>) {
    let mut rest = text.trim_start();
    assert!(rest.starts_with("<?xml"), "missing XML declaration");
    rest = &rest[rest.find("?>").expect("unterminated declaration") + 2..];
    let mut stack: Vec<Elem> = Vec::new();
    let mut root: Option<Elem> = None;
    let mut comments = Vec::new();
    loop {
        let lt = match rest.find('<') {
            Some(i) => i,
            None => {
                assert!(rest.trim().is_empty(), "text after the root element");
                break;
            }
        };
        assert!(
            rest[..lt].trim().is_empty(),
            "unexpected text content {:?}",
            &rest[..lt]
        );
        rest = &rest[lt..];
        if let Some(r) = rest.strip_prefix("<!--") {
            let end = r.find("-->").expect("unterminated comment");
            let body = &r[..end];
            assert!(
                !body.contains("--") && !body.ends_with('-'),
                "illegal '--' in comment {body:?}"
            );
            comments.push(body.to_string());
            rest = &r[end + 3..];
            continue;
        }
        let gt = rest.find('>').expect("unterminated tag");
        let tag = &rest[1..gt];
        rest = &rest[gt + 1..];
        assert!(root.is_none(), "content after the root element");
        if let Some(name) = tag.strip_prefix('/') {
            let e = stack
                .pop()
                .unwrap_or_else(|| panic!("closing </{name}> without opening tag"));
            assert_eq!(e.name, name.trim(), "mismatched closing tag");
            match stack.last_mut() {
                Some(p) => p.children.push(e),
                None => root = Some(e),
            }
        } else if let Some(body) = tag.strip_suffix('/') {
            let (name, attrs) = parse_tag(body);
            let e = Elem {
                name,
                attrs,
                children: vec![],
            };
            match stack.last_mut() {
                Some(p) => p.children.push(e),
                None => root = Some(e),
            }
        } else {
            let (name, attrs) = parse_tag(tag);
            stack.push(Elem {
                name,
                attrs,
                children: vec![],
            });
        }
    }
    assert!(
        stack.is_empty(),
        "unclosed tags: {:?}",
        stack.iter().map(|e| &e.name).collect::<Vec<_>>()
    );
    (root.expect("no root element"), comments)
}

/// `R = Rz(yaw) Ry(pitch) Rx(roll)` (URDF convention).
fn rpy(v: &[f64]) -> Matrix3<f64> {
    let r = nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), v[0]);
    let p = nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), v[1]);
    let y = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), v[2]);
    (y * p * r).into_inner()
}

fn origin(e: &Elem) -> (Vector3<f64>, Matrix3<f64>) {
    match e.child("origin") {
        Some(o) => {
            let x = o.floats("xyz");
            (Vector3::new(x[0], x[1], x[2]), rpy(&o.floats("rpy")))
        }
        None => (Vector3::zeros(), Matrix3::identity()),
    }
}

/// Structural checks; returns (links by name, joints in chain order from the root, comments).
fn check_structure(arm: &ArmModel, text: &str) -> (HashMap<String, Elem>, Vec<Elem>, Vec<String>) {
    let (robot, comments) = parse_xml(text);
    assert_eq!(robot.name, "robot");
    let mut links = HashMap::new();
    let mut joints = Vec::new();
    for c in &robot.children {
        match c.name.as_str() {
            "link" => assert!(
                links
                    .insert(c.attr("name").to_string(), c.clone())
                    .is_none(),
                "duplicate link"
            ),
            "joint" => joints.push(c.clone()),
            other => panic!("unexpected <{other}> in <robot>"),
        }
    }
    let mut child_of: HashMap<String, Elem> = HashMap::new();
    let mut joint_names = std::collections::HashSet::new();
    for j in &joints {
        assert!(
            joint_names.insert(j.attr("name").to_string()),
            "duplicate joint name"
        );
        let p = j
            .child("parent")
            .expect("joint without parent")
            .attr("link");
        let c = j.child("child").expect("joint without child").attr("link");
        assert!(
            links.contains_key(p),
            "joint {} references missing parent {p}",
            j.attr("name")
        );
        assert!(
            links.contains_key(c),
            "joint {} references missing child {c}",
            j.attr("name")
        );
        assert!(
            child_of.insert(c.to_string(), j.clone()).is_none(),
            "link {c} has two parent joints"
        );
        match j.attr("type") {
            "fixed" => {}
            "continuous" => {
                assert_eq!(j.child("axis").unwrap().floats("xyz"), vec![0.0, -1.0, 0.0])
            }
            t => panic!("unexpected joint type {t}"),
        }
    }
    let roots: Vec<_> = links
        .keys()
        .filter(|l| !child_of.contains_key(*l))
        .collect();
    assert_eq!(
        roots,
        vec!["world"],
        "the tree must have the single root 'world'"
    );
    // Walk the chain from the root (it is a chain: every link has at most one child joint).
    let mut order = Vec::new();
    let mut cur = "world".to_string();
    while let Some(j) = joints
        .iter()
        .find(|j| j.child("parent").unwrap().attr("link") == cur)
    {
        assert_eq!(
            joints
                .iter()
                .filter(|k| k.child("parent").unwrap().attr("link") == cur)
                .count(),
            1
        );
        order.push(j.clone());
        cur = j.child("child").unwrap().attr("link").to_string();
    }
    assert_eq!(
        order.len(),
        joints.len(),
        "joints not reachable from the root"
    );
    assert_eq!(cur, "tool");
    assert_eq!(
        order
            .iter()
            .filter(|j| j.attr("type") == "continuous")
            .count(),
        arm.dof()
    );
    // Inertias: positive mass, PD diagonal inertia satisfying the triangle inequality, and the
    // in-plane inertia in iyy.
    for (j, l) in arm.links.iter().enumerate() {
        let e = &links[&format!("link{}", j + 1)];
        let inertial = e.child("inertial").expect("link without inertial");
        assert_eq!(inertial.child("mass").unwrap().floats("value")[0], l.mass);
        let i = inertial.child("inertia").unwrap();
        let f = |k: &str| i.floats(k)[0];
        let (ixx, iyy, izz) = (f("ixx"), f("iyy"), f("izz"));
        assert_eq!((f("ixy"), f("ixz"), f("iyz")), (0.0, 0.0, 0.0));
        assert_eq!(iyy, l.inertia);
        assert!(ixx >= 0.0 && iyy >= 0.0 && izz >= 0.0);
        for (a, b, c) in [(ixx, iyy, izz), (iyy, izz, ixx), (izz, ixx, iyy)] {
            assert!(a + b >= c, "triangle inequality violated: {a} + {b} < {c}");
        }
        // Armature comment and damping.
        let jn = format!("joint{}", j + 1);
        let key = format!(" of {jn}: ");
        let com = comments
            .iter()
            .find(|c| c.contains("armature") && c.contains(&key))
            .expect("armature comment");
        let val: f64 = com
            .split(&key)
            .nth(1)
            .unwrap()
            .split_whitespace()
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(val, l.reflected_inertia(), "{jn}: armature");
        let joint = order.iter().find(|x| x.attr("name") == jn).unwrap();
        assert_eq!(
            joint.child("dynamics").unwrap().floats("damping")[0],
            l.friction
        );
        assert_eq!(
            joint.child("dynamics").unwrap().floats("friction")[0],
            l.coulomb
        );
    }
    (links, order, comments)
}

/// 3-D evaluation of the parsed URDF at joint angles `q`: tool pose (x, z, φ about −y), mass
/// matrix `Σ m J_vᵀJ_v + J_ωᵀ R I Rᵀ J_ω + diag(armature)`, gravity `G_j = Σ m g ∂z_c/∂q_j`.
fn evaluate(
    arm: &ArmModel,
    links: &HashMap<String, Elem>,
    order: &[Elem],
    q: &[f64],
    g: f64,
) -> ([f64; 3], DMatrix<f64>, Vec<f64>) {
    let n = arm.dof();
    let mut pos = Vector3::zeros();
    let mut rot = Matrix3::identity();
    let mut axes: Vec<(Vector3<f64>, Vector3<f64>)> = Vec::new(); // (point, world axis) per joint
    let mut bodies = Vec::new(); // (mass, world com, world inertia, number of joints above)
    let mut k = 0;
    for j in order {
        let (xyz, r) = origin(j);
        pos += rot * xyz;
        rot *= r;
        if j.attr("type") == "continuous" {
            let a = j.child("axis").unwrap().floats("xyz");
            let axis = Vector3::new(a[0], a[1], a[2]);
            axes.push((pos, rot * axis));
            rot *= nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), q[k])
                .into_inner();
            k += 1;
        }
        let child = &links[j.child("child").unwrap().attr("link")];
        if let Some(inertial) = child.child("inertial") {
            let (c, rc) = origin(inertial);
            let m = inertial.child("mass").unwrap().floats("value")[0];
            let i = inertial.child("inertia").unwrap();
            let f = |s: &str| i.floats(s)[0];
            let ib = Matrix3::new(
                f("ixx"),
                f("ixy"),
                f("ixz"),
                f("ixy"),
                f("iyy"),
                f("iyz"),
                f("ixz"),
                f("iyz"),
                f("izz"),
            );
            let rw = rot * rc;
            bodies.push((m, pos + rot * c, rw * ib * rw.transpose(), k));
        }
    }
    let mut mass = DMatrix::zeros(n, n);
    let mut grav = vec![0.0; n];
    for (m, c, iw, above) in &bodies {
        let mut jv = DMatrix::zeros(3, n);
        let mut jw = DMatrix::zeros(3, n);
        for (j, (p, a)) in axes.iter().enumerate().take(*above) {
            jv.set_column(j, &a.cross(&(c - p)));
            jw.set_column(j, a);
        }
        let iw = DMatrix::from_fn(3, 3, |r, s| iw[(r, s)]);
        mass += *m * jv.transpose() * &jv + jw.transpose() * iw * &jw;
        for (j, gj) in grav.iter_mut().enumerate() {
            *gj += m * g * jv[(2, j)];
        }
    }
    for (j, l) in arm.links.iter().enumerate() {
        mass[(j, j)] += l.reflected_inertia();
    }
    // Tool frame: x axis in the x–z plane; angle about −y from +x towards +z.
    let phi = rot[(2, 0)].atan2(rot[(0, 0)]);
    assert!(rot[(1, 1)] > 1.0 - 1e-12, "tool frame left the x–z plane");
    ([pos[0], pos[2], phi], mass, grav)
}

/// The paper arms and random arms (2–5 joints): structure checks, and the URDF's own 3-D model
/// reproduces etcoop's tool pose, M and G at random q. Tolerance 1e-12: the same quantities
/// through a different algorithm (3-D rotations, cross products) on O(1) values; the numbers in
/// the file round-trip exactly (shortest round-trip formatting).
#[test]
fn urdf_is_well_formed_and_reproduces_the_model() {
    let mut rng = Rng::new(0x0DF);
    let mut arms = paper_system().arms;
    for _ in 0..50 {
        arms.push(random_arm_any(&mut rng));
    }
    let g = 9.8;
    let (mut e_pose, mut e_m, mut e_g): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for arm in &arms {
        let text = arm_to_urdf(arm);
        let (links, order, _) = check_structure(arm, &text);
        for _ in 0..5 {
            let (q, _, _) = random_state(&mut rng, arm.dof());
            let (pose, m, gr) = evaluate(arm, &links, &order, &q, g);
            let mut d = arm.data();
            forward_kinematics(arm, &mut d, &q);
            mass_matrix(arm, &mut d);
            gravity_torque(arm, &mut d, g);
            let ep = (pose[0] - d.tool_pose[0])
                .abs()
                .max((pose[1] - d.tool_pose[1]).abs())
                .max(wrap_angle(pose[2] - d.tool_pose[2]).abs());
            e_pose = e_pose.max(ep);
            e_m = e_m.max(max_abs_diff(&m, &d.mass));
            e_g = e_g.max(max_abs_diff_slice(&gr, d.gravity.as_slice()));
            assert!(
                ep < 1e-12 && e_m < 1e-12 && e_g < 1e-12,
                "{}: pose {ep:e}, M {e_m:e}, G {e_g:e}",
                arm.name
            );
        }
    }
    println!("URDF 3-D model vs etcoop: |Δpose| = {e_pose:e}, |ΔM| = {e_m:e}, |ΔG| = {e_g:e}");
}

/// Names are escaped, negative zeros are not written, and no number uses exponent notation
/// (some URDF parsers reject it).
#[test]
fn urdf_text_details() {
    let mut arm = paper_system().arms[0].clone();
    arm.name = "a<&\"b".into();
    let text = arm_to_urdf(&arm);
    let (robot, _) = parse_xml(&text);
    assert_eq!(robot.attr("name"), "a&lt;&amp;&quot;b");
    assert!(
        !text.contains("\"-0 ") && !text.contains(" -0 ") && !text.contains(" -0\""),
        "negative zero written"
    );
    let mut rng = Rng::new(5);
    for _ in 0..50 {
        let arm = random_arm_any(&mut rng);
        let text = arm_to_urdf(&arm);
        for tok in text.split(['"', ' ']) {
            if tok.parse::<f64>().is_ok() {
                assert!(
                    !tok.contains('e') && !tok.contains('E'),
                    "exponent notation: {tok}"
                );
            }
        }
    }
}
