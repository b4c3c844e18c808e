//! A short fuzz run of every target on each `cargo test` (a few seconds; the long run and its
//! figures are in docs/fuzzing.md). The RNG seed is fixed (`ETCOOP_FUZZ_SEED=N` explores
//! others); a failure prints the minimal input.
use etcoop_fuzz::{fuzz, targets};

fn execs(name: &str) -> u32 {
    match name {
        "scenario" => 4000,
        _ => 4000,
    }
}

#[test]
fn every_target_survives_a_short_run() {
    let seed = std::env::var("ETCOOP_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    for t in targets::ALL {
        let r = fuzz(t, execs(t.name), seed);
        eprintln!(
            "{}: {} executions in {:.2} s, {} accepted, {} crashes",
            r.target, r.execs, r.seconds, r.accepted, r.crashes
        );
        if let Some((input, why)) = &r.crash {
            panic!(
                "{} (seed {seed}): {why}\ninput: {:?}",
                t.name,
                String::from_utf8_lossy(input)
            );
        }
        assert!(r.execs >= u64::from(execs(t.name)) * 9 / 10, "{}", r.execs);
        // The mutator keeps some inputs valid: the run reaches past the parser.
        assert!(r.accepted > 0, "{}: no input was accepted", t.name);
    }
}

#[test]
fn every_target_has_a_committed_corpus() {
    for t in targets::ALL {
        let d = etcoop_fuzz::corpus_dir(t.name);
        let n = std::fs::read_dir(&d).map(|r| r.count()).unwrap_or(0);
        assert!(n > 0, "no seed corpus in {}", d.display());
        // Every seed runs without a crash.
        for s in etcoop_fuzz::load_seeds(t) {
            (t.run)(&s).unwrap_or_else(|e| panic!("{}: seed broke the oracle: {e}", t.name));
        }
    }
}
