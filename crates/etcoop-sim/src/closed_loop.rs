//! The sampled-data closed loop: one documented, fixed step sequence (style.md §4).
//!
//! Time is split by the controller's sample instants `t_k = k·dt` (k = 0 … N, `N = round(T/dt)`).
//! At each `t_k`:
//! 1. **sample sensors**: q, q̇, x_o, ẋ_o from the plant state, and the wrist wrenches `F` the
//!    plant produces at `t_k` under the torque the actuator holds (`F(t_k⁻)`);
//! 2. **update controller**: τ_cmd from the measurement, the reference `x_d(t_k)` and the
//!    controller state; the controller state advances to `t_{k+1}`;
//! 3. **transmit and latch**: the command goes to the actuator, which holds it (zero-order hold);
//! 4. **record** one trace row: the state at `t_k`, the torque applied from `t_k` on, and the wrenches
//!    `F(t_k⁺)` and internal wrenches `F_I = (I − W†W)F` under that torque;
//! 5. **integrate** the plant with RK4 (step ≤ `plant_step`) from `t_k` to `t_{k+1}`, stopping
//!    exactly at any instant where the held torque changes.
//!
//! A divergence (non-finite state, constraint blow-up, state out of bounds, singular arm) stops
//! the run: the rows recorded before it are kept, the summary says `diverged` with the time and
//! reason, and no NaN is ever written.
use crate::controllers::{Controller, Measurement, Reference};
use crate::error::SimError;
use crate::integrator::Rk4;
use crate::plant::Plant;
use crate::reference::Trajectory;
use crate::summary::Summary;
use crate::trace::Trace;
use etcoop_model::algorithms::grasp_map::internal_wrench;

/// Timing and initial conditions of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunConfig {
    /// Scenario name (for the summary).
    pub scenario: String,
    /// Duration `T`, s.
    pub duration: f64,
    /// Controller sample period `dt`, s.
    pub sample_time: f64,
    /// Maximum RK4 step, s.
    pub plant_step: f64,
    /// Initial object pose.
    pub x0: [f64; 3],
    /// Initial object twist.
    pub v0: [f64; 3],
    /// Desired object trajectory, if any.
    pub reference: Option<Trajectory>,
}

/// What a run produces.
#[derive(Clone, Debug)]
pub struct RunOutput {
    /// One row per sample.
    pub trace: Trace,
    /// Run summary (metrics added by the caller).
    pub summary: Summary,
}

/// Column names of the trace for a plant with these arm joint counts.
pub fn trace_columns(dofs: &[usize], with_reference: bool) -> Vec<String> {
    let mut c: Vec<String> = ["t", "px", "pz", "phi", "vx", "vz", "wphi"].iter().map(|s| s.to_string()).collect();
    if with_reference {
        for s in ["pxd", "pzd", "phid", "epx", "epz", "ephi"] {
            c.push(s.into());
        }
    }
    for (prefix, _) in [("q", 0), ("qd", 1), ("tau", 2)] {
        for (a, &n) in dofs.iter().enumerate() {
            for j in 0..n {
                c.push(format!("{prefix}{}_{}", a + 1, j + 1));
            }
        }
    }
    for prefix in ["F", "FI"] {
        for a in 0..dofs.len() {
            for s in ["x", "z", "m"] {
                c.push(format!("{prefix}{}_{s}", a + 1));
            }
        }
    }
    c.push("residual".into());
    c
}

/// Run the closed loop. Returns `Err` only when the run cannot start (unreachable or singular
/// initial pose); a divergence during the run is reported in the summary.
pub fn run(cfg: &RunConfig, plant: &mut Plant, ctrl: &mut dyn Controller) -> Result<RunOutput, SimError> {
    if !(cfg.sample_time > 0.0 && cfg.duration > 0.0 && cfg.plant_step > 0.0) {
        return Err(SimError::Config("duration, sample time and plant step must be positive".into()));
    }
    let mut y = plant.initial_state(cfg.x0, cfg.v0)?;
    let nj = plant.nj();
    let k_arms = plant.model.n_arms();
    let n_samples = (cfg.duration / cfg.sample_time).round() as usize;
    let dofs = plant.dofs().to_vec();
    let names = trace_columns(&dofs, cfg.reference.is_some());
    let mut trace = Trace::new(names, n_samples + 1);
    let mut rk = Rk4::new(plant.state_len(), cfg.plant_step);
    let mut xc = vec![0.0; ctrl.state_len()];
    ctrl.init_state(&mut xc);
    let mut tau_held = vec![0.0; nj];
    let mut tau_cmd = vec![0.0; nj];
    let mut f_meas = vec![0.0; 3 * k_arms];
    let mut f_int = vec![0.0; 3 * k_arms];
    let mut row = vec![0.0; trace.ncols()];
    let mut error: Option<SimError> = None;
    let mut samples = 0usize;

    for k in 0..=n_samples {
        let t = k as f64 * cfg.sample_time;
        // 1. sensors
        if let Err(e) = plant.evaluate(t, &y, &tau_held).and_then(|_| plant.check(t, &y)) {
            error = Some(e);
            break;
        }
        f_meas.copy_from_slice(&plant.ws.wrench);
        let reference: Option<Reference> = cfg.reference.as_ref().map(|r| r.eval(t));
        // 2. controller
        {
            let (q, qd, xo, xod) = plant.split(&y);
            let m = Measurement { t, q, qd, xo, xod, wrench: &f_meas };
            if let Err(e) = ctrl.update(&m, reference.as_ref(), &mut xc, cfg.sample_time, &mut tau_cmd) {
                error = Some(e);
                break;
            }
        }
        if let Some(i) = tau_cmd.iter().position(|v| !v.is_finite()) {
            error = Some(SimError::Diverged { t, reason: format!("controller output tau[{i}] is not finite") });
            break;
        }
        // 3. transmit and latch (ideal channel)
        tau_held.copy_from_slice(&tau_cmd);
        // 4. record
        if let Err(e) = plant.evaluate(t, &y, &tau_held) {
            error = Some(e);
            break;
        }
        internal_wrench(&plant.ws.wt, &plant.ws.wrench, &mut f_int);
        fill_row(&mut row, t, plant, &y, reference.as_ref(), &tau_held, &f_int);
        trace.push_row(&row);
        samples += 1;
        if k == n_samples {
            break;
        }
        // 5. integrate
        let t1 = (k + 1) as f64 * cfg.sample_time;
        if let Err(e) = rk.integrate(plant, t, t1, &mut y, &tau_held) {
            error = Some(e);
            break;
        }
    }
    let summary = Summary::new(cfg, &ctrl.name(), samples, rk.steps, rk.max_residual, error.as_ref());
    Ok(RunOutput { trace, summary })
}

fn fill_row(row: &mut [f64], t: f64, plant: &Plant, y: &[f64], r: Option<&Reference>, tau: &[f64], f_int: &[f64]) {
    let (q, qd, xo, xod) = plant.split(y);
    let mut i = 0;
    let mut put = |v: f64| {
        row[i] = v;
        i += 1;
    };
    put(t);
    xo.iter().chain(xod.iter()).for_each(|v| put(*v));
    if let Some(r) = r {
        r.x.iter().for_each(|v| put(*v));
        for c in 0..3 {
            put(r.x[c] - xo[c]);
        }
    }
    q.iter().chain(qd).chain(tau).for_each(|v| put(*v));
    plant.ws.wrench.iter().chain(f_int).for_each(|v| put(*v));
    put(plant.constraint_residual());
}
