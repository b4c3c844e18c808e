//! `etcoop control`: the controller node. It runs the scenario's controller and trigger rule
//! (`etcoop_sim::simulation::ControllerSide`, the same object the in-process loop uses) on the
//! sensor frames the plant sends, and answers each: a torque frame when the trigger sends, in
//! lockstep an authenticated hold otherwise (in real time: nothing, so the torque frames on the
//! wire are exactly the trigger's transmissions). A controller failure is sent as a Fault and
//! ends the run like a divergence.
use crate::endpoint::{Endpoint, Incoming};
use crate::error::DeployError;
use crate::frame::Direction;
use crate::handshake::KeyLog;
use crate::impair::{Impairer, Impairment};
use crate::key::Key;
use crate::message::{Answer, EndStatus, Fault, Hello, Message, Mode, Sensor};
use crate::plant::RTO;
use crate::stats::Samples;
use etcoop_scenario::Compiled;
use etcoop_sim::controllers::{Measurement, Reference};
use etcoop_sim::simulation::{ControllerInput, ControllerPort, ControllerSide, Decision};
use serde_json::json;
use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, SocketAddr};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

const SLICE: Duration = Duration::from_millis(50);

/// Options of `control`.
#[derive(Clone, Debug)]
pub struct ControlOptions {
    /// The plant's address.
    pub connect: SocketAddr,
    /// Pre-shared key.
    pub key: Key,
    /// Loop mode (must match the plant's).
    pub mode: Mode,
    /// Sending-side impairment.
    pub impair: Impairment,
    /// Give up when the plant is silent this long (also: no answer to Hello).
    pub timeout: Duration,
    /// Set by Ctrl-C.
    pub stop: Arc<AtomicBool>,
    /// Diagnostics and tests only: receives this side's ephemeral handshake secrets
    /// ([`KeyLog`]). `None` in the CLI.
    pub key_log: Option<KeyLog>,
}

/// How the controller's session ended.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ControlOutcome {
    /// The plant finished the run (exit 0).
    Finished,
    /// The run diverged or this controller failed (exit 3).
    Diverged,
    /// The plant stopped the run early: interrupted, or it lost this controller (exit 4).
    PlantStopped,
    /// The plant went silent (exit 4).
    LostPeer,
    /// No plant answered the Hello within the timeout (exit 4).
    NoPlant,
    /// Ctrl-C (exit 130).
    Interrupted,
}

impl ControlOutcome {
    /// Name in the report.
    pub fn name(&self) -> &'static str {
        match self {
            ControlOutcome::Finished => "finished",
            ControlOutcome::Diverged => "diverged",
            ControlOutcome::PlantStopped => "plant-stopped",
            ControlOutcome::LostPeer => "lost-peer",
            ControlOutcome::NoPlant => "no-plant",
            ControlOutcome::Interrupted => "interrupted",
        }
    }

    /// One line for the terminal.
    pub fn describe(&self) -> &'static str {
        match self {
            ControlOutcome::Finished => "the plant finished the run",
            ControlOutcome::Diverged => "the run diverged",
            ControlOutcome::PlantStopped => "the plant stopped the run early",
            ControlOutcome::LostPeer => "lost the plant (silent for the timeout)",
            ControlOutcome::NoPlant => "no plant answered within the timeout",
            ControlOutcome::Interrupted => "interrupted",
        }
    }
}

/// A finished controller session.
#[derive(Clone, Debug)]
pub struct ControlRun {
    /// How it ended.
    pub outcome: ControlOutcome,
    /// The report sent to the plant in Bye (counters, latencies).
    pub report: serde_json::Value,
}

struct State {
    ctrl: ControllerSide,
    reference: Option<etcoop_sim::reference::Trajectory>,
    mode: Mode,
    next_k: u64,
    last_k: Option<u64>,
    cached: Option<Message>,
    faulted: bool,
    skipped: u64,
    stale: u64,
    resent: u64,
    p2c: Samples,
    compute: Samples,
}

impl State {
    /// Evaluate the controller on a sensor frame: the answer to send (None: real-time hold).
    fn evaluate(&mut self, s: &Sensor, received: Instant) -> Option<Message> {
        // Real time: samples lost on the way are skipped; the controller state then advances
        // over the whole gap.
        let dt = match self.last_k {
            Some(l) if s.k > l + 1 => s.dt * (s.k - l) as f64,
            _ => s.dt,
        };
        if let Some(l) = self.last_k {
            self.skipped += s.k - l - 1;
        }
        let reference: Option<Reference> = self.reference.as_ref().map(|r| r.eval(s.t));
        let input = ControllerInput {
            t: s.t,
            dt,
            measurement: Measurement {
                t: s.meas_t,
                q: &s.q,
                qd: &s.qd,
                xo: s.xo,
                xod: s.xod,
                wrench: &s.wrench,
                tau_applied: &s.applied,
                spatial: s.spatial,
            },
            reference: reference.as_ref(),
            applied: &s.applied,
        };
        let r = self.ctrl.evaluate(&input);
        self.last_k = Some(s.k);
        self.next_k = s.k + 1;
        let compute_ns = received.elapsed().as_nanos() as u64;
        self.compute.push(compute_ns as f64 * 1e-9);
        let signals = self.ctrl.signals();
        let msg = match r {
            Ok(Decision::Send) => {
                let (seq, tau) = self.ctrl.command();
                Some(Message::Torque(Answer {
                    k: s.k,
                    seq,
                    compute_ns,
                    signals,
                    tau: tau.to_vec(),
                }))
            }
            Ok(Decision::Hold) => (self.mode == Mode::Lockstep).then(|| {
                Message::Hold(Answer {
                    k: s.k,
                    seq: 0,
                    compute_ns,
                    signals,
                    tau: Vec::new(),
                })
            }),
            Err(error) => {
                self.faulted = true;
                Some(Message::Fault(Fault { k: s.k, error }))
            }
        };
        self.cached = msg.clone();
        msg
    }
}

/// Run the controller node for scenario `c` against the plant at `opts.connect`. `log` gets
/// one-line notes. Errors: configuration (bad socket, refused by the plant).
pub fn control(
    c: &Compiled,
    opts: &ControlOptions,
    log: &mut dyn FnMut(&str),
) -> Result<ControlRun, DeployError> {
    let dims = crate::dims(c);
    crate::check_dims(dims)?;
    let fp = crate::fingerprint(c);
    let ctrl = ControllerSide::new(
        c.controller(),
        c.trigger(),
        c.run.trigger_reference,
        dims.nj,
    );
    let hello = Message::Hello(Hello {
        fingerprint: fp,
        mode: opts.mode,
        dims,
        has_signals: ctrl.signals().is_some(),
        controller: ctrl.name(),
        trigger: ctrl.trigger_name(),
    });
    let local: SocketAddr = match opts.connect.ip() {
        IpAddr::V4(_) => (Ipv4Addr::UNSPECIFIED, 0).into(),
        IpAddr::V6(_) => (Ipv6Addr::UNSPECIFIED, 0).into(),
    };
    let impair = Impairer::new(opts.impair.clone(), c.spec.seed, crate::CONTROLLER_STREAM);
    let mut ep = Endpoint::bind(
        local,
        &opts.key.0,
        Direction::ControllerToPlant,
        dims,
        impair,
        opts.key_log.clone(),
    )?;
    let to = opts.connect;
    let mut st = State {
        ctrl,
        reference: c.run.reference.clone(),
        mode: opts.mode,
        next_k: 0,
        last_k: None,
        cached: None,
        faulted: false,
        skipped: 0,
        stale: 0,
        resent: 0,
        p2c: Samples::default(),
        compute: Samples::default(),
    };

    // The Noise handshake (init until the response), then Hello until Welcome (or Refuse).
    let give_up = Instant::now() + opts.timeout;
    let mut next = Instant::now();
    let mut helloed = false;
    loop {
        if opts.stop.load(Ordering::Relaxed) {
            return Ok(finish(&mut ep, &st, ControlOutcome::Interrupted, false));
        }
        let now = Instant::now();
        if now >= give_up {
            return Ok(finish(&mut ep, &st, ControlOutcome::NoPlant, false));
        }
        if now >= next {
            if !ep.send_init(to)? {
                ep.send(to, &hello);
            }
            next = now + RTO;
        }
        let Some(inc) = ep.poll(next.min(give_up).min(now + SLICE)) else {
            continue;
        };
        match inc.msg {
            Message::HandshakeResponse if !helloed => {
                helloed = true;
                ep.send(to, &hello);
                next = Instant::now() + RTO;
            }
            Message::Welcome { fingerprint, mode } if fingerprint == fp && mode == opts.mode => {
                ep.bind_peer(inc.header.sender, inc.header.seq);
                break;
            }
            Message::Refuse(reason) => return Err(DeployError::Refused(reason)),
            _ => ep.ignore(),
        }
    }

    // Ready until the first frame of the run; then answer sensor frames until End.
    let heartbeat = (opts.timeout / 8).min(Duration::from_millis(250));
    let mut started = false;
    let mut last_heard = Instant::now();
    let mut last_sent = Instant::now();
    ep.send(to, &Message::Ready);
    let mut next_ready = Instant::now() + RTO;
    loop {
        if opts.stop.load(Ordering::Relaxed) {
            ep.send(
                to,
                &Message::Abort("controller interrupted (Ctrl-C)".into()),
            );
            return Ok(finish(&mut ep, &st, ControlOutcome::Interrupted, true));
        }
        let now = Instant::now();
        if now.saturating_duration_since(last_heard) > opts.timeout {
            log(&format!(
                "no frame from the plant for {:.1} s: giving up",
                opts.timeout.as_secs_f64()
            ));
            return Ok(finish(&mut ep, &st, ControlOutcome::LostPeer, true));
        }
        let mut wake = now + SLICE;
        if !started {
            wake = wake.min(next_ready);
        }
        if started && opts.mode == Mode::RealTime {
            wake = wake.min(last_sent + heartbeat);
        }
        let inc = ep.poll(wake);
        let now = Instant::now();
        let Some(inc) = inc else {
            if !started && now >= next_ready {
                ep.send(to, &Message::Ready);
                next_ready = now + RTO;
                last_sent = now;
            }
            if started && opts.mode == Mode::RealTime && now >= last_sent + heartbeat {
                ep.send(to, &Message::Heartbeat);
                last_sent = now;
            }
            continue;
        };
        last_heard = last_heard.max(inc.at);
        match inc.msg {
            Message::Sensor(ref s) => {
                started = true;
                if let Some(reply) = on_sensor(&mut st, s, &inc) {
                    ep.send(to, &reply);
                    last_sent = Instant::now();
                }
            }
            Message::End { status, .. } => {
                let outcome = match status {
                    EndStatus::Finished => ControlOutcome::Finished,
                    EndStatus::Diverged => ControlOutcome::Diverged,
                    EndStatus::Interrupted | EndStatus::PeerLost => ControlOutcome::PlantStopped,
                };
                let outcome = if st.faulted {
                    ControlOutcome::Diverged
                } else {
                    outcome
                };
                return Ok(bye(&mut ep, to, &st, outcome));
            }
            _ => ep.ignore(),
        }
    }
}

fn on_sensor(st: &mut State, s: &Sensor, inc: &Incoming) -> Option<Message> {
    st.p2c.push(inc.one_way_s());
    if st.faulted {
        // The run is over for this controller: repeat the fault (lockstep retransmission).
        st.resent += 1;
        return st.cached.clone();
    }
    match st.mode {
        Mode::Lockstep => {
            if s.k == st.next_k {
                st.evaluate(s, inc.at)
            } else if st.last_k == Some(s.k) {
                // The plant did not get the answer: send it again (a fresh datagram).
                st.resent += 1;
                st.cached.clone()
            } else {
                st.stale += 1;
                None
            }
        }
        Mode::RealTime => {
            if s.k >= st.next_k {
                st.evaluate(s, inc.at)
            } else {
                st.stale += 1;
                None
            }
        }
    }
}

fn report(ep: &Endpoint, st: &State, outcome: &ControlOutcome) -> serde_json::Value {
    let c = st.ctrl.counters();
    let imp = ep.impairer();
    let cfg = imp.config();
    json!({
        "outcome": outcome.name(),
        "controller": st.ctrl.name(),
        "trigger": st.ctrl.trigger_name(),
        "evaluations": c.evaluations,
        "transmissions": c.transmissions,
        "min_inter_event_s": if c.min_inter_event.is_finite() { c.min_inter_event } else { 0.0 },
        "skipped_samples": st.skipped,
        "stale_sensor_frames": st.stale,
        "resent_answers": st.resent,
        "session_counters": ep.counters,
        "impairment": {
            "loss": cfg.loss,
            "dup": cfg.dup,
            "reorder": cfg.reorder,
            "delay_s": cfg.delay.as_secs_f64(),
            "jitter_s": cfg.jitter.as_secs_f64(),
            "hold_s": cfg.hold.as_secs_f64(),
            "counters": imp.counters,
        },
        "latency_plant_to_controller": st.p2c.summary(),
        "compute": st.compute.summary(),
    })
}

fn finish(ep: &mut Endpoint, st: &State, outcome: ControlOutcome, drain: bool) -> ControlRun {
    if drain {
        ep.drain(Duration::from_millis(200));
    }
    ControlRun {
        report: report(ep, st, &outcome),
        outcome,
    }
}

/// Send the report (Bye) until acknowledged (at most 10 tries).
fn bye(ep: &mut Endpoint, to: SocketAddr, st: &State, outcome: ControlOutcome) -> ControlRun {
    let r = report(ep, st, &outcome);
    let text = r.to_string();
    for _ in 0..10 {
        ep.send(to, &Message::Bye(text.clone()));
        let until = Instant::now() + RTO;
        let mut acked = false;
        while let Some(inc) = ep.poll(until) {
            match inc.msg {
                Message::ByeAck => {
                    acked = true;
                    break;
                }
                _ => ep.ignore(),
            }
        }
        if acked {
            break;
        }
    }
    ep.drain(Duration::from_millis(200));
    ControlRun { report: r, outcome }
}
