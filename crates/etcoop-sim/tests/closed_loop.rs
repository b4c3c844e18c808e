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

/// A run stepped sample by sample, with the parameter-error part of the Lyapunov function
/// `V_Λ = V + ½Λ̃ᵀΓ⁻¹Λ̃` (docs/theory.md §5): V and D from the trace (the controller's V uses the
/// belief's M̄, so the belief is exact here: `belief={}`), Λ̃ = Λ − Λ̂ with the true Λ of the plant
/// and its disturbance (the paper's τ_d lies in the regressor's span at ω = 1, H = 2), Γ of the
/// law. Returns (t, V, V_Λ, D) per sample and whether the run finished.
type LyapunovRun = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>, bool);
fn lyapunov_run(extra: &[&str]) -> LyapunovRun {
    use etcoop_sim::controllers::adaptation::Adaptation;
    use etcoop_sim::controllers::regressor::{Regressor, RegressorKind};
    use etcoop_sim::simulation::Status;
    let mut all = vec!["belief={}", "controller.initial_estimate=zero"];
    all.extend_from_slice(extra);
    let c = load("paper", &sets(&all)).expect("scenario loads");
    let etcoop_scenario::spec::ControllerSpec::Proposed(p) = &c.spec.controller else {
        panic!("paper uses the proposed law");
    };
    let terms = c.terms(&p.regressor_terms);
    let belief = c.belief_model();
    let reg = Regressor::new(RegressorKind::Cooperative, &terms, &belief);
    let truth = reg.parameters(&c.model, Some(&c.spec.disturbance));
    let adapt = Adaptation::new(
        &p.adaptation,
        &reg,
        &reg.parameters(&belief, None),
        belief.n_joints(),
    );
    let gamma = adapt.gamma().to_vec();
    let mut sim = c.simulation().expect("starts");
    let mut w = Vec::new();
    loop {
        let th = sim.controller_state_part("lambda_hat").expect("Λ̂").to_vec();
        w.push(
            th.iter()
                .zip(&truth)
                .zip(&gamma)
                .map(|((a, b), g)| 0.5 * (b - a) * (b - a) / g)
                .sum::<f64>(),
        );
        if sim.step() != Status::Running {
            break;
        }
    }
    let finished = sim.status() == Status::Finished;
    let (out, _) = sim.finish();
    let v = col(&out.trace, "V");
    let d = col(&out.trace, "D");
    let t = col(&out.trace, "t");
    let vl: Vec<f64> = v.iter().zip(&w).map(|(a, b)| a + b).collect();
    (t, v, vl, d, finished)
}

/// The composite law's inequality along a time-triggered run (docs/theory.md §5): with the
/// paper's disturbance in the regressor's span, `V̇_Λ ≤ −D − Λ̃ᵀP_fᵀRP_fΛ̃ ≤ −D` (the friction
/// mismatch only adds dissipation). The controller starts knowing nothing (Λ̂(0) = 0: no link or
/// payload parameters, no friction, no disturbance). Sampled with a zero-order hold, the
/// one-step decrease required is `V_Λ,k+1 − V_Λ,k ≤ −0.01·dt·min(D_k, D_k+1)` at every sample with
/// `V_Λ,k ≥ 1e-4 V_Λ,0`, and the tracking part V must decay below 1e-3 V(0) (the parameter part
/// keeps the error of the directions the lemniscate does not excite, so V_Λ itself does not go
/// to zero). Measured: the bound holds at all 628 samples, worst ratio ΔV_Λ/(dt·min D) = −1.44;
/// V_Λ from 47.4 to 2.23 (the unexcited parameter error), V from 1.42 to 5.0e-6.
#[test]
fn lyapunov_decrease_time_triggered() {
    let (_, v, vl, d, finished) = lyapunov_run(&["trigger={kind=\"tt\"}"]);
    assert!(finished);
    let dt = 0.01;
    let floor = 1e-4 * vl[0];
    let mut checked = 0;
    let mut worst = f64::NEG_INFINITY;
    for k in 0..vl.len() - 1 {
        if vl[k] < floor {
            continue;
        }
        checked += 1;
        let dmin = d[k].min(d[k + 1]);
        worst = worst.max((vl[k + 1] - vl[k]) / (dt * dmin));
        let bound = -0.01 * dt * dmin;
        assert!(
            vl[k + 1] - vl[k] <= bound,
            "k = {k}: ΔV_Λ = {:.3e} > {bound:.3e} (V_Λ = {:.3e}, D = {:.3e})",
            vl[k + 1] - vl[k],
            vl[k],
            d[k]
        );
    }
    let n = v.len() - 1;
    println!(
        "TT: {checked} samples above the floor, worst ΔV_Λ/(dt·min D) = {worst:.3}, V_Λ {:.3e} -> {:.3e}, V {:.3e} -> {:.3e}",
        vl[0], vl[n], v[0], v[n]
    );
    assert!(checked >= 10, "only {checked} samples above the floor");
    assert!(v[n] < 1e-3 * v[0], "V did not decay: {} -> {}", v[0], v[n]);
}

/// With the Lyapunov trigger (the paper's ξ = 0.9), between events
/// `V̇_Λ ≤ −(1 − ξ)D + ε`: outside a small ball V_Λ decreases. Checked per sample:
/// `V_Λ,k+1 − V_Λ,k ≤ −0.01(1 − ξ)·dt·min(D_k, D_k+1)` whenever `V_Λ,k ≥ 1e-3 V_Λ,0`, and the
/// tracking part stays ultimately bounded (V ≤ 1e-3 V(0) for t ≥ 2 s). Measured: worst ratio
/// ΔV_Λ/((1 − ξ)dt·min D) = −14.4; max V after 2 s = 3.0e-4 V(0).
#[test]
fn lyapunov_between_events_bound() {
    let (t, v, vl, d, finished) = lyapunov_run(&[]);
    assert!(finished);
    let (dt, xi) = (0.01, 0.9);
    let mut worst = f64::NEG_INFINITY;
    let mut late: f64 = 0.0;
    for k in 0..vl.len() - 1 {
        if vl[k] >= 1e-3 * vl[0] {
            let dmin = d[k].min(d[k + 1]);
            worst = worst.max((vl[k + 1] - vl[k]) / ((1.0 - xi) * dt * dmin));
            let bound = -0.01 * (1.0 - xi) * dt * dmin;
            assert!(
                vl[k + 1] - vl[k] <= bound,
                "k = {k}: ΔV_Λ = {:.3e} > {bound:.3e}",
                vl[k + 1] - vl[k]
            );
        }
        if t[k] >= 2.0 {
            late = late.max(v[k] / v[0]);
        }
    }
    println!("ET: worst ΔV_Λ/((1-ξ)dt·min D) = {worst:.3}, max V/V0 after 2 s = {late:.2e}");
    assert!(late <= 1e-3, "V left the ultimate bound: {late:e}");
}

/// A further ±30 % error of every mass and inertia on top of the default belief (`model_error`):
/// the adaptive law still tracks (max |e| after 2 s below 2 mm / 2 mrad; measured −30 %: 0.389 mm,
/// 0.126 mm, 0.176 mrad; +30 %: 0.439 mm, 0.141 mm, 0.183 mrad).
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

/// The default preset (uncertain belief, moderate gains) meets the targets: max |e_px|,
/// |e_pz| ≤ 1 mm and |e_φ| ≤ 1 mrad after 2 s, internal-force RMS after 2 s ≤ 1 N, saving ≥ 70 %
/// against TT (measured 0.432 mm, 0.133 mm, 0.179 mrad, 0.0457 N, N = 138 → 78.0 %).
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
    assert!(m.bandwidth_saving >= 0.7, "saving {}", m.bandwidth_saving);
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

/// Remark 4: larger ξ gives fewer transmissions and larger errors. Checked over ξ ∈ {0.1, 0.3,
/// 0.5, 0.7, 0.9} on the default (uncertain, adaptive) preset: N non-increasing; the largest
/// position error (max of |e_px|, |e_pz|) and |e_φ| after 2 s of ξ = 0.9 above those of ξ = 0.1,
/// and between neighbours never falling by more than 2 % (the adaptive law's error after 2 s is
/// set mostly by the estimate, so neighbouring ξ differ little). Measured: N = 189, 164, 155,
/// 145, 138; max |e_p| = 0.362, 0.361, 0.402, 0.402, 0.432 mm; max |e_φ| = 0.167, 0.168, 0.166,
/// 0.177, 0.179 mrad (dips of 0.4 % in e_p at ξ = 0.3 and 1.4 % in e_φ at ξ = 0.5).
#[test]
fn larger_xi_fewer_transmissions_larger_errors() {
    let mut rows: Vec<(u64, [f64; 2])> = Vec::new();
    for xi in ["0.1", "0.3", "0.5", "0.7", "0.9"] {
        let (out, comm) = run(&[&format!("trigger.xi={xi}")]);
        assert!(!out.summary.diverged);
        let m = out.summary.metrics.unwrap().max_error_after_window;
        let e = [m[0].max(m[1]), m[2]];
        println!(
            "ξ = {xi}: N = {}, max e after 2 s = {e:?}",
            comm.transmissions
        );
        rows.push((comm.transmissions, e));
    }
    for w in rows.windows(2) {
        let ((n0, e0), (n1, e1)) = (w[0], w[1]);
        assert!(n1 <= n0, "N rose from {n0} to {n1}");
        for c in 0..2 {
            assert!(
                e1[c] >= 0.98 * e0[c],
                "max error {c} fell from {} to {}",
                e0[c],
                e1[c]
            );
        }
    }
    let (first, last) = (rows[0], rows[rows.len() - 1]);
    assert!(last.0 < first.0, "N: {} vs {}", last.0, first.0);
    for c in 0..2 {
        assert!(
            last.1[c] > first.1[c],
            "max error {c}: ξ = 0.9 {} vs ξ = 0.1 {}",
            last.1[c],
            first.1[c]
        );
    }
}

/// The null-space force loop tracks a non-zero desired internal wrench (a 1 N squeeze along x)
/// without disturbing the motion: after 2 s the RMS error of every internal-wrench component is
/// ≤ 0.1 and its largest deviation ≤ 0.3 (N or N·m), and the motion errors stay ≤ 1.5 mm / mrad
/// (measured 0.433 mm, 0.132 mm, 0.178 mrad).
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
