//! Controller-section validation.
use etcoop_scenario::load;

fn err(sets: &[&str]) -> String {
    let s: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    load("paper", &s)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default()
}

#[test]
fn zero_initial_estimate_needs_a_band_that_contains_zero() {
    let e = err(&[
        "controller.initial_estimate=zero",
        "controller.adaptation.bound=0.5",
    ]);
    assert!(
        e.contains("controller.adaptation.bound") && e.contains("got 0.5"),
        "{e}"
    );
    assert!(err(&[
        "controller.initial_estimate=zero",
        "controller.adaptation.bound=1"
    ])
    .is_empty());
}

#[test]
fn gains_out_of_range_name_the_field() {
    let e = err(&["controller.c2=[30.0, -1.0, 30.0]"]);
    assert!(e.contains("controller.c2[1]") && e.contains("-1"), "{e}");
    let e = err(&["controller.delta=0"]);
    assert!(e.contains("controller.delta"), "{e}");
    let e = err(&["trigger.xi=1.5"]);
    assert!(e.contains("trigger.xi") && e.contains("(0, 1)"), "{e}");
    let e = err(&["sensors.noise.q=-1"]);
    assert!(e.contains("sensors.noise.q"), "{e}");
}
