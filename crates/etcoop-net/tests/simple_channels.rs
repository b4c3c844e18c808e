//! Ideal, delay, Bernoulli and Gilbert–Elliott channels: hand-computed expectations,
//! statistical checks (4 sigma) and determinism.

use etcoop_net::{
    BernoulliChannel, BernoulliParams, Channel, DelayChannel, DelayParams, Delivery, Frame,
    GilbertElliottChannel, GilbertElliottParams, IdealChannel, Jitter, NetError,
};

fn frame(seq: u64, t: f64) -> Frame {
    Frame {
        src: 0,
        dst: Some(1),
        seq,
        stamp: t,
        payload_bits: 100,
    }
}

fn drain(ch: &mut dyn Channel, t_limit: f64, out: &mut Vec<Delivery>) {
    while let Some(d) = ch.advance_until(t_limit) {
        out.push(d);
    }
}

#[test]
fn ideal_delivers_at_submit_time_in_order() {
    let mut ch = IdealChannel::with_header_bits(16);
    let mut out = Vec::new();
    for k in 0..10u64 {
        let t = k as f64 * 0.01;
        ch.send(t, frame(k, t));
        ch.send(t, frame(100 + k, t));
        drain(&mut ch, t, &mut out);
    }
    assert_eq!(out.len(), 20);
    for (i, d) in out.iter().enumerate() {
        let k = (i / 2) as u64;
        assert_eq!(d.at, k as f64 * 0.01);
        assert_eq!(d.frame.seq, if i % 2 == 0 { k } else { 100 + k });
    }
    let s = ch.stats();
    assert_eq!((s.frames_sent, s.delivered, s.lost), (20, 20, 0));
    assert_eq!(s.bits_sent, 20 * 116);
    assert_eq!(s.delay_summary().max, 0.0);
    assert_eq!(ch.name(), "ideal");
}

#[test]
fn advance_contract_clock_and_limits() {
    let mut ch = DelayChannel::new(
        DelayParams {
            delay: 0.005,
            ..Default::default()
        },
        1,
    )
    .unwrap();
    ch.send(0.0, frame(0, 0.0));
    // nothing due before 5 ms
    assert_eq!(ch.advance_until(0.004), None);
    let d = ch.advance_until(1.0).unwrap();
    assert_eq!(d.at, 0.005);
    assert_eq!(ch.advance_until(1.0), None);
    assert_eq!(ch.stats().delays, vec![0.005]);
}

#[test]
fn delay_fifo_never_overtakes_and_non_fifo_sorts() {
    for fifo in [true, false] {
        let p = DelayParams {
            delay: 0.002,
            jitter: Jitter::Uniform { max: 0.02 },
            fifo,
            header_bits: 0,
        };
        let mut ch = DelayChannel::new(p, 7).unwrap();
        let mut out = Vec::new();
        for k in 0..2000u64 {
            let t = k as f64 * 1e-3;
            ch.send(t, frame(k, t));
            drain(&mut ch, t, &mut out);
        }
        drain(&mut ch, 10.0, &mut out);
        assert_eq!(out.len(), 2000);
        assert!(out.windows(2).all(|w| w[0].at <= w[1].at));
        let in_order = out.windows(2).all(|w| w[0].frame.seq < w[1].frame.seq);
        assert_eq!(in_order, fifo, "fifo = {fifo}");
        for d in &out {
            let lag = d.at - d.frame.stamp;
            assert!(lag >= 0.002 - 1e-12);
            if !fifo {
                assert!(lag <= 0.022 + 1e-12);
            }
        }
        // mean delay without FIFO: 2 ms + 10 ms (uniform mean); sigma of the mean of 2000
        // samples: 0.02/sqrt(12)/sqrt(2000) = 1.29e-4 s -> 4 sigma = 5.2e-4 s
        if !fifo {
            let m = ch.stats().delay_summary().mean;
            assert!((m - 0.012).abs() < 5.2e-4, "mean {m}");
        }
    }
}

#[test]
fn delay_exponential_mean() {
    let p = DelayParams {
        delay: 0.001,
        jitter: Jitter::Exponential { mean: 0.004 },
        fifo: false,
        header_bits: 0,
    };
    let mut ch = DelayChannel::new(p, 3).unwrap();
    let mut out = Vec::new();
    for k in 0..20_000u64 {
        let t = k as f64 * 1e-3;
        ch.send(t, frame(k, t));
        drain(&mut ch, t, &mut out);
    }
    drain(&mut ch, 1e9, &mut out);
    // mean 1 ms + 4 ms; sigma of the mean 0.004 / sqrt(20000) = 2.83e-5 -> 4 sigma 1.13e-4
    let m = ch.stats().delay_summary().mean;
    assert!((m - 0.005).abs() < 1.13e-4, "mean {m}");
}

#[test]
fn bernoulli_loss_fraction_within_4_sigma() {
    let p = 0.3;
    let n = 100_000u64;
    let mut ch = BernoulliChannel::new(
        BernoulliParams {
            loss_prob: p,
            delay: 0.001,
            header_bits: 0,
        },
        2024,
    )
    .unwrap();
    let mut out = Vec::new();
    for k in 0..n {
        let t = k as f64 * 1e-3;
        ch.send(t, frame(k, t));
        drain(&mut ch, t, &mut out);
    }
    drain(&mut ch, 1e9, &mut out);
    let s = ch.stats();
    assert_eq!(s.frames_sent, n);
    assert_eq!(s.delivered + s.lost, n);
    assert_eq!(s.lost, s.lost_random);
    assert_eq!(s.lost, s.lost_by_cause_total());
    let frac = s.lost as f64 / n as f64;
    // sigma = sqrt(p(1-p)/n) = sqrt(0.21/1e5) = 1.449e-3; 4 sigma = 5.8e-3
    let sigma = (p * (1.0 - p) / n as f64).sqrt();
    assert!((frac - p).abs() < 4.0 * sigma, "loss {frac}");
    assert!(out
        .iter()
        .all(|d| (d.at - d.frame.stamp - 0.001).abs() < 1e-12));
}

#[test]
fn gilbert_elliott_stationary_loss_over_1e6_frames() {
    let params = GilbertElliottParams {
        p_gb: 0.02,
        p_bg: 0.2,
        loss_good: 0.01,
        loss_bad: 0.7,
        ..Default::default()
    };
    // pi_B = 0.02 / 0.22 = 0.0909; loss = 0.9091 * 0.01 + 0.0909 * 0.7 = 0.072727
    let want = params.stationary_loss();
    assert!((want - (0.2 / 0.22 * 0.01 + 0.02 / 0.22 * 0.7)).abs() < 1e-15);
    let mut ch = GilbertElliottChannel::new(params, 99).unwrap();
    let n = 1_000_000u64;
    let batch = 1000u64;
    let mut batch_means = Vec::with_capacity((n / batch) as usize);
    let mut lost_before = 0;
    for k in 0..n {
        ch.send(k as f64 * 1e-3, frame(k, 0.0));
        if (k + 1) % batch == 0 {
            let lost = ch.stats().lost;
            batch_means.push((lost - lost_before) as f64 / batch as f64);
            lost_before = lost;
            while ch.advance_until(k as f64 * 1e-3).is_some() {}
        }
    }
    let s = ch.stats();
    let est = s.lost as f64 / n as f64;
    // Batch means: 1000 batches of 1000 frames (>> the chain's correlation time
    // 1/(p_gb + p_bg) = 4.5 frames), standard error = sd(batch means) / sqrt(1000).
    let m = batch_means.len() as f64;
    let mean = batch_means.iter().sum::<f64>() / m;
    let var = batch_means.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (m - 1.0);
    let se = (var / m).sqrt();
    println!("GE: estimate {est:.6}, stationary {want:.6}, batch-means se {se:.2e}");
    assert!(
        (est - want).abs() < 4.0 * se,
        "est {est} want {want} se {se}"
    );
    assert!(s.lost_burst > 0 && s.lost_random > 0);
    assert_eq!(s.lost, s.lost_by_cause_total());
}

#[test]
fn gilbert_elliott_frozen_chain() {
    let p = GilbertElliottParams {
        p_gb: 0.0,
        p_bg: 0.0,
        loss_bad: 1.0,
        start_bad: true,
        ..Default::default()
    };
    let mut ch = GilbertElliottChannel::new(p, 1).unwrap();
    assert_eq!(ch.stationary_loss(), 1.0);
    for k in 0..100 {
        ch.send(k as f64, frame(k, 0.0));
    }
    assert_eq!(ch.stats().lost_burst, 100);
    assert!(ch.is_bad());
}

#[test]
fn same_seed_same_deliveries() {
    let run = |seed: u64| {
        let mut chans: Vec<Box<dyn Channel>> = vec![
            Box::new(
                DelayChannel::new(
                    DelayParams {
                        delay: 0.001,
                        jitter: Jitter::Exponential { mean: 0.003 },
                        fifo: false,
                        header_bits: 0,
                    },
                    seed,
                )
                .unwrap(),
            ),
            Box::new(
                BernoulliChannel::new(
                    BernoulliParams {
                        loss_prob: 0.2,
                        ..Default::default()
                    },
                    seed,
                )
                .unwrap(),
            ),
            Box::new(GilbertElliottChannel::new(Default::default(), seed).unwrap()),
        ];
        let mut all = Vec::new();
        for ch in chans.iter_mut() {
            let mut out = Vec::new();
            for k in 0..5000u64 {
                let t = k as f64 * 1e-3;
                ch.send(t, frame(k, t));
                drain(ch.as_mut(), t, &mut out);
            }
            drain(ch.as_mut(), 1e9, &mut out);
            all.push(out);
        }
        all
    };
    assert_eq!(run(5), run(5));
    assert_ne!(run(5), run(6));
}

#[test]
fn invalid_parameters_are_typed_errors() {
    let e = BernoulliChannel::new(
        BernoulliParams {
            loss_prob: 1.5,
            ..Default::default()
        },
        0,
    )
    .unwrap_err();
    assert!(
        matches!(e, NetError::InvalidParam { ref field, .. } if field == "bernoulli.loss_prob")
    );
    assert_eq!(
        e.to_string(),
        "bernoulli.loss_prob: must be a probability in [0, 1], got 1.5"
    );
    assert!(DelayChannel::new(
        DelayParams {
            delay: -1.0,
            ..Default::default()
        },
        0
    )
    .is_err());
}
