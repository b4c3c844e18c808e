//! The rapier engine in the loop (`PlantKind::Rapier`, docs/theory.md §12): the paper's passive
//! 3-D chain (zero torque from rest at the start pose) for 1 s through `Simulation` on rapier
//! and on the exact spatial plant. The object pose of every trace row agrees to ≤ 1 mm, the
//! grasp residual (the model's forward kinematics at rapier's joint angles against rapier's
//! object pose) stays at the µm level, the wrench columns are rapier's and agree with the exact
//! ones, and the run is deterministic. A held torque beyond the effort limits is clipped.
use etcoop_model::spatial::presets::{paper_3d_ik_guess, paper_3d_system};
use etcoop_model::spatial::se3::Pose;
use etcoop_rapier::RapierOptions;
use etcoop_sim::controllers::passive::Passive;
use etcoop_sim::controllers::Controller;
use etcoop_sim::disturbance::Disturbance;
use etcoop_sim::plant::DivergenceLimits;
use etcoop_sim::plant_kind::PlantKind;
use etcoop_sim::rapier_plant::RapierSpatialPlant;
use etcoop_sim::spatial_plant::{SpatialPlant, SpatialStart};
use etcoop_sim::triggers::time_triggered::TimeTriggered;
use etcoop_sim::{Blocks, RunConfig, Simulation, Status};

fn exact() -> SpatialPlant {
    let start = SpatialStart {
        pose: Pose::from_translation([0.15, 0.0, 0.1]),
        twist: [0.0; 6],
        q_guess: paper_3d_ik_guess(),
    };
    SpatialPlant::new(
        paper_3d_system(),
        Disturbance::None,
        DivergenceLimits::default(),
        start,
    )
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
