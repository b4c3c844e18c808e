//! The rapier engine in the loop (`PlantKind::Engine` with a `RapierSpatialPlant`,
//! docs/theory.md §12): the paper's passive 3-D chain (zero torque from rest at the start pose)
//! for 1 s through `Simulation` on rapier and on the exact spatial plant. The object pose of every trace row agrees to ≤ 1 mm, the
//! grasp residual (the model's forward kinematics at rapier's joint angles against rapier's
//! object pose) stays at the µm level, the wrench columns are rapier's and agree with the exact
//! ones, and the run is deterministic. With viscous joint friction on every joint and the paper's
//! disturbance on joints 2–4 (the same model parameters and `Disturbance` both engines read) the
//! two engines agree to ≤ 0.1 mm (measured 3.0e-5 m: the friction damps the motion), and the
//! exact run moves by more than 1 mm from the frictionless, undisturbed one (measured 0.45 m).
use etcoop_model::spatial::presets::{paper_3d_ik_guess, paper_3d_system};
use etcoop_model::spatial::se3::Pose;
use etcoop_rapier::{RapierOptions, RapierSpatialPlant};
use etcoop_sim::controllers::passive::Passive;
use etcoop_sim::controllers::Controller;
use etcoop_sim::disturbance::Disturbance;
use etcoop_sim::plant::DivergenceLimits;
use etcoop_sim::plant_kind::PlantKind;
use etcoop_sim::spatial_plant::{SpatialPlant, SpatialStart};
use etcoop_sim::triggers::time_triggered::TimeTriggered;
use etcoop_sim::{Blocks, RunConfig, Simulation, Status};

fn exact() -> SpatialPlant {
    exact_with(0.0, Disturbance::None)
}

/// The passive chain with viscous friction `b` on every joint and the disturbance `d`.
fn exact_with(b: f64, d: Disturbance) -> SpatialPlant {
    let start = SpatialStart {
        pose: Pose::from_translation([0.15, 0.0, 0.1]),
        twist: [0.0; 6],
        q_guess: paper_3d_ik_guess(),
    };
    let mut sys = paper_3d_system();
    for body in sys.arms.iter_mut().flat_map(|a| a.bodies.iter_mut()) {
        body.friction = b;
    }
    SpatialPlant::new(sys, d, DivergenceLimits::default(), start)
}

/// Largest distance between the object positions of two traces' rows.
fn max_position_difference(a: &etcoop_sim::trace::Trace, b: &etcoop_sim::trace::Trace) -> f64 {
    let mut dp: f64 = 0.0;
    for r in 0..a.nrows() {
        let d: f64 = ["px", "py", "pz"]
            .iter()
            .map(|c| (a.column(c).unwrap()[r] - b.column(c).unwrap()[r]).powi(2))
            .sum();
        dp = dp.max(d.sqrt());
    }
    dp
}

fn run(plant: PlantKind) -> (Simulation, Vec<u8>) {
    let cfg = RunConfig {
        scenario: "spatial-passive".into(),
        duration: 1.0,
        sample_time: 0.01,
        plant_step: 0.001,
        integrator: Default::default(),
        x0: [0.15, 0.1, 0.0],
        v0: [0.0; 3],
        reference: None,
        continuous: false,
        trigger_reference: Default::default(),
        sensors: Default::default(),
        seed: 1,
        kernels: None,
    };
    let blocks = Blocks {
        controller: Box::new(Passive) as Box<dyn Controller>,
        trigger: Box::new(TimeTriggered),
        channel: Box::new(etcoop_net::ideal::IdealChannel::new()),
    };
    let mut sim = Simulation::new(cfg, plant, blocks).unwrap();
    sim.run();
    let mut csv = Vec::new();
    sim.trace().write_csv(&mut csv).unwrap();
    (sim, csv)
}

#[test]
fn rapier_in_the_loop_agrees_with_the_exact_plant() {
    let (se, _) = run(exact().into());
    let rapier = RapierSpatialPlant::new(exact(), RapierOptions::default());
    let (sr, csv) = run(rapier.into());
    assert_eq!(se.status(), Status::Finished, "{:?}", se.error());
    assert_eq!(sr.status(), Status::Finished, "{:?}", sr.error());
    let (te, tr) = (se.trace(), sr.trace());
    assert_eq!(te.names, tr.names);
    assert_eq!(te.nrows(), tr.nrows());
    let col = |t: &etcoop_sim::trace::Trace, c: &str| t.column(c).unwrap();
    let mut dp: f64 = 0.0;
    for r in 0..tr.nrows() {
        let d: f64 = ["px", "py", "pz"]
            .iter()
            .map(|c| (col(tr, c)[r] - col(te, c)[r]).powi(2))
            .sum();
        dp = dp.max(d.sqrt());
    }
    let res = col(tr, "residual").iter().cloned().fold(0.0_f64, f64::max);
    // Wrenches over the first 0.1 s (rows 1..=10: after the first engine steps).
    let (mut fd, mut fm): (f64, f64) = (0.0, 0.0);
    for c in ["F1_x", "F1_z", "F2_x", "F2_z"] {
        for r in 1..=10 {
            fm = fm.max(col(te, c)[r].abs());
            fd = fd.max((col(tr, c)[r] - col(te, c)[r]).abs());
        }
    }
    let steps = sr.summary().plant_steps;
    println!(
        "rapier in the loop, 1 s: max |Δp_o| {dp:.3e} m, residual ≤ {res:.2e} m, wrenches (first 0.1 s) {:.2e} of the peak, {steps} rapier steps",
        fd / fm
    );
    assert!(dp <= 1e-3, "object position differs by {dp:.3e} m");
    assert!(res <= 1e-6, "grasp residual {res:.3e} m");
    assert!(fd / fm <= 0.02, "wrenches differ by {:.2e}", fd / fm);
    assert_eq!(steps, 1000);
    let (_, csv2) = run(RapierSpatialPlant::new(exact(), RapierOptions::default()).into());
    assert_eq!(csv, csv2, "rapier runs are not deterministic");
}

#[test]
fn rapier_with_friction_and_disturbance_agrees_with_the_exact_plant() {
    let d = Disturbance::Paper {
        scale: 1.0,
        joints: [2, 3, 4],
    };
    let (se, _) = run(exact_with(0.5, d.clone()).into());
    let rapier = RapierSpatialPlant::new(exact_with(0.5, d), RapierOptions::default());
    let (sr, _) = run(rapier.into());
    let (sf, _) = run(exact().into());
    for s in [&se, &sr, &sf] {
        assert_eq!(s.status(), Status::Finished, "{:?}", s.error());
    }
    let dp = max_position_difference(se.trace(), sr.trace());
    let moved = max_position_difference(se.trace(), sf.trace());
    println!(
        "friction b = 0.5 and the paper disturbance on joints 2-4, 1 s: rapier vs exact max |Δp_o| {dp:.3e} m; \
         exact with vs without them {moved:.3e} m"
    );
    assert!(dp <= 1e-4, "object position differs by {dp:.3e} m");
    assert!(
        moved > 1e-3,
        "friction and disturbance change the run by only {moved:.3e} m"
    );
}
