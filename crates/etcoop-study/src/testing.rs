//! Constructed run results for the unit tests.
use crate::run::RunResult;
use etcoop_sim::metrics::Metrics;

/// A run named `name` with status `status` (`ok`, `diverged` at 1.5 s, `unavailable`) and `n`
/// transmissions out of `n_tt` samples.
pub fn result(name: &str, status: &str, n: u64, n_tt: u64) -> RunResult {
    let metrics = (status != "unavailable").then(|| Metrics {
        transmissions: n,
        transmissions_tt: n_tt,
        bandwidth_saving: 1.0 - n as f64 / n_tt as f64,
        ..Default::default()
    });
    RunResult {
        name: name.into(),
        label: name.into(),
        builtin: String::new(),
        sets: vec![],
        status: status.into(),
        message: (status == "unavailable").then(|| "did not load".into()),
        diverged_at_s: (status == "diverged").then_some(1.5),
        controller: "test".into(),
        communication: None,
        metrics,
        summary: None,
        trace: None,
        estimates: None,
    }
}
