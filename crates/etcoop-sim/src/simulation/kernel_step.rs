//! The loop with TrueTime-class kernels ([`crate::kernels`]): the sensor, controller and
//! actuator nodes schedule the plant side, the controller side and the link.
//!
//! # The three nodes
//! - **sensor** (task 0, periodic): at its job's start the plant is sampled (q, q̇, x_o, ẋ_o,
//!   `F(t⁻)`, noise, and the held torque); at its end the sensor frame leaves, over the
//!   shared network with `sensors.link = "network"`, else over a dedicated link of constant
//!   delay `kernels.wire_delay` (TrueTime's separate sensor network; 0 by default);
//! - **controller** (task 0, event-driven by default: each fresh sensor frame releases a job;
//!   or periodic: each job takes the newest delivered frame): at its job's start the controller
//!   and the trigger evaluate on that frame (measurement, reference and `dt` at the frame's
//!   sampling time and period; `e_m` against the held torque the frame carries); at its end the
//!   torque frame leaves if the trigger fired;
//! - **actuator** (task 0, event-driven by default: each control frame releases a job; or
//!   periodic: each job takes the newest delivered frame): at its job's end the frame is
//!   applied (newest sequence number wins, stale frames are dropped).
//!
//! Other tasks on a node only load its CPU.
//!
//! # One step (`t_k` to `t_{k+1}`)
//! Events are processed in time order: the instant `t_k`, then every kernel event (a job
//! completion, a periodic release), network delivery and dedicated-link arrival in
//! `(t_k, t_{k+1})`; events at `t_{k+1}` belong to the next step. At each instant, passes
//! repeat until nothing changes; one pass: (1) network deliveries due now, in the channel's
//! order, (2) dedicated-link arrivals due now, (3) periodic releases due now, (4) each node
//! brought up to date in the order actuator, controller, sensor (completions, then the
//! scheduler's choice; zero-time jobs complete within the pass). So an actuator write and a
//! sensor read at the same instant see the write first (the sampled loop's tie rule), and a
//! chain of zero-time jobs runs within its instant. The row of `t_k` is recorded after the
//! instant `t_k`. At `t_N = T` nothing periodic is released (nothing is computed for after
//! the run); deliveries and their handlers still run.
//!
//! The plant is integrated up to an instant whenever a job touches it (sensor read, actuator
//! write) and at every row; with `kernels.plant_breaks = "every-event"` at every instant.
//! With every execution time 0 and a zero-delay dedicated sensor link, the instants and the
//! order of all actions are those of the sampled loop, so the trace is the same
//! (`tests/truetime.rs`).
use super::{ControllerInput, ControllerPort, Decision, Link, PlantSide, Route, Simulation};
use crate::config::RunConfig;
use crate::error::SimError;
use crate::kernels::schedule_log::FrameRecord;
use crate::kernels::{
    Hooks, Job, KernelConfig, Kernels, NetLink, NodeId, PlantBreaks, ScheduleLog,
};
use etcoop_net::Delivery;
use std::collections::VecDeque;

/// Frames on the dedicated sensor link the loop can hold in flight without allocating.
const WIRE_CAP: usize = 256;

/// Kernel state outside the kernels: frames in flight, job outputs, the frame log.
pub(crate) struct KernelIo {
    wire: VecDeque<(f64, u64)>,
    wire_delay: f64,
    breaks: PlantBreaks,
    /// Sequence number of the torque frame the running controller job will send.
    ctrl_out: Option<u64>,
    /// Newest control frame delivered to a periodic actuator, and the one its job applies.
    act_mailbox: Option<u64>,
    act_out: Option<u64>,
    /// A delivery due at the next step's first instant.
    stash: Option<Delivery>,
    frames: [Vec<FrameRecord>; 2],
    controller_event: bool,
    actuator_event: bool,
}

/// Kernels and their I/O state.
pub(crate) struct KernelLoop {
    pub(crate) kernels: Kernels,
    io: KernelIo,
}

impl KernelLoop {
    /// Kernels for a run of `rows` samples ending at `horizon`; the logs are sized for the
    /// default one frame per link and two intervals per task per sample.
    pub(crate) fn new(cfg: &KernelConfig, seed: u64, horizon: f64, rows: usize) -> Self {
        let mut kernels = Kernels::new(cfg, seed, horizon);
        let tasks: usize = NodeId::ALL.iter().map(|&n| cfg.node(n).tasks.len()).sum();
        kernels.log_mut().intervals.reserve(2 * tasks * rows);
        let io = KernelIo {
            wire: VecDeque::with_capacity(WIRE_CAP),
            wire_delay: cfg.wire_delay,
            breaks: cfg.breaks,
            ctrl_out: None,
            act_mailbox: None,
            act_out: None,
            stash: None,
            frames: [Vec::with_capacity(rows), Vec::with_capacity(rows)],
            controller_event: kernels.is_event_driven(NodeId::Controller),
            actuator_event: kernels.is_event_driven(NodeId::Actuator),
        };
        KernelLoop { kernels, io }
    }

    /// The schedule log with the frames of both links.
    pub(crate) fn log(&self) -> ScheduleLog {
        let mut log = self.kernels.log().clone();
        log.frames = self.io.frames.clone();
        log
    }
}

fn log_sent(frames: &mut [Vec<FrameRecord>; 2], link: NetLink, seq: u64, t: f64) {
    let f = &mut frames[link as usize];
    if seq as usize == f.len() + 1 {
        f.push(FrameRecord {
            sent: t,
            delivered: None,
        });
    }
}

fn log_delivered(frames: &mut [Vec<FrameRecord>; 2], link: NetLink, seq: u64, t: f64) {
    if let Some(r) = frames[link as usize].get_mut((seq as usize).wrapping_sub(1)) {
        r.delivered.get_or_insert(t);
    }
}

/// The jobs' actions on the plant side, the controller side and the link.
struct IoHooks<'a, C: ControllerPort> {
    plant: &'a mut PlantSide,
    ctrl: &'a mut C,
    link: &'a mut Link,
    io: &'a mut KernelIo,
    cfg: &'a RunConfig,
}

impl<C: ControllerPort> Hooks for IoHooks<'_, C> {
    fn on_start(
        &mut self,
        node: NodeId,
        task: usize,
        job: &Job,
        now: f64,
        measure: bool,
    ) -> Result<Option<f64>, SimError> {
        if task != 0 {
            return Ok(None);
        }
        match node {
            NodeId::Sensor => {
                self.plant.integrate_to(now)?;
                self.plant.prepare()?;
                self.plant.sample();
                Ok(None)
            }
            NodeId::Controller => {
                let inbox = self.link.inbox();
                let snap = if self.io.controller_event {
                    inbox.get(job.payload).unwrap_or(inbox.latest())
                } else {
                    inbox.latest()
                };
                let reference = self.cfg.reference.as_ref().map(|r| r.eval(snap.t));
                let input = ControllerInput {
                    t: snap.t,
                    dt: self.cfg.sample_time,
                    measurement: snap.measurement(snap.t),
                    reference: reference.as_ref(),
                    applied: &snap.tau,
                };
                let t0 = measure.then(std::time::Instant::now);
                let decision = self.ctrl.evaluate(&input)?;
                let cost = t0.map(|t0| t0.elapsed().as_secs_f64());
                self.io.ctrl_out = (decision == Decision::Send).then(|| self.ctrl.command().0);
                Ok(cost)
            }
            NodeId::Actuator => {
                if !self.io.actuator_event {
                    self.io.act_out = self.io.act_mailbox.take();
                }
                Ok(None)
            }
        }
    }

    fn on_complete(
        &mut self,
        node: NodeId,
        task: usize,
        job: &Job,
        now: f64,
    ) -> Result<(), SimError> {
        if task != 0 {
            return Ok(());
        }
        match node {
            NodeId::Sensor => {
                let seq = self.link.send_sensors(now, self.plant.snapshot());
                log_sent(&mut self.io.frames, NetLink::Sensor, seq, now);
                if !self.link.networked_sensors() && self.io.wire.len() < WIRE_CAP {
                    self.io.wire.push_back((now + self.io.wire_delay, seq));
                }
            }
            NodeId::Controller => {
                if let Some(seq) = self.io.ctrl_out.take() {
                    let (s, tau) = self.ctrl.command();
                    debug_assert_eq!(s, seq);
                    self.link.send_command(now, s, tau);
                    self.plant.note_sent();
                    log_sent(&mut self.io.frames, NetLink::Control, seq, now);
                }
            }
            NodeId::Actuator => {
                let seq = if self.io.actuator_event {
                    Some(job.payload)
                } else {
                    self.io.act_out.take()
                };
                if let Some(seq) = seq {
                    self.plant.integrate_to(now)?;
                    self.plant.apply(seq, self.link.payload(seq));
                }
            }
        }
        Ok(())
    }
}

impl<C: ControllerPort> Simulation<C> {
    /// A frame arrived from the network at `now`: route it to the node it is for.
    fn kernel_deliver(&mut self, d: &Delivery, now: f64) {
        let kl = self.kernels.as_mut().expect("kernel loop");
        let seq = d.frame.seq;
        match self.link.route(d) {
            Route::Sensor { fresh } => {
                log_delivered(&mut kl.io.frames, NetLink::Sensor, seq, now);
                // A job per fresh frame (older or duplicate ones are ignored on arrival).
                if kl.io.controller_event && fresh {
                    kl.kernels.release(NodeId::Controller, now, seq);
                }
            }
            Route::Command => {
                log_delivered(&mut kl.io.frames, NetLink::Control, seq, now);
                if kl.io.actuator_event {
                    kl.kernels.release(NodeId::Actuator, now, seq);
                } else {
                    kl.io.act_mailbox = Some(kl.io.act_mailbox.map_or(seq, |m| m.max(seq)));
                }
            }
        }
    }

    /// Process the instant `now` to its fixpoint (module doc); `first` is a delivery already
    /// taken from the channel for it.
    fn kernel_instant(&mut self, now: f64, first: Option<Delivery>) -> Result<(), SimError> {
        let mut pending = first;
        if self
            .kernels
            .as_ref()
            .is_some_and(|k| k.io.breaks == PlantBreaks::EveryEvent)
        {
            self.plant.integrate_to(now)?;
        }
        loop {
            let mut progressed = false;
            if let Some(d) = pending.take() {
                self.kernel_deliver(&d, now);
                progressed = true;
            }
            while let Some(d) = self.link.next_delivery(now) {
                self.kernel_deliver(&d, now);
                progressed = true;
            }
            let kl = self.kernels.as_mut().expect("kernel loop");
            while kl.io.wire.front().is_some_and(|w| w.0 <= now) {
                let (_, seq) = kl.io.wire.pop_front().expect("front");
                log_delivered(&mut kl.io.frames, NetLink::Sensor, seq, now);
                if self.link.deliver_sensors(seq) && kl.io.controller_event {
                    kl.kernels.release(NodeId::Controller, now, seq);
                }
                progressed = true;
            }
            progressed |= kl.kernels.release_periodic(now);
            let mut hooks = IoHooks {
                plant: &mut self.plant,
                ctrl: &mut self.ctrl,
                link: &mut self.link,
                io: &mut kl.io,
                cfg: &self.cfg,
            };
            for id in [NodeId::Actuator, NodeId::Controller, NodeId::Sensor] {
                progressed |= kl.kernels.dispatch(id, now, &mut hooks)?;
            }
            if !progressed {
                return Ok(());
            }
        }
    }

    /// One step with kernels (module doc); `Ok(true)` after the last instant.
    pub(super) fn kernel_step(&mut self) -> Result<bool, SimError> {
        let k = self.k;
        let t = k as f64 * self.period;
        let last = k == self.n_steps;
        // Λ̂ as the controller holds it when t_k begins (before a job at t_k updates it).
        if let Some(e) = self.ctrl.estimates() {
            self.plant.hold_estimates(e);
        }
        let stash = self.kernels.as_mut().and_then(|kl| kl.io.stash.take());
        self.kernel_instant(t, stash)?;
        self.plant.integrate_to(t)?;
        let reference = self.cfg.reference.as_ref().map(|r| r.eval(t));
        self.plant.record(reference.as_ref(), self.ctrl.signals())?;
        if last {
            self.kernels.as_mut().expect("kernel loop").kernels.close(t);
            return Ok(true);
        }
        let t1 = (k + 1) as f64 * self.period;
        loop {
            let kl = self.kernels.as_ref().expect("kernel loop");
            let wire = kl.io.wire.front().map_or(f64::INFINITY, |w| w.0);
            let next = kl.kernels.next_event().min(wire).min(t1);
            match self.link.next_delivery(next) {
                Some(d) if d.at >= t1 => {
                    self.kernels.as_mut().expect("kernel loop").io.stash = Some(d);
                    break;
                }
                Some(d) => self.kernel_instant(d.at, Some(d))?,
                None if next >= t1 => break,
                None => self.kernel_instant(next, None)?,
            }
        }
        self.plant.integrate_to(t1)?;
        self.plant.prepare()?;
        Ok(false)
    }
}
