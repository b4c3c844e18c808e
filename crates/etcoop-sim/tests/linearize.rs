//! `etcoop_sim::linearize`: the closed chain on its minimal coordinates.
//! - the 3-D SCORBOT chain (`paper-3d-passive` under the held gravity-compensation torque at
//!   t = 0, with `paper-3d`'s effort limits) has one unstable real pole, the sway mode, at 6.08 /s (an independent model of the
//!   exported URDFs measured 6.08 /s); frictionless, at rest: the spectrum is symmetric (±λ) and
//!   `∂ξ̈/∂ξ̇ = 0`;
//! - `B = M̄⁻¹ηᵀ` of the controllers' reduced model (an independent code path);
//! - central differences agree with a second step size; the linear prediction matches
//!   `f(x₀ + δ) − f(x₀)` to second order;
//! - the linear model predicts the growth of a small perturbation of the full nonlinear plant
//!   (RK4, Baumgarte constraint, 0.6 s);
//! - the planar paper chain: 3 coordinates, structure, and bad input refused.
use etcoop_model::spatial::algorithms::arm_terms::arm_terms;
use etcoop_model::spatial::algorithms::reduced_model::{
    spatial_reduced_model, SpatialReducedData, TaskChart,
};
use etcoop_sim::integrator::Rk4;
use etcoop_sim::linearize::{linearize, Linearization, MinimalChain, DEFAULT_STEP};
use etcoop_sim::plant_kind::PlantKind;
use etcoop_sim::Simulation;
use nalgebra::{DMatrix, DVector};

/// Run the scenario to `t`; the plant, the state at `t` and the torque held after the sample at
/// `t`.
fn operating_point(name: &str, sets: &[&str], t: f64) -> (PlantKind, Vec<f64>, Vec<f64>) {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let c = etcoop_scenario::load(name, &sets).unwrap();
    let mut sim: Simulation = c.simulation().unwrap();
    sim.run_until(t);
    let y = sim.state().to_vec();
    let plant = sim.plant_side().plant().clone();
    sim.step();
    (plant, y, sim.held_torque().to_vec())
}

/// `paper-3d-passive` holding the bar: gravity compensation, and the effort limits of `paper-3d`
/// (the stall-derived ones cannot hold 5 kg).
const GRAVITY_HOLD: &[&str] = &[
    "controller.kind=\"gravity-compensation\"",
    "arms.0.effort_limits=[50.0, 50.0, 50.0, 20.0, 20.0]",
    "arms.1.effort_limits=[50.0, 50.0, 50.0, 20.0, 20.0]",
];

fn sway() -> (PlantKind, Vec<f64>, Vec<f64>, Linearization) {
    let (plant, y, tau) = operating_point("paper-3d-passive", GRAVITY_HOLD, 0.0);
    let lin = linearize(&plant, 0.0, &y, &tau, DEFAULT_STEP).unwrap();
    (plant, y, tau, lin)
}

#[test]
fn the_3d_chain_has_an_unstable_sway_pole_at_6_08() {
    let (_, _, tau, lin) = sway();
    assert_eq!(lin.coordinates, ["p_x", "p_z", "phi", "rho"]);
    assert_eq!((lin.a.shape(), lin.b.shape()), ((8, 8), (8, 10)));
    assert!(
        tau.iter().any(|v| v.abs() > 1.0),
        "a gravity torque is held"
    );
    let poles = lin.poles();
    println!("paper-3d-passive, held gravity torque, t = 0: poles {poles:?}");
    println!(
        "accuracy (h vs 2h) {:.2e}, |f(x0)| = {:.2e}",
        lin.accuracy,
        lin.xdot0.iter().fold(0.0f64, |m, v| m.max(v.abs()))
    );
    let unstable: Vec<_> = poles.iter().filter(|p| p.0 > 1e-3).collect();
    assert_eq!(unstable.len(), 1, "one unstable pole: {poles:?}");
    let (re, im) = *unstable[0];
    assert!(im.abs() < 1e-9, "the sway pole is real: {re} + {im}i");
    assert!(
        (re - 6.08).abs() < 0.03 * 6.08,
        "sway pole {re} /s, expected 6.08 /s"
    );
    // Conservative chain at rest: the spectrum is symmetric about the imaginary axis and no
    // velocity term enters the accelerations.
    for p in &poles {
        let mirror = poles
            .iter()
            .map(|q| ((q.0 + p.0).powi(2) + (q.1 - p.1).powi(2)).sqrt())
            .fold(f64::INFINITY, f64::min);
        assert!(
            mirror < 1e-4 * (1.0 + p.0.abs() + p.1.abs()),
            "no mirror of {p:?}"
        );
    }
    let damping = lin.a.view((4, 4), (4, 4)).abs().max();
    assert!(damping < 1e-6, "∂ξ̈/∂ξ̇ = {damping:e} at rest");
    assert!(lin.accuracy < 1e-6, "accuracy {:e}", lin.accuracy);
    assert!(lin.xdot0.iter().all(|v| v.abs() < 1e-6), "an equilibrium");
}

#[test]
fn b_is_the_reduced_models_inverse_inertia_times_eta_transpose() {
    let (plant, y, _, lin) = sway();
    let p = plant.spatial().unwrap();
    let sys = &p.model;
    let (q, qd, pose, nu) = p.split(&y);
    let mut ws = sys.data();
    arm_terms(sys, &mut ws, q, qd, &pose, &nu);
    let mut rd = SpatialReducedData::new(sys, TaskChart::XzPitchRoll, vec![true; 10]);
    spatial_reduced_model(sys, &ws, &mut rd, &pose, &nu).unwrap();
    let expect = rd.mbar.clone().try_inverse().unwrap() * rd.eta.transpose();
    let got = lin.b.view((4, 0), (4, 10)).into_owned();
    let err = (&got - &expect).abs().max() / expect.abs().max();
    println!("|B − M̄⁻¹ηᵀ| / |M̄⁻¹ηᵀ| = {err:.2e}");
    assert!(err < 1e-6, "relative error {err:e}");
    assert!(lin.b.view((0, 0), (4, 10)).iter().all(|v| *v == 0.0));
}

#[test]
fn the_linear_model_predicts_f_to_second_order() {
    let (plant, y, tau, lin) = sway();
    let mut chain = MinimalChain::new(&plant, &y).unwrap();
    let x0 = lin.x0.clone();
    let f0 = chain.derivative(0.0, &x0, &tau).unwrap();
    let dir = [1.0, -0.5, 0.8, 0.3, -0.2, 0.4, 0.1, -0.6];
    let du: Vec<f64> = (0..10).map(|j| 0.1 * ((j as f64) * 0.7).sin()).collect();
    let resid = |s: f64, chain: &mut MinimalChain| {
        let x: Vec<f64> = x0.iter().zip(dir).map(|(a, d)| a + s * d).collect();
        let u: Vec<f64> = tau.iter().zip(&du).map(|(a, d)| a + s * d).collect();
        let f = chain.derivative(0.0, &x, &u).unwrap();
        let dx = DVector::from_iterator(8, dir.iter().map(|d| s * d));
        let duv = DVector::from_iterator(10, du.iter().map(|d| s * d));
        let pred = &lin.a * dx + &lin.b * duv;
        (0..8)
            .map(|r| (f[r] - f0[r] - pred[r]).abs())
            .fold(0.0, f64::max)
    };
    let (r1, r2) = (resid(1e-3, &mut chain), resid(2e-3, &mut chain));
    println!(
        "second-order residuals: {r1:.3e} at 1e-3, {r2:.3e} at 2e-3 (ratio {:.2})",
        r2 / r1
    );
    assert!((r2 / r1 - 4.0).abs() < 0.5, "ratio {}", r2 / r1);
    // A second step size agrees.
    let lin2 = chain.linearize(0.0, &x0, &tau, 4.0 * DEFAULT_STEP).unwrap();
    let da = (&lin.a - &lin2.a).abs().max() / lin.a.abs().max();
    println!("|A(h) − A(4h)| / |A| = {da:.2e}");
    assert!(da < 1e-6);
}

/// The nonlinear plant from `x0 + δ` under the held torque against `exp(A t) δ`.
#[test]
fn a_small_perturbation_grows_as_the_linear_model_says() {
    let (mut plant, y, tau, lin) = sway();
    let mut chain = MinimalChain::new(&plant, &y).unwrap();
    // Along the stable–unstable plane of the sway: displace p_x by 1e-6 m.
    let mut x = lin.x0.clone();
    x[0] += 1e-6;
    let mut yy = chain.full_state(&x).unwrap();
    let mut rk = Rk4::new(plant.state_len(), 1e-3);
    let a = &lin.a;
    let horizon = 0.6;
    let mut worst: f64 = 0.0;
    let mut last = (0.0, 0.0);
    for k in 0..60 {
        let (t0, t1) = (k as f64 * 0.01, (k + 1) as f64 * 0.01);
        plant.integrate(&mut rk, t0, t1, &mut yy, &tau).unwrap();
        let xm = chain.minimal_state(&yy).unwrap();
        let dev: Vec<f64> = xm.iter().zip(&lin.x0).map(|(a, b)| a - b).collect();
        let mut d0 = DVector::zeros(8);
        d0[0] = 1e-6;
        let pred = expm(&(a * t1)) * d0;
        let err = (0..8).map(|r| (dev[r] - pred[r]).abs()).fold(0.0, f64::max);
        worst = worst.max(err / pred.abs().max());
        last = (dev[0], pred[0]);
    }
    println!(
        "p_x deviation after {horizon} s: nonlinear {:.4e} m, linear {:.4e} m (growth ×{:.1}); worst relative gap {worst:.2e}",
        last.0,
        last.1,
        last.0 / 1e-6
    );
    assert!(last.0 / 1e-6 > 5.0, "the perturbation grows");
    assert!(worst < 0.02, "relative gap {worst:e}");
}

/// `exp(M)` by scaling and squaring with a Taylor series (small, well-scaled matrices).
fn expm(m: &DMatrix<f64>) -> DMatrix<f64> {
    let n = m.nrows();
    let norm = m.abs().max() * n as f64;
    let s = if norm > 0.5 {
        (norm / 0.5).log2().ceil() as i32
    } else {
        0
    };
    let ms = m / 2f64.powi(s);
    let mut term = DMatrix::identity(n, n);
    let mut sum = DMatrix::identity(n, n);
    for k in 1..30 {
        term = &term * &ms / k as f64;
        sum += &term;
    }
    for _ in 0..s {
        sum = &sum * &sum;
    }
    sum
}

#[test]
fn the_planar_chain_has_three_coordinates() {
    let (plant, y, tau) = operating_point("paper", &[], 0.5);
    let lin = linearize(&plant, 0.5, &y, &tau, DEFAULT_STEP).unwrap();
    assert_eq!(lin.coordinates, ["p_x", "p_z", "phi"]);
    assert_eq!(lin.states[3], "p_x_dot");
    assert_eq!(lin.inputs[0], "tau1_1");
    assert_eq!(
        (lin.a.shape(), lin.b.shape(), lin.c.shape()),
        ((6, 6), (6, 6), (3, 6))
    );
    assert!(lin.accuracy < 1e-6, "accuracy {:e}", lin.accuracy);
    println!("paper at t = 0.5 s: poles {:?}", lin.poles());
    // The operating point is the simulated one.
    let (_, _, xo, xod) = plant.planar().unwrap().split(&y);
    assert_eq!(&lin.x0[..3], &xo);
    assert_eq!(&lin.x0[3..], &xod);
    // Wrong sizes are refused with the field named.
    let mut chain = MinimalChain::new(&plant, &y).unwrap();
    let e = chain
        .derivative(0.0, &[0.0; 4], &tau)
        .unwrap_err()
        .to_string();
    assert!(e.contains("state has 4 entries"), "{e}");
    let e = chain
        .derivative(0.0, &lin.x0, &[0.0; 2])
        .unwrap_err()
        .to_string();
    assert!(e.contains("torque has 2 entries"), "{e}");
    let e = chain
        .linearize(0.0, &lin.x0, &tau, f64::NAN)
        .unwrap_err()
        .to_string();
    assert!(e.contains("step"), "{e}");
}
