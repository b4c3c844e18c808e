//! The plant side of the loop: the plant and its state, the RK4 integrator, the actuator latch,
//! the sensor sampling and the trace recording. It knows nothing of the controller: it is
//! handed torque frames ([`PlantSide::apply`]) and asked for sensor samples
//! ([`PlantSide::sample`]), rows ([`PlantSide::record`]) and time ([`PlantSide::integrate_to`]),
//! so a deployment can run it in its own process.
//!
//! Evaluation bookkeeping (no duplicate plant evaluation): the workspace `plant.ws` is known to
//! hold the closed-chain evaluation at `(t, y, held τ)` after an integration that ended at `t`
//! and until the actuator latches a new command; [`PlantSide::prepare`] and
//! [`PlantSide::record`] evaluate only when it does not. The skipped evaluations are exact
//! repeats (the evaluation is a pure function of `(t, y, τ)`), so outputs are unchanged.
use super::actuator::Actuator;
use super::record::Record;
use crate::config::RunConfig;
use crate::controllers::Reference;
use crate::error::SimError;
use crate::integrator::Rk4;
use crate::plant_kind::PlantKind;
use crate::sensors::{SensorSampler, SensorSnapshot};
use crate::trace::Trace;

/// Plant, integrator, actuator, sensors and trace.
pub struct PlantSide {
    plant: PlantKind,
    y: Vec<f64>,
    t: f64,
    rk: Rk4,
    actuator: Actuator,
    sampler: SensorSampler,
    trace: Trace,
    row: Vec<f64>,
    f_int: Vec<f64>,
    sent_since_row: u32,
    samples: usize,
    /// `plant.ws` holds the evaluation at `(t, y, held τ)`.
    evaluated: bool,
    /// ... and that evaluation passed the divergence checks.
    checked: bool,
    /// The held torque before the last offer (to keep the evaluation when a new command
    /// carries the same bits).
    tau_prev: Vec<f64>,
    /// The Λ̂ columns: the estimates for the next row ([`PlantSide::hold_estimates`]) and their
    /// truth (empty without truth columns); both empty for a law that does not adapt.
    est: Vec<f64>,
    est_truth: Vec<f64>,
}

/// The parameter-estimate columns of a trace (docs/outputs.md): `lambda_hat_{name}` for each
/// estimate and, when known, `lambda_true_{name}` with its constant true value.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EstimateColumns {
    /// Parameter names ([`crate::controllers::Controller::estimate_names`]).
    pub names: Vec<String>,
    /// True values, one per name (`None`: no truth columns).
    pub truth: Option<Vec<f64>>,
}

impl PlantSide {
    /// The plant at the run's initial state (`cfg.x0`, `cfg.v0`), holding zero torque, with an
    /// empty trace sized for the whole run. Fails for an unreachable or singular start.
    ///
    /// `estimates` adds the Λ̂ columns after the plant's (none when its names are empty).
    pub fn new(
        plant: impl Into<PlantKind>,
        cfg: &RunConfig,
        with_signals: bool,
        estimates: &EstimateColumns,
    ) -> Result<Self, SimError> {
        let mut plant = plant.into();
        let y = plant.initial_state(cfg)?;
        let nj = plant.nj();
        let k3 = plant.wrench_len();
        let mut names = plant.trace_columns(cfg.reference.is_some(), with_signals);
        let p = estimates.names.len();
        let truth = estimates
            .truth
            .clone()
            .filter(|t| t.len() == p)
            .unwrap_or_default();
        names.extend(estimates.names.iter().map(|n| format!("lambda_hat_{n}")));
        if !truth.is_empty() {
            names.extend(estimates.names.iter().map(|n| format!("lambda_true_{n}")));
        }
        let trace = Trace::new(names, cfg.rows());
        let row = vec![0.0; trace.ncols()];
        Ok(PlantSide {
            rk: Rk4::with_method(plant.state_len(), cfg.plant_step, cfg.integrator),
            actuator: Actuator::new(nj),
            sampler: SensorSampler::new(cfg.sensors.noise, cfg.seed, nj, k3),
            f_int: vec![0.0; k3],
            plant,
            y,
            t: 0.0,
            trace,
            row,
            sent_since_row: 0,
            samples: 0,
            evaluated: false,
            checked: false,
            tau_prev: vec![0.0; nj],
            est: vec![0.0; p],
            est_truth: truth,
        })
    }

    /// The estimates Λ̂ the next row records (copied; ignored when their length is not that
    /// of the columns). The loop calls it before the controller updates, so row k holds the
    /// Λ̂ that computed the torque of t_k.
    pub fn hold_estimates(&mut self, estimates: &[f64]) {
        if estimates.len() == self.est.len() {
            self.est.copy_from_slice(estimates);
        }
    }

    /// Make `plant.ws` hold the evaluation at `(t, y, held τ)` and check it against the
    /// divergence limits (a no-op when the last integration already did both).
    pub fn prepare(&mut self) -> Result<(), SimError> {
        if !self.evaluated {
            self.plant.evaluate(self.t, &self.y, self.actuator.tau())?;
            self.evaluated = true;
        }
        if !self.checked {
            self.plant.check(self.t, &self.y)?;
            self.checked = true;
        }
        Ok(())
    }

    /// Sample the sensors at the current time: q, q̇, x_o, ẋ_o and the wrenches `F(t⁻)` under
    /// the held torque, plus noise. Call [`PlantSide::prepare`] first.
    pub fn sample(&mut self) -> &SensorSnapshot {
        debug_assert!(self.evaluated);
        self.plant.sample(&mut self.sampler, self.t, &self.y);
        self.sampler.set_held(self.actuator.tau());
        self.sampler.snapshot()
    }

    /// The exact state now, without noise (what the controller knows of the initial state).
    /// Call [`PlantSide::prepare`] first. Allocates.
    pub fn exact_snapshot(&self) -> SensorSnapshot {
        let mut exact = SensorSampler::new(
            Default::default(),
            0,
            self.plant.nj(),
            self.plant.wrench_len(),
        );
        self.plant.sample(&mut exact, self.t, &self.y);
        exact.set_held(self.actuator.tau());
        exact.snapshot().clone()
    }

    /// The last sensor sample.
    pub fn snapshot(&self) -> &SensorSnapshot {
        self.sampler.snapshot()
    }

    /// The actuator receives torque frame `seq` with `payload` (`None` when it can no longer be
    /// recovered). Returns whether it was applied (newer than the held one).
    pub fn apply(&mut self, seq: u64, payload: Option<&[f64]>) -> bool {
        self.tau_prev.copy_from_slice(self.actuator.tau());
        let applied = self.actuator.offer(seq, payload);
        // A newer command with bitwise the same torque (a passive run's zeros) leaves the
        // evaluation at (t, y, τ) valid: it is a pure function of them.
        let same = self
            .tau_prev
            .iter()
            .zip(self.actuator.tau())
            .all(|(a, b)| a.to_bits() == b.to_bits());
        if applied && !same {
            self.evaluated = false;
            self.checked = false;
        }
        applied
    }

    /// Count one transmission for the `sent` column of the next row.
    pub fn note_sent(&mut self) {
        self.sent_since_row += 1;
    }

    /// Record one trace row at the current time: the state, the held torque (applied from now
    /// on), `F(t⁺)` and `F_I` under it, and the controller's `(V, D)` if it has them.
    pub fn record(
        &mut self,
        reference: Option<&Reference>,
        signals: Option<(f64, f64)>,
    ) -> Result<(), SimError> {
        if !self.evaluated {
            self.plant.evaluate(self.t, &self.y, self.actuator.tau())?;
            self.evaluated = true;
        }
        self.plant.internal_wrench(&mut self.f_int);
        let rec = Record {
            t: self.t,
            r: reference,
            tau: self.actuator.tau(),
            f_int: &self.f_int,
            sent: self.sent_since_row,
            held: self.actuator.seq(),
            sig: signals,
        };
        self.plant.fill_row(&mut self.row, &self.y, &rec);
        let base = self.row.len() - self.est.len() - self.est_truth.len();
        for (dst, v) in self.row[base..]
            .iter_mut()
            .zip(self.est.iter().chain(&self.est_truth))
        {
            *dst = if *v == 0.0 { 0.0 } else { *v };
        }
        // Never write a non-finite value: a row that has one ends the run (outputs.md).
        if let Some(c) = self.row.iter().position(|v| !v.is_finite()) {
            return Err(SimError::Diverged {
                t: self.t,
                reason: format!("trace column `{}` is not finite", self.trace.names[c]),
            });
        }
        self.trace.push_row(&self.row);
        self.samples += 1;
        self.sent_since_row = 0;
        Ok(())
    }

    /// Integrate the plant from the current time to `t1` under the held torque (RK4, steps of at
    /// most `plant_step`, landing exactly on `t1`). A no-op when `t1` is not later.
    pub fn integrate_to(&mut self, t1: f64) -> Result<(), SimError> {
        if t1 <= self.t {
            return Ok(());
        }
        let t0 = self.t;
        self.evaluated = false;
        self.checked = false;
        self.plant
            .integrate(&mut self.rk, t0, t1, &mut self.y, self.actuator.tau())?;
        self.t = t1;
        // `Rk4::integrate` ends with the evaluation at (t1, y, τ) and its check.
        self.evaluated = true;
        self.checked = true;
        Ok(())
    }

    /// Time of the plant state, s.
    pub fn t(&self) -> f64 {
        self.t
    }

    /// The flat plant state (planar `[q, q̇, x_o, ẋ_o]`; spatial `[q, q̇, p_o, quat_o, ν_o]`).
    pub fn state(&self) -> &[f64] {
        &self.y
    }

    /// The plant (model, workspace, limits).
    pub fn plant(&self) -> &PlantKind {
        &self.plant
    }

    /// Wrist wrenches `F` (3k planar, 6k spatial) at the current time under the held torque
    /// (valid after [`PlantSide::prepare`] or a completed step).
    pub fn wrenches(&self) -> &[f64] {
        self.plant.wrench()
    }

    /// Internal wrenches `F_I = (I − W†W) F` into `out`.
    pub fn internal_wrenches_into(&self, out: &mut [f64]) {
        self.plant.internal_wrench(out);
    }

    /// The actuator (held torque, held sequence number, counters).
    pub fn actuator(&self) -> &Actuator {
        &self.actuator
    }

    /// The trace recorded so far.
    pub fn trace(&self) -> &Trace {
        &self.trace
    }

    /// Rows recorded.
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// RK4 steps taken.
    pub fn plant_steps(&self) -> u64 {
        self.rk.steps
    }

    /// Largest grasp residual seen by the integrator, m.
    pub fn max_residual(&self) -> f64 {
        self.rk.max_residual
    }

    /// The trace, taking it out (the run is over).
    pub fn into_trace(self) -> Trace {
        self.trace
    }
}
