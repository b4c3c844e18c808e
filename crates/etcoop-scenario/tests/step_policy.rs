//! The default step policy (docs/scenarios.md `plant_step`, docs/theory.md §11
//! "Integration"): with `plant_step` omitted, RK4 at 2.5 ms for planar, time-triggered runs of a
//! smooth law (or none) evaluated per sample, 1 ms for every other run, never above
//! `sample_time`; an explicit `plant_step` always wins. Checked on the compiled run
//! configuration (`RunConfig::plant_step`), the value the integrator uses.
use etcoop_scenario::load;

fn step(name: &str, s: &[&str]) -> f64 {
    let sets: Vec<String> = s.iter().map(|x| x.to_string()).collect();
    let c = load(name, &sets).unwrap_or_else(|e| panic!("{name} {s:?}: {e}"));
    assert_eq!(c.run.plant_step, c.spec.plant_step(), "{name} {s:?}");
    c.run.plant_step
}

#[test]
fn time_triggered_smooth_planar_runs_take_2_5_ms() {
    for name in ["paper-passive", "paper-tt-ab", "paper-tt-auab"] {
        assert_eq!(step(name, &[]), 0.0025, "{name}");
    }
    // The proposed law, time-triggered; gravity compensation.
    assert_eq!(step("paper", &[r#"trigger={kind="tt"}"#]), 0.0025);
    assert_eq!(
        step(
            "paper",
            &[
                r#"controller={kind="gravity-compensation"}"#,
                r#"trigger={kind="tt"}"#
            ]
        ),
        0.0025
    );
}

#[test]
fn event_triggered_switching_continuous_and_spatial_runs_keep_1_ms() {
    for name in [
        "paper",
        "paper-et-ab",
        "paper-et-auab",
        "paper-drop40",
        "paper-wlan",
        "paper-truetime",
        "paper-gains",
        "paper-et-smc",
        "paper-et-ac",
        "paper-3d",
        "paper-3d-passive",
    ] {
        assert_eq!(step(name, &[]), 0.001, "{name}");
    }
    // A switching law stays at 1 ms even when time-triggered.
    assert_eq!(step("paper-et-smc", &[r#"trigger={kind="tt"}"#]), 0.001);
    assert_eq!(step("paper-et-ac", &[r#"trigger={kind="tt"}"#]), 0.001);
    // Continuous evaluation: the step is the controller's rate.
    assert_eq!(
        step("paper-tt-ab", &[r#"trigger_evaluation="continuous""#]),
        0.001
    );
}

#[test]
fn an_explicit_step_wins_and_the_policy_never_exceeds_the_sample_time() {
    assert_eq!(step("paper-passive", &["plant_step=0.001"]), 0.001);
    assert_eq!(step("paper", &["plant_step=0.0025"]), 0.0025);
    assert_eq!(
        step("paper-passive", &["sample_time=0.002", "duration=0.2"]),
        0.002
    );
    assert_eq!(
        step("paper", &["sample_time=0.0005", "duration=0.1"]),
        0.0005
    );
}
