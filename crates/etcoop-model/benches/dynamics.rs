//! Benchmarks of the model's hot kernels on the paper's system.
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use etcoop_model::algorithms::closed_chain::closed_chain_dynamics;
use etcoop_model::presets::paper_system;

fn bench(c: &mut Criterion) {
    let sys = paper_system();
    let mut ws = sys.data();
    let xo = [0.15, 0.10, 0.0];
    let xod = [0.01, -0.02, 0.03];
    let q = sys.grasp_configuration(xo).unwrap();
    let qd = sys.grasp_velocity(&q, xo, xod);
    let tau = vec![0.5; 6];
    let tau_d = vec![0.1; 6];
    c.bench_function("closed_chain_dynamics (paper, k=2, n=3)", |b| {
        b.iter(|| {
            closed_chain_dynamics(
                &sys,
                &mut ws,
                black_box(q.as_slice()),
                qd.as_slice(),
                xo,
                xod,
                &tau,
                &tau_d,
            )
            .unwrap();
            black_box(ws.xodd)
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
