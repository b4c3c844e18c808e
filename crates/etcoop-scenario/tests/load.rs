//! Scenario loading at the library level: every built-in compiles, `--set` reaches any field,
//! and every error is one line that names the field.
use etcoop_scenario::{builtins, load, ScenarioError};

fn sets(s: &[&str]) -> Vec<String> {
    s.iter().map(|x| x.to_string()).collect()
}

fn err(name: &str, s: &[&str]) -> (ScenarioError, String) {
    let e = load(name, &sets(s)).expect_err("should fail");
    let m = e.to_string();
    assert!(!m.contains('\n'), "multi-line error: {m:?}");
    (e, m)
}

#[test]
fn every_builtin_compiles() {
    for name in builtins::names() {
        let c = load(name, &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(c.spec.name, name);
        assert!(c.run.duration > 0.0);
    }
}

#[test]
fn overrides_reach_nested_fields_and_replace_tables() {
    let c = load(
        "paper-passive",
        &sets(&[
            "gravity=0",
            "arms.1.links.2.mass=0.75",
            "object.initial_pose=[0.1, 0.12, 0.05]",
        ]),
    )
    .unwrap();
    assert_eq!(c.model.gravity, 0.0);
    assert_eq!(c.model.arms[1].links[2].mass, 0.75);
    assert_eq!(c.run.x0, [0.1, 0.12, 0.05]);
    // Replacing a whole table drops the law-specific fields of `paper`'s controller.
    let c = load(
        "paper",
        &sets(&[
            "controller={ kind = \"none\" }",
            "trigger={ kind = \"tt\" }",
        ]),
    )
    .unwrap();
    assert_eq!(c.controller().name(), "none");
}

#[test]
fn errors_name_the_field_on_one_line() {
    let (e, m) = err("paper-passive", &["object.colour=3"]);
    assert!(
        matches!(e, ScenarioError::Field { ref field, .. } if field == "object.colour"),
        "{m}"
    );
    assert!(!m.contains("in `object`"), "{m}");
    let (_, m) = err("paper-passive", &["duration=\"abc\""]);
    assert!(m.contains("field `duration`") && m.contains("abc"), "{m}");
    let (_, m) = err("paper-passive", &["arms.0.links.1.mass=-1"]);
    assert!(
        m.contains("arms[0].links[1].mass") && m.contains("-1"),
        "{m}"
    );
    let (_, m) = err("paper-passive", &["gravity=nan"]);
    assert!(m.contains("gravity") && m.contains("NaN"), "{m}");
    let (_, m) = err("paper-passive", &["object.initial_pose=[5.0, 0.1, 0.0]"]);
    assert!(
        m.contains("object.initial_pose") && m.contains("unreachable"),
        "{m}"
    );
    let (_, m) = err("paper-passive", &["object.initial_pose=[-0.105, 0.0, 0.0]"]);
    assert!(
        m.contains("object.initial_pose") && m.contains("singular"),
        "{m}"
    );
    let (e, m) = err("paper-passive", &["arms.9.mass=1"]);
    assert!(
        matches!(e, ScenarioError::Override { .. }) && m.contains("out of range"),
        "{m}"
    );
    let (e, _) = err("/nonexistent/scenario.toml", &[]);
    assert!(matches!(e, ScenarioError::NotFound(..)));
}

#[test]
fn syntax_errors_carry_the_line() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("etcoop-scenario");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("bad.toml");
    std::fs::write(&p, "name = \"x\"\nduration = 1.0\nobject = { mass = [1\n").unwrap();
    let (e, m) = err(p.to_str().unwrap(), &[]);
    assert!(
        matches!(e, ScenarioError::Parse { line: Some(3), .. }),
        "{m}"
    );
    assert!(m.contains("bad.toml:3"), "{m}");
}
