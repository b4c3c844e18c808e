//! Scenario-layer hardening: a table must be a table (in files and in `--set`), every TOML
//! syntax error carries a message, the documented ranges are what the validator enforces, and
//! `--set SECTION.kind=…` switches a tagged section's kind.
use etcoop_scenario::spec::{ControllerSpec, TriggerSpec};
use etcoop_scenario::{builtins, load, load_text, network::NetworkSpec, ScenarioError};

fn sets(s: &[&str]) -> Vec<String> {
    s.iter().map(|x| x.to_string()).collect()
}

/// `(field, message)` of a field error (panics on success or another kind of error).
fn field_error(name: &str, s: &[&str]) -> (String, String) {
    match load(name, &sets(s)) {
        Err(ScenarioError::Field { field, message, .. }) => (field, message),
        Err(e) => panic!("{name} {s:?}: expected a field error, got {e}"),
        Ok(_) => panic!("{name} {s:?}: accepted"),
    }
}

/// A `--set` path (`arms.0.grasp`) in the spec's error notation (`arms[0].grasp`).
fn spec_path(dotted: &str) -> String {
    let mut out = String::new();
    for p in dotted.split('.') {
        if p.parse::<usize>().is_ok() {
            out.push_str(&format!("[{p}]"));
        } else {
            if !out.is_empty() {
                out.push('.');
            }
            out.push_str(p);
        }
    }
    out
}

/// Every table of a value tree (but the root), as a dotted `--set` path; array elements that
/// are tables too (`arms.0`, `arms.0.links.1`).
fn tables(v: &toml::Value, path: &str, out: &mut Vec<String>) {
    let child = |k: &str| {
        if path.is_empty() {
            k.to_string()
        } else {
            format!("{path}.{k}")
        }
    };
    match v {
        toml::Value::Table(t) => {
            if !path.is_empty() {
                out.push(path.to_string());
            }
            for (k, x) in t {
                tables(x, &child(k), out);
            }
        }
        toml::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                tables(x, &child(&i.to_string()), out);
            }
        }
        _ => {}
    }
}

fn assert_table_expected(name: &str, path: &str, value: &str) {
    let set = format!("{path}={value}");
    let (field, message) = field_error(name, &[&set]);
    assert_eq!(field, spec_path(path), "{name} --set {set}: {message}");
    assert!(
        message.contains("expected a table"),
        "{name} --set {set}: {field}: {message}"
    );
}

/// Sections and sub-tables that the built-ins leave to their defaults (so the walk over the
/// built-ins' trees does not see them): `(scenario, path)`.
const DEFAULTED: &[(&str, &str)] = &[
    ("paper", "plant"),
    ("paper", "sensors"),
    ("paper", "sensors.noise"),
    ("paper", "belief"),
    ("paper", "kernels"),
    ("paper", "controller.force"),
    ("paper", "controller.adaptation"),
    ("paper", "controller.regressor_terms"),
    ("paper", "controller.sr_inverse"),
    ("paper", "arms.0.grasp"),
    ("paper", "object"),
    ("paper-3d", "plant.rapier"),
    ("paper-3d", "controller.adaptation"),
    ("paper-3d", "controller.force"),
    ("paper-3d", "arms.1.grasp"),
    ("paper-truetime", "kernels.sensor"),
    ("paper-truetime", "kernels.controller.exec"),
    ("paper-wlan", "network.interferers.0"),
];

#[test]
fn a_table_given_as_an_array_is_an_error_naming_the_field() {
    // The reported cases.
    for (name, set) in [
        ("paper", "sensors.noise=[0.01]"),
        ("paper", "plant=[0.0,0.0]"),
        ("paper", "kernels=[]"),
        ("paper", "belief=[0.5]"),
        ("paper", "controller.force=[1.0]"),
        ("paper", "controller.adaptation=[1.0]"),
        ("paper-3d", "plant.rapier=[0.001]"),
        ("paper", "arms.0.grasp=[[0.0,0.0]]"),
    ] {
        let (path, value) = set.split_once('=').unwrap();
        assert_table_expected(name, path, value);
    }
    // Every table of every built-in, and the defaulted ones, as `[]` and as a non-empty array.
    let mut n = 0;
    for (name, _, _) in builtins::BUILTINS {
        let (_, tree) = etcoop_scenario::tree(name, &[]).unwrap();
        let mut paths = Vec::new();
        tables(&tree, "", &mut paths);
        paths.extend(
            DEFAULTED
                .iter()
                .filter(|d| d.0 == *name)
                .map(|d| d.1.to_string()),
        );
        for p in &paths {
            for value in ["[]", "[0.0, 1.0]"] {
                assert_table_expected(name, p, value);
                n += 1;
            }
        }
    }
    assert!(n > 300, "only {n} cases");
}

#[test]
fn a_table_given_as_an_array_in_a_file_is_an_error() {
    let text = builtins::source("paper").unwrap().1;
    // `[plant]` becomes `plant = [...]` (a top-level key, so it goes before the first table).
    let start = text.find("[plant]").unwrap();
    let end = start + text[start..].find("[object]").unwrap();
    for (line, field) in [
        ("plant = [2500.0, 0.0]", "plant"),
        ("sensors = { noise = [0.01] }", "sensors.noise"),
        ("kernels = []", "kernels"),
    ] {
        let t = format!("{line}\n{}{}", &text[..start], &text[end..]);
        match load_text("f.toml", &t, &[]) {
            Err(ScenarioError::Field {
                field: f, message, ..
            }) => {
                assert_eq!(f, field, "{message}");
                assert!(message.contains("expected a table"), "{message}");
            }
            other => panic!("{field}: {other:?}"),
        }
    }
}

#[test]
fn every_toml_syntax_error_has_a_message_and_a_position() {
    for (text, line, what) in [
        ("# c\rname = \"a\"\n", 1, "carriage return"),
        ("# c\u{1}\nname = \"a\"\n", 1, "U+0001"),
        ("name = \"a\"\n# \u{7f}\n", 2, "U+007F"),
        ("name = \"a\u{0}\"\n", 1, "invalid basic string"),
        ("name = \"a\"\nx = \n", 2, ""),
        ("name = \"a\"\n[x\n", 2, ""),
        ("name = \"a", 1, ""),
    ] {
        match load_text("cr.toml", text, &[]) {
            Err(e @ ScenarioError::Parse { .. }) => {
                let ScenarioError::Parse {
                    message, line: l, ..
                } = &e
                else {
                    unreachable!()
                };
                let shown = e.to_string();
                assert_eq!(*l, Some(line), "{text:?}: {shown}");
                assert!(message.contains("(column "), "{text:?}: {shown}");
                let body = message.split(" (column ").next().unwrap();
                assert!(!body.trim().is_empty(), "{text:?}: empty message: {shown}");
                assert!(shown.contains(what), "{text:?}: {shown}");
                assert!(!shown.contains('\n'), "{shown:?}");
            }
            other => panic!("{text:?}: {other:?}"),
        }
    }
}

#[test]
fn the_reported_doc_validator_disagreements() {
    let (f, m) = field_error("paper", &["arms.0.links.2.inertia=0"]);
    assert_eq!(f, "arms[0].links[2].inertia", "{m}");
    let (f, m) = field_error("paper", &["controller.adaptation.memory=0"]);
    assert_eq!(f, "controller.adaptation.memory", "{m}");
    let (f, m) = field_error("paper", &["reference.rate=0"]);
    assert_eq!(f, "reference.rate", "{m}");
    // …while a lemniscate at rate 0 with no harmonics to feed is a constant pose.
    load(
        "paper",
        &sets(&["reference.rate=0", "controller.regressor_terms.harmonics=0"]),
    )
    .unwrap();
    let (f, m) = field_error("paper-3d", &["arms.0.links=[]"]);
    assert_eq!(f, "arms[0].links", "{m}");
    // Any 64-bit seed: TOML integers are signed, a negative one is its two's complement.
    let c = load("paper", &sets(&["seed=-1"])).unwrap();
    assert_eq!(c.spec.seed, u64::MAX);
    let c = load("paper", &sets(&["seed=-9223372036854775808"])).unwrap();
    assert_eq!(c.spec.seed, 1 << 63);
    let c = load("paper", &sets(&["seed=9223372036854775807"])).unwrap();
    assert_eq!(c.spec.seed, i64::MAX as u64);
    let (f, _) = field_error("paper", &["seed=1.5"]);
    assert_eq!(f, "seed");
}

/// One documented bound: `path` rejected at `bad` (the error names `field`), accepted at
/// `good`, on `scenario` with `extra` overrides.
struct Bound {
    scenario: &'static str,
    extra: &'static [&'static str],
    path: &'static str,
    bad: &'static str,
    good: &'static str,
    field: &'static str,
}

const fn b(
    scenario: &'static str,
    path: &'static str,
    bad: &'static str,
    good: &'static str,
    field: &'static str,
) -> Bound {
    Bound {
        scenario,
        extra: &[],
        path,
        bad,
        good,
        field,
    }
}

const fn bx(
    scenario: &'static str,
    extra: &'static [&'static str],
    path: &'static str,
    bad: &'static str,
    good: &'static str,
    field: &'static str,
) -> Bound {
    Bound {
        scenario,
        extra,
        path,
        bad,
        good,
        field,
    }
}

/// The ranges docs/scenarios.md states, field by field, each just outside and just inside.
const BOUNDS: &[Bound] = &[
    // Numbers: magnitude 0 or in [1e-15, 1e12].
    b("paper", "gravity", "1.1e12", "1e12", "gravity"),
    b("paper", "object.length", "9e-16", "1e-15", "object.length"),
    // Top level.
    b("paper", "gravity", "-1e-9", "0", "gravity"),
    b("paper", "duration", "0", "0.01", "duration"),
    b("paper", "duration", "0.015", "0.02", "duration"),
    b("paper", "sample_time", "0", "0.01", "sample_time"),
    b("paper", "plant_step", "0", "0.001", "plant_step"),
    b("paper", "plant_step", "0.0101", "0.01", "plant_step"),
    bx(
        "paper",
        &["duration=10000"],
        "sample_time",
        "0.0099",
        "0.01",
        "duration",
    ),
    bx(
        "paper-passive",
        &["duration=1000"],
        "plant_step",
        "0.00009",
        "0.0001",
        "plant_step",
    ),
    b("paper", "name", "\"\"", "\"a\"", "name"),
    // [plant].
    b(
        "paper",
        "plant.baumgarte_kp",
        "-1",
        "0",
        "plant.baumgarte_kp",
    ),
    b(
        "paper",
        "plant.baumgarte_kd",
        "-1",
        "0",
        "plant.baumgarte_kd",
    ),
    b(
        "paper",
        "plant.max_constraint_error",
        "0",
        "1e-3",
        "plant.max_constraint_error",
    ),
    b(
        "paper",
        "plant.max_object_excursion",
        "0",
        "5",
        "plant.max_object_excursion",
    ),
    b(
        "paper",
        "plant.max_joint_speed",
        "0",
        "200",
        "plant.max_joint_speed",
    ),
    b("paper", "plant.min_sigma", "-1e-9", "0", "plant.min_sigma"),
    b(
        "paper",
        "plant.tolerance",
        "1.1e-2",
        "1e-2",
        "plant.tolerance",
    ),
    b(
        "paper",
        "plant.tolerance",
        "9e-15",
        "1e-14",
        "plant.tolerance",
    ),
    bx(
        "paper-3d-passive",
        &["plant.engine=rapier"],
        "plant.rapier.dt",
        "0.0011",
        "0.001",
        "plant.rapier.dt",
    ),
    bx(
        "paper-3d-passive",
        &["plant.engine=rapier"],
        "plant.rapier.dt",
        "0",
        "0.0005",
        "plant.rapier.dt",
    ),
    bx(
        "paper-3d-passive",
        &["plant.engine=rapier", "duration=0.05"],
        "plant.rapier.solver_iterations",
        "1001",
        "1000",
        "plant.rapier.solver_iterations",
    ),
    bx(
        "paper-3d-passive",
        &["plant.engine=rapier"],
        "plant.rapier.solver_iterations",
        "0",
        "1",
        "plant.rapier.solver_iterations",
    ),
    bx(
        "paper-3d-passive",
        &["plant.engine=rapier", "duration=0.05"],
        "plant.rapier.pgs_iterations",
        "1001",
        "1000",
        "plant.rapier.pgs_iterations",
    ),
    bx(
        "paper-3d-passive",
        &["plant.engine=rapier"],
        "plant.rapier.pgs_iterations",
        "0",
        "1",
        "plant.rapier.pgs_iterations",
    ),
    // [object].
    b("paper", "object.mass", "0", "5", "object.mass"),
    b("paper", "object.inertia", "0", "0.9", "object.inertia"),
    b("paper-3d", "object.mass", "0", "5", "object.mass"),
    // [[arms]] links.
    b(
        "paper",
        "arms.0.links.0.length",
        "0",
        "0.221",
        "arms[0].links[0].length",
    ),
    b(
        "paper",
        "arms.0.links.0.mass",
        "0",
        "1.5",
        "arms[0].links[0].mass",
    ),
    b(
        "paper",
        "arms.0.links.2.inertia",
        "0",
        "0.001",
        "arms[0].links[2].inertia",
    ),
    b(
        "paper",
        "arms.0.links.1.rotor_inertia",
        "-1e-9",
        "0",
        "arms[0].links[1].rotor_inertia",
    ),
    b(
        "paper",
        "arms.0.links.1.friction",
        "-1e-9",
        "0",
        "arms[0].links[1].friction",
    ),
    b(
        "paper",
        "arms.0.links.1.coulomb",
        "-1e-9",
        "0",
        "arms[0].links[1].coulomb",
    ),
    b(
        "paper",
        "arms.0.links.1.coulomb_velocity",
        "0",
        "0.05",
        "arms[0].links[1].coulomb_velocity",
    ),
    b(
        "paper",
        "arms.0.links",
        "[]",
        "[{length=0.221,mass=1.5},{length=0.221,mass=1.2},{length=0.145,mass=0.5}]",
        "arms[0].links",
    ),
    // Spatial arms.
    b(
        "paper-3d",
        "arms.0.effort_limits",
        "[50,50,20,20,0]",
        "[50,50,20,20,1e-3]",
        "arms[0].effort_limits[4]",
    ),
    // [disturbance].
    b(
        "paper",
        "disturbance.scale",
        "nan",
        "0",
        "disturbance.scale",
    ),
    // [reference].
    b("paper", "reference.rate", "157.08", "1", "reference.rate"),
    // [controller].
    b(
        "paper-passive",
        "controller",
        "{kind=\"gravity-compensation\",model_error=-1}",
        "{kind=\"gravity-compensation\",model_error=-0.99}",
        "controller.model_error",
    ),
    b(
        "paper",
        "controller.sr_inverse.damping",
        "0",
        "1e-3",
        "controller.sr_inverse.damping",
    ),
    b(
        "paper",
        "controller.adaptation.memory",
        "0",
        "1e-3",
        "controller.adaptation.memory",
    ),
    b(
        "paper",
        "controller.adaptation.gain",
        "-1e-9",
        "0",
        "controller.adaptation.gain",
    ),
    b(
        "paper-3d",
        "controller.c1",
        "[1,1,1,0]",
        "[1,1,1,1e-3]",
        "controller.c1[3]",
    ),
    b("paper-3d", "controller.delta", "0", "1", "controller.delta"),
    b(
        "paper-3d",
        "controller.damping_max",
        "-1",
        "0",
        "controller.damping_max",
    ),
    b(
        "paper-3d",
        "controller.adaptation.bound",
        "1.01",
        "1",
        "controller.adaptation.bound",
    ),
    b(
        "paper-3d",
        "controller.adaptation.bound",
        "-0.01",
        "0",
        "controller.adaptation.bound",
    ),
    // [belief].
    b(
        "paper",
        "belief.link_mass",
        "-1e-9",
        "0",
        "belief.link_mass",
    ),
    b("paper", "belief.friction", "-1e-9", "0", "belief.friction"),
    // [trigger].
    b("paper", "trigger.xi", "1", "0.99", "trigger.xi"),
    b("paper", "trigger.xi", "0", "0.01", "trigger.xi"),
    b("paper", "trigger.epsilon", "-1e-9", "0", "trigger.epsilon"),
    b("paper", "trigger.xi_f", "-1e-9", "0", "trigger.xi_f"),
    b(
        "paper",
        "trigger.epsilon_f",
        "-1e-9",
        "0",
        "trigger.epsilon_f",
    ),
    // [sensors].
    b("paper", "sensors.noise.q", "-1e-9", "0", "sensors.noise.q"),
    b(
        "paper",
        "sensors.noise.wrench",
        "-1e-9",
        "0",
        "sensors.noise.wrench",
    ),
    // [kernels].
    b(
        "paper-truetime",
        "kernels.wire_delay",
        "-1e-9",
        "0",
        "kernels.wire_delay",
    ),
    b(
        "paper-truetime",
        "kernels.sensor.period",
        "0",
        "0.01",
        "kernels.sensor.period",
    ),
    b(
        "paper-truetime",
        "kernels.sensor.offset",
        "-1e-9",
        "0",
        "kernels.sensor.offset",
    ),
    b(
        "paper-truetime",
        "kernels.controller.deadline",
        "0",
        "0.01",
        "kernels.controller.deadline",
    ),
    // [network] (wlan interferers).
    b(
        "paper-wlan",
        "network.interferers.0.bw_share",
        "1.01",
        "1",
        "network.interferers[0].bw_share",
    ),
    b(
        "paper-wlan",
        "network.interferers.0.period",
        "0",
        "1e-3",
        "network.interferers[0].period",
    ),
];

#[test]
fn every_documented_bound_fails_just_outside_and_passes_just_inside() {
    let mut failures = Vec::new();
    for x in BOUNDS {
        let with = |v: &str| {
            let mut s: Vec<String> = x.extra.iter().map(|e| e.to_string()).collect();
            s.push(format!("{}={v}", x.path));
            load(x.scenario, &s)
        };
        match with(x.bad) {
            Err(ScenarioError::Field { field, .. }) if field == x.field => {}
            other => failures.push(format!(
                "{} {}={} must be rejected at {}, got {:?}",
                x.scenario,
                x.path,
                x.bad,
                x.field,
                other.map(|_| "accepted").map_err(|e| e.to_string())
            )),
        }
        if let Err(e) = with(x.good) {
            failures.push(format!(
                "{} {}={} must be accepted: {e}",
                x.scenario, x.path, x.good
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn changing_a_sections_kind_by_set_works() {
    // The three of the report, on `paper`.
    let c = load("paper", &sets(&["trigger.kind=\"tt\""])).unwrap();
    assert_eq!(c.spec.trigger, TriggerSpec::Tt);
    assert_eq!(c.notes.len(), 1, "{:?}", c.notes);
    let n = &c.notes[0];
    assert!(
        n.contains("trigger.kind `lyapunov` -> `tt`") && n.contains("`trigger.xi`"),
        "{n}"
    );
    assert!(!n.contains('\n'));
    let c = load("paper", &sets(&["controller.kind=\"ab\""])).unwrap();
    let ControllerSpec::Ab(ab) = &c.spec.controller else {
        panic!("{:?}", c.spec.controller)
    };
    // Fields both kinds have keep their values.
    let ControllerSpec::Proposed(p) = &load("paper", &[]).unwrap().spec.controller else {
        panic!()
    };
    assert_eq!(ab.c1, p.c1);
    let c = load("paper", &sets(&["network.kind=\"bernoulli\""])).unwrap();
    assert!(matches!(c.spec.network, NetworkSpec::Bernoulli(_)));
    // A bare word works as in every `--set`.
    assert!(load("paper", &sets(&["trigger.kind=tt"])).is_ok());
    // The dropped fields of a no-parameter kind.
    let c = load("paper", &sets(&["controller.kind=none", "trigger.kind=tt"])).unwrap();
    assert_eq!(c.spec.controller, ControllerSpec::None);
    assert_eq!(c.notes.len(), 2, "{:?}", c.notes);
    // Every tagged section: disturbance, reference, network.jitter, kernels exec.
    let c = load(
        "paper",
        &sets(&["disturbance.scale=2", "disturbance.kind=none"]),
    )
    .unwrap();
    assert!(c.notes[0].contains("`disturbance.scale`"), "{:?}", c.notes);
    let (f, _) = field_error("paper", &["reference.kind=hold"]);
    assert_eq!(f, "reference.pose", "hold has no default pose");
    let c = load(
        "paper",
        &sets(&[
            "reference.kind=hold",
            "reference.pose=[0.1,0.1,0.0]",
            "controller.regressor_terms.harmonics=0",
        ]),
    )
    .unwrap();
    assert!(c.notes[0].contains("`reference.center`"), "{:?}", c.notes);
    let c = load(
        "paper",
        &sets(&[
            "network={kind=\"delay\",delay=0.001,jitter={kind=\"uniform\",max=0.001}}",
            "network.jitter.kind=exponential",
            "network.jitter.mean=0.001",
        ]),
    )
    .unwrap();
    assert!(c.notes[0].contains("`network.jitter.max`"), "{:?}", c.notes);
    let c = load(
        "paper-truetime",
        &sets(&["kernels.controller.exec.kind=measured"]),
    )
    .unwrap();
    assert!(
        c.notes[0].contains("`kernels.controller.exec.value`"),
        "{:?}",
        c.notes
    );
    // Nothing dropped: no note.
    let c = load("paper", &sets(&["trigger.kind=dynamic"])).unwrap();
    assert!(c.notes.is_empty(), "{:?}", c.notes);
    // The same kind again: nothing changes.
    let c = load("paper", &sets(&["trigger.kind=lyapunov"])).unwrap();
    assert!(c.notes.is_empty());
    // A field the new kind does not have, given in the file, is still an error.
    let text = builtins::source("paper").unwrap().1;
    let text = text.replacen("kind = \"lyapunov\"", "kind = \"tt\"", 1);
    match load_text("f.toml", &text, &[]) {
        Err(ScenarioError::Field { field, message, .. }) => {
            assert!(field.starts_with("trigger."), "{field}: {message}");
            assert!(message.contains("unknown field"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    // An unknown new kind is reported with its field.
    let (f, m) = field_error("paper", &["trigger.kind=nope"]);
    assert_eq!(f, "trigger.kind", "{m}");
}
