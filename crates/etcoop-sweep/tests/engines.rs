//! The rapier engine is a cargo feature (`rapier`) of etcoop-scenario, which this crate does
//! not turn on: sweeps build without rapier3d. Built alone (`cargo test -p etcoop-sweep`), a
//! scenario with `plant.engine = "rapier"` is an error naming `plant.engine` and the missing
//! feature, found when the scenario loads, and the exact engine runs; in a build where another
//! crate turns the feature on (the CLI, the workspace's tests), the same scenario runs on
//! rapier. Either way the test checks what this build can do.
use etcoop_scenario::spatial::ENGINES;

fn load(engine: &str) -> Result<etcoop_scenario::Compiled, etcoop_scenario::ScenarioError> {
    etcoop_scenario::load(
        "paper-3d-passive",
        &[format!("plant.engine={engine}"), "duration=0.02".into()],
    )
}

#[test]
fn the_rapier_engine_needs_its_feature() {
    let exact = load("exact").expect("the exact engine is always built");
    assert_eq!(exact.plant_kind().engine_name(), "exact");
    assert!(ENGINES.contains(&"exact"));
    match load("rapier") {
        Ok(c) => {
            assert!(
                ENGINES.contains(&"rapier"),
                "rapier compiled without the feature"
            );
            assert_eq!(c.plant_kind().engine_name(), "rapier");
            let (out, _) = c.run().expect("a short rapier run");
            assert!(!out.summary.diverged);
            println!("this build has the rapier engine: ran 0.02 s on it");
        }
        Err(e) => {
            assert!(
                !ENGINES.contains(&"rapier"),
                "rapier listed but refused: {e}"
            );
            let msg = e.to_string();
            println!("this build has no rapier engine: {msg}");
            assert!(msg.contains("field `plant.engine`"), "{msg}");
            assert!(msg.contains("feature `rapier`"), "{msg}");
        }
    }
}
