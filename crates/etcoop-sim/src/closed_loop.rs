//! The sampled-data closed loop: one documented, fixed step sequence (style.md §4).
//!
//! Time is split by the controller's sample instants `t_k = k·dt` (k = 0 … N, `N = round(T/dt)`).
//! At each `t_k`:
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
//!    delivered command.
//!
//! Tie rules: a delivery at exactly `t_{k+1}` is applied before the sensors sample at `t_{k+1}`;
//! several deliveries at one instant are applied in the channel's order (the newest sequence
//! number wins). With `continuous` evaluation the controller and trigger run at every plant step
//! (control period = `sample_time / round(sample_time / plant_step)`) while rows are still
//! recorded every `sample_time`.
//!
//! A divergence (non-finite state, constraint blow-up, state out of bounds, singular arm) stops
//! the run: the rows recorded before it are kept, the summary says `diverged` with the time and
//! reason, and no NaN is ever written.
use crate::controllers::{Controller, Reference};
use crate::error::SimError;
use crate::integrator::Rk4;
use crate::plant::Plant;
use crate::reference::Trajectory;
use crate::sensors::{SensorConfig, Sensors, ACTUATOR_NODE, CONTROLLER_NODE};
use crate::summary::Summary;
use crate::trace::Trace;
use crate::triggers::{TriggerContext, TriggerRule};
use etcoop_model::algorithms::grasp_map::internal_wrench;
use etcoop_net::{Channel, Delivery, Frame};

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
    /// Evaluate controller and trigger at every plant step instead of every sample.
    pub continuous: bool,
    /// What the trigger's measurement error `e_m = τ_a − τ̄` compares against.
    pub trigger_reference: TriggerReference,
    /// Sensor noise and the sensor→controller link.
    pub sensors: SensorConfig,
    /// Seed of the sensor-noise stream.
    pub seed: u64,
}

/// The `τ̄` of the event-triggering error `e_m = τ_a − τ̄`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum TriggerReference {
    /// The command the actuator applies (paper, Remark 1: τ̄_a drives the arms). The actuator
    /// reports its held command with the sensor data (the sensor→controller link is ideal), so a
    /// lost frame leaves `e_m` large and the rule fires again.
    #[default]
    Applied,
    /// The last command the controller transmitted (the controller knows nothing of losses).
    Sent,
}

/// What a run produces.
#[derive(Clone, Debug)]
pub struct RunOutput {
    /// One row per sample.
    pub trace: Trace,
    /// Run summary (metrics added by the caller).
    pub summary: Summary,
}

/// The blocks wired into one loop.
pub struct Blocks<'a> {
    /// The controller.
    pub controller: &'a mut dyn Controller,
    /// The event-triggering rule.
    pub trigger: &'a mut dyn TriggerRule,
    /// The controller→actuator channel.
    pub channel: &'a mut dyn Channel,
}

/// Bits of one control frame's payload: the torque vector as 32-bit floats plus a 32-bit
/// sequence number and a 32-bit time stamp.
pub fn payload_bits(n_joints: usize) -> u32 {
    32 * n_joints as u32 + 64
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

/// Ring of transmitted commands, indexed by sequence number: one flat buffer of `CAP × Σn`
/// values (no allocation per transmission).
struct CommandPool {
    nj: usize,
    cmds: Vec<f64>,
}

impl CommandPool {
    const CAP: usize = 1024;
    fn new(nj: usize) -> Self {
        CommandPool {
            nj,
            cmds: vec![0.0; nj * Self::CAP],
        }
    }
    fn slot(&mut self, seq: u64) -> &mut [f64] {
        let o = (seq as usize % Self::CAP) * self.nj;
        &mut self.cmds[o..o + self.nj]
    }
}

/// The actuator: holds the newest delivered command.
struct Actuator {
    tau: Vec<f64>,
    seq: Option<u64>,
    applied: u64,
    stale: u64,
}

impl Actuator {
    fn deliver(&mut self, d: &Delivery, pool: &mut CommandPool, newest_sent: u64) {
        let s = d.frame.seq;
        let newer = self.seq.is_none_or(|h| s > h);
        // A frame older than the pool's capacity can no longer be recovered: dropped as stale.
        if newer && newest_sent - s < CommandPool::CAP as u64 {
            self.tau.copy_from_slice(pool.slot(s));
            self.seq = Some(s);
            self.applied += 1;
        } else {
            self.stale += 1;
        }
    }
}

/// Column names of the trace for a plant with these arm joint counts.
pub fn trace_columns(dofs: &[usize], with_reference: bool, with_signals: bool) -> Vec<String> {
    let mut c: Vec<String> = ["t", "px", "pz", "phi", "vx", "vz", "wphi"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    if with_reference {
        for s in ["pxd", "pzd", "phid", "epx", "epz", "ephi"] {
            c.push(s.into());
        }
    }
    for prefix in ["q", "qd", "tau"] {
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
    c.push("sent".into());
    c.push("held_seq".into());
    if with_signals {
        c.push("V".into());
        c.push("D".into());
    }
    c
}

/// Run the closed loop. Returns `Err` only when the run cannot start (unreachable or singular
/// initial pose, bad configuration); a divergence during the run is reported in the summary.
pub fn run(
    cfg: &RunConfig,
    plant: &mut Plant,
    blocks: Blocks,
) -> Result<(RunOutput, CommStats), SimError> {
    if !(cfg.sample_time > 0.0 && cfg.duration > 0.0 && cfg.plant_step > 0.0) {
        return Err(SimError::Config(
            "duration, sample time and plant step must be positive".into(),
        ));
    }
    let Blocks {
        controller: ctrl,
        trigger,
        channel,
    } = blocks;
    let mut y = plant.initial_state(cfg.x0, cfg.v0)?;
    let nj = plant.nj();
    let k_arms = plant.model.n_arms();
    let (period, record_every) = if cfg.continuous {
        let r = (cfg.sample_time / cfg.plant_step).round().max(1.0) as usize;
        (cfg.sample_time / r as f64, r)
    } else {
        (cfg.sample_time, 1)
    };
    let n_samples = (cfg.duration / cfg.sample_time).round() as usize;
    let n_steps = n_samples * record_every;
    let dofs = plant.dofs().to_vec();
    let with_signals = ctrl.signals().is_some();
    let names = trace_columns(&dofs, cfg.reference.is_some(), with_signals);
    let mut trace = Trace::new(names, n_samples + 1);
    let mut rk = Rk4::new(plant.state_len(), cfg.plant_step);
    let mut xc = vec![0.0; ctrl.state_len()];
    ctrl.init_state(&mut xc);
    let mut xt = vec![0.0; trigger.state_len()];
    let mut pool = CommandPool::new(nj);
    let mut act = Actuator {
        tau: vec![0.0; nj],
        seq: None,
        applied: 0,
        stale: 0,
    };
    let mut tau_cmd = vec![0.0; nj];
    let mut tau_sent = vec![0.0; nj];
    let mut sensors = Sensors::new(cfg.sensors, cfg.seed, nj, 3 * k_arms);
    let mut f_int = vec![0.0; 3 * k_arms];
    let mut row = vec![0.0; trace.ncols()];
    let mut error: Option<SimError> = None;
    let mut samples = 0usize;
    let bits = payload_bits(nj);
    let mut comm = CommStats {
        payload_bits: bits,
        ..Default::default()
    };
    let mut seq: u64 = 0;
    let mut last_tx: Option<f64> = None;
    let mut min_iet = f64::INFINITY;
    let mut sent_since_row: u32 = 0;

    for k in 0..=n_steps {
        let t = k as f64 * period;
        // 1. sensors
        if let Err(e) = plant
            .evaluate(t, &y, &act.tau)
            .and_then(|_| plant.check(t, &y))
        {
            error = Some(e);
            break;
        }
        {
            let (q, qd, xo, xod) = plant.split(&y);
            sensors.sample(t, q, qd, xo, xod, &plant.ws.wrench);
        }
        // The last instant t = T is only recorded: nothing is sent or computed for after the run,
        // so a time-triggered run transmits N_TT = T/dt frames.
        let last = k == n_steps;
        if !last {
            sensors.transmit(channel, t);
        }
        while let Some(d) = channel.advance_until(t) {
            dispatch(&d, &mut act, &mut pool, seq, &mut sensors);
        }
        let reference: Option<Reference> = cfg.reference.as_ref().map(|r| r.eval(t));
        // 2. controller
        if !last {
            let m = sensors.measurement(t);
            if let Err(e) = ctrl.update(&m, reference.as_ref(), &mut xc, period, &mut tau_cmd) {
                error = Some(e);
                break;
            }
        }
        if !last {
            comm.evaluations += 1;
        }
        if let Some(i) = tau_cmd.iter().position(|v| !v.is_finite()) {
            error = Some(SimError::Diverged {
                t,
                reason: format!("controller output tau[{i}] is not finite"),
            });
            break;
        }
        // 3. trigger
        let reference_tau = match cfg.trigger_reference {
            TriggerReference::Applied => &act.tau,
            TriggerReference::Sent => &tau_sent,
        };
        let ctx = TriggerContext {
            t,
            dt: period,
            tau: &tau_cmd,
            tau_sent: reference_tau,
            signals: ctrl.signals(),
            first: seq == 0,
        };
        let send = match if last {
            Ok(false)
        } else {
            trigger.decide(&ctx, &mut xt)
        } {
            Ok(s) => s,
            Err(e) => {
                error = Some(e);
                break;
            }
        };
        // 4. transmit
        if send {
            trigger.on_sent(&ctx, &mut xt);
            seq += 1;
            pool.slot(seq).copy_from_slice(&tau_cmd);
            tau_sent.copy_from_slice(&tau_cmd);
            channel.send(
                t,
                Frame {
                    src: CONTROLLER_NODE,
                    dst: Some(ACTUATOR_NODE),
                    seq,
                    stamp: t,
                    payload_bits: bits,
                },
            );
            comm.transmissions += 1;
            if let Some(tl) = last_tx {
                min_iet = min_iet.min(t - tl);
            }
            last_tx = Some(t);
            sent_since_row += 1;
        }
        // 5. latch deliveries due now
        while let Some(d) = channel.advance_until(t) {
            dispatch(&d, &mut act, &mut pool, seq, &mut sensors);
        }
        // 6. record
        if k % record_every == 0 {
            if let Err(e) = plant.evaluate(t, &y, &act.tau) {
                error = Some(e);
                break;
            }
            internal_wrench(&plant.ws.wt, &plant.ws.wrench, &mut f_int);
            let sig = ctrl.signals().map(|s| (s.lyapunov, s.dissipation));
            let rec = Record {
                t,
                r: reference.as_ref(),
                tau: &act.tau,
                f_int: &f_int,
                sent: sent_since_row,
                held: act.seq,
                sig,
            };
            fill_row(&mut row, plant, &y, &rec);
            trace.push_row(&row);
            samples += 1;
            sent_since_row = 0;
        }
        if k == n_steps {
            break;
        }
        // 7. integrate, stopping at deliveries
        let t1 = (k + 1) as f64 * period;
        let mut tc = t;
        let res = loop {
            match channel.advance_until(t1) {
                Some(d) => {
                    let td = d.at.max(tc);
                    if let Err(e) = rk.integrate(plant, tc, td, &mut y, &act.tau) {
                        break Err(e);
                    }
                    tc = td;
                    dispatch(&d, &mut act, &mut pool, seq, &mut sensors);
                }
                None => break rk.integrate(plant, tc, t1, &mut y, &act.tau),
            }
        };
        if let Err(e) = res {
            error = Some(e);
            break;
        }
    }
    comm.applied = act.applied;
    comm.sensor_frames = sensors.sent;
    comm.sensor_applied = sensors.applied;
    comm.sensor_payload_bits = sensors.payload_bits();
    comm.stale = act.stale;
    comm.min_inter_event = if min_iet.is_finite() { min_iet } else { 0.0 };
    let summary = Summary::new(
        cfg,
        &ctrl.name(),
        samples,
        rk.steps,
        rk.max_residual,
        error.as_ref(),
    );
    Ok((RunOutput { trace, summary }, comm))
}

/// Route a delivery: frames for the controller node are sensor snapshots, the rest commands.
fn dispatch(
    d: &Delivery,
    act: &mut Actuator,
    pool: &mut CommandPool,
    newest_sent: u64,
    sensors: &mut Sensors,
) {
    if d.frame.dst == Some(CONTROLLER_NODE) {
        sensors.deliver(d);
    } else {
        act.deliver(d, pool, newest_sent);
    }
}

/// What goes into one trace row besides the plant state.
struct Record<'a> {
    t: f64,
    r: Option<&'a Reference>,
    tau: &'a [f64],
    f_int: &'a [f64],
    /// Transmissions since the previous row (more than 1 only with continuous evaluation).
    sent: u32,
    held: Option<u64>,
    sig: Option<(f64, f64)>,
}

fn fill_row(row: &mut [f64], plant: &Plant, y: &[f64], rec: &Record) {
    let (q, qd, xo, xod) = plant.split(y);
    let mut i = 0;
    let mut put = |v: f64| {
        // Normalise −0 so identical runs print identically whatever the sign of a zero.
        row[i] = if v == 0.0 { 0.0 } else { v };
        i += 1;
    };
    put(rec.t);
    xo.iter().chain(xod.iter()).for_each(|v| put(*v));
    if let Some(r) = rec.r {
        r.x.iter().for_each(|v| put(*v));
        for c in 0..3 {
            let e = r.x[c] - xo[c];
            put(if c == 2 {
                etcoop_model::wrap_angle(e)
            } else {
                e
            });
        }
    }
    q.iter().chain(qd).chain(rec.tau).for_each(|v| put(*v));
    plant
        .ws
        .wrench
        .iter()
        .chain(rec.f_int)
        .for_each(|v| put(*v));
    put(plant.constraint_residual());
    put(rec.sent as f64);
    put(rec.held.map(|s| s as f64).unwrap_or(0.0));
    if let Some((v, d)) = rec.sig {
        put(v);
        put(d);
    }
}
