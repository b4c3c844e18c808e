//! Joint friction and the joint disturbance on the spatial plant, set from the scenario like the
//! planar ones (`arms[i].friction`, `coulomb`, `coulomb_velocity` per joint; `[disturbance]`):
//! the paper-3d-passive chain (two SCORBOT-ER VPlus arms, 5 kg bar) under gravity, τ = 0.
//!
//! Tolerances (each test can fail):
//! - viscous friction `b = 0.5` N·m·s/rad on every joint: the mechanical energy decreases at the
//!   rate `q̇ᵀBq̇`, i.e. `E(t) − E(0) = −∫ q̇ᵀ B q̇ dt` (trapezoidal quadrature at the RK4 step,
//!   0.5 ms, 1 s) within 1e-8 of the dissipated energy (measured 1.7e-9 of 47.2 J), and the chain
//!   keeps less kinetic energy than without friction (0.05 J vs 36.5 J);
//! - Coulomb friction `f_c = 1` N·m (smoothed, `ω_c = 0.05` rad/s) on joints 1–4: the same
//!   balance at 0.1 ms within 1e-7 (measured 8.7e-9 of 24.5 J), less kinetic energy than without
//!   friction (below 90 %; measured 22.4 J vs 36.5 J), and RK4 at 1 ms within 2e-4 rad of 0.1 ms
//!   (measured 4.1e-5). Not on the wrist roll (joint 5): the smoothed law's slope at rest,
//!   `f_c/ω_c = 20` N·m·s/rad, against the small inertia about that axis (4.5e-3 kg·m² on the
//!   diagonal of M) is a mode of order 10³ 1/s, at the edge of RK4's stability at 1 ms; there a
//!   larger `coulomb_velocity` or a smaller `plant_step` is needed (measured: f_c = 1 on joint 5
//!   alone, 1 ms and 0.5 ms differ by 1.2e-2 rad after 1 s);
//! - disturbance: `paper` on joints 2, 3, 4 puts the profile on those joints and 0 on joints 1
//!   and 5, and a plant with it at τ = 0 gives the same q̈, ν̇_o and F (≤ 1e-12) as a plant
//!   without it driven by τ = −τ_d(t); a run with it moves the object away from the
//!   undisturbed run;
//! - `[belief] friction` scales the spatial joints' `b` and `f_c` in the controllers' model;
//! - bad values are errors naming the field.
use etcoop_scenario::load;
use etcoop_sim::disturbance::Disturbance;
use etcoop_sim::integrator::Rk4;
use etcoop_sim::spatial_plant::SpatialPlant;

fn sets(s: &[&str]) -> Vec<String> {
    s.iter().map(|x| x.to_string()).collect()
}

/// The spatial plant of `paper-3d-passive` with the overrides.
fn plant(extra: &[&str]) -> SpatialPlant {
    let c = load("paper-3d-passive", &sets(extra)).unwrap();
    c.plant_kind().spatial().expect("a spatial plant").clone()
}

/// One run at RK4 step `h` for `t_end` s with τ = 0: (final state, ΔE, dissipated energy,
/// final kinetic energy).
fn energy_run(extra: &[&str], h: f64, t_end: f64) -> (Vec<f64>, f64, f64, f64) {
    let mut p = plant(extra);
    let mut y = p.initial_state().unwrap();
    let tau = vec![0.0; p.nj()];
    let energy = |p: &mut SpatialPlant, y: &[f64]| {
        let k = p.kinetic_energy(y);
        k + p.potential_energy(y)
    };
    let e0 = energy(&mut p, &y);
    let mut rk = Rk4::new(p.state_len(), h);
    let steps = (t_end / h).round() as usize;
    let mut dissipated = 0.0;
    let mut p_prev = p.friction_power(&y);
    for s in 0..steps {
        let t = s as f64 * h;
        rk.integrate(&mut p, t, t + h, &mut y, &tau).unwrap();
        let w = p.friction_power(&y);
        dissipated += 0.5 * h * (w + p_prev);
        p_prev = w;
    }
    let e1 = energy(&mut p, &y);
    let kin = p.kinetic_energy(&y);
    (y, e1 - e0, dissipated, kin)
}

const VISCOUS: [&str; 2] = [
    "arms.0.friction=[0.5, 0.5, 0.5, 0.5, 0.5]",
    "arms.1.friction=[0.5, 0.5, 0.5, 0.5, 0.5]",
];
const COULOMB: [&str; 2] = [
    "arms.0.coulomb=[1.0, 1.0, 1.0, 1.0, 0.0]",
    "arms.1.coulomb=[1.0, 1.0, 1.0, 1.0, 0.0]",
];

#[test]
fn viscous_friction_dissipates_at_the_rate_qd_b_qd() {
    let p = plant(&VISCOUS);
    assert!(p
        .model
        .arms
        .iter()
        .flat_map(|a| &a.bodies)
        .all(|b| b.friction == 0.5 && b.coulomb == 0.0));
    let (_, de, diss, kin) = energy_run(&VISCOUS, 5e-4, 1.0);
    let (_, de_free, diss_free, kin_free) = energy_run(&[], 5e-4, 1.0);
    let balance = (de + diss).abs() / diss;
    println!(
        "spatial viscous friction: ΔE = {de:.6} J, dissipated {diss:.6} J, balance error {balance:.3e}; \
         kinetic energy at 1 s {kin:.4} J vs {kin_free:.4} J without friction (ΔE {de_free:.2e} J)"
    );
    assert_eq!(diss_free, 0.0);
    assert!(balance <= 1e-8, "energy balance error {balance:e}");
    assert!(diss > 0.0 && kin < kin_free);
}

#[test]
fn coulomb_friction_dissipates() {
    let (y_coarse, _, _, _) = energy_run(&COULOMB, 1e-3, 1.0);
    let (y_fine, de, diss, kin) = energy_run(&COULOMB, 1e-4, 1.0);
    let (_, _, _, kin_free) = energy_run(&[], 5e-4, 1.0);
    let nj = 10;
    let dq = (0..nj)
        .map(|j| (y_coarse[j] - y_fine[j]).abs())
        .fold(0.0, f64::max);
    let balance = (de + diss).abs() / diss;
    println!(
        "spatial Coulomb friction: max |Δq| (1 ms vs 0.1 ms) = {dq:.3e} rad; ΔE = {de:.6} J, dissipated \
         {diss:.6} J, balance error {balance:.3e}; kinetic energy at 1 s {kin:.3e} J vs {kin_free:.4} J"
    );
    assert!(balance <= 1e-7, "energy balance error {balance:e}");
    assert!(dq <= 2e-4, "RK4 at 1 ms differs from 0.1 ms by {dq:e} rad");
    assert!(diss > 0.0 && kin < 0.9 * kin_free);
}

#[test]
fn the_paper_disturbance_acts_on_the_chosen_joints() {
    let dist = r#"disturbance={kind="paper", scale=1.0, joints=[2, 3, 4]}"#;
    let mut pd = plant(&[dist]);
    assert_eq!(
        pd.disturbance,
        Disturbance::Paper {
            scale: 1.0,
            joints: [2, 3, 4]
        }
    );
    let mut p0 = plant(&[]);
    let y0 = p0.initial_state().unwrap();
    let nj = p0.nj();
    let mut worst: f64 = 0.0;
    for (k, t) in [0.0, 0.37, 1.9].into_iter().enumerate() {
        let mut y = y0.clone();
        // A state off the start (joint speeds need not be admissible for this comparison).
        for j in 0..nj {
            y[nj + j] = 0.01 * (k as f64 + 1.0) * ((j % 3) as f64 - 1.0);
        }
        pd.evaluate(t, &y, &vec![0.0; nj]).unwrap();
        let td = pd.tau_d().to_vec();
        let prof = [
            2.0 + (2.0 * t).cos(),
            t.sin() + t.cos(),
            2.0 + (2.0 * t).sin(),
        ];
        for a in 0..2 {
            assert_eq!(td[5 * a], 0.0);
            assert_eq!(td[5 * a + 4], 0.0);
            assert_eq!(&td[5 * a + 1..5 * a + 4], &prof[..]);
        }
        let minus: Vec<f64> = td.iter().map(|v| -v).collect();
        p0.evaluate(t, &y, &minus).unwrap();
        for (a, b) in [
            (&pd.ws.qdd[..], &p0.ws.qdd[..]),
            (&pd.ws.xodd[..], &p0.ws.xodd[..]),
            (&pd.ws.wrench[..], &p0.ws.wrench[..]),
        ] {
            for (u, v) in a.iter().zip(b) {
                worst = worst.max((u - v).abs());
            }
        }
    }
    println!("spatial disturbance: τ_d on joints 2–4 ≡ τ = −τ_d, max difference {worst:.2e}");
    assert!(
        worst <= 1e-12,
        "disturbed and shifted-torque plants differ by {worst:e}"
    );

    // In the loop: the disturbance moves the bar (the profile's mean 2 N·m lifts the arms).
    let run = |extra: &[&str]| {
        let c = load("paper-3d-passive", &sets(extra)).unwrap();
        let (out, _) = c.run().unwrap();
        let pz = out.trace.column("pz").unwrap().to_vec();
        (out.summary, pz)
    };
    let (s0, z0) = run(&[]);
    let (s1, z1) = run(&[dist]);
    assert!(!s0.diverged && !s1.diverged);
    let dz = z0
        .iter()
        .zip(&z1)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!("spatial disturbance in the loop: max |Δp_z| = {dz:.3e} m over 1 s");
    assert!(
        dz > 1e-3,
        "the disturbance does not move the bar ({dz:e} m)"
    );
}

#[test]
fn bad_friction_and_disturbance_values_name_the_field() {
    let err = |extra: &[&str]| {
        load("paper-3d-passive", &sets(extra))
            .unwrap_err()
            .to_string()
    };
    for (set, want) in [
        ("arms.0.friction=[0.5, 0.5]", "arms[0].friction"),
        (
            "arms.1.friction=[0.5, 0.5, -1.0, 0.5, 0.5]",
            "arms[1].friction[2]",
        ),
        ("arms.0.coulomb=[1, 1, 1, 1, 1, 1]", "arms[0].coulomb"),
        (
            "arms.0.coulomb_velocity=[0.05, 0.05, 0.0, 0.05, 0.05]",
            "arms[0].coulomb_velocity[2]",
        ),
        (
            r#"disturbance={kind="paper", joints=[2, 3, 6]}"#,
            "disturbance.joints[2]",
        ),
        (
            r#"disturbance={kind="paper", joints=[2, 2, 4]}"#,
            "disturbance.joints[1]",
        ),
    ] {
        let e = err(&[set]);
        assert!(e.contains(want), "{set}: {e}");
    }
    // The per-joint lists are spatial-arm fields; a planar arm gives friction per link.
    let e = load("paper-passive", &sets(&["arms.0.friction=[0.5, 0.5, 0.5]"]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("arms[0].friction"), "{e}");
    let e = load(
        "paper-passive",
        &sets(&[r#"disturbance={kind="paper", joints=[1, 2, 4]}"#]),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("disturbance.joints[2]"), "{e}");
}

#[test]
fn the_belief_scales_the_spatial_joints_friction() {
    let c = load(
        "paper-3d-passive",
        &sets(&[
            VISCOUS[0],
            VISCOUS[1],
            COULOMB[0],
            COULOMB[1],
            "belief.friction=0.4",
        ]),
    )
    .unwrap();
    let s = c.spatial.as_ref().unwrap();
    let belief = etcoop_scenario::spatial::belief_spatial(&s.model, &c.spec.belief, 0.0);
    let truth = s.model.arms.iter().flat_map(|a| &a.bodies);
    let believed = belief.arms.iter().flat_map(|a| &a.bodies);
    for (t, b) in truth.zip(believed) {
        assert_eq!(t.friction, 0.5);
        assert_eq!(b.friction, 0.4 * t.friction);
        assert_eq!(b.coulomb, 0.4 * t.coulomb);
        assert_eq!(b.coulomb_velocity, t.coulomb_velocity);
    }
    assert_eq!(s.model.arms[1].bodies[3].coulomb, 1.0);
}
