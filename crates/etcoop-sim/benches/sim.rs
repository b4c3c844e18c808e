//! Benchmark of a full passive run of the paper's system: 6.28 s of simulated time, RK4 at
//! 1 ms (6280 steps, 25 120 closed-chain evaluations), 629 trace rows, controller `none`,
//! disturbance `none`, time-triggered ideal channel. Target: ≤ 30 ms per run on one core.
//!
//! The free chain passes near-singular arm configurations after ≈ 1 s; the singularity guard is
//! lowered (`plant.min_sigma = 1e-9`) so that the run covers the whole 6.28 s instead of stopping
//! there (asserted below). Also the proposed law on `paper`, and the kernel layer:
//! `paper-wlan` against `paper-truetime` (with its execution times, and with zero execution
//! times, which gives the same trace as `paper-wlan`). Results: docs/benchmarks.md.
use criterion::{black_box, criterion_group, criterion_main, Criterion};

fn bench(c: &mut Criterion) {
    let sets: Vec<String> = [
        "controller={ kind = \"none\" }",
        "trigger={ kind = \"tt\" }",
        "disturbance.kind=none",
        "plant.min_sigma=1e-9",
        // RK4 at 1 ms, as this bench has always measured (the default step policy would give
        // this time-triggered run 2.5 ms; that case is `tools/mujoco-bench/ratio.py`'s).
        "plant_step=0.001",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let scenario = etcoop_scenario::load("paper", &sets).expect("paper scenario");
    let (out, _) = scenario.run().expect("run starts");
    assert!(
        !out.summary.diverged,
        "benchmark run diverged: {:?}",
        out.summary.divergence_reason
    );
    assert_eq!(out.summary.samples, 629);
    assert_eq!(out.summary.plant_steps, 6280);

    let mut g = c.benchmark_group("sim");
    g.sample_size(30);
    g.bench_function(
        "passive paper run, 6.28 s (6280 RK4 steps, 629 rows)",
        |b| {
            b.iter(|| {
                let (out, _) = black_box(&scenario).run().unwrap();
                black_box(out.trace.nrows())
            })
        },
    );
    // The proposed event-triggered law in the default `paper` preset (disturbance on, Lyapunov
    // rule, ideal channel): the closed-loop benchmark (target ≤ 50 ms per run).
    let proposed = etcoop_scenario::load("paper", &[]).expect("paper scenario");
    let (out, _) = proposed.run().expect("run starts");
    assert!(!out.summary.diverged);
    g.bench_function("proposed ET law, paper default preset, 6.28 s", |b| {
        b.iter(|| {
            let (out, _) = black_box(&proposed).run().unwrap();
            black_box(out.trace.nrows())
        })
    });
    // The kernel layer: `paper-truetime` (TrueTime kernel nodes, 802.11b WLAN) against
    // `paper-wlan` (the sampled loop over the same WLAN), and `paper-truetime` with zero
    // execution times (the same trace as `paper-wlan`: pure kernel overhead).
    let wlan = etcoop_scenario::load("paper-wlan", &[]).expect("paper-wlan");
    let tt = etcoop_scenario::load("paper-truetime", &[]).expect("paper-truetime");
    let zero: Vec<String> = ["sensor", "controller", "actuator"]
        .iter()
        .map(|n| format!("kernels.{n}.exec.value=0"))
        .collect();
    let tt0 = etcoop_scenario::load("paper-truetime", &zero).expect("paper-truetime");
    for (name, c) in [
        ("paper-wlan, 6.28 s", &wlan),
        ("paper-truetime, 6.28 s", &tt),
        ("paper-truetime, zero execution times, 6.28 s", &tt0),
    ] {
        let (out, _) = c.run().expect("run starts");
        assert!(!out.summary.diverged, "{name} diverged");
        g.bench_function(name, |b| {
            b.iter(|| {
                let (out, _) = black_box(c).run().unwrap();
                black_box(out.trace.nrows())
            })
        });
    }
    // The 3-D chain: `paper-3d-passive` for the full 6.28 s (two 5-DOF SCORBOT-ER
    // VPlus arms, 12 grasp constraints, quaternion state), exact engine, RK4 at 1 ms.
    let p3 = etcoop_scenario::load(
        "paper-3d-passive",
        &[
            "duration=6.28".to_string(),
            "plant.min_sigma=1e-9".to_string(),
        ],
    )
    .expect("paper-3d-passive scenario");
    let (out, _) = p3.run().expect("run starts");
    assert!(
        !out.summary.diverged,
        "3-D benchmark run diverged: {:?}",
        out.summary.divergence_reason
    );
    assert_eq!(out.summary.plant_steps, 6280);
    g.sample_size(10);
    g.bench_function(
        "passive paper-3d run, 6.28 s (exact engine, 6280 RK4 steps)",
        |b| {
            b.iter(|| {
                let (out, _) = black_box(&p3).run().unwrap();
                black_box(out.trace.nrows())
            })
        },
    );
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
