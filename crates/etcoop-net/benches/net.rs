//! Throughput of the 802.11b model in the interference-loaded case: a 200-bit control frame
//! every 10 ms from node 0 to node 1 plus two interference nodes (80-bit broadcast every 1 ms
//! with probability 0.5 and 0.8), 10 s of simulated time per iteration. Criterion reports
//! the throughput in internal events per second (`Throughput::Elements` = events per run).
//! Also: the simple channels at 1e5 frames.

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use etcoop_net::{
    BernoulliChannel, BernoulliParams, Channel, Frame, GilbertElliottChannel, InterfererParams,
    NodePos, Wlan, WlanParams,
};

fn loaded_wlan(seed: u64) -> Wlan {
    let nodes = vec![
        NodePos::new(0.0, 0.0),
        NodePos::new(10.0, 0.0),
        NodePos::new(5.0, 8.0),
        NodePos::new(-5.0, 6.0),
    ];
    Wlan::new(WlanParams::default(), nodes, seed)
        .unwrap()
        .with_interferer(InterfererParams {
            node: 2,
            bw_share: 0.5,
            ..Default::default()
        })
        .unwrap()
        .with_interferer(InterfererParams {
            node: 3,
            bw_share: 0.8,
            offset: 0.37e-3,
            ..Default::default()
        })
        .unwrap()
}

/// Runs 10 s; returns (events processed, deliveries).
fn run_wlan(seed: u64) -> (u64, u64) {
    let mut w = loaded_wlan(seed);
    let mut n = 0;
    for k in 0..1000u64 {
        let t = k as f64 * 0.01;
        while w.advance_until(t).is_some() {
            n += 1;
        }
        w.send(
            t,
            Frame {
                src: 0,
                dst: Some(1),
                seq: k,
                stamp: t,
                payload_bits: 200,
            },
        );
    }
    while w.advance_until(10.0).is_some() {
        n += 1;
    }
    (w.events_processed(), n)
}

fn bench_wlan(c: &mut Criterion) {
    let (events, _) = run_wlan(1);
    let mut g = c.benchmark_group("wlan_interference_10s");
    g.throughput(Throughput::Elements(events));
    g.bench_function("events", |b| b.iter(|| black_box(run_wlan(black_box(1)))));
    g.finish();
}

fn bench_simple(c: &mut Criterion) {
    let n = 100_000u64;
    let mut g = c.benchmark_group("simple_1e5_frames");
    g.throughput(Throughput::Elements(n));
    let frame = |k: u64| Frame {
        src: 0,
        dst: Some(1),
        seq: k,
        stamp: 0.0,
        payload_bits: 100,
    };
    g.bench_function("bernoulli", |b| {
        b.iter(|| {
            let p = BernoulliParams {
                loss_prob: 0.2,
                delay: 1e-3,
                header_bits: 0,
            };
            let mut ch = BernoulliChannel::new(p, 1).unwrap();
            let mut got = 0u64;
            for k in 0..n {
                let t = k as f64 * 1e-3;
                ch.send(t, frame(k));
                while ch.advance_until(t).is_some() {
                    got += 1;
                }
            }
            black_box(got)
        })
    });
    g.bench_function("gilbert_elliott", |b| {
        b.iter(|| {
            let mut ch = GilbertElliottChannel::new(Default::default(), 1).unwrap();
            let mut got = 0u64;
            for k in 0..n {
                let t = k as f64 * 1e-3;
                ch.send(t, frame(k));
                while ch.advance_until(t).is_some() {
                    got += 1;
                }
            }
            black_box(got)
        })
    });
    g.finish();
}

criterion_group!(benches, bench_wlan, bench_simple);
criterion_main!(benches);
