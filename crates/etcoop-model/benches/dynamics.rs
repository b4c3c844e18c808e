//! Benchmarks of the model's hot kernels on the paper's system.
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use etcoop_model::algorithms::closed_chain::{
    closed_chain_acceleration, closed_chain_dynamics, closed_chain_dynamics_general,
};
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
    // The same evaluation on the component-wise path (`arm_terms`, the per-arm blocks, the
    // tail): what `closed_chain_dynamics` ran for this shape before the one-pass kernel, with
    // bit-identical results.
    c.bench_function(
        "closed_chain_dynamics_general (paper, k=2, n=3, component-wise)",
        |b| {
            b.iter(|| {
                closed_chain_dynamics_general(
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
        },
    );
    // An integrator stage (only q̈, ẍ_o, F, ε, ε̇ are stored).
    c.bench_function("closed_chain_acceleration (paper, k=2, n=3, stage)", |b| {
        b.iter(|| {
            closed_chain_acceleration(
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

/// One evaluation of the spatial closed chain (paper-3d system: two 5-DOF SCORBOT-ER VPlus arms,
/// 12 × 12 constraint system) at the start pose with an admissible velocity along the bar's x.
fn bench_spatial(c: &mut Criterion) {
    use etcoop_model::spatial::algorithms::closed_chain::closed_chain_dynamics as spatial_ccd;
    use etcoop_model::spatial::presets::{paper_3d_ik_guess, paper_3d_system};
    use etcoop_model::spatial::Pose;
    let sys = paper_3d_system();
    let mut ws = sys.data();
    let x = Pose::from_translation([0.15, 0.0, 0.1]);
    let q = sys.grasp_configuration(&x, &paper_3d_ik_guess()).unwrap();
    let qd = vec![0.05; 10];
    let nu = [0.01, 0.0, -0.02, 0.0, 0.03, 0.0];
    let tau = vec![0.5; 10];
    let tau_d = vec![0.1; 10];
    c.bench_function("spatial closed_chain_dynamics (paper-3d, k=2, n=5)", |b| {
        b.iter(|| {
            spatial_ccd(
                &sys,
                &mut ws,
                black_box(q.as_slice()),
                &qd,
                &x,
                &nu,
                &tau,
                &tau_d,
            )
            .unwrap();
            black_box(ws.xodd)
        })
    });
}

criterion_group!(benches, bench, bench_spatial);
criterion_main!(benches);
