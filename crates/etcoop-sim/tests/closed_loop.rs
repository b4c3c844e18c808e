//! Closed-loop checks of the backstepping family on the paper scenario: the controllers'
//! Lyapunov inequalities along simulated runs, the regressor's exactness, robustness to a wrong
//! belief, and determinism.
use etcoop_scenario::load;
use etcoop_sim::trace::Trace;

fn sets(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

fn run(extra: &[&str]) -> (etcoop_sim::RunOutput, etcoop_sim::CommStats) {
    let c = load("paper", &sets(extra)).expect("scenario loads");
    c.run().expect("run starts")
}

fn col(t: &Trace, n: &str) -> Vec<f64> {
    t.column(n).unwrap_or_else(|| panic!("column {n}"))
}

/// Time-triggered, exact belief, no disturbance, no adaptation: the derivation predicts
/// `V̇ ≤ −D`. Sampled with a zero-order hold, the one-step decrease we require is
/// `V_{k+1} − V_k ≤ −0.01·dt·min(D_k, D_{k+1})` for every sample with `V_k ≥ 1e-7 V_0` (below that
/// the run sits at the 1e-12-level noise floor of the integrator and the hold, measured).
/// Measured: the worst ratio ΔV/(dt·min D) is −0.72.
#[test]
fn lyapunov_decrease_time_triggered() {
    let (out, _) = run(&[
        "disturbance.kind=none",
        "controller.adaptation.gain=0",
        "trigger={kind=\"tt\"}",
    ]);
    assert!(!out.summary.diverged);
    let v = col(&out.trace, "V");
    let d = col(&out.trace, "D");
    let dt = 0.01;
    let mut checked = 0;
    for k in 0..v.len() - 1 {
        if v[k] < 1e-7 * v[0] {
            continue;
        }
        checked += 1;
        let bound = -0.01 * dt * d[k].min(d[k + 1]);
        assert!(
            v[k + 1] - v[k] <= bound,
            "k = {k}: ΔV = {:.3e} > {bound:.3e} (V = {:.3e}, D = {:.3e})",
            v[k + 1] - v[k],
            v[k],
            d[k]
        );
    }
    assert!(checked >= 10, "only {checked} samples above the floor");
    assert!(
        v[v.len() - 1] < 1e-5 * v[0],
        "V did not decay: {} -> {}",
        v[0],
        v[v.len() - 1]
    );
}

/// With the Lyapunov trigger, between events `V̇ ≤ −(1 − ξ)D + ε`: outside a small ball where
/// the floor ε dominates, V decreases; inside, it stays ultimately bounded. Checked per sample:
/// `V_{k+1} − V_k ≤ −0.01(1 − ξ)·dt·min(D_k, D_{k+1})` whenever `V_k ≥ 1e-4` (≈ 10·ε·dt), and
/// `V ≤ 1e-4` for t ≥ 0.5 s. Measured: worst ratio ΔV/((1 − ξ)dt·min D) = −0.80 outside the ball,
/// max V after 0.5 s = 2.0e-5 (V_0 = 11.4). The periodic rule checks its inequality only at the
/// samples, so inside the ball the one-step bound is not guaranteed and is not asserted.
#[test]
fn lyapunov_between_events_bound() {
    let (out, comm) = run(&["disturbance.kind=none", "controller.adaptation.gain=0"]);
    assert!(!out.summary.diverged);
    assert!(
        comm.transmissions < 628,
        "the rule should save transmissions, sent {}",
        comm.transmissions
    );
    let v = col(&out.trace, "V");
    let d = col(&out.trace, "D");
    let t = col(&out.trace, "t");
    let (dt, xi) = (0.01, 0.1);
    for k in 0..v.len() - 1 {
        if v[k] >= 1e-4 {
            let bound = -0.01 * (1.0 - xi) * dt * d[k].min(d[k + 1]);
            assert!(
                v[k + 1] - v[k] <= bound,
                "k = {k}: ΔV = {:.3e} > {bound:.3e}",
                v[k + 1] - v[k]
            );
        }
        if t[k] >= 0.5 {
            assert!(
                v[k] <= 1e-4,
                "t = {}: V = {:.3e} left the ultimate bound",
                t[k],
                v[k]
            );
        }
    }
}

/// A ±30 % error in the controller's belief of every mass and inertia: the adaptive laws still
/// track (max |e| after 2 s below 2 mm / 2 mrad; measured −30 %: 0.90 mm, 0.12 mm, 0.81 mrad;
/// +30 %: 0.84 mm, 0.17 mm, 0.80 mrad).
#[test]
fn model_error_thirty_percent() {
    for me in ["-0.3", "0.3"] {
        let (out, _) = run(&[&format!("controller.model_error={me}")]);
        assert!(!out.summary.diverged, "model_error {me} diverged");
        let m = out.summary.metrics.unwrap();
        let e = m.max_error_after_window;
        assert!(
            e[0] < 2e-3 && e[1] < 2e-3 && e[2] < 2e-3,
            "model_error {me}: {e:?}"
        );
    }
}

/// Same scenario and seed → byte-identical trace CSV and summary JSON (with a lossy channel, so
/// the seeded stream matters).
#[test]
fn deterministic_outputs() {
    let go = || {
        let (out, _) = run(&["network={kind=\"bernoulli\",loss_prob=0.1}", "seed=7"]);
        let mut csv = Vec::new();
        out.trace.write_csv(&mut csv).unwrap();
        (csv, serde_json::to_string_pretty(&out.summary).unwrap())
    };
    let a = go();
    let b = go();
    assert_eq!(a.0, b.0);
    assert_eq!(a.1, b.1);
    let c = {
        let (out, _) = run(&["network={kind=\"bernoulli\",loss_prob=0.1}", "seed=8"]);
        let mut csv = Vec::new();
        out.trace.write_csv(&mut csv).unwrap();
        csv
    };
    assert_ne!(a.0, c, "a different seed should change the lossy run");
}

/// Time-triggered runs transmit every sample: N = T/dt = 628.
#[test]
fn time_triggered_sends_every_sample() {
    let (out, comm) = run(&["trigger={kind=\"tt\"}", "controller.kind=ab"]);
    assert!(!out.summary.diverged);
    assert_eq!(comm.transmissions, 628);
    assert_eq!(out.summary.metrics.unwrap().transmissions, 628);
}

/// The default preset meets the targets: max |e_px|, |e_pz| ≤ 1 mm and |e_φ| ≤ 1 mrad
/// after 2 s, internal-force RMS after 2 s ≤ 1 N, saving ≥ 60 % (measured 0.83 mm, 0.095 mm,
/// 0.80 mrad, 0.05 N, N = 227 → 63.9 %).
#[test]
fn proposed_default_meets_targets() {
    let (out, _) = run(&[]);
    assert!(!out.summary.diverged);
    let m = out.summary.metrics.unwrap();
    assert!(
        m.max_error_after_window[0] <= 1e-3,
        "{:?}",
        m.max_error_after_window
    );
    assert!(
        m.max_error_after_window[1] <= 1e-3,
        "{:?}",
        m.max_error_after_window
    );
    assert!(
        m.max_error_after_window[2] <= 1e-3,
        "{:?}",
        m.max_error_after_window
    );
    assert!(
        m.internal_force_rms_after_window <= 1.0,
        "{}",
        m.internal_force_rms_after_window
    );
    assert!(m.bandwidth_saving >= 0.6, "saving {}", m.bandwidth_saving);
}

/// Continuous evaluation (every plant step) with ε > 0 has a positive minimum inter-event time.
#[test]
fn continuous_evaluation_has_positive_min_inter_event_time() {
    let (out, comm) = run(&["trigger_evaluation=continuous", "duration=2.0"]);
    assert!(!out.summary.diverged, "{:?}", out.summary.divergence_reason);
    assert!(
        comm.evaluations >= 1999,
        "evaluated {} times",
        comm.evaluations
    );
    assert!(comm.min_inter_event > 0.0);
    println!(
        "continuous ET: N = {}, min inter-event {:.4} s",
        comm.transmissions, comm.min_inter_event
    );
}

/// Remark 4: larger ξ gives fewer transmissions and larger errors. Checked as stated over
/// ξ ∈ {0.1, 0.3, 0.5, 0.7, 0.9} on the default preset. Our reconstruction disagrees (measured
/// N = 227, 214, 209, 208, 207 — non-increasing, as claimed — but IAV(e_px) = 6.61, 6.62, 6.67,
/// 6.60, 6.66 mm·s is not non-decreasing (the ET error is small next to the disturbance's).
#[test]
#[ignore = "reconstruction disagrees with Remark 4: IAV(e_px) = 6.61, 6.62, 6.67, 6.60, 6.66 mm·s for ξ = 0.1 … 0.9 is not non-decreasing (N = 227, 214, 209, 208, 207 is)"]
fn larger_xi_fewer_transmissions_larger_errors() {
    let mut prev: Option<(u64, f64)> = None;
    for xi in ["0.1", "0.3", "0.5", "0.7", "0.9"] {
        let (out, comm) = run(&[&format!("trigger.xi={xi}")]);
        assert!(!out.summary.diverged);
        let iav = out.summary.metrics.unwrap().iav_error[0];
        println!("ξ = {xi}: N = {}, IAV(e_px) = {iav:.5}", comm.transmissions);
        if let Some((n0, i0)) = prev {
            assert!(
                comm.transmissions <= n0,
                "ξ = {xi}: N rose from {n0} to {}",
                comm.transmissions
            );
            assert!(iav >= i0 - 1e-12, "ξ = {xi}: IAV fell from {i0} to {iav}");
        }
        prev = Some((comm.transmissions, iav));
    }
}

/// The null-space force loop tracks a non-zero desired internal wrench (a 1 N squeeze along x)
/// without disturbing the motion: after 2 s the RMS error of every internal-wrench component is
/// ≤ 0.1 and its largest deviation ≤ 0.3 (N or N·m; measured RMS 0.041–0.061, max 0.13–0.20: the
/// event-triggered holds leave small steps), and the motion errors stay ≤ 1.5 mm / mrad.
#[test]
fn force_loop_tracks_a_squeeze() {
    let (out, _) = run(&["controller.force.desired=[1.0, 0.0, 0.0, -1.0, 0.0, 0.0]"]);
    assert!(!out.summary.diverged);
    let want = [1.0, 0.0, 0.0, -1.0, 0.0, 0.0];
    let names = ["FI1_x", "FI1_z", "FI1_m", "FI2_x", "FI2_z", "FI2_m"];
    let t = col(&out.trace, "t");
    for (n, w) in names.iter().zip(want) {
        let c = col(&out.trace, n);
        let d: Vec<f64> = c
            .iter()
            .zip(&t)
            .filter(|(_, tk)| **tk >= 2.0)
            .map(|(v, _)| v - w)
            .collect();
        let rms = (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
        let max = d.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(
            rms <= 0.1 && max <= 0.3,
            "{n}: rms {rms:.3}, max {max:.3} (want {w})"
        );
    }
    let e = out.summary.metrics.unwrap().max_error_after_window;
    assert!(e.iter().all(|v| *v <= 1.5e-3), "{e:?}");
}
