//! Regression tests for the defects found by the malformed-input corpus, at the
//! library level (the CLI's exit codes and files are checked in `crates/etcoop/tests/hardening.rs`).
use etcoop_scenario::{builtins, load, spec, ScenarioError};

fn sets(s: &[&str]) -> Vec<String> {
    s.iter().map(|x| x.to_string()).collect()
}

/// The error of loading `name` with `s`, which must be a one-line field error at `field`.
fn field_err(name: &str, s: &[&str], field: &str) -> String {
    let e = load(name, &sets(s)).expect_err(&format!("{s:?} should fail"));
    let m = e.to_string();
    assert!(!m.contains('\n'), "multi-line: {m}");
    match &e {
        ScenarioError::Field { field: f, .. } => {
            assert_eq!(f, field, "{s:?}: {m}")
        }
        other => panic!("{s:?}: not a field error: {other}"),
    }
    m
}

#[test]
fn type_errors_inside_tagged_tables_name_the_field() {
    field_err("paper", &["trigger.xi=\"abc\""], "trigger.xi");
    field_err("paper", &["controller.c3=true"], "controller.c3");
    field_err("paper", &["reference.amplitude=[]"], "reference.amplitude");
    field_err("paper", &["disturbance.scale=x"], "disturbance.scale");
    field_err(
        "paper-wlan",
        &["network.retry_limit=-1"],
        "network.retry_limit",
    );
    field_err(
        "paper-wlan",
        &["network.interferers.0.bits=\"x\""],
        "network.interferers[0].bits",
    );
    field_err(
        "paper-wlan",
        &["network.interferers.0.bits=-1"],
        "network.interferers[0].bits",
    );
    field_err(
        "paper",
        &["controller.adaptation.gain=\"a\""],
        "controller.adaptation.gain",
    );
    field_err(
        "paper",
        &["controller.sr_inverse.damping=[1]"],
        "controller.sr_inverse.damping",
    );
    // Nested tagged table, flattened parameters, missing fields.
    field_err(
        "paper",
        &[r#"network={kind="delay",jitter={kind="uniform",max="x"}}"#],
        "network.jitter.max",
    );
    field_err(
        "paper",
        &[r#"trigger={kind="dynamic",xi="a"}"#],
        "trigger.xi",
    );
    field_err(
        "paper",
        &[r#"trigger={kind="dynamic",lambda="a"}"#],
        "trigger.lambda",
    );
    field_err("paper", &[r#"trigger={kind="fixed"}"#], "trigger.m");
    field_err("paper", &["trigger.kind=3"], "trigger.kind");
    field_err("paper", &["trigger=3"], "trigger");
    let m = field_err("paper", &["trigger.kind=nope"], "trigger.kind");
    assert!(m.contains("lyapunov") && m.contains("nope"), "{m}");
}

#[test]
fn kinds_without_parameters_reject_every_key() {
    for (s, f) in [
        ("network.loss_prob=0.9", "network.loss_prob"),
        (r#"trigger={kind="tt",xi=0.1}"#, "trigger.xi"),
        (r#"controller={kind="none",c3=1.0}"#, "controller.c3"),
        (
            r#"disturbance={kind="none",scale=2.0}"#,
            "disturbance.scale",
        ),
        (
            r#"network={kind="delay",jitter={kind="none",max=1.0}}"#,
            "network.jitter.max",
        ),
    ] {
        let m = field_err("paper", &[s], f);
        assert!(m.contains("unknown field"), "{m}");
    }
    // The sweep of the corpus: every grid point of a parameter the channel does not have fails.
    field_err("paper", &["network.loss_prob=2.0"], "network.loss_prob");
}

#[test]
fn missing_validation_is_caught() {
    for v in ["nan", "inf", "-1"] {
        field_err("paper", &[&format!("trigger.xi_f={v}")], "trigger.xi_f");
        field_err(
            "paper",
            &[&format!("trigger.epsilon_f={v}")],
            "trigger.epsilon_f",
        );
    }
    for f in ["lambda_plus", "lambda_minus", "damping"] {
        for v in ["-1", "nan"] {
            let p = format!("controller.sr_inverse.{f}");
            field_err("paper", &[&format!("{p}={v}")], &p);
        }
    }
    field_err(
        "paper",
        &["controller.sr_inverse.lambda_plus=0.001"],
        "controller.sr_inverse.lambda_plus",
    );
    field_err(
        "paper",
        &["controller.sr_inverse.extra=1"],
        "controller.sr_inverse.extra",
    );
    field_err("paper", &["name=\"\""], "name");
    field_err("paper", &["name=\"a\\nb\""], "name");
    field_err("paper", &["arms.0.name=\"   \""], "arms[0].name");
    // The companion is switched off by name, not by a negative gain.
    let c = load("paper", &sets(&["trigger.internal_force=false"])).unwrap();
    assert!(matches!(c.spec.trigger, spec::TriggerSpec::Lyapunov(ref p) if !p.internal_force));
}

#[test]
fn configuration_errors_are_not_reported_as_divergence() {
    field_err("paper", &["reference.amplitude=nan"], "reference.amplitude");
    field_err("paper", &["controller.delta=1e-320"], "controller.delta");
    let m = field_err("paper", &[r#"controller={kind="none"}"#], "trigger.kind");
    assert!(m.contains("lyapunov") && m.contains("none"), "{m}");
    field_err(
        "paper",
        &[r#"controller={kind="gravity-compensation"}"#],
        "trigger.kind",
    );
    field_err("paper", &["controller.c3=1e308"], "controller.c3");
    // A reference out of reach, too fast to sample, or beyond the excursion limit.
    let m = field_err("paper", &["reference.center=[3.0, 0.1]"], "reference");
    assert!(
        m.contains("out of reach of arm 1") && m.contains("reference.center"),
        "{m}"
    );
    field_err("paper", &["reference.rate=200"], "reference.rate");
    field_err("paper", &["plant.max_object_excursion=0.01"], "reference");
    // A start above the joint-speed limit.
    field_err(
        "paper",
        &["object.initial_velocity=[1e5, 0.0, 0.0]"],
        "object.initial_velocity",
    );
    // Every controller that tracks gets the reference check; the passive one does not.
    assert!(load(
        "paper-passive",
        &sets(&[r#"reference={kind="hold",pose=[3.0,0.0,0.0]}"#])
    )
    .is_ok());
}

#[test]
fn work_is_bounded_by_the_limits() {
    let m = field_err("paper", &["plant_step=1e-320"], "plant_step");
    assert!(m.contains("1e-15"), "{m}");
    let m = field_err("paper", &["plant_step=1e-9"], "plant_step");
    assert!(m.contains("limit of 1e7"), "{m}");
    let m = field_err("paper", &["duration=20000", "sample_time=0.01"], "duration");
    assert!(m.contains("limit of 1e6"), "{m}");
    let long = "x".repeat(1 << 20);
    let m = field_err("paper", &[&format!("name=\"{long}\"")], "name");
    assert!(
        m.len() < 300,
        "the message echoes the whole name: {} bytes",
        m.len()
    );
    let m = field_err("paper", &[&format!("name=\"{}\"", "x".repeat(200))], "name");
    assert!(m.contains("128"), "{m}");
    let ten: Vec<String> = (0..10)
        .map(|i| format!("{{position=[{i}.0,1.0],period=1e-7,bw_share=0.5}}"))
        .collect();
    let m = field_err(
        "paper",
        &[&format!(
            "network={{kind=\"wlan\",interferers=[{}]}}",
            ten.join(",")
        )],
        "network.interferers",
    );
    assert!(m.contains("2e6"), "{m}");
    let many: Vec<String> = (0..65)
        .map(|_| "{position=[1.0,1.0]}".to_string())
        .collect();
    field_err(
        "paper",
        &[&format!(
            "network={{kind=\"wlan\",interferers=[{}]}}",
            many.join(",")
        )],
        "network.interferers",
    );
    // A `--set` key deep enough to overflow the stack (65 000 levels did, before the limit).
    let deep = format!("{}b=1", "a.".repeat(65_000));
    let e = load("paper", &sets(&[&deep])).unwrap_err();
    assert!(
        matches!(e, ScenarioError::Override { .. }) && e.to_string().contains("limit of 32"),
        "{e}"
    );
    // Huge integers where a float is expected.
    field_err("paper", &["gravity=9223372036854775807"], "gravity");
    // Any 64-bit seed is fine.
    assert!(load("paper-passive", &sets(&["seed=9223372036854775807"])).is_ok());
}

#[test]
fn sample_time_fits_the_duration() {
    let m = field_err("paper-passive", &["sample_time=1.5"], "sample_time");
    assert!(m.contains("duration"), "{m}");
    let m = field_err("paper-passive", &["sample_time=0.3"], "duration");
    assert!(m.contains("whole number"), "{m}");
    // 6.28 / 0.01 is not exactly 628 in floating point: accepted.
    assert!(load("paper-passive", &sets(&["duration=6.28"])).is_ok());
    // The run ends exactly at `duration`, and its last state is checked like every other.
    let c = load(
        "paper-passive",
        &sets(&["sample_time=0.25", "duration=1.0"]),
    )
    .unwrap();
    let (out, _) = c.run().unwrap();
    assert_eq!(out.trace.nrows(), 5);
    assert_eq!(out.trace.row(4)[0], 1.0);
    let c = load(
        "paper-passive",
        &sets(&[
            "sample_time=0.5",
            "duration=1.0",
            "plant.max_constraint_error=1e-12",
        ]),
    )
    .unwrap();
    let (out, _) = c.run().unwrap();
    assert!(
        out.summary.diverged,
        "a residual above the limit must be reported"
    );
}

#[test]
fn the_start_reports_every_field_it_depends_on() {
    let m = field_err(
        "paper-passive",
        &["arms.1.base=[-1.2, 0.0]"],
        "object.initial_pose (arm 2)",
    );
    for f in [
        "arms[1].base",
        "arms[1].links",
        "arms[1].grasp.point",
        "object.initial_pose",
    ] {
        assert!(m.contains(f), "{f} missing: {m}");
    }
}

/// The checks of phase 1 accept exactly what the spec types accept: for each kind, the
/// defaults of its table load (or fail only in compile), and every kind of every tagged
/// section is listed (serde's own "expected one of" list is compared with ours).
#[test]
fn phase_one_kinds_match_the_spec_types() {
    for (section, kinds) in spec::TAGGED {
        let bad = load(
            "paper-passive",
            &sets(&[&format!("{section}={{kind=\"zz\"}}")]),
        )
        .unwrap_err()
        .to_string();
        for (k, _) in kinds.iter() {
            assert!(
                bad.contains(&format!("`{k}`")),
                "{section}: {k} missing in {bad}"
            );
        }
        // serde's list (phase 2) must not know more kinds than phase 1.
        let derived: Result<toml::Value, _> =
            toml::from_str(&format!("[{section}]\nkind = \"zz\""));
        let v = derived.unwrap();
        let msg = match *section {
            "controller" => serde_err::<spec::ControllerSpec>(&v[section]),
            "trigger" => serde_err::<spec::TriggerSpec>(&v[section]),
            "disturbance" => serde_err::<etcoop_sim::disturbance::Disturbance>(&v[section]),
            "reference" => serde_err::<etcoop_sim::reference::Trajectory>(&v[section]),
            "network" => serde_err::<etcoop_scenario::network::NetworkSpec>(&v[section]),
            other => panic!("unlisted section {other}"),
        };
        let listed = msg.matches('`').count() / 2 - 1;
        assert_eq!(listed, kinds.len(), "{section}: serde knows {msg}");
    }
}

fn serde_err<T: serde::de::DeserializeOwned + std::fmt::Debug>(v: &toml::Value) -> String {
    let m = T::deserialize(v.clone()).unwrap_err().to_string();
    m.lines().next().unwrap_or_default().to_string()
}

#[test]
fn every_builtin_loads_and_prints_its_own_source() {
    for (name, _, text) in builtins::BUILTINS {
        let (origin, t) = builtins::source(name).unwrap();
        assert_eq!(&t, text);
        assert!(origin.contains(name));
        assert!(etcoop_scenario::load_text(&origin, text, &[]).is_ok());
    }
}

/// The field images of struct variants accept each variant's full field set and the defaults.
#[test]
fn struct_variant_fields_are_accepted_with_and_without_defaults() {
    for s in [
        r#"trigger={kind="fixed",m=1.0}"#,
        r#"trigger={kind="relative",delta=0.1,m1=0.5}"#,
        r#"trigger={kind="switching",delta=0.1,m1=0.5,m2=2.0,level=20.0}"#,
        r#"trigger={kind="state-error",rho=0.1,beta=0.5,lipschitz=0.5}"#,
        r#"controller={kind="gravity-compensation",model_error=0.1}"#,
        r#"controller={kind="gravity-compensation"}"#,
        r#"disturbance={kind="paper",scale=2.0}"#,
        r#"disturbance={kind="paper"}"#,
        r#"reference={kind="hold",pose=[0.15,0.1,0.0]}"#,
        r#"reference={kind="lemniscate",center=[0.1,0.1],amplitude=0.05,rate=2.0,phi=0.1}"#,
        r#"reference={kind="lemniscate",center=[0.1,0.1],amplitude=0.05}"#,
        r#"network={kind="delay",delay=0.001,jitter={kind="uniform",max=0.001}}"#,
        r#"network={kind="delay",jitter={kind="exponential",mean=0.001}}"#,
    ] {
        load("paper-passive", &sets(&[s])).unwrap_or_else(|e| panic!("{s}: {e}"));
        let bad = s.replacen('}', ",zz=1}", 1);
        let e = load("paper-passive", &sets(&[&bad]))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(".zz`") || e.contains(".zz:") || e.contains("zz`"),
            "{bad}: {e}"
        );
    }
}
