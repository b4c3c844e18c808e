//! Physical witnesses of the closed-chain plant:
//! gravity compensation at the paper's start pose, energy conservation without gravity,
//! a passive run that falls and swings, determinism, and divergence reporting.
//!
//! Tolerances (each test can fail):
//! - gravity compensation: |ẍ_o| ≤ 1e-9, |q̈| ≤ 1e-9, |F_i − (0, m_o g/2, 0)| ≤ 1e-9 N;
//! - energy (g = 0, no friction, τ = 0, τ_d = 0, ẋ_o(0) = (0.05, −0.03, 0.2), RK4 at 1 ms, 5 s):
//!   relative kinetic energy drift ≤ 1e-6 and grasp residual ≤ 1e-8 m at every step (measured:
//!   8.4e-11 and 1.5e-11 m);
//! - passive 1 s run of `paper-passive`: no divergence, every trace value finite, the object
//!   falls (p_z drops by more than 0.1 m) and swings (p_z rises again afterwards), residual ≤ 1e-6 m
//!   at the default 2.5 ms step and ≤ 1e-8 m at the 1 ms reference;
//! - determinism: byte-identical trace CSV for two runs (also from another thread);
//! - divergence: an absurd gravity or disturbance ends the run with `diverged`, a time and a
//!   reason, and no non-finite value in the trace.
use etcoop_scenario::load;
use etcoop_sim::controllers::Measurement;
use etcoop_sim::integrator::Rk4;
use etcoop_sim::trace::Trace;

fn sets(s: &[&str]) -> Vec<String> {
    s.iter().map(|x| x.to_string()).collect()
}

fn csv(trace: &Trace) -> Vec<u8> {
    let mut out = Vec::new();
    trace.write_csv(&mut out).unwrap();
    out
}

#[test]
fn gravity_compensation_holds_the_paper_object_still() {
    let c = load(
        "paper",
        &sets(&[
            "disturbance.kind=none",
            // The controller knows the plant exactly (the default belief does not know the payload).
            "belief={}",
            "controller={ kind = \"gravity-compensation\" }",
            "trigger={ kind = \"tt\" }",
        ]),
    )
    .unwrap();
    let mut plant = c.plant();
    let mut ctrl = c.controller();
    let y = plant.initial_state([0.15, 0.10, 0.0], [0.0; 3]).unwrap();
    let nj = plant.nj();
    let k = plant.model.n_arms();
    let wrench0 = vec![0.0; 3 * k];
    let mut tau = vec![0.0; nj];
    let mut xc = vec![0.0; ctrl.state_len()];
    ctrl.init_state(&mut xc);
    {
        let (q, qd, xo, xod) = plant.split(&y);
        let m = Measurement {
            t: 0.0,
            q,
            qd,
            xo,
            xod,
            wrench: &wrench0,
            spatial: None,
            tau_applied: &[],
        };
        ctrl.update(&m, None, &mut xc, 0.01, &mut tau).unwrap();
    }
    plant.evaluate(0.0, &y, &tau).unwrap();
    let ws = &plant.ws;
    let half_weight = plant.model.object.mass * plant.model.gravity / 2.0;
    assert!((half_weight - 24.5).abs() < 1e-12);
    println!("x_o'' = {:?}", ws.xodd);
    println!("F = {:?}", ws.wrench);
    for (i, a) in ws.xodd.iter().enumerate() {
        assert!(a.abs() <= 1e-9, "x_o''[{i}] = {a:e}");
    }
    for (i, a) in ws.qdd.iter().enumerate() {
        assert!(a.abs() <= 1e-9, "q''[{i}] = {a:e}");
    }
    for arm in 0..k {
        let f = &ws.wrench[3 * arm..3 * arm + 3];
        let want = [0.0, half_weight, 0.0];
        for c in 0..3 {
            assert!(
                (f[c] - want[c]).abs() <= 1e-9,
                "arm {}: F = {f:?}, want {want:?}",
                arm + 1
            );
        }
    }
}

#[test]
fn kinetic_energy_is_conserved_without_gravity_and_torque() {
    let c = load(
        "paper",
        &sets(&[
            "plant_step=0.001",
            "gravity=0",
            "disturbance.kind=none",
            "controller={ kind = \"none\" }",
            "trigger={ kind = \"tt\" }",
            "object.initial_velocity=[0.05, -0.03, 0.2]",
            // The free chain drifts through near-singular arm configurations after ≈ 1.4–1.7 s
            // (σ_min(J) < 1e-3, the default guard); the closed-chain solve stays well-posed there
            // because the object's inertia keeps the constraint system positive definite.
            "plant.min_sigma=1e-9",
            // Conservative chain: no joint friction.
            "arms.0.links.0.friction=0",
            "arms.0.links.1.friction=0",
            "arms.0.links.2.friction=0",
            "arms.1.links.0.friction=0",
            "arms.1.links.1.friction=0",
            "arms.1.links.2.friction=0",
            "arms.0.links.0.coulomb=0",
            "arms.0.links.1.coulomb=0",
            "arms.0.links.2.coulomb=0",
            "arms.1.links.0.coulomb=0",
            "arms.1.links.1.coulomb=0",
            "arms.1.links.2.coulomb=0",
        ]),
    )
    .unwrap();
    assert!(c.model.arms.iter().all(|a| a
        .links
        .iter()
        .all(|l| l.friction == 0.0 && l.coulomb == 0.0)));
    let mut plant = c.plant();
    let mut y = plant.initial_state(c.run.x0, c.run.v0).unwrap();
    let tau = vec![0.0; plant.nj()];
    let e0 = plant.kinetic_energy(&y);
    assert!(
        e0 > 1e-3,
        "initial kinetic energy {e0} should be clearly non-zero"
    );
    let h = 1e-3;
    let mut rk = Rk4::new(plant.state_len(), h);
    let (mut max_rel, mut max_res) = (0.0f64, 0.0f64);
    let steps = 5000;
    for s in 0..steps {
        let t = s as f64 * h;
        rk.integrate(&mut plant, t, t + h, &mut y, &tau)
            .unwrap_or_else(|e| panic!("step {s}: {e}"));
        max_res = max_res.max(plant.constraint_residual());
        let e = plant.kinetic_energy(&y);
        max_rel = max_rel.max((e - e0).abs() / e0);
    }
    let (_, _, xo, _) = plant.split(&y);
    println!(
        "energy: E0 = {e0:.6e} J, max |E - E0|/E0 = {max_rel:.3e}, max residual = {max_res:.3e} m over 5 s; x_o(5 s) = {xo:?}"
    );
    assert!(
        max_rel <= 1e-6,
        "relative kinetic energy drift {max_rel:e} > 1e-6"
    );
    assert!(
        max_res <= 1e-8,
        "constraint residual {max_res:e} m > 1e-8 m"
    );
}

#[test]
fn passive_run_falls_and_swings() {
    // The default step (2.5 ms, the step policy): residual ≤ 1e-6 m (measured 3.5e-7 m); the
    // 1 ms RK4 reference: ≤ 1e-8 m (measured 9.2e-9 m).
    for (extra, bound) in [(&[][..], 1e-6), (&["plant_step=0.001"][..], 1e-8)] {
        passive_run_falls_and_swings_at(extra, bound);
    }
}

fn passive_run_falls_and_swings_at(extra: &[&str], bound: f64) {
    let c = load("paper-passive", &sets(extra)).unwrap();
    assert_eq!(c.run.duration, 1.0);
    let (out, _) = c.run().unwrap();
    let s = &out.summary;
    assert!(!s.diverged, "diverged: {:?}", s.divergence_reason);
    assert_eq!(s.samples, 101);
    assert_eq!(out.trace.nrows(), 101);
    assert!(
        out.trace.data.iter().all(|v| v.is_finite()),
        "non-finite value in the trace"
    );
    let pz = out.trace.column("pz").unwrap();
    let (imin, zmin) =
        pz.iter().copied().enumerate().fold(
            (0, f64::INFINITY),
            |a, (i, z)| if z < a.1 { (i, z) } else { a },
        );
    println!(
        "passive: pz(0) = {:.4}, min pz = {zmin:.4} at row {imin}, pz(1 s) = {:.4}, max residual = {:.3e} m",
        pz[0],
        pz[pz.len() - 1],
        s.max_constraint_residual_m
    );
    assert!(pz[10] < pz[0], "the object must start falling");
    assert!(
        zmin < pz[0] - 0.1,
        "the object must fall by more than 0.1 m, min pz = {zmin}"
    );
    let rebound = pz[imin..].iter().copied().fold(f64::NEG_INFINITY, f64::max);
    assert!(
        rebound > zmin + 0.05,
        "the chain must swing back up after the lowest point"
    );
    assert!(
        s.max_constraint_residual_m <= bound,
        "residual {:e} > {bound:e} ({extra:?})",
        s.max_constraint_residual_m
    );
    let res = out.trace.column("residual").unwrap();
    assert!(res.iter().all(|r| *r <= bound));
    // zero torque throughout
    for n in out.trace.names.iter().filter(|n| n.starts_with("tau")) {
        assert!(
            out.trace.column(n).unwrap().iter().all(|v| *v == 0.0),
            "{n} must be zero"
        );
    }
}

#[test]
fn identical_runs_give_byte_identical_traces() {
    for (name, extra) in [("paper-passive", vec![]), ("paper", vec!["duration=1.0"])] {
        let c = load(name, &sets(&extra)).unwrap();
        let a = csv(&c.run().unwrap().0.trace);
        let b = csv(&c.run().unwrap().0.trace);
        let c2 = load(name, &sets(&extra)).unwrap();
        let t = std::thread::spawn(move || csv(&c2.run().unwrap().0.trace))
            .join()
            .unwrap();
        assert!(a.len() > 1000);
        assert!(a == b, "{name}: two runs differ");
        assert!(a == t, "{name}: a run on another thread differs");
    }
}

#[test]
fn divergence_is_reported_not_written_as_nan() {
    for (name, s) in [
        ("paper-passive", vec!["gravity=1e4"]),
        (
            "paper",
            vec!["disturbance.kind=paper", "disturbance.scale=1e6"],
        ),
    ] {
        let c = load(name, &sets(&s)).unwrap();
        let (out, _) = c.run().unwrap();
        let sum = &out.summary;
        println!(
            "{name} {s:?}: {:?} at {:?}",
            sum.divergence_reason, sum.diverged_at_s
        );
        assert!(sum.diverged, "{name} {s:?} should diverge");
        assert!(sum
            .diverged_at_s
            .is_some_and(|t| (0.0..=c.run.duration).contains(&t)));
        assert!(sum
            .divergence_reason
            .as_deref()
            .is_some_and(|r| !r.is_empty()));
        assert!(out.trace.nrows() < 1 + (c.run.duration / c.run.sample_time).round() as usize);
        assert!(
            out.trace.data.iter().all(|v| v.is_finite()),
            "{name}: non-finite value in the trace"
        );
        assert!(sum.max_constraint_residual_m.is_finite());
    }
}

/// Coulomb friction `f_c tanh(q̇/ω_c)` (plus viscous `b q̇`) in the plant, with the default
/// regularisation `ω_c` (theory §2): the passive chain of `paper-passive` (falls and swings, so
/// the joint velocities cross zero) with `b = 0.5 N·m·s/rad`, `f_c = 1 N·m` on every joint.
/// - RK4 accuracy: the 1 ms step (the plant's default) against a 0.1 ms reference over 1 s:
///   max |Δq| ≤ 1e-6 rad (measured 4.3e-9 rad; with ω_c = 0.01 rad/s it is 1.0e-5 rad and with
///   0.002 rad/s 1.8e-3 rad, which is why the default is 0.05 rad/s);
/// - energy balance (a physical invariant): `E(t) − E(0) = −∫ q̇ᵀB(q̇) dt` within 1e-8 of the
///   dissipated energy (trapezoidal quadrature at 0.1 ms; measured 6.9e-12 relative, 36.5 J);
/// - friction dissipates: at 1 s the chain keeps less than 90 % of the frictionless run's kinetic
///   energy (measured 0.0009 J vs 27.1 J: the chain is nearly held by Coulomb friction).
#[test]
fn coulomb_friction_dissipates_and_rk4_stays_accurate() {
    let fric = [
        "plant.min_sigma=1e-9",
        "arms.0.links.0.friction=0.5",
        "arms.0.links.1.friction=0.5",
        "arms.0.links.2.friction=0.5",
        "arms.1.links.0.friction=0.5",
        "arms.1.links.1.friction=0.5",
        "arms.1.links.2.friction=0.5",
        "arms.0.links.0.coulomb=1.0",
        "arms.0.links.1.coulomb=1.0",
        "arms.0.links.2.coulomb=1.0",
        "arms.1.links.0.coulomb=1.0",
        "arms.1.links.1.coulomb=1.0",
        "arms.1.links.2.coulomb=1.0",
    ];
    let run = |h: f64, with_friction: bool| {
        let c = load(
            "paper-passive",
            &sets(if with_friction { &fric } else { &fric[..1] }),
        )
        .unwrap();
        let mut plant = c.plant();
        let mut y = plant.initial_state(c.run.x0, c.run.v0).unwrap();
        let tau = vec![0.0; plant.nj()];
        let energy = |p: &mut etcoop_sim::plant::Plant, y: &[f64]| {
            let k = p.kinetic_energy(y);
            k + p.potential_energy(y)
        };
        let e0 = energy(&mut plant, &y);
        let mut rk = Rk4::new(plant.state_len(), h);
        let steps = (1.0 / h).round() as usize;
        let mut dissipated = 0.0;
        let mut p_prev = plant.friction_power(&y);
        for s in 0..steps {
            let t = s as f64 * h;
            rk.integrate(&mut plant, t, t + h, &mut y, &tau).unwrap();
            let p = plant.friction_power(&y);
            dissipated += 0.5 * h * (p + p_prev);
            p_prev = p;
        }
        let e1 = energy(&mut plant, &y);
        let kin = plant.kinetic_energy(&y);
        (y, e1 - e0, dissipated, kin)
    };
    let (y_coarse, _, _, kin_fric) = run(1e-3, true);
    let (y_fine, de, diss, _) = run(1e-4, true);
    let (_, _, _, kin_free) = run(1e-3, false);
    let nj = 6;
    let dq = (0..nj)
        .map(|j| (y_coarse[j] - y_fine[j]).abs())
        .fold(0.0, f64::max);
    let balance = (de + diss).abs() / diss;
    println!(
        "friction: max |Δq| (1 ms vs 0.1 ms) = {dq:.3e} rad; ΔE = {de:.6} J, dissipated = {diss:.6} J, \
         balance error = {balance:.3e}; kinetic energy at 1 s {kin_fric:.4} J vs {kin_free:.4} J without friction"
    );
    assert!(dq <= 1e-6, "RK4 at 1 ms differs from 0.1 ms by {dq:e} rad");
    assert!(balance <= 1e-8, "energy balance error {balance:e}");
    assert!(diss > 0.0 && kin_fric < 0.9 * kin_free);
}
