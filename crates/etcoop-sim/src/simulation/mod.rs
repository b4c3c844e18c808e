//! The sampled-data closed loop as a steppable [`Simulation`]: one documented, fixed step
//! sequence (style.md §4).
//!
//! The loop is two sides and the channel between them:
//! - the **plant side** ([`PlantSide`]): plant, RK4 integrator, actuator latch, sensor sampling
//!   and trace recording;
//! - the **controller side** (a [`ControllerPort`]; in process: [`ControllerSide`]):
//!   controller, trigger rule and their state; given a measurement it answers "send this torque
//!   frame" or "hold";
//! - the **link** ([`Link`]): the network model and the payloads of the frames in flight.
//!
//! [`Simulation`] composes them and owns all loop state; [`Simulation::step`] advances one
//! sample, [`Simulation::run_until`] and [`Simulation::run`] repeat it, and the accessors read
//! the state between steps (q, q̇, object pose and twist, wrenches, controller and trigger
//! state, counters).
//!
//! # One step
//! Time is split by the controller's sample instants `t_k = k·dt` (k = 0 … N, `N = round(T/dt)`);
//! step `k` handles `t_k` and the interval up to `t_{k+1}`:
//! 1. **sample sensors**: q, q̇, x_o, ẋ_o from the plant state, and the wrist wrenches `F` the
//!    plant produces at `t_k` under the torque the actuator holds (`F(t_k⁻)`), plus optional
//!    noise ([`crate::sensors`]); with a networked sensor link the snapshot is sent to the
//!    controller, deliveries due at `t_k` are processed, and the controller uses the newest one;
//! 2. **update controller**: τ_cmd from the measurement, the reference `x_d(t_k)` and the
//!    controller state; the controller state advances to `t_{k+1}`;
//! 3. **evaluate the trigger**: the rule decides whether τ_cmd is transmitted (the first sample
//!    always is);
//! 4. **transmit**: a frame (sequence number, time stamp, [`payload_bits`]) is submitted to the
//!    controller→actuator channel; deliveries due at `t_k` (zero-delay channels) are applied now;
//! 5. **latch**: the actuator applies the newest delivered command and drops stale or duplicate
//!    ones (sequence number not newer than the held one), and holds it (zero-order hold);
//! 6. **record** one trace row (every recorded sample): the state at `t_k`, the torque applied
//!    from `t_k` on, the wrenches `F(t_k⁺)` and internal wrenches `F_I = (I − W†W)F` under it;
//! 7. **integrate** the plant with RK4 (step ≤ `plant_step`) from `t_k` to `t_{k+1}`, stopping
//!    exactly at every delivery instant the channel reports, where the actuator latches the
//!    delivered command; then evaluate the plant at `t_{k+1}` and check it (the evaluation
//!    step 1 of the next sample reads).
//!
//! The last instant `t_N = T` is only sampled and recorded: nothing is sent or computed for
//! after the run, so a time-triggered run transmits `N_TT = T/dt` frames. A run has `N + 1`
//! steps; after step `k < N` the state is at `t_{k+1}`.
//!
//! Tie rules: a delivery at exactly `t_{k+1}` is applied before the sensors sample at `t_{k+1}`;
//! several deliveries at one instant are applied in the channel's order (the newest sequence
//! number wins). With `continuous` evaluation the controller and trigger run at every plant step
//! (control period = `sample_time / round(sample_time / plant_step)`) while rows are still
//! recorded every `sample_time`; a step is then one control period.
//!
//! A divergence (non-finite state, constraint blow-up, state out of bounds, singular arm) stops
//! the run: the rows recorded before it are kept, the summary says `diverged` with the time and
//! reason, and no NaN is ever written.
mod actuator;
mod controller_side;
mod kernel_step;
mod link;
mod plant_side;
pub(crate) mod record;

pub use actuator::Actuator;
pub use controller_side::{
    ControllerCounters, ControllerInput, ControllerPort, ControllerSide, Decision,
};
pub use link::{payload_bits, Link, Route};
pub use plant_side::{EstimateColumns, PlantSide};
pub use record::trace_columns;

use crate::config::RunConfig;
use crate::controllers::{Controller, Reference};
use crate::error::SimError;
use crate::kernels::{Kernels, ScheduleLog};
use crate::plant_kind::PlantKind;
use crate::summary::{Communication, Summary};
use crate::trace::Trace;
use crate::triggers::TriggerRule;
use etcoop_net::{Channel, Delivery};

/// What a run produces.
#[derive(Clone, Debug)]
pub struct RunOutput {
    /// One row per sample.
    pub trace: Trace,
    /// Run summary (metrics added by the caller).
    pub summary: Summary,
    /// The kernels' schedule and the frames on the links (runs with kernels only).
    pub schedule: Option<ScheduleLog>,
}

/// The blocks wired into one loop (owned).
pub struct Blocks {
    /// The controller.
    pub controller: Box<dyn Controller>,
    /// The event-triggering rule.
    pub trigger: Box<dyn TriggerRule>,
    /// The controller→actuator channel.
    pub channel: Box<dyn Channel>,
}

/// Counters of a run's communication.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CommStats {
    /// Frames the trigger sent.
    pub transmissions: u64,
    /// Frames the actuator applied.
    pub applied: u64,
    /// Delivered frames the actuator dropped as stale or duplicate.
    pub stale: u64,
    /// Controller evaluations (samples, or plant steps with continuous evaluation).
    pub evaluations: u64,
    /// Smallest time between two transmissions, s (0 with fewer than two).
    pub min_inter_event: f64,
    /// Bits per control frame payload.
    pub payload_bits: u32,
    /// Sensor frames sent over the network (0 with an ideal sensor link).
    pub sensor_frames: u64,
    /// Sensor frames the controller used.
    pub sensor_applied: u64,
    /// Bits per sensor frame payload.
    pub sensor_payload_bits: u32,
}

/// Where a run stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// More steps to go.
    Running,
    /// All `N + 1` samples done.
    Finished,
    /// Stopped by a divergence ([`Simulation::error`] says why).
    Diverged,
}

/// The closed loop: plant side, controller side and link, and where the run stands.
pub struct Simulation<C: ControllerPort = ControllerSide> {
    cfg: RunConfig,
    plant: PlantSide,
    ctrl: C,
    link: Link,
    period: f64,
    record_every: usize,
    n_steps: usize,
    k: usize,
    status: Status,
    error: Option<SimError>,
    kernels: Option<Box<kernel_step::KernelLoop>>,
}

impl Simulation<ControllerSide> {
    /// Wire `plant` and `blocks` for the run `cfg`. Returns `Err` only when the run cannot start
    /// (bad configuration, unreachable or singular initial pose); a divergence at `t = 0` is
    /// reported by the status like any other.
    pub fn new(
        cfg: RunConfig,
        plant: impl Into<PlantKind>,
        blocks: Blocks,
    ) -> Result<Self, SimError> {
        let plant = plant.into();
        let Blocks {
            controller,
            trigger,
            channel,
        } = blocks;
        let ctrl = ControllerSide::new(controller, trigger, cfg.trigger_reference, plant.nj());
        Simulation::with_port(cfg, plant, ctrl, channel)
    }

    /// The controller side (controller and trigger state, commands).
    pub fn controller_side(&self) -> &ControllerSide {
        &self.ctrl
    }

    /// The controller state vector.
    pub fn controller_state(&self) -> &[f64] {
        self.ctrl.controller_state()
    }

    /// A named part of the controller state, e.g. `"lambda_hat"` (Λ̂); see
    /// [`crate::controllers::Controller::state_parts`].
    pub fn controller_state_part(&self, name: &str) -> Option<&[f64]> {
        self.ctrl.state_part(name)
    }

    /// The trigger rule's state vector.
    pub fn trigger_state(&self) -> &[f64] {
        self.ctrl.trigger_state()
    }
}

impl<C: ControllerPort> Simulation<C> {
    /// Wire `plant`, a controller side and `channel` for the run `cfg`.
    pub fn with_port(
        cfg: RunConfig,
        plant: impl Into<PlantKind>,
        ctrl: C,
        channel: Box<dyn Channel>,
    ) -> Result<Self, SimError> {
        if !(cfg.sample_time > 0.0 && cfg.duration > 0.0 && cfg.plant_step > 0.0) {
            return Err(SimError::Config(
                "duration, sample time and plant step must be positive".into(),
            ));
        }
        let plant: PlantKind = plant.into();
        let nj = plant.nj();
        let k3 = plant.wrench_len();
        let estimates = EstimateColumns {
            names: ctrl.estimate_names(),
            truth: ctrl.estimate_truth(&plant),
        };
        let plant = PlantSide::new(plant, &cfg, ctrl.signals().is_some(), &estimates)?;
        let link = Link::new(channel, nj, k3, cfg.sensors.link);
        let (period, record_every, n_steps) = cfg.schedule();
        let kernels = match &cfg.kernels {
            Some(_) if cfg.continuous => {
                return Err(SimError::Config(
                    "continuous evaluation has no meaning with kernels (the controller runs when its task runs)".into(),
                ))
            }
            Some(kc) => Some(Box::new(kernel_step::KernelLoop::new(
                kc,
                cfg.seed,
                n_steps as f64 * period,
                cfg.rows(),
            ))),
            None => None,
        };
        let mut sim = Simulation {
            cfg,
            plant,
            ctrl,
            link,
            period,
            record_every,
            n_steps,
            k: 0,
            status: Status::Running,
            error: None,
            kernels,
        };
        if let Err(e) = sim.plant.prepare() {
            sim.stop(e);
        }
        if sim.kernels.is_some() {
            // The controller knows the initial state before the first sensor frame arrives.
            let first = sim.plant.exact_snapshot();
            sim.link.start_sensors(&first);
        }
        Ok(sim)
    }

    fn stop(&mut self, e: SimError) {
        self.error = Some(e);
        self.status = Status::Diverged;
    }

    /// Advance one sample (one control period with continuous evaluation). A no-op once the
    /// run is over.
    pub fn step(&mut self) -> Status {
        if self.status != Status::Running {
            return self.status;
        }
        let r = if self.kernels.is_some() {
            self.kernel_step()
        } else {
            self.sampled_step()
        };
        match r {
            Ok(true) => self.status = Status::Finished,
            Ok(false) => self.k += 1,
            Err(e) => self.stop(e),
        }
        self.status
    }

    /// Step until the plant time reaches `t` (the first step boundary at or after `t`) or the
    /// run is over.
    pub fn run_until(&mut self, t: f64) -> Status {
        while self.status == Status::Running && self.plant.t() < t {
            self.step();
        }
        self.status
    }

    /// Step to the end of the run.
    pub fn run(&mut self) -> Status {
        while self.step() == Status::Running {}
        self.status
    }

    fn deliver(&mut self, d: &Delivery) {
        if self.link.route(d) == Route::Command {
            let seq = d.frame.seq;
            self.plant.apply(seq, self.link.payload(seq));
        }
    }

    /// Steps 1–7 of the module doc for `t_k`; `Ok(true)` after the last instant.
    fn sampled_step(&mut self) -> Result<bool, SimError> {
        let k = self.k;
        let t = k as f64 * self.period;
        let last = k == self.n_steps;
        // 1. sensors (the plant was evaluated and checked at t_k by `prepare`)
        let now = self.plant.sample();
        self.link.sensor_sample(t, now, !last);
        while let Some(d) = self.link.next_delivery(t) {
            self.deliver(&d);
        }
        let reference: Option<Reference> = self.cfg.reference.as_ref().map(|r| r.eval(t));
        let record = k.is_multiple_of(self.record_every);
        if record {
            // Λ̂(t_k), the estimates this sample's torque is computed with.
            if let Some(e) = self.ctrl.estimates() {
                self.plant.hold_estimates(e);
            }
        }
        // 2.–4. controller, trigger, transmit
        if !last {
            let m = self
                .link
                .measurement_source(self.plant.snapshot())
                .measurement(t);
            let input = ControllerInput {
                t,
                dt: self.period,
                measurement: m,
                reference: reference.as_ref(),
                applied: self.plant.actuator().tau(),
            };
            if self.ctrl.evaluate(&input)? == Decision::Send {
                let (seq, tau) = self.ctrl.command();
                self.link.send_command(t, seq, tau);
                self.plant.note_sent();
            }
        }
        // 5. latch deliveries due now
        while let Some(d) = self.link.next_delivery(t) {
            self.deliver(&d);
        }
        // 6. record
        if record {
            self.plant.record(reference.as_ref(), self.ctrl.signals())?;
        }
        if last {
            return Ok(true);
        }
        // 7. integrate, stopping at deliveries
        let t1 = (k + 1) as f64 * self.period;
        while let Some(d) = self.link.next_delivery(t1) {
            self.plant.integrate_to(d.at)?;
            self.deliver(&d);
        }
        self.plant.integrate_to(t1)?;
        self.plant.prepare()?;
        Ok(false)
    }

    /// Where the run stands.
    pub fn status(&self) -> Status {
        self.status
    }

    /// Why the run stopped early, if it did.
    pub fn error(&self) -> Option<&SimError> {
        self.error.as_ref()
    }

    /// The run's configuration.
    pub fn config(&self) -> &RunConfig {
        &self.cfg
    }

    /// Steps done (the next step handles `t_k` with this `k`).
    pub fn steps_done(&self) -> usize {
        self.k + usize::from(self.status == Status::Finished)
    }

    /// Steps of a complete run, `N + 1` (`N·r + 1` with continuous evaluation).
    pub fn total_steps(&self) -> usize {
        self.n_steps + 1
    }

    /// Time of the plant state, s.
    pub fn t(&self) -> f64 {
        self.plant.t()
    }

    /// The flat plant state `y = [q, q̇, x_o, ẋ_o]`.
    pub fn state(&self) -> &[f64] {
        self.plant.state()
    }

    /// Joint positions (Σn), rad.
    pub fn q(&self) -> &[f64] {
        self.plant.plant().joints(self.plant.state()).0
    }

    /// Joint velocities (Σn), rad/s.
    pub fn qd(&self) -> &[f64] {
        self.plant.plant().joints(self.plant.state()).1
    }

    /// Object pose `(p_x, p_z, φ)` (a spatial plant: its x–z-plane projection).
    pub fn object_pose(&self) -> [f64; 3] {
        self.plant.plant().planar_object_state(self.plant.state()).0
    }

    /// Object twist `(v_x, v_z, ω)` (a spatial plant: its x–z-plane projection).
    pub fn object_twist(&self) -> [f64; 3] {
        self.plant.plant().planar_object_state(self.plant.state()).1
    }

    /// The 3-D object pose of a spatial plant (`None` for a planar one).
    pub fn object_pose_3d(&self) -> Option<etcoop_model::spatial::Pose> {
        let p = self.plant.plant().spatial()?;
        Some(p.split(self.plant.state()).2)
    }

    /// The 3-D object twist `(v_o, ω_o)` of a spatial plant (`None` for a planar one).
    pub fn object_twist_3d(&self) -> Option<[f64; 6]> {
        let p = self.plant.plant().spatial()?;
        Some(p.split(self.plant.state()).3)
    }

    /// Wrist wrenches `F` (3k planar, 6k spatial) at the current time under the held torque.
    pub fn wrenches(&self) -> &[f64] {
        self.plant.wrenches()
    }

    /// Internal wrenches `F_I = (I − W†W)F` (3k) at the current time (allocates the result).
    pub fn internal_wrenches(&self) -> Vec<f64> {
        let mut out = vec![0.0; self.plant.wrenches().len()];
        self.plant.internal_wrenches_into(&mut out);
        out
    }

    /// The torque the actuator holds (Σn).
    pub fn held_torque(&self) -> &[f64] {
        self.plant.actuator().tau()
    }

    /// The plant side.
    pub fn plant_side(&self) -> &PlantSide {
        &self.plant
    }

    /// The controller port.
    pub fn port(&self) -> &C {
        &self.ctrl
    }

    /// The link (channel, sensor inbox).
    pub fn link(&self) -> &Link {
        &self.link
    }

    /// The trace recorded so far.
    pub fn trace(&self) -> &Trace {
        self.plant.trace()
    }

    /// The node kernels (runs with kernels only).
    pub fn kernels(&self) -> Option<&Kernels> {
        self.kernels.as_ref().map(|k| &k.kernels)
    }

    /// The schedule log so far: task intervals and frames on both links (runs with kernels
    /// only; copies the log).
    pub fn schedule_log(&self) -> Option<ScheduleLog> {
        self.kernels.as_ref().map(|k| k.log())
    }

    /// Communication counters so far.
    pub fn comm(&self) -> CommStats {
        let c = self.ctrl.counters();
        let act = self.plant.actuator();
        let inbox = self.link.inbox();
        CommStats {
            transmissions: c.transmissions,
            applied: act.applied,
            stale: act.stale,
            evaluations: c.evaluations,
            min_inter_event: if c.min_inter_event.is_finite() {
                c.min_inter_event
            } else {
                0.0
            },
            payload_bits: self.link.payload_bits(),
            sensor_frames: inbox.sent,
            sensor_applied: inbox.applied,
            sensor_payload_bits: self.plant.snapshot().payload_bits(),
        }
    }

    /// The summary so far: run, outcome, communication counters and channel statistics
    /// (metrics are added by the caller).
    pub fn summary(&self) -> Summary {
        let comm = self.comm();
        let mut s = Summary::new(
            &self.cfg,
            &self.ctrl.name(),
            self.plant.samples(),
            self.plant.plant_steps(),
            self.plant.max_residual(),
            self.error.as_ref(),
        );
        let stats = self.link.channel().stats();
        s.communication = Some(Communication {
            channel: self.link.channel().name().to_string(),
            trigger: self.ctrl.trigger_name(),
            transmissions: comm.transmissions,
            applied: comm.applied,
            stale: comm.stale,
            lost: stats.lost,
            evaluations: comm.evaluations,
            min_inter_event_s: comm.min_inter_event,
            payload_bits: comm.payload_bits,
            sensor_frames: comm.sensor_frames,
            sensor_applied: comm.sensor_applied,
            sensor_payload_bits: comm.sensor_payload_bits,
            extra: Default::default(),
        });
        let mut net = serde_json::to_value(stats).unwrap_or(serde_json::Value::Null);
        if let serde_json::Value::Object(o) = &mut net {
            o.insert(
                "delay".into(),
                serde_json::to_value(stats.delay_summary()).unwrap_or_default(),
            );
            o.insert(
                "utilisation".into(),
                serde_json::json!(stats.utilisation(self.cfg.duration)),
            );
        }
        s.network = Some(net);
        s.kernels = self
            .kernels
            .as_ref()
            .map(|k| k.kernels.summary(self.n_steps as f64 * self.period));
        s
    }

    /// End the run: the trace, the summary and the counters.
    pub fn finish(self) -> (RunOutput, CommStats) {
        let summary = self.summary();
        let comm = self.comm();
        (
            RunOutput {
                schedule: self.schedule_log(),
                trace: self.plant.into_trace(),
                summary,
            },
            comm,
        )
    }
}
