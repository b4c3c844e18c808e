//! Interference sweep: a control flow (200 bit every 10 ms from node 0 to node 1 for 10 s)
//! under an interference node at bw_share ∈ {0, 0.2, 0.4, 0.6, 0.8} (80-bit broadcast every
//! 1 ms with probability bw_share), averaged over 5 seeds. Mean delay and loss fraction must
//! be non-decreasing in bw_share. Run with `--nocapture` to see the tables.
//!
//! Two geometries:
//! - shared: all three nodes within carrier-sense range (the interferer defers by CSMA, so it
//!   mainly adds waiting delay);
//! - hidden: the interferer is 120 m from the sender (−52.9 dBm, below the −48 dBm sensing
//!   threshold) and 60 m from the receiver, like the sender, so overlaps collide.

use etcoop_net::{Channel, Frame, InterfererParams, NodePos, Wlan, WlanParams};

const SHARES: [f64; 5] = [0.0, 0.2, 0.4, 0.6, 0.8];
const SEEDS: [u64; 5] = [1, 2, 3, 4, 5];

#[derive(Default, Clone, Copy)]
struct Row {
    mean_delay: f64,
    p99_delay: f64,
    loss: f64,
    collisions: f64,
    retries: f64,
    util: f64,
}

fn run(nodes: &[NodePos], share: f64, seed: u64) -> Row {
    let horizon = 10.0;
    let mut w = Wlan::new(WlanParams::default(), nodes.to_vec(), seed)
        .unwrap()
        .with_interferer(InterfererParams {
            node: 2,
            bw_share: share,
            ..Default::default()
        })
        .unwrap();
    for k in 0..1000u64 {
        let t = k as f64 * 0.01;
        while w.advance_until(t).is_some() {}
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
    while w.advance_until(horizon + 0.5).is_some() {}
    let s = w.stats();
    assert_eq!(s.frames_sent, 1000);
    assert_eq!(s.delivered + s.lost, 1000, "every control frame resolved");
    assert_eq!(s.lost, s.lost_by_cause_total());
    let d = s.delay_summary();
    Row {
        mean_delay: d.mean,
        p99_delay: d.p99,
        loss: s.loss_fraction(),
        collisions: s.collisions as f64,
        retries: s.retries as f64,
        util: s.utilisation(horizon + 0.5),
    }
}

fn sweep(name: &str, nodes: &[NodePos]) -> Vec<Row> {
    println!(
        "\n{name}: control 200 bit / 10 ms, 0 -> 1, 10 s, mean of {} seeds",
        SEEDS.len()
    );
    println!(
        "{:>8} {:>14} {:>13} {:>10} {:>11} {:>9} {:>6}",
        "bw_share", "mean delay us", "p99 delay us", "loss", "collisions", "retries", "util"
    );
    let mut rows = Vec::new();
    for share in SHARES {
        let mut acc = Row::default();
        for seed in SEEDS {
            let r = run(nodes, share, seed);
            acc.mean_delay += r.mean_delay;
            acc.p99_delay += r.p99_delay;
            acc.loss += r.loss;
            acc.collisions += r.collisions;
            acc.retries += r.retries;
            acc.util += r.util;
        }
        let m = SEEDS.len() as f64;
        let r = Row {
            mean_delay: acc.mean_delay / m,
            p99_delay: acc.p99_delay / m,
            loss: acc.loss / m,
            collisions: acc.collisions / m,
            retries: acc.retries / m,
            util: acc.util / m,
        };
        println!(
            "{:>8.1} {:>14.1} {:>13.1} {:>10.4} {:>11.1} {:>9.1} {:>6.3}",
            share,
            r.mean_delay * 1e6,
            r.p99_delay * 1e6,
            r.loss,
            r.collisions,
            r.retries,
            r.util
        );
        rows.push(r);
    }
    rows
}

fn assert_monotone(rows: &[Row]) {
    for w in rows.windows(2) {
        assert!(
            w[1].mean_delay >= w[0].mean_delay,
            "mean delay decreased: {} -> {}",
            w[0].mean_delay,
            w[1].mean_delay
        );
        assert!(
            w[1].loss >= w[0].loss,
            "loss decreased: {} -> {}",
            w[0].loss,
            w[1].loss
        );
    }
}

#[test]
fn interference_sweep_shared_medium() {
    let nodes = [
        NodePos::new(0.0, 0.0),
        NodePos::new(10.0, 0.0),
        NodePos::new(5.0, 8.0),
    ];
    let rows = sweep("shared medium (all in range)", &nodes);
    // bw_share 0: every frame on an idle medium: DIFS + 340 µs = 390 µs exactly
    assert!((rows[0].mean_delay - 390e-6).abs() < 1e-9);
    assert_eq!(rows[0].loss, 0.0);
    assert!(rows[4].mean_delay > rows[0].mean_delay);
    assert_monotone(&rows);
}

#[test]
fn interference_sweep_hidden_interferer() {
    let nodes = [
        NodePos::new(0.0, 0.0),
        NodePos::new(60.0, 0.0),
        NodePos::new(120.0, 0.0),
    ];
    let rows = sweep("hidden interferer", &nodes);
    assert!((rows[0].mean_delay - 390e-6).abs() < 1e-9);
    assert!(rows[4].loss > 0.0 || rows[4].collisions > 0.0);
    assert_monotone(&rows);
}
