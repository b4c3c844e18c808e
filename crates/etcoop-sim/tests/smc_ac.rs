//! The comparison controllers on the paper scenario: ET-SMC (Kumari et al.) under its
//! state-error rule and ET-AC (Xing et al. style) under the switching threshold, in their default
//! presets. The whole `[controller]` table is replaced (inline-table override) so that the
//! paper preset's backstepping gains do not leak into them.
use etcoop_scenario::load;

fn sets(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

fn run(extra: &[&str]) -> (etcoop_sim::RunOutput, etcoop_sim::CommStats) {
    let c = load("paper", &sets(extra)).expect("scenario loads");
    c.run().expect("run starts")
}

const SMC: &str = "controller={kind=\"et-smc\"}";
const SE: &str = "trigger={kind=\"state-error\",rho=0.1,beta=0.5,lipschitz=0.5}";
const AC: &str = "controller={kind=\"et-ac\"}";
const SW: &str = "trigger={kind=\"switching\",delta=0.1,m1=0.1,m2=0.5,level=5.0}";
const TT: &str = "trigger={kind=\"tt\"}";

/// Largest |e| over t ≥ t0 of a trace error column.
fn max_after(out: &etcoop_sim::RunOutput, name: &str, t0: f64) -> f64 {
    let t = out.trace.column("t").expect("t");
    let e = out
        .trace
        .column(name)
        .unwrap_or_else(|| panic!("column {name}"));
    t.iter()
        .zip(e.iter())
        .filter(|(t, _)| **t >= t0)
        .map(|(_, e)| e.abs())
        .fold(0.0, f64::max)
}

/// ET-SMC's default preset (the paper's gains, the scenario's uncertain belief) runs the 6.28 s
/// lemniscate under TT and the state-error rule (σ = ρβ/L = 0.1). Measured: max |e| after 2 s =
/// (0.61 mm, 1.06 mm, 0.51 mrad), N = 617 with the state-error rule.
#[test]
fn et_smc_runs_the_paper_lemniscate() {
    for tr in [TT, SE] {
        let (out, comm) = run(&[SMC, tr]);
        assert!(
            !out.summary.diverged,
            "{tr}: {:?}",
            out.summary.divergence_reason
        );
        let m = out.summary.metrics.unwrap();
        println!(
            "et-smc {tr}: max e after 2 s {:?}, N = {}, sign rate {:.1}/s",
            m.max_error_after_window, comm.transmissions, m.torque_sign_change_rate
        );
        for e in m.max_error_after_window {
            assert!(e.is_finite() && e < 0.01, "{:?}", m.max_error_after_window);
        }
    }
}

/// The paper's ET-SMC gain c = 150 runs, at the edge of the sampled loop's stability: with the
/// plant's joint friction and the uncertain belief, c = 150 keeps the internal-force RMS after
/// 2 s at 10 N, while c = 160 squeezes the bar (measured RMS 174 N, max |e_pz| 9.3 mm).
#[test]
fn et_smc_paper_gain_c150_is_at_the_edge() {
    let (out, _) = run(&[SMC, SE]);
    assert!(!out.summary.diverged, "{:?}", out.summary.divergence_reason);
    let fi = out.summary.metrics.unwrap().internal_force_rms_after_window;
    let (out2, _) = run(&["controller={kind=\"et-smc\",c=[160.0,160.0,160.0]}", SE]);
    let fi2 = out2
        .summary
        .metrics
        .unwrap()
        .internal_force_rms_after_window;
    println!("et-smc internal-force RMS after 2 s: c = 150 {fi:.2} N, c = 160 {fi2:.2} N");
    assert!(fi < 20.0 && (out2.summary.diverged || fi2 > 100.0));
}

/// ET-SMC chatters (unsmoothed sign): its torque sign-change rate is far above the proposed
/// law's (paper default preset), and its error does not vanish after 2 s.
/// Measured: 96.3 /s (state-error) vs 1.9 /s (proposed + Lyapunov rule); max |e| over the last
/// second (0.33 mm, 1.06 mm, 0.27 mrad): the unknown payload's weight is not rejected.
#[test]
fn et_smc_chatters_and_keeps_an_error() {
    let (smc, _) = run(&[SMC, SE]);
    let (prop, _) = run(&[]);
    assert!(!smc.summary.diverged && !prop.summary.diverged);
    let ms = smc.summary.metrics.clone().unwrap();
    let mp = prop.summary.metrics.clone().unwrap();
    println!(
        "sign-change rate: et-smc {:.1}/s, proposed {:.1}/s",
        ms.torque_sign_change_rate, mp.torque_sign_change_rate
    );
    assert!(ms.torque_sign_change_rate > 3.0 * mp.torque_sign_change_rate);
    assert!(ms.torque_sign_change_rate > 50.0);
    // The error keeps a floor in the last second (it does not converge to zero).
    let late: Vec<f64> = ["epx", "epz", "ephi"]
        .iter()
        .map(|n| max_after(&smc, n, 5.28))
        .collect();
    println!("et-smc max |e| over the last second: {late:?}");
    assert!(late[0] > 1e-4, "{late:?}");
}

/// ET-AC's default preset runs the lemniscate under TT and Xing's switching threshold.
/// Measured (λ = 11, K = 80, the shared adaptation): max |e| after 2 s = (1.81 mm, 0.78 mm,
/// 1.61 mrad), N = 77 with this switching rule; (0.69 mm, 0.33 mm, 0.41 mrad) under TT.
#[test]
fn et_ac_runs_the_paper_lemniscate() {
    for tr in [TT, SW] {
        let (out, comm) = run(&[AC, tr]);
        assert!(
            !out.summary.diverged,
            "{tr}: {:?}",
            out.summary.divergence_reason
        );
        let m = out.summary.metrics.unwrap();
        println!(
            "et-ac {tr}: max e after 2 s {:?}, N = {}, sign rate {:.1}/s",
            m.max_error_after_window, comm.transmissions, m.torque_sign_change_rate
        );
        for e in m.max_error_after_window {
            assert!(e.is_finite() && e < 0.01, "{:?}", m.max_error_after_window);
        }
        assert!(m.internal_force_rms_after_window < 1.0);
    }
    // The Lyapunov rule also works with it (it exposes η s and D = sᵀKs).
    let (out, _) = run(&[AC]);
    assert!(!out.summary.diverged, "{:?}", out.summary.divergence_reason);
}
