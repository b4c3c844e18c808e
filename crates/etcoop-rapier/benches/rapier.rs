//! The full 6.28 s passive run of the paper's 3-D chain (zero torque from the start pose) on
//! rapier at the default options and on the exact closed-chain dynamics (RK4 at 1 ms, the step
//! the exact reference needs: 2.7e-9 m from RK4 at 0.25 ms over 1 s), measured in one session;
//! plus one rapier step.
//! `cargo bench -p etcoop-rapier`
#[path = "../tests/common/mod.rs"]
mod common;

use common::{paper_3d_passive, start_pose, Exact};
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use etcoop_rapier::{RapierOptions, RapierPlant, Weld};
use std::time::Duration;

/// The paper's run length (T = 6.28 s as printed, not 2π).
#[allow(clippy::approx_constant)]
const T_END: f64 = 6.28;

fn bench(c: &mut Criterion) {
    let (sys, q0) = paper_3d_passive();
    let z = vec![0.0; sys.n_joints()];
    let mut g = c.benchmark_group("paper-3d-passive 6.28 s");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(60));
    for weld in [Weld::Multibody, Weld::Impulse] {
        let opts = RapierOptions {
            weld,
            ..RapierOptions::default()
        };
        g.bench_function(
            format!("rapier (dt 1 ms, 40 iterations, {} weld)", weld.name()),
            |b| {
                b.iter(|| {
                    let mut r = RapierPlant::new(&sys, &q0, &opts).unwrap();
                    r.advance(&z, &z, (T_END / opts.dt).round() as usize)
                        .unwrap();
                    black_box(r.object_pose())
                })
            },
        );
    }
    g.bench_function("exact (RK4, 1 ms)", |b| {
        b.iter(|| {
            let mut e = Exact::new(&sys, &q0, &start_pose());
            for _ in 0..(T_END / 1e-3).round() as usize {
                e.step(&z, 1e-3);
            }
            black_box(e.object_pose())
        })
    });
    g.finish();
    let opts = RapierOptions::default();
    let mut r = RapierPlant::new(&sys, &q0, &opts).unwrap();
    c.bench_function("rapier step (dt 1 ms, 40 iterations)", |b| {
        b.iter(|| r.step(black_box(&z), &z).unwrap())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
