//! Property tests: a built-in scenario with random admissible-looking parameters (every number
//! scaled by a random factor in [0.5, 2], random seed, a short run) either fails to load with a
//! one-line error (exit 2 in the CLI) or runs to the end or to a reported divergence (exit 3):
//! never a panic, never a non-finite value in the trace.
use etcoop_scenario::{builtins, load_value};
use proptest::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use toml::Value;

static RAN: AtomicUsize = AtomicUsize::new(0);
static REJECTED: AtomicUsize = AtomicUsize::new(0);

/// Scale the `k`-th number of the tree (depth-first) by `f` for each `(k, f)`.
fn scale(v: &mut Value, picks: &[(usize, f64)], counter: &mut usize) {
    match v {
        Value::Float(x) => {
            for (k, f) in picks {
                if *k == *counter {
                    *x *= f;
                }
            }
            *counter += 1;
        }
        Value::Table(t) => {
            for (key, x) in t.iter_mut() {
                if key != "seed" && key != "duration" {
                    scale(x, picks, counter);
                }
            }
        }
        Value::Array(a) => a.iter_mut().for_each(|x| scale(x, picks, counter)),
        _ => {}
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_parameters_run_or_fail_cleanly(
        which in 0..builtins::BUILTINS.len(),
        picks in proptest::collection::vec((0usize..80, 0.5f64..2.0), 1..6),
        seed in any::<u64>(),
        samples in 1usize..25,
    ) {
        let (name, _, text) = builtins::BUILTINS[which];
        let mut tree: Value = toml::from_str(text).unwrap();
        let mut counter = 0;
        scale(&mut tree, &picks, &mut counter);
        let t = tree.as_table_mut().unwrap();
        t.insert("seed".into(), Value::Integer(seed as i64 & i64::MAX));
        let dt = t.get("sample_time").and_then(Value::as_float).unwrap_or(0.01);
        t.insert("duration".into(), Value::Float(samples as f64 * dt));
        match load_value(name, tree) {
            Err(e) => {
                let m = e.to_string();
                prop_assert!(!m.is_empty() && !m.contains('\n'), "{}", m);
                REJECTED.fetch_add(1, Ordering::Relaxed);
            }
            Ok(c) => {
                let (out, _) = c.run().map_err(|e| TestCaseError::fail(format!("{name}: compiled but did not start: {e}")))?;
                prop_assert!(out.trace.data.iter().all(|x| x.is_finite()), "{}: non-finite trace", name);
                RAN.fetch_add(1, Ordering::Relaxed);
                if out.summary.diverged {
                    prop_assert!(out.summary.divergence_reason.is_some());
                } else {
                    prop_assert_eq!(out.trace.nrows(), samples + 1);
                }
            }
        }
    }
}

/// Runs after the property (alphabetical order is not guaranteed, so it re-runs a few cases):
/// most random cases must actually run, or the property says little.
#[test]
fn most_random_cases_run() {
    random_parameters_run_or_fail_cleanly();
    let (r, j) = (
        RAN.load(Ordering::Relaxed),
        REJECTED.load(Ordering::Relaxed),
    );
    eprintln!("random cases: {r} ran, {j} rejected");
    assert!(r >= j, "only {r} of {} random cases ran", r + j);
}
