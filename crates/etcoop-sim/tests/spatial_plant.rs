//! The spatial plant in the loop (paper-3d system: two SCORBOT-ER VPlus arms, 5 kg bar):
//! - g = 0 coasting through `SpatialPlant` + `Rk4` (quaternion renormalised every step) conserves
//!   kinetic energy to 1e-8 relative over 5 s with the grasp residual ≤ 1e-8 m (position) and
//!   ≤ 1e-8 rad (orientation), and the quaternion stays unit;
//! - gravity compensation at the start pose holds the object still with `F_i = (0, 0, m g/2, 0)`;
//! - a passive `Simulation` run falls and swings without divergence, residual ≤ 1e-8 m, every
//!   trace value finite, determinism (byte-identical trace), and the effort limits clip τ.
use etcoop_model::spatial::presets::{paper_3d_ik_guess, paper_3d_system};
use etcoop_model::spatial::se3::Pose;
use etcoop_sim::controllers::gravity_compensation::GravityCompensation;
use etcoop_sim::controllers::passive::Passive;
use etcoop_sim::controllers::{Controller, Measurement, SpatialMeasurement};
use etcoop_sim::disturbance::Disturbance;
use etcoop_sim::integrator::Rk4;
use etcoop_sim::plant::DivergenceLimits;
use etcoop_sim::spatial_plant::{SpatialPlant, SpatialStart};
use etcoop_sim::triggers::time_triggered::TimeTriggered;
use etcoop_sim::{Blocks, RunConfig, Simulation, Status};
use nalgebra::DMatrix;

fn start() -> SpatialStart {
    SpatialStart {
        pose: Pose::from_translation([0.15, 0.0, 0.1]),
        twist: [0.0; 6],
        q_guess: paper_3d_ik_guess(),
    }
}

fn plant(gravity: f64) -> SpatialPlant {
    let mut sys = paper_3d_system();
    sys.gravity = gravity;
    SpatialPlant::new(sys, Disturbance::None, DivergenceLimits::default(), start())
}

/// A twist of the chain's 4-DOF tangent space at `y`: the (q̇, ν) null space of `[J, −Wᵀ]`.
fn admissible(p: &mut SpatialPlant, y: &[f64], coef: [f64; 4]) -> Vec<f64> {
    let nj = p.nj();
    p.evaluate(0.0, y, &vec![0.0; nj]).unwrap();
    let mut phi = DMatrix::zeros(12, nj + 6);
    for i in 0..2 {
        phi.view_mut((6 * i, 5 * i), (6, 5))
            .copy_from(&p.ws.arms[i].jac);
        for r in 0..6 {
            for c in 0..6 {
                phi[(6 * i + r, nj + c)] = -p.ws.wt[i][(r, c)];
            }
        }
    }
    let e = (phi.transpose() * &phi).symmetric_eigen();
    let mut idx: Vec<usize> = (0..nj + 6).collect();
    idx.sort_by(|a, b| e.eigenvalues[*a].partial_cmp(&e.eigenvalues[*b]).unwrap());
    let top = e.eigenvalues.max();
    let mut u = nalgebra::DVector::zeros(nj + 6);
    for (k, &i) in idx[..4].iter().enumerate() {
        assert!(e.eigenvalues[i] < 1e-13 * top, "mobility is not 4");
        u += e.eigenvectors.column(i) * coef[k];
    }
    assert!(
        e.eigenvalues[idx[4]] > 1e-6 * top,
        "mobility is more than 4"
    );
    let mut y2 = y.to_vec();
    y2[nj..2 * nj].copy_from_slice(&u.as_slice()[..nj]);
    y2[2 * nj + 7..].copy_from_slice(&u.as_slice()[nj..]);
    y2
}

#[test]
fn coasting_conserves_energy_and_constraint() {
    let mut p = plant(0.0);
    // The free chain passes near-singular arm configurations; only the dynamics matter here.
    p.limits.min_sigma = 1e-9;
    let y0 = p.initial_state().unwrap();
    let mut y = admissible(&mut p, &y0, [0.6, -0.4, 0.3, 0.8]);
    let e0 = p.kinetic_energy(&y);
    let nj = p.nj();
    let tau = vec![0.0; nj];
    let mut rk = Rk4::new(p.state_len(), 1e-3);
    let (mut worst_e, mut worst_r, mut worst_rot, mut worst_q): (f64, f64, f64, f64) =
        (0.0, 0.0, 0.0, 0.0);
    for k in 0..500 {
        let t0 = k as f64 * 0.01;
        rk.integrate(&mut p, t0, t0 + 0.01, &mut y, &tau).unwrap();
        worst_r = worst_r.max(p.constraint_residual());
        worst_rot = worst_rot.max(p.constraint_residual_rotation());
        let qn: f64 = y[2 * nj + 3..2 * nj + 7].iter().map(|v| v * v).sum::<f64>();
        worst_q = worst_q.max((qn.sqrt() - 1.0).abs());
        worst_e = worst_e.max((p.kinetic_energy(&y) - e0).abs() / e0);
    }
    println!(
        "spatial plant, g = 0, 5 s at 1 ms: |ΔE|/E0 = {worst_e:e} (E0 = {e0:.3} J), residual {worst_r:e} m, {worst_rot:e} rad, |‖quat‖ − 1| = {worst_q:e}, {} RK4 steps",
        rk.steps
    );
    assert!(worst_e < 1e-8 && worst_r < 1e-8 && worst_rot < 1e-8 && worst_q < 1e-14);
}

#[test]
fn gravity_compensation_holds_the_object_still() {
    let mut p = plant(9.8);
    let y = p.initial_state().unwrap();
    let nj = p.nj();
    let (q, qd, x, nu) = p.split(&y);
    let wrench = vec![0.0; 12];
    let m = Measurement {
        t: 0.0,
        q,
        qd,
        xo: [0.15, 0.1, 0.0],
        xod: [0.0; 3],
        wrench: &wrench,
        tau_applied: &[],
        spatial: Some(SpatialMeasurement {
            position: [x.translation.x, x.translation.y, x.translation.z],
            quaternion: p.quaternion(&y),
            twist: nu,
        }),
    };
    let mut gc = GravityCompensation::spatial(paper_3d_system());
    let mut tau = vec![0.0; nj];
    gc.update(&m, None, &mut [], 0.01, &mut tau).unwrap();
    // Unlimited efforts: the paper's 5 kg exceeds the SCORBOT's stall torque (see docs/theory.md).
    for a in &mut p.model.arms {
        for b in &mut a.bodies {
            b.effort_limit = None;
        }
    }
    let mut p = SpatialPlant::new(
        p.model.clone(),
        Disturbance::None,
        DivergenceLimits::default(),
        start(),
    );
    p.evaluate(0.0, &y, &tau).unwrap();
    let worst_acc =
        p.ws.qdd
            .iter()
            .chain(p.ws.xodd.iter())
            .fold(0.0_f64, |a, v| a.max(v.abs()));
    let half = 5.0 * 9.8 / 2.0;
    let mut worst_f: f64 = 0.0;
    for i in 0..2 {
        let want = [0.0, 0.0, half, 0.0, 0.0, 0.0];
        for c in 0..6 {
            worst_f = worst_f.max((p.ws.wrench[6 * i + c] - want[c]).abs());
        }
    }
    println!("spatial gravity compensation: max |q̈|, |ν̇| = {worst_acc:e}; max |F − (0,0,mg/2,0,0,0)| = {worst_f:e} N; τ = {tau:.3?}");
    assert!(worst_acc < 1e-8 && worst_f < 1e-8);
    // With the SCORBOT's stall-torque limits the shoulder command is clipped.
    let mut p2 = plant(9.8);
    p2.evaluate(0.0, &y, &tau).unwrap();
    assert!(p2.tau_applied()[1] < tau[1] && (p2.tau_applied()[1] - 0.106 * 127.1).abs() < 1e-12);
}

fn run_passive() -> (Simulation, Vec<u8>) {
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
    let mut sim = Simulation::new(cfg, plant(9.8), blocks).unwrap();
    sim.run();
    let mut csv = Vec::new();
    sim.trace().write_csv(&mut csv).unwrap();
    (sim, csv)
}

#[test]
fn passive_run_falls_swings_and_is_deterministic() {
    let (sim, csv) = run_passive();
    assert_eq!(sim.status(), Status::Finished, "{:?}", sim.error());
    let tr = sim.trace();
    assert_eq!(tr.nrows(), 101);
    assert!(tr.data.iter().all(|v| v.is_finite()));
    let pz = tr.column("pz").unwrap();
    let py = tr.column("py").unwrap();
    let res = tr.column("residual").unwrap();
    let zmin = pz.iter().cloned().fold(f64::INFINITY, f64::min);
    let drop = pz[0] - zmin;
    let rise = pz.last().unwrap() - zmin;
    let max_res = res.iter().cloned().fold(0.0, f64::max);
    let max_y = py.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
    let roll = tr
        .column("q1_5")
        .unwrap()
        .iter()
        .fold(0.0_f64, |a, x| a.max(x.abs()));
    let yaw = tr
        .column("q1_1")
        .unwrap()
        .iter()
        .fold(0.0_f64, |a, x| a.max(x.abs()));
    // Starting in the x–z plane the chain stays in it (p_y, yaw); the products of inertia of the
    // SCORBOT links excite only a tiny roll of the bar about its axis (the 4th DOF).
    println!("spatial passive 1 s: bar drops {drop:.3} m and rises {rise:.3} m again; |p_y| ≤ {max_y:.2e} m, |q1| ≤ {yaw:.1e}, roll |q5| ≤ {roll:.1e} rad; residual ≤ {max_res:.2e} m");
    assert!(drop > 0.1 && rise > 0.01 && max_res < 1e-8);
    for c in ["quat_w", "phi", "F1_mz", "FI2_x", "q2_5", "tau1_1"] {
        assert!(tr.col_index(c).is_some(), "missing column {c}");
    }
    let (_, csv2) = run_passive();
    assert_eq!(csv, csv2, "spatial runs are not deterministic");
}
