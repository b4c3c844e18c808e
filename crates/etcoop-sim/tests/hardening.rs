//! Hardening, simulator level: the plant runs through kinematic singularities (it stops
//! only where a quantity it needs is undefined), no non-finite value is ever written to a
//! trace, and an unrepresentable step count is an error, not a hang.
use etcoop_model::algorithms::{forward_kinematics::forward_kinematics, jacobian::tool_jacobian};
use etcoop_model::linalg::sigma_min;
use etcoop_scenario::load;
use etcoop_sim::integrator::Rk4;

fn sets(s: &[&str]) -> Vec<String> {
    s.iter().map(|x| x.to_string()).collect()
}

#[test]
fn passive_paper_run_completes_through_the_singular_poses() {
    let c = load("paper-passive", &sets(&["duration=6.28"])).unwrap();
    assert_eq!(
        c.limits.min_sigma, 0.0,
        "the default must not stop the plant"
    );
    let (out, _) = c.run().unwrap();
    let s = &out.summary;
    assert!(!s.diverged, "{:?}", s.divergence_reason);
    assert_eq!(s.samples, 629);
    // The default step policy's 2.5 ms: measured 3.9e-7 m (1 ms: below 1e-8 m).
    assert!(
        s.max_constraint_residual_m < 1e-6,
        "{}",
        s.max_constraint_residual_m
    );
    // It did pass (near-)singular poses: the smallest σ(J) along the trace is below the old
    // 1e-3 guard that ended this run at 1.04 s.
    let mut smallest = f64::INFINITY;
    for r in 0..out.trace.nrows() {
        for (i, a) in c.model.arms.iter().enumerate() {
            let q: Vec<f64> = (1..=3)
                .map(|j| out.trace.row(r)[out.trace.col_index(&format!("q{}_{j}", i + 1)).unwrap()])
                .collect();
            let mut d = a.data();
            forward_kinematics(a, &mut d, &q);
            tool_jacobian(a, &mut d);
            smallest = smallest.min(sigma_min(&d.jac));
        }
    }
    eprintln!("smallest sigma(J) along the passive 6.28 s run: {smallest:.3e}");
    assert!(smallest < 1e-3, "{smallest}");
    // The guard is still available on request.
    let c = load(
        "paper-passive",
        &sets(&["duration=6.28", "plant.min_sigma=1e-3"]),
    )
    .unwrap();
    let (out, _) = c.run().unwrap();
    assert!(out.summary.diverged);
    assert!(out.summary.divergence_reason.unwrap().contains("singular"));
}

/// A controller whose torque is finite but so large that the wrenches it causes are not.
struct Huge;
impl etcoop_sim::controllers::Controller for Huge {
    fn name(&self) -> String {
        "huge".into()
    }
    fn update(
        &mut self,
        _m: &etcoop_sim::controllers::Measurement,
        _r: Option<&etcoop_sim::controllers::Reference>,
        _x: &mut [f64],
        _dt: f64,
        tau: &mut [f64],
    ) -> Result<(), etcoop_sim::SimError> {
        tau.iter_mut().for_each(|t| *t = 1e308);
        Ok(())
    }
}

#[test]
fn a_non_finite_row_ends_the_run_instead_of_being_written() {
    let c = load("paper-passive", &[]).unwrap();
    let mut blocks = c.blocks();
    blocks.controller = Box::new(Huge);
    let mut sim = c.simulation_with(blocks).unwrap();
    sim.run();
    let (out, _) = sim.finish();
    assert!(out.summary.diverged);
    assert!(
        out.trace.data.iter().all(|v| v.is_finite()),
        "non-finite value in the trace"
    );
    let reason = out.summary.divergence_reason.unwrap();
    assert!(reason.contains("not finite"), "{reason}");
    // Gains at the magnitude limit diverge as a run, with a finite trace.
    for s in ["controller.c3=1e12", "object.mass=1e11"] {
        let c = load("paper", &sets(&[s])).unwrap();
        let (out, _) = c.run().unwrap();
        assert!(out.summary.diverged, "{s}");
        assert!(out.trace.data.iter().all(|v| v.is_finite()), "{s}");
    }
}

#[test]
fn an_unrepresentable_step_count_is_an_error_not_a_hang() {
    let c = load("paper-passive", &[]).unwrap();
    let mut plant = c.plant();
    let mut y = plant.initial_state(c.run.x0, c.run.v0).unwrap();
    let tau = vec![0.0; plant.nj()];
    let mut rk = Rk4::new(plant.state_len(), 1e-320);
    let e = rk
        .integrate(&mut plant, 0.0, 0.01, &mut y, &tau)
        .unwrap_err();
    assert!(e.to_string().contains("steps"), "{e}");
}
