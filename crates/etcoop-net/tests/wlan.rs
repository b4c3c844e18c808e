//! IEEE 802.11b CSMA/CA model: hand-computed timing, threshold, retry, collision and
//! broadcast behaviour, plus invariants and determinism.
//!
//! Defaults used in the arithmetic: R = 800 000 bit/s, min frame 272 bit, DIFS 50 µs,
//! SIFS 10 µs, slot 20 µs, ACK 272 bit (340 µs), ACK timeout 40 µs, retry limit 5, cw_min 31.

use etcoop_net::phy::dbm_to_mw;
use etcoop_net::{Channel, Delivery, Frame, InterfererParams, NetError, NodePos, Wlan, WlanParams};

const US: f64 = 1e-6;

fn frame(src: usize, dst: Option<usize>, seq: u64, bits: u32) -> Frame {
    Frame {
        src,
        dst,
        seq,
        stamp: 0.0,
        payload_bits: bits,
    }
}

fn drain(ch: &mut dyn Channel, t_limit: f64) -> Vec<Delivery> {
    let mut out = Vec::new();
    while let Some(d) = ch.advance_until(t_limit) {
        out.push(d);
    }
    out
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-12
}

#[test]
fn airtime_is_max_of_bits_and_min_frame_over_rate() {
    let p = WlanParams::default();
    // 100-bit payload: max(100, 272) / 800 000 = 340 µs
    assert!(close(p.airtime(100), 272.0 / 800_000.0));
    assert!(close(p.airtime(100), 340.0 * US));
    // 1000 bit: 1000 / 800 000 = 1.25 ms
    assert!(close(p.airtime(1000), 1.25e-3));
    // 200 bit (the control frame) is padded to 272 bit as well
    assert!(close(p.airtime(200), 340.0 * US));
    // with a 64-bit header, 300 + 64 = 364 bit -> 455 µs
    let h = WlanParams {
        header_bits: 64,
        ..Default::default()
    };
    assert!(close(h.airtime(300), 455.0 * US));
    assert!(close(p.ack_airtime(), 340.0 * US));
}

#[test]
fn single_sender_idle_medium_difs_plus_airtime() {
    let nodes = vec![NodePos::new(0.0, 0.0), NodePos::new(10.0, 0.0)];
    let mut w = Wlan::new(WlanParams::default(), nodes, 1).unwrap();
    assert!(drain(&mut w, 1.0).is_empty());
    assert_eq!(w.clock(), 1.0);
    w.send(1.0, frame(0, Some(1), 7, 100));
    let out = drain(&mut w, 2.0);
    assert_eq!(out.len(), 1);
    // delivery = submit + DIFS + airtime = 1 s + 50 µs + 340 µs = 1.000390 s
    let want = 1.0 + 50.0 * US + 340.0 * US;
    assert!(close(out[0].at, want), "{} vs {want}", out[0].at);
    assert_eq!(out[0].frame.seq, 7);
    assert_eq!(out[0].frame.dst, Some(1));
    let s = w.stats();
    assert_eq!(
        (s.frames_sent, s.delivered, s.lost, s.retries),
        (1, 1, 0, 0)
    );
    assert_eq!(s.acks, 1);
    assert_eq!(s.bits_sent, 100);
    // busy = data 340 µs + ACK 340 µs (the 10 µs SIFS gap is idle)
    assert!(close(s.busy_time, 680.0 * US));
    assert!(close(s.delays[0], 390.0 * US));
}

#[test]
fn busy_medium_backoff_after_difs_unicast_with_ack() {
    // Nodes 0, 1, 2 all within carrier-sense range of each other.
    let nodes = vec![
        NodePos::new(0.0, 0.0),
        NodePos::new(10.0, 0.0),
        NodePos::new(0.0, 10.0),
    ];
    let seed = 42;
    let mut w = Wlan::new(WlanParams::default(), nodes, seed).unwrap();
    w.send(0.0, frame(2, Some(1), 1, 100));
    assert!(drain(&mut w, 100.0 * US).is_empty());
    w.send(100.0 * US, frame(0, Some(1), 2, 100));
    let out = drain(&mut w, 1.0);
    // Node 0 finds the medium busy at 100 µs and draws k = below(cw_min + 1 = 32) from its
    // backoff stream, the first draw of that stream.
    let k = Wlan::backoff_rng(seed, 0).below(32) as f64;
    // Node 2: DIFS 0-50 µs, data 50-390 µs. Node 1: SIFS, ACK 400-740 µs.
    // Node 0: idle at 390 µs, busy again at 400 µs before its DIFS ends (no slot counted),
    // idle at 740 µs, DIFS to 790 µs, k slots, data 340 µs:
    // delivery = 740 + 50 + 20 k + 340 = 1130 + 20 k µs.
    assert_eq!(out.len(), 2);
    assert!(close(out[0].at, 390.0 * US));
    assert_eq!(out[0].frame.seq, 1);
    let want = (1130.0 + 20.0 * k) * US;
    assert!(close(out[1].at, want), "k = {k}: {} vs {want}", out[1].at);
    assert_eq!(out[1].frame.seq, 2);
    assert_eq!(w.stats().collisions, 0);
}

#[test]
fn busy_medium_backoff_after_broadcast() {
    let nodes = vec![
        NodePos::new(0.0, 0.0),
        NodePos::new(10.0, 0.0),
        NodePos::new(0.0, 10.0),
    ];
    let seed = 9;
    let mut w = Wlan::new(WlanParams::default(), nodes, seed).unwrap();
    w.send(0.0, frame(2, None, 1, 100));
    assert!(drain(&mut w, 100.0 * US).is_empty());
    w.send(100.0 * US, frame(0, Some(1), 2, 100));
    let out = drain(&mut w, 1.0);
    let k = Wlan::backoff_rng(seed, 0).below(32) as f64;
    // Broadcast 50-390 µs, received by nodes 0 and 1 (one delivery each, ascending node id).
    // No ACK: node 0 waits DIFS from 390 µs, then k slots: 390 + 50 + 20 k + 340 µs.
    assert_eq!(out.len(), 3);
    assert!(close(out[0].at, 390.0 * US) && close(out[1].at, 390.0 * US));
    assert_eq!(out[0].frame.dst, Some(0));
    assert_eq!(out[1].frame.dst, Some(1));
    let want = (780.0 + 20.0 * k) * US;
    assert!(close(out[2].at, want), "k = {k}: {} vs {want}", out[2].at);
    assert_eq!(w.stats().acks, 1);
}

#[test]
fn below_threshold_is_retried_retry_limit_times_then_dropped() {
    // P_rx = P_tx / (d + 1)^3.5 with P_tx = 20 dBm = 100 mW. Threshold -48 dBm = 1.585e-5 mW
    // is reached at (d + 1) = (100 / 1.585e-5)^(1/3.5) = 87.7, d = 86.7 m.
    // At d = 200 m: 100 / 201^3.5 = 100 / 1.151e8 = 8.69e-7 mW = -60.6 dBm < -48 dBm.
    let nodes = vec![NodePos::new(0.0, 0.0), NodePos::new(200.0, 0.0)];
    let mut w = Wlan::new(WlanParams::default(), nodes, 3).unwrap();
    let p_rx = w.received_power_mw(0, 1);
    assert!((p_rx - 100.0 / 201f64.powf(3.5)).abs() < 1e-18);
    assert!(p_rx < dbm_to_mw(-48.0));
    w.send(0.0, frame(0, Some(1), 0, 100));
    let out = drain(&mut w, 10.0);
    assert!(out.is_empty());
    let s = w.stats();
    assert_eq!(s.retries, 5);
    assert_eq!(s.lost_retry_limit, 1);
    assert_eq!(s.lost, 1);
    assert_eq!(
        s.lost_below_threshold, 0,
        "unicast loss is charged to the retry limit"
    );
    assert_eq!(s.collisions, 0);
    assert_eq!(s.bits_sent, 6 * 100, "1 attempt + 5 retries");
    assert_eq!(s.acks, 0);
    assert_eq!(w.queue_len(0), 0);
}

#[test]
fn retry_timing_first_retry_is_difs_plus_backoff_after_ack_timeout() {
    let nodes = vec![NodePos::new(0.0, 0.0), NodePos::new(200.0, 0.0)];
    let seed = 11;
    let p = WlanParams {
        retry_limit: 1,
        ..Default::default()
    };
    let mut w = Wlan::new(p, nodes, seed).unwrap();
    w.send(0.0, frame(0, Some(1), 0, 100));
    // Attempt 1: 50-390 µs, ACK timeout at 430 µs, cw = 2 * 32 - 1 = 63, k = below(64),
    // attempt 2 starts at 430 + 50 + 20 k µs and its ACK timeout ends 380 µs later:
    // the busy time is exactly 2 * 340 µs and the run is over at 430 + 50 + 20k + 380 µs.
    let k = Wlan::backoff_rng(seed, 0).below(64) as f64;
    let end = (430.0 + 50.0 + 20.0 * k + 380.0) * US;
    let _ = drain(&mut w, end - 1.0 * US);
    assert_eq!(w.stats().lost, 0);
    let _ = drain(&mut w, end + 1e-9);
    assert_eq!(w.stats().lost_retry_limit, 1);
    assert!(close(w.stats().busy_time, 680.0 * US));
}

#[test]
fn simultaneous_senders_collide_then_back_off() {
    // Senders 0 and 2 at 10 m on either side of receiver 1: equal power, SINR = 1,
    // BER = 0.5 erfc(1) = 0.079 > 0.03 -> both frames lost while overlapping.
    let nodes = vec![
        NodePos::new(0.0, 0.0),
        NodePos::new(10.0, 0.0),
        NodePos::new(20.0, 0.0),
    ];
    let mut w = Wlan::new(WlanParams::default(), nodes, 5).unwrap();
    w.send(0.0, frame(0, Some(1), 0, 100));
    w.send(0.0, frame(2, Some(1), 1, 100));
    let out = drain(&mut w, 1.0);
    let s = w.stats();
    assert!(s.collisions >= 1, "collisions {}", s.collisions);
    assert!(s.retries >= 2);
    assert_eq!(out.len(), 2);
    assert_eq!(s.lost, 0);
    assert_ne!(out[0].at, out[1].at);
    assert!(
        out[0].at > 50.0 * US + 340.0 * US,
        "the first attempt collided"
    );
    let mut seqs: Vec<_> = out.iter().map(|d| d.frame.seq).collect();
    seqs.sort();
    assert_eq!(seqs, vec![0, 1]);
}

#[test]
fn lost_broadcast_is_not_retried() {
    let nodes = vec![NodePos::new(0.0, 0.0), NodePos::new(200.0, 0.0)];
    let mut w = Wlan::new(WlanParams::default(), nodes.clone(), 1).unwrap();
    w.send(0.0, frame(0, None, 0, 100));
    assert!(drain(&mut w, 1.0).is_empty());
    let s = w.stats();
    assert_eq!((s.lost, s.lost_below_threshold, s.retries), (1, 1, 0));
    assert_eq!(s.bits_sent, 100);
    assert!(close(s.busy_time, 340.0 * US));

    // Random loss (probability 1 per attempt) on a broadcast within range: one attempt.
    let near = vec![NodePos::new(0.0, 0.0), NodePos::new(10.0, 0.0)];
    let p = WlanParams {
        loss_prob: 1.0,
        ..Default::default()
    };
    let mut w = Wlan::new(p, near.clone(), 1).unwrap();
    w.send(0.0, frame(0, None, 0, 100));
    assert!(drain(&mut w, 1.0).is_empty());
    let s = w.stats();
    assert_eq!((s.lost, s.lost_random, s.retries), (1, 1, 0));

    // Same random loss on a unicast: 5 retries, then the retry limit.
    let mut w = Wlan::new(p, near, 1).unwrap();
    w.send(0.0, frame(0, Some(1), 0, 100));
    assert!(drain(&mut w, 1.0).is_empty());
    let s = w.stats();
    assert_eq!((s.lost, s.lost_retry_limit, s.retries), (1, 1, 5));
}

#[test]
fn hidden_interferer_causes_collisions_and_loss() {
    // 0 -> 1 at 60 m; interferer 2 at 120 m from 0 (cannot sense each other: -52.9 dBm),
    // 60 m from 1 (equal power at the receiver).
    let nodes = vec![
        NodePos::new(0.0, 0.0),
        NodePos::new(60.0, 0.0),
        NodePos::new(120.0, 0.0),
    ];
    let w = Wlan::new(WlanParams::default(), nodes, 8).unwrap();
    assert!(w.received_power_mw(0, 2) < dbm_to_mw(-48.0));
    assert!(w.received_power_mw(0, 1) > dbm_to_mw(-48.0));
    let mut w = w
        .with_interferer(InterfererParams {
            node: 2,
            bw_share: 0.8,
            ..Default::default()
        })
        .unwrap();
    let mut out = Vec::new();
    for k in 0..500u64 {
        let t = k as f64 * 0.01;
        out.extend(drain(&mut w, t));
        w.send(t, frame(0, Some(1), k, 200));
    }
    out.extend(drain(&mut w, 6.0));
    let s = w.stats();
    assert!(s.collisions > 0);
    assert!(s.retries > 0);
    assert_eq!(s.frames_sent, s.delivered + s.lost);
    assert_eq!(s.lost, s.lost_by_cause_total());
    assert!(out.windows(2).all(|p| p[0].at <= p[1].at));
}

fn loaded_run(seed: u64) -> (Vec<Delivery>, etcoop_net::NetStats) {
    let nodes = vec![
        NodePos::new(0.0, 0.0),
        NodePos::new(10.0, 0.0),
        NodePos::new(5.0, 8.0),
        NodePos::new(-5.0, 5.0),
    ];
    let mut w = Wlan::new(WlanParams::default(), nodes, seed)
        .unwrap()
        .with_interferer(InterfererParams {
            node: 2,
            bw_share: 0.5,
            ..Default::default()
        })
        .unwrap();
    let mut out = Vec::new();
    for k in 0..300u64 {
        let t = k as f64 * 0.005;
        out.extend(drain(&mut w, t));
        w.send(t, frame(0, Some(1), k, 200));
        w.send(t, frame(3, Some(1), 1000 + k, 120));
        if k % 10 == 0 {
            w.send(t, frame(1, None, 5000 + k, 64));
        }
    }
    out.extend(drain(&mut w, 3.0));
    (out, w.stats().clone())
}

#[test]
fn determinism_same_seed_identical_deliveries() {
    let (a, sa) = loaded_run(77);
    let (b, sb) = loaded_run(77);
    assert_eq!(a, b);
    assert_eq!(sa, sb);
    let (c, _) = loaded_run(78);
    assert_ne!(a, c);
    assert!(a.windows(2).all(|p| p[0].at <= p[1].at));
    assert_eq!(sa.lost, sa.lost_by_cause_total());
    // interference broadcasts are attempted once each (frames still queued at the end are not)
    assert!(sa.interferer_frames > 0);
    assert!(sa.interferer_bits <= 80 * sa.interferer_frames);
    assert!(sa.interferer_bits >= 80 * (sa.interferer_frames - 2));
}

#[test]
fn invalid_inputs() {
    let nodes = vec![NodePos::new(0.0, 0.0), NodePos::new(10.0, 0.0)];
    let mut w = Wlan::new(WlanParams::default(), nodes.clone(), 1).unwrap();
    w.send(0.0, frame(5, Some(1), 0, 100));
    w.send(0.0, frame(0, Some(0), 0, 100));
    assert!(drain(&mut w, 1.0).is_empty());
    assert_eq!(w.stats().lost_invalid, 2);
    let e = w
        .add_interferer(InterfererParams {
            node: 4,
            ..Default::default()
        })
        .unwrap_err();
    assert!(matches!(
        e,
        NetError::UnknownNode {
            node: 4,
            nodes: 2,
            ..
        }
    ));
    let bad = WlanParams {
        cw_min: 2000,
        ..Default::default()
    };
    let e = Wlan::new(bad, nodes, 1).unwrap_err();
    assert!(e.to_string().starts_with("wlan.cw_min:"), "{e}");
}

/// Seeded random configurations (2-5 nodes in a 150 m square, random unicast flows, 0-2
/// interferers): deliveries in nondecreasing time, every unicast user frame resolved exactly
/// once (delivered or lost), loss causes add up, utilisation in [0, 1].
#[test]
fn random_configurations_keep_invariants() {
    let mut rng = etcoop_net::Rng::new(2718);
    for case in 0..40 {
        let n = 2 + rng.below(4) as usize;
        let nodes: Vec<_> = (0..n)
            .map(|_| NodePos::new(150.0 * rng.uniform(), 150.0 * rng.uniform()))
            .collect();
        let params = WlanParams {
            loss_prob: 0.1 * rng.uniform(),
            ..Default::default()
        };
        let mut w = Wlan::new(params, nodes, case).unwrap();
        for _ in 0..rng.below(3) {
            let node = rng.below(n as u64) as usize;
            w.add_interferer(InterfererParams {
                node,
                bw_share: rng.uniform(),
                offset: 1e-3 * rng.uniform(),
                ..Default::default()
            })
            .unwrap();
        }
        let mut out = Vec::new();
        let mut t = 0.0;
        for k in 0..300u64 {
            t += rng.exponential(200.0);
            out.extend(drain(&mut w, t));
            let src = rng.below(n as u64) as usize;
            let dst = (src + 1 + rng.below(n as u64 - 1) as usize) % n;
            let bits = 50 + rng.below(1500) as u32;
            w.send(t, frame(src, Some(dst), k, bits));
        }
        out.extend(drain(&mut w, t + 5.0));
        let s = w.stats();
        assert!(out.windows(2).all(|p| p[0].at <= p[1].at), "case {case}");
        assert!(out.iter().all(|d| d.at >= 0.0));
        assert_eq!(s.delivered, out.len() as u64);
        assert_eq!(s.delivered + s.lost, 300, "case {case}");
        assert_eq!(s.lost, s.lost_by_cause_total());
        assert!(s.retries <= 300 * 5);
        let u = s.utilisation(t + 5.0);
        assert!((0.0..=1.0).contains(&u));
        assert!(s.delays.iter().all(|&d| d >= 390e-6 - 1e-12), "case {case}");
        let mut seqs: Vec<_> = out.iter().map(|d| d.frame.seq).collect();
        seqs.sort();
        seqs.dedup();
        assert_eq!(seqs.len(), out.len(), "no duplicate delivery, case {case}");
    }
}
