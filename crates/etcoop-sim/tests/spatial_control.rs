//! The 3-D laws on the paper's 3-D chain (two SCORBOT-ER VPlus arms, 5 kg bar; theory §12):
//! - the force loop acts in `ker ηᵀ`: `ηᵀJᵀP u = 0` for any wrench `u` (so it cannot move the
//!   object), and `(ηᵀ)⁺` inverts `ηᵀ` on the motion part;
//! - Lyapunov inequality along a time-triggered run (exact belief, adaptation off): the one-step
//!   decrease `V_{k+1} − V_k ≤ −0.01·dt·min(D_k, D_{k+1})` wherever `V_k ≥ 1e-5 V_0` (below, the
//!   zero-order hold's residual, V ≈ 1e-9..1e-6 V_0, dominates a derivation made in continuous time);
//! - with the Lyapunov trigger, `V_{k+1} − V_k ≤ −0.01·dt·((1 − ξ) min D − ε)` outside the
//!   ε-ball (`(1 − ξ) min D ≥ 2ε`), where the rule's `V̇ ≤ −(1 − ξ)D + ε` is a strict decrease;
//! - the wrist-servo mode (joints 1 and 5 held by local servos) tracks too; started with a roll
//!   rate, its servos bring joints 1 and 5 back to their setpoints and the law's command on them is
//!   zero (without the servos the same start lets the roll run away).
use etcoop_model::spatial::presets::{paper_3d_ik_guess, paper_3d_system};
use etcoop_model::spatial::se3::Pose;
use etcoop_sim::controllers::adaptive_backstepping::Variant;
use etcoop_sim::controllers::spatial_backstepping::{
    driven_joints, SpatialBackstepping, SpatialBacksteppingParams, SpatialMode,
};
use etcoop_sim::controllers::{Controller, Measurement, SpatialMeasurement};
use etcoop_sim::disturbance::Disturbance;
use etcoop_sim::plant::DivergenceLimits;
use etcoop_sim::reference::Trajectory;
use etcoop_sim::spatial_plant::{JointServo, SpatialPlant, SpatialStart};
use etcoop_sim::trace::Trace;
use etcoop_sim::triggers::lyapunov::{Lyapunov, LyapunovParams};
use etcoop_sim::triggers::time_triggered::TimeTriggered;
use etcoop_sim::triggers::TriggerRule;
use etcoop_sim::{Blocks, CommStats, RunConfig, RunOutput, Simulation};

fn system() -> etcoop_model::spatial::SpatialSystem {
    let mut sys = paper_3d_system();
    for a in &mut sys.arms {
        for (j, b) in a.bodies.iter_mut().enumerate() {
            b.effort_limit = Some(if j < 3 { 50.0 } else { 20.0 });
        }
    }
    sys
}

fn start() -> SpatialStart {
    SpatialStart {
        pose: Pose::from_translation([0.15, 0.0, 0.1]),
        twist: [0.0; 6],
        q_guess: paper_3d_ik_guess(),
    }
}

fn run(
    p: SpatialBacksteppingParams,
    trigger: Box<dyn TriggerRule>,
    dt: f64,
    duration: f64,
) -> (RunOutput, CommStats) {
    run_from(p, trigger, dt, duration, [0.0; 6], true)
}

/// [`run`] from the start pose with an initial object twist, with or without the wrist-servo
/// mode's local servos.
fn run_from(
    p: SpatialBacksteppingParams,
    trigger: Box<dyn TriggerRule>,
    dt: f64,
    duration: f64,
    twist: [f64; 6],
    servos: bool,
) -> (RunOutput, CommStats) {
    let sys = system();
    let mut plant = SpatialPlant::new(
        sys.clone(),
        Disturbance::None,
        DivergenceLimits::default(),
        SpatialStart { twist, ..start() },
    );
    if servos && p.mode == SpatialMode::WristServo {
        let servos = sys
            .arms
            .iter()
            .flat_map(|a| {
                let n = a.dof();
                (0..n).map(move |j| {
                    if j == 0 {
                        Some(JointServo {
                            kp: p.servo_kp[0],
                            kd: p.servo_kd[0],
                        })
                    } else if j + 1 == n {
                        Some(JointServo {
                            kp: p.servo_kp[1],
                            kd: p.servo_kd[1],
                        })
                    } else {
                        None
                    }
                })
            })
            .collect();
        plant = plant.with_servos(servos);
    }
    let cfg = RunConfig {
        scenario: "paper-3d".into(),
        duration,
        sample_time: dt,
        plant_step: 0.001,
        x0: [0.15, 0.1, 0.0],
        v0: [0.0; 3],
        reference: Some(Trajectory::Lemniscate {
            center: [0.1, 0.1],
            amplitude: 0.05,
            rate: 1.0,
            phi: 0.0,
        }),
        continuous: false,
        trigger_reference: Default::default(),
        sensors: Default::default(),
        seed: 1,
        kernels: None,
        integrator: Default::default(),
    };
    let blocks = Blocks {
        controller: Box::new(SpatialBackstepping::new(Variant::Proposed, p, sys)),
        trigger,
        channel: Box::new(etcoop_net::ideal::IdealChannel::new()),
    };
    let mut sim = Simulation::new(cfg, plant, blocks).expect("start");
    sim.run();
    sim.finish()
}

fn col(t: &Trace, n: &str) -> Vec<f64> {
    t.column(n).unwrap_or_else(|| panic!("no column {n}"))
}

fn exact() -> SpatialBacksteppingParams {
    let mut p = SpatialBacksteppingParams::default();
    p.adaptation.payload = 0.0;
    p.adaptation.links = 0.0;
    p
}

#[test]
fn force_loop_is_in_the_null_space_of_eta_transpose() {
    let sys = system();
    let mut plant = SpatialPlant::new(
        sys.clone(),
        Disturbance::None,
        DivergenceLimits::default(),
        start(),
    );
    let y = plant.initial_state().unwrap();
    let (q, qd, x, nu) = plant.split(&y);
    let wrench = [0.0; 12];
    let held = [0.0; 10];
    let m = Measurement {
        t: 0.0,
        q,
        qd,
        xo: [0.15, 0.1, 0.0],
        xod: [0.0; 3],
        wrench: &wrench,
        tau_applied: &held,
        spatial: Some(SpatialMeasurement {
            position: [x.translation.x, x.translation.y, x.translation.z],
            quaternion: plant.quaternion(&y),
            twist: nu,
        }),
    };
    for mode in [SpatialMode::Full, SpatialMode::WristServo] {
        let p = SpatialBacksteppingParams { mode, ..exact() };
        let mut c = SpatialBackstepping::new(Variant::Proposed, p, sys.clone());
        let mut state = vec![0.0; c.state_len()];
        c.init_state(&mut state);
        let mut tau = vec![0.0; 10];
        let r = etcoop_sim::controllers::Reference::default();
        c.update(&m, Some(&r), &mut state, 0.01, &mut tau).unwrap();
        let ts = c.task_space();
        let md = ts.dim();
        let mut worst: f64 = 0.0;
        let mut worst_pinv: f64 = 0.0;
        for k in 0..12 {
            let mut u = [0.0; 12];
            u[k] = 1.0;
            let pu: Vec<f64> = (0..12)
                .map(|r| (0..12).map(|c| ts.proj[(r, c)] * u[c]).sum())
                .collect();
            let mut t = vec![0.0; 10];
            ts.jt_mul(&pu, &mut t);
            for a in 0..md {
                let v: f64 = (0..10).map(|j| ts.rd.eta[(j, a)] * t[j]).sum();
                worst = worst.max(v.abs());
            }
        }
        let driven = driven_joints(&sys, mode);
        for a in 0..md {
            let mut e = [0.0; 4];
            e[a] = 1.0;
            let mut t = vec![0.0; 10];
            let mut ts2 = ts.clone();
            ts2.eta_t_pinv_mul(&e, &mut t);
            for b in 0..md {
                let v: f64 = (0..10).map(|j| ts.rd.eta[(j, b)] * t[j]).sum();
                worst_pinv = worst_pinv.max((v - if a == b { 1.0 } else { 0.0 }).abs());
            }
            for j in 0..10 {
                if !driven[j] {
                    assert_eq!(t[j], 0.0, "(ηᵀ)⁺ drives a servo joint");
                }
            }
        }
        println!("{mode:?}: |ηᵀJᵀPu| ≤ {worst:.2e}, |ηᵀ(ηᵀ)⁺ − 1| ≤ {worst_pinv:.2e}");
        assert!(worst < 1e-10 && worst_pinv < 1e-10);
    }
}

/// Time-triggered, payload known, adaptation off, sampled at 0.01 s: the derivation predicts
/// `V̇ ≤ −D`; checked per sample above the floor `V ≥ 1e-5 V_0`.
#[test]
fn lyapunov_decrease_time_triggered_3d() {
    let (out, _) = run(exact(), Box::new(TimeTriggered), 0.01, 6.3);
    assert!(!out.summary.diverged, "{:?}", out.summary.divergence_reason);
    let v = col(&out.trace, "V");
    let d = col(&out.trace, "D");
    let dt = 0.01;
    let (mut checked, mut worst) = (0, f64::NEG_INFINITY);
    for k in 0..v.len() - 1 {
        if v[k] < 1e-5 * v[0] {
            continue;
        }
        checked += 1;
        let ratio = (v[k + 1] - v[k]) / (dt * d[k].min(d[k + 1]));
        worst = worst.max(ratio);
        assert!(
            ratio <= -0.01,
            "k = {k}: ΔV = {:.3e}, dt·min D = {:.3e} (V = {:.3e})",
            v[k + 1] - v[k],
            dt * d[k].min(d[k + 1]),
            v[k]
        );
    }
    println!(
        "3-D TT: {checked} samples checked, worst ΔV/(dt·min D) = {worst:.3}, V {:.3e} -> {:.3e}",
        v[0],
        v[v.len() - 1]
    );
    assert!(checked >= 10);
}

/// Lyapunov trigger (ξ = 0.9, ε = 1e-3): `V_{k+1} − V_k ≤ −0.01·dt·((1 − ξ) min D − ε)` where
/// `(1 − ξ) min D ≥ 2ε` and `V_k ≥ 1e-5 V_0`.
#[test]
fn lyapunov_between_events_bound_3d() {
    let xi = 0.9;
    let eps = 1e-3;
    let (out, comm) = run(
        exact(),
        Box::new(Lyapunov::new(LyapunovParams {
            xi,
            epsilon: eps,
            ..Default::default()
        })),
        0.01,
        6.3,
    );
    assert!(!out.summary.diverged, "{:?}", out.summary.divergence_reason);
    assert!(comm.transmissions < 630);
    let v = col(&out.trace, "V");
    let d = col(&out.trace, "D");
    let dt = 0.01;
    let floor = 1e-5 * v[0];
    let (mut checked, mut worst) = (0, f64::NEG_INFINITY);
    for k in 0..v.len() - 1 {
        let margin = (1.0 - xi) * d[k].min(d[k + 1]) - eps;
        if v[k] >= floor && margin >= eps {
            checked += 1;
            let ratio = (v[k + 1] - v[k]) / (dt * margin);
            worst = worst.max(ratio);
            assert!(ratio <= -0.01, "k = {k}: ratio {ratio:.3}");
        }
    }
    println!(
        "3-D Lyapunov rule: N = {}, {checked} samples outside the ε-ball, worst ΔV/(dt((1 − ξ)min D − ε)) = {worst:.3}",
        comm.transmissions
    );
    assert!(checked >= 10);
}

/// Wrist-servo mode at the study's 0.05 s sampling with the Lyapunov rule, started with a roll
/// rate ω_x = 0.2 rad/s (joints 5 of both arms turning; the servos stop them within 0.8 mrad):
/// tracks within 2 mm / 2 mrad after 2 s,
/// the servos bring joints 1 and 5 back to their setpoints (within 2 mrad after 2 s, where they
/// started 0 and rolled away), and the held command on those joints is zero (the law does not
/// drive them). The same start without the servos leaves the roll free: its joints 5 run away
/// (≥ 0.2 rad after 2 s), so the check above fails if the servos are not active.
#[test]
fn wrist_servo_mode_tracks_3d() {
    let p = SpatialBacksteppingParams {
        mode: SpatialMode::WristServo,
        ..exact()
    };
    let roll_rate = [0.0, 0.0, 0.0, 0.2, 0.0, 0.0];
    let (out, comm) = run_from(
        p.clone(),
        Box::new(Lyapunov::new(LyapunovParams::default())),
        0.05,
        6.3,
        roll_rate,
        true,
    );
    assert!(!out.summary.diverged, "{:?}", out.summary.divergence_reason);
    let m = etcoop_sim::metrics::compute(&out.trace, 0.05, 2.0, comm.payload_bits, 10);
    println!(
        "wrist-servo: max|e| after 2 s = {:?}, N = {}",
        m.max_error_after_window, m.transmissions
    );
    assert!(m.max_error_after_window[0] < 2e-3 && m.max_error_after_window[1] < 2e-3);
    assert!(m.max_error_after_window[2] < 2e-3);
    let t = col(&out.trace, "t");
    let servo_drift = |tr: &Trace| {
        let mut worst: f64 = 0.0;
        for arm in 1..=2 {
            for j in [1, 5] {
                let q = col(tr, &format!("q{arm}_{j}"));
                for (k, v) in q.iter().enumerate() {
                    if t[k] >= 2.0 {
                        worst = worst.max((v - q[0]).abs());
                    }
                }
            }
        }
        worst
    };
    let (mut moved, mut held_tau): (f64, f64) = (0.0, 0.0);
    for arm in 1..=2 {
        let q5 = col(&out.trace, &format!("q{arm}_5"));
        moved = moved.max(q5.iter().map(|v| (v - q5[0]).abs()).fold(0.0, f64::max));
        for j in [1, 5] {
            let tau = col(&out.trace, &format!("tau{arm}_{j}"));
            held_tau = held_tau.max(tau.iter().map(|v| v.abs()).fold(0.0, f64::max));
        }
    }
    let worst = servo_drift(&out.trace);
    println!(
        "wrist-servo: joints 5 rolled up to {moved:.2e} rad; joints 1, 5 within {worst:.2e} rad of \
         their setpoints after 2 s; held command on them ≤ {held_tau:.1e} N·m"
    );
    assert!(
        moved > 4e-4,
        "the roll rate did not excite joints 5 ({moved} rad)"
    );
    assert!(
        worst < 2e-3,
        "servo joints off their setpoints by {worst} rad"
    );
    assert_eq!(held_tau, 0.0, "the law's command reaches a servo joint");
    // Without the servos the same start leaves the roll undriven.
    let (free, _) = run_from(
        p,
        Box::new(Lyapunov::new(LyapunovParams::default())),
        0.05,
        3.0,
        roll_rate,
        false,
    );
    let free_drift = servo_drift(&free.trace);
    println!("wrist-servo without servos: joints 1, 5 off by {free_drift:.2e} rad after 2 s");
    assert!(
        free_drift > 0.2,
        "the check cannot fail: {free_drift} rad without servos"
    );
}
