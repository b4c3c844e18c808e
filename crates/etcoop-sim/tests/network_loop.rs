//! The closed loop over non-ideal channels: deliveries at exact instants, stale frames dropped,
//! the paper's WLAN packet-drop case.
use etcoop_scenario::load;

fn run(name: &str, extra: &[&str]) -> (etcoop_sim::RunOutput, etcoop_sim::CommStats) {
    let sets: Vec<String> = extra.iter().map(|s| s.to_string()).collect();
    load(name, &sets)
        .expect("scenario loads")
        .run()
        .expect("run starts")
}

/// A constant 25 ms delay (longer than dt = 10 ms): every TT frame is applied 2.5 samples late,
/// in order, none stale; the held sequence number at t_k is the one sent at t_k − 25 ms. (Gravity
/// compensation without disturbance: the delivery mechanics are under test, not a feedback law,
/// and the high-gain preset is not designed for 25 ms of delay.)
#[test]
fn delayed_frames_are_applied_at_their_delivery_instant() {
    let (out, comm) = run(
        "paper",
        &[
            "controller={kind=\"gravity-compensation\"}",
            "disturbance.kind=none",
            "trigger={kind=\"tt\"}",
            "network={kind=\"delay\",delay=0.025}",
            "duration=1.0",
        ],
    );
    assert!(!out.summary.diverged, "{:?}", out.summary.divergence_reason);
    assert_eq!(comm.transmissions, 100);
    assert_eq!(comm.stale, 0);
    // Frames sent after 0.975 s (at 0.98 and 0.99 s) arrive after the run ends.
    assert_eq!(comm.applied, 98);
    let held = out.trace.column("held_seq").unwrap();
    let t = out.trace.column("t").unwrap();
    for (k, (h, tk)) in held.iter().zip(&t).enumerate() {
        // seq s is sent at (s − 1)·dt and delivered at (s − 1)·dt + 0.025.
        let expected = if *tk < 0.025 - 1e-12 {
            0.0
        } else {
            ((tk - 0.025) / 0.01 + 1e-9).floor() + 1.0
        };
        assert_eq!(*h, expected, "row {k} (t = {tk})");
    }
}

/// Jittered delays without FIFO reorder frames; the actuator keeps the newest and drops older
/// ones as stale.
#[test]
fn reordered_frames_are_dropped_as_stale() {
    let (out, comm) = run(
        "paper",
        &[
            "controller={kind=\"gravity-compensation\"}",
            "disturbance.kind=none",
            "trigger={kind=\"tt\"}",
            "network={kind=\"delay\",delay=0.0,fifo=false,jitter={kind=\"uniform\",max=0.03}}",
            "duration=1.0",
        ],
    );
    assert!(!out.summary.diverged, "{:?}", out.summary.divergence_reason);
    assert!(
        comm.stale > 0,
        "no stale frame with 30 ms jitter at 10 ms period"
    );
    let held = out.trace.column("held_seq").unwrap();
    assert!(
        held.windows(2).all(|w| w[1] >= w[0]),
        "the held sequence number went backwards"
    );
}

/// The paper's Case 2 over the 802.11b WLAN: drop probability 0.4 (per transmission attempt,
/// TrueTime's `loss_prob`) stays stable. Measured over seeds 1–3: stable at 0 and 0.4.
#[test]
fn wlan_drop_040_is_stable() {
    for seed in ["1", "2", "3"] {
        for p in ["0.0", "0.4"] {
            let (out, _) = run(
                "paper-wlan",
                &[&format!("network.loss_prob={p}"), &format!("seed={seed}")],
            );
            assert!(
                !out.summary.diverged,
                "p = {p}, seed {seed}: {:?}",
                out.summary.divergence_reason
            );
        }
    }
}

/// The paper's Fig 10 observation: with drop probability 0.4 the proposed law triggers (slightly)
/// more often than without loss. Over the WLAN with TrueTime's retry limit 5 a frame is lost only
/// with 0.4⁶ ≈ 0.4 %; the loss is mostly delay, and N rises by a few percent (10 seeds in
/// docs/network.md: 212.5 ± 3.1 at 0, 216.3 ± 3.7 at 0.4). Here: the mean over seeds 1–5.
#[test]
fn wlan_drop_040_triggers_more() {
    let n = |p: &str| -> f64 {
        (1..=5)
            .map(|s| {
                run(
                    "paper-wlan",
                    &[&format!("network.loss_prob={p}"), &format!("seed={s}")],
                )
                .1
                .transmissions as f64
            })
            .sum::<f64>()
            / 5.0
    };
    let (n0, n4) = (n("0.0"), n("0.4"));
    assert!(n4 > n0, "N at 0.4 = {n4}, at 0 = {n0}");
}

/// Sensor→controller over the network: on an ideal channel the run is identical to the ideal
/// sensor link, and one sensor frame per control instant is sent and used.
#[test]
fn networked_sensors_on_an_ideal_channel_change_nothing() {
    let (a, _) = run("paper", &["duration=1.0"]);
    let (b, cb) = run("paper", &["duration=1.0", "sensors.link=network"]);
    assert_eq!(a.trace, b.trace);
    assert_eq!(cb.sensor_frames, 100);
    assert_eq!(cb.sensor_applied, 100);
}

/// With a 15 ms sensor delay the controller acts on old snapshots: the run differs from the
/// ideal one, and the snapshot in use is never newer than the delay allows.
#[test]
fn delayed_sensor_frames_are_used_when_they_arrive() {
    let base = [
        "duration=1.0",
        "controller={kind=\"gravity-compensation\"}",
        "disturbance.kind=none",
        "trigger={kind=\"tt\"}",
    ];
    let (a, _) = run("paper", &base);
    let mut with = base.to_vec();
    with.extend([
        "sensors.link=network",
        "network={kind=\"delay\",delay=0.015}",
    ]);
    let (b, cb) = run("paper", &with);
    assert!(!b.summary.diverged, "{:?}", b.summary.divergence_reason);
    assert_ne!(a.trace, b.trace);
    // Snapshots sent at 0 … 0.99 s; those sent after 0.985 s arrive after the end.
    assert_eq!(cb.sensor_frames, 100);
    assert_eq!(cb.sensor_applied, 99);
}

/// Sensor noise is seeded: the same seed gives the same run, another seed another one.
#[test]
fn sensor_noise_is_seeded() {
    let noisy = [
        "duration=0.5",
        "sensors.noise.q=1e-4",
        "sensors.noise.wrench=0.1",
    ];
    let (a, _) = run("paper", &noisy);
    let (b, _) = run("paper", &noisy);
    assert_eq!(a.trace, b.trace);
    let mut other = noisy.to_vec();
    other.push("seed=2");
    let (c, _) = run("paper", &other);
    assert_ne!(a.trace, c.trace);
    let (clean, _) = run("paper", &["duration=0.5"]);
    assert_ne!(a.trace, clean.trace);
}

/// The Fig 10 observation holds when a drop really costs the frame: with the MAC retry limit
/// lowered to 1 (a frame is lost with probability 0.4² = 0.16 at `loss_prob = 0.4`) the proposed
/// law stays stable and triggers more often than without loss. Measured over 10 seeds
/// (docs/network.md): N = 212.5 ± 3.1 at 0 and 267.5 ± 10.8 at 0.4, none diverged. Here: seeds 1–3.
#[test]
fn wlan_drop_040_triggers_more_when_frames_are_lost() {
    let n = |p: &str| -> f64 {
        (1..=3)
            .map(|s| {
                let (out, comm) = run(
                    "paper-wlan",
                    &[
                        "network.retry_limit=1",
                        &format!("network.loss_prob={p}"),
                        &format!("seed={s}"),
                    ],
                );
                assert!(
                    !out.summary.diverged,
                    "p = {p}, seed {s}: {:?}",
                    out.summary.divergence_reason
                );
                comm.transmissions as f64
            })
            .sum::<f64>()
            / 3.0
    };
    let (n0, n4) = (n("0.0"), n("0.4"));
    println!("retry limit 1: N = {n0} at loss 0, {n4} at loss 0.4");
    assert!(n4 > n0, "N at 0.4 = {n4}, at 0 = {n0}");
}
