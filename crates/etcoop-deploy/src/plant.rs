//! `etcoop serve-plant`: the plant, its actuator and its sensors, serving one controller.
//!
//! The plant runs the scenario's own loop, `etcoop_sim::Simulation`, with a [`RemotePort`] as
//! its controller side: at every sample the port sends the measurement to the controller
//! program and returns its answer as the loop's decision. Everything else (the step sequence,
//! the actuator latch, the trace and the summary) is the loop's.
//!
//! - **Lockstep**: the port waits for the answer of the sample (a torque frame or an
//!   authenticated hold), retransmitting the sensor frame every [`RTO`] and giving up after
//!   the timeout (lost peer). The loop keeps the scenario's simulated channel, so the trace is
//!   that of `etcoop run`, byte for byte.
//! - **Real time**: the sensor frame of sample `k` leaves at wall time `start + t_k` (the port
//!   waits for it); the port then listens for the answer until `start + t_{k+1}`. A torque frame
//!   answering sample `k` that arrives in that period takes effect at its measured arrival time
//!   (the loop's channel is [`UdpChannel`], which delivers it then) and ends the wait, so the
//!   loop integrates the rest of the period at once; one arriving later is a deadline miss and
//!   is dropped. Without an answer (the trigger held) the wait lasts the whole period, and the
//!   integration follows it. The simulated network of the scenario is replaced by the real one.
use crate::endpoint::{Counters, Endpoint};
use crate::error::DeployError;
use crate::frame::{Direction, Kind};
use crate::handshake::KeyLog;
use crate::impair::{Impairer, Impairment};
use crate::key::Key;
use crate::message::{Dims, EndStatus, Hello, Message, Mode, Sensor};
use crate::stats::Samples;
use etcoop_net::{Channel, Delivery, Frame, NetStats};
use etcoop_scenario::Compiled;
use etcoop_sim::simulation::{ControllerCounters, ControllerInput, ControllerPort, Decision};
use etcoop_sim::{CommStats, RunOutput, SimError, Simulation, Status};
use serde_json::{json, Value};
use std::collections::HashMap;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// Lockstep retransmission interval of an unanswered sensor frame (and of End, Hello, Ready).
pub const RTO: Duration = Duration::from_millis(50);
/// Longest single wait, so Ctrl-C and timeouts are seen promptly.
const SLICE: Duration = Duration::from_millis(50);

/// Options of `serve-plant`.
#[derive(Clone, Debug)]
pub struct PlantOptions {
    /// Address to listen on.
    pub listen: SocketAddr,
    /// Pre-shared key.
    pub key: Key,
    /// Loop mode.
    pub mode: Mode,
    /// Sending-side impairment.
    pub impair: Impairment,
    /// A run stops when the controller is silent this long (lost peer).
    pub timeout: Duration,
    /// How long to wait for a controller to connect.
    pub wait: Duration,
    /// Put wall-clock measurements (latency, pacing) in the summary.
    pub wall_time: bool,
    /// Set by Ctrl-C.
    pub stop: Arc<AtomicBool>,
    /// Diagnostics and tests only: receives this side's ephemeral handshake secrets
    /// ([`KeyLog`]). `None` in the CLI.
    pub key_log: Option<KeyLog>,
}

/// How a started run ended.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// All samples done.
    Finished,
    /// The plant diverged or the controller failed (exit 3).
    Diverged,
    /// Ctrl-C (exit 130).
    Interrupted,
    /// The controller went silent for the timeout (exit 4).
    LostPeer,
    /// The controller stopped before the end (exit 4), with its reason.
    PeerStopped(String),
}

impl Outcome {
    /// Name in summary.json.
    pub fn name(&self) -> &'static str {
        match self {
            Outcome::Finished => "finished",
            Outcome::Diverged => "diverged",
            Outcome::Interrupted => "interrupted",
            Outcome::LostPeer => "lost-peer",
            Outcome::PeerStopped(_) => "peer-stopped",
        }
    }
}

/// A finished `serve-plant` run.
#[derive(Debug)]
pub struct PlantRun {
    /// Trace and summary (metrics, `communication.rejected*` and `deployment` filled in).
    pub output: RunOutput,
    /// The loop's counters.
    pub comm: CommStats,
    /// How it ended.
    pub outcome: Outcome,
    /// The controller address.
    pub peer: SocketAddr,
}

/// What `serve_plant` did.
#[derive(Debug)]
pub enum Served {
    /// A controller connected and a run took place.
    Ran(Box<PlantRun>),
    /// No controller connected within the wait (exit 4).
    NoController,
    /// Ctrl-C before any controller connected (exit 130, nothing written).
    Interrupted,
}

/// The plant's network state, shared by the port (inside the loop) and the server (before and
/// after it).
struct PlantNet {
    ep: Endpoint,
    peer: SocketAddr,
    mode: Mode,
    start: Instant,
    timeout: Duration,
    stop: Arc<AtomicBool>,
    outcome: Option<Outcome>,
    last_heard: Instant,
    /// Next sample index.
    k: u64,
    /// Plant time of the last accepted torque frame's arrival (f64 bits), for [`UdpChannel`].
    arrival: Arc<AtomicU64>,
    c2p: Samples,
    rtt: Samples,
    lateness: Samples,
    retransmissions: u64,
    stale_answers: u64,
    deadline_misses: u64,
    overruns: u64,
}

/// An answer to the awaited sample: the message, its arrival and its one-way latency (s).
type Got = Option<(Message, Instant, f64)>;

impl PlantNet {
    fn heard(&mut self, at: Instant) {
        if at > self.last_heard {
            self.last_heard = at;
        }
    }

    /// Listen until `until`, or until the answer (Torque, Hold or Fault) to sample `want`
    /// arrives; `resend`: the sensor frame to retransmit every [`RTO`] (lockstep). Frames of no
    /// use are counted (late torque frames as deadline misses in real time); Ctrl-C, a silent
    /// controller or its Abort set the outcome and end the wait.
    fn wait(&mut self, until: Instant, want: Option<u64>, resend: Option<&Message>) -> Got {
        let current = self.k;
        let mut next_rto = Instant::now() + RTO;
        loop {
            if self.stop.load(Ordering::Relaxed) {
                self.outcome = Some(Outcome::Interrupted);
                return None;
            }
            let now = Instant::now();
            if now.saturating_duration_since(self.last_heard) > self.timeout {
                self.outcome = Some(Outcome::LostPeer);
                return None;
            }
            if now >= until {
                return None;
            }
            let mut wake = until.min(now + SLICE);
            if resend.is_some() {
                wake = wake.min(next_rto);
            }
            let Some(inc) = self.ep.poll(wake) else {
                if let Some(m) = resend {
                    if Instant::now() >= next_rto {
                        let peer = self.peer;
                        self.ep.send(peer, m);
                        self.retransmissions += 1;
                        next_rto = Instant::now() + RTO;
                    }
                }
                continue;
            };
            self.heard(inc.at);
            let one_way = inc.one_way_s();
            let k = match &inc.msg {
                Message::Torque(a) | Message::Hold(a) => Some(a.k),
                Message::Fault(f) => Some(f.k),
                _ => None,
            };
            match (inc.msg, k) {
                (m, Some(k)) if Some(k) == want => return Some((m, inc.at, one_way)),
                (Message::Torque(_), Some(k)) if k < current && self.mode == Mode::RealTime => {
                    self.deadline_misses += 1;
                    self.ep.ignore();
                }
                (_, Some(_)) => {
                    self.stale_answers += 1;
                    self.ep.ignore();
                }
                (Message::Abort(reason), _) => {
                    self.outcome = Some(Outcome::PeerStopped(reason));
                    return None;
                }
                (Message::Heartbeat, _) => {}
                _ => self.ep.ignore(),
            }
        }
    }
}

fn lock(m: &Mutex<PlantNet>) -> MutexGuard<'_, PlantNet> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// The loop's controller side when the controller is another program: each evaluation is a
/// sensor frame out and an answer in.
pub struct RemotePort {
    net: Arc<Mutex<PlantNet>>,
    tau: Vec<f64>,
    seq: u64,
    signals: Option<(f64, f64)>,
    name: String,
    trigger: String,
    counters: ControllerCounters,
    last_tx: Option<f64>,
}

fn secs(x: f64) -> Duration {
    Duration::from_secs_f64(x.max(0.0))
}

impl ControllerPort for RemotePort {
    fn evaluate(&mut self, input: &ControllerInput) -> Result<Decision, SimError> {
        let net = self.net.clone();
        let mut n = lock(&net);
        if n.outcome.is_some() {
            return Ok(Decision::Hold);
        }
        let k = n.k;
        let realtime = n.mode == Mode::RealTime;
        let nominal = n.start + secs(input.t);
        if realtime {
            // Sample k is taken at wall time t_k (an early answer to the previous sample let
            // the loop integrate ahead); frames arriving meanwhile are handled.
            n.wait(nominal, None, None);
            if n.outcome.is_some() {
                return Ok(Decision::Hold);
            }
            let late = Instant::now().saturating_duration_since(nominal);
            n.lateness.push(late.as_secs_f64());
            if late > secs(input.dt) {
                n.overruns += 1;
            }
        }
        self.counters.evaluations += 1;
        let m = &input.measurement;
        let sensor = Message::Sensor(Sensor {
            k,
            t: input.t,
            dt: input.dt,
            meas_t: m.t,
            q: m.q.to_vec(),
            qd: m.qd.to_vec(),
            xo: m.xo,
            xod: m.xod,
            wrench: m.wrench.to_vec(),
            applied: input.applied.to_vec(),
            spatial: m.spatial,
        });
        let peer = n.peer;
        let sent_at = Instant::now();
        n.ep.send(peer, &sensor);
        // Real time: the answer must come within the period. Lockstep: it must come.
        let deadline = if realtime {
            n.start + secs(input.t + input.dt)
        } else {
            sent_at + Duration::from_secs(365 * 86400)
        };
        let resend = (!realtime).then_some(&sensor);
        let got = n.wait(deadline, Some(k), resend);
        n.k += 1;
        let Some((msg, at, one_way)) = got else {
            return Ok(Decision::Hold);
        };
        n.c2p.push(one_way);
        n.rtt
            .push(at.saturating_duration_since(sent_at).as_secs_f64());
        match msg {
            Message::Torque(a) => {
                let t_at = at.saturating_duration_since(n.start).as_secs_f64();
                let t_at = if realtime {
                    t_at.clamp(input.t, input.t + input.dt)
                } else {
                    input.t
                };
                n.arrival.store(t_at.to_bits(), Ordering::Relaxed);
                self.tau.copy_from_slice(&a.tau);
                self.seq = a.seq;
                self.signals = a.signals;
                self.counters.transmissions += 1;
                if let Some(tl) = self.last_tx {
                    self.counters.min_inter_event = self.counters.min_inter_event.min(input.t - tl);
                }
                self.last_tx = Some(input.t);
                Ok(Decision::Send)
            }
            Message::Hold(a) => {
                self.signals = a.signals;
                Ok(Decision::Hold)
            }
            Message::Fault(f) => Err(f.error),
            _ => Ok(Decision::Hold),
        }
    }

    fn command(&self) -> (u64, &[f64]) {
        (self.seq, &self.tau)
    }

    fn signals(&self) -> Option<(f64, f64)> {
        self.signals
    }

    fn name(&self) -> String {
        self.name.clone()
    }

    fn trigger_name(&self) -> String {
        self.trigger.clone()
    }

    fn counters(&self) -> ControllerCounters {
        self.counters
    }
}

/// The loop's channel in real time: a torque frame is delivered at its measured arrival (set by
/// the port just before the loop submits it); frames to the controller node (a scenario with a
/// networked sensor link) at once, since the real network carries the sensor frames.
pub struct UdpChannel {
    arrival: Arc<AtomicU64>,
    queue: Vec<Delivery>,
    stats: NetStats,
}

impl UdpChannel {
    fn new(arrival: Arc<AtomicU64>) -> Self {
        UdpChannel {
            arrival,
            queue: Vec::new(),
            stats: NetStats::default(),
        }
    }
}

impl Channel for UdpChannel {
    fn send(&mut self, t: f64, frame: Frame) {
        self.stats.frames_sent += 1;
        let at = if frame.dst == Some(etcoop_sim::sensors::CONTROLLER_NODE) {
            t
        } else {
            f64::from_bits(self.arrival.load(Ordering::Relaxed)).max(t)
        };
        let i = self.queue.partition_point(|d| d.at <= at);
        self.queue.insert(i, Delivery { at, frame });
    }

    fn advance_until(&mut self, t_limit: f64) -> Option<Delivery> {
        if self.queue.first().is_some_and(|d| d.at <= t_limit) {
            let d = self.queue.remove(0);
            self.stats.delivered += 1;
            self.stats.delays.push(d.at - d.frame.stamp);
            Some(d)
        } else {
            None
        }
    }

    fn stats(&self) -> &NetStats {
        &self.stats
    }

    fn name(&self) -> &'static str {
        "udp"
    }
}

fn check_hello(h: &Hello, fingerprint: u64, mode: Mode, dims: Dims) -> Result<(), String> {
    if h.fingerprint != fingerprint {
        return Err(format!(
            "scenario fingerprint {:016x} differs from the plant's {fingerprint:016x} (load the same scenario with the same --set overrides)",
            h.fingerprint
        ));
    }
    if h.mode != mode {
        return Err(format!(
            "the controller asks for {} mode, the plant runs {}",
            h.mode.name(),
            mode.name()
        ));
    }
    if h.dims != dims {
        return Err(format!(
            "dimensions {:?} differ from the plant's {:?}",
            h.dims, dims
        ));
    }
    Ok(())
}

/// Serve one controller for one run of scenario `c`. `on_listen` is told the bound address;
/// `log` gets one-line notes (a refused controller). Errors are configuration errors found
/// before any run started.
pub fn serve_plant(
    c: &Compiled,
    opts: &PlantOptions,
    on_listen: &mut dyn FnMut(SocketAddr),
    log: &mut dyn FnMut(&str),
) -> Result<Served, DeployError> {
    let dims = crate::dims(c);
    crate::check_dims(dims)?;
    let fp = crate::fingerprint(c);
    let mode = opts.mode;
    let impair = Impairer::new(opts.impair.clone(), c.spec.seed, crate::PLANT_STREAM);
    let mut ep = Endpoint::bind(
        opts.listen,
        &opts.key.0,
        Direction::PlantToController,
        dims,
        impair,
        opts.key_log.clone(),
    )?;
    let local = ep.local_addr().map_err(|e| DeployError::Socket {
        what: "reading the address of",
        addr: opts.listen.to_string(),
        source: e,
    })?;
    on_listen(local);

    // Handshake: the Noise init is answered by the response (the same one for every copy),
    // Hello → Welcome (or Refuse), then the controller's Ready binds the session.
    let wait_end = Instant::now() + opts.wait;
    let mut hellos: HashMap<u64, (Hello, SocketAddr)> = HashMap::new();
    let (hello, peer) = loop {
        if opts.stop.load(Ordering::Relaxed) {
            return Ok(Served::Interrupted);
        }
        let now = Instant::now();
        if now >= wait_end {
            return Ok(Served::NoController);
        }
        let Some(inc) = ep.poll(wait_end.min(now + SLICE)) else {
            continue;
        };
        match inc.msg {
            Message::HandshakeInit => ep.send_response(inc.src, inc.header.sender),
            Message::Hello(h) => match check_hello(&h, fp, mode, dims) {
                Ok(()) => {
                    ep.send_to(
                        inc.src,
                        inc.header.sender,
                        &Message::Welcome {
                            fingerprint: fp,
                            mode,
                        },
                    );
                    hellos.insert(inc.header.sender, (h, inc.src));
                }
                Err(reason) => {
                    log(&format!("refused a controller at {}: {reason}", inc.src));
                    ep.send_to(inc.src, inc.header.sender, &Message::Refuse(reason));
                }
            },
            Message::Ready => {
                if let Some((h, _)) = hellos.remove(&inc.header.sender) {
                    ep.bind_peer(inc.header.sender, inc.header.seq);
                    break (h, inc.src);
                }
                ep.ignore();
            }
            _ => ep.ignore(),
        }
    };

    let arrival = Arc::new(AtomicU64::new(0f64.to_bits()));
    let now = Instant::now();
    let net = Arc::new(Mutex::new(PlantNet {
        ep,
        peer,
        mode,
        start: now,
        timeout: opts.timeout,
        stop: opts.stop.clone(),
        outcome: None,
        last_heard: now,
        k: 0,
        arrival: arrival.clone(),
        c2p: Samples::default(),
        rtt: Samples::default(),
        lateness: Samples::default(),
        retransmissions: 0,
        stale_answers: 0,
        deadline_misses: 0,
        overruns: 0,
    }));
    let nj = dims.nj;
    let port = RemotePort {
        net: net.clone(),
        tau: vec![0.0; nj],
        seq: 0,
        signals: hello.has_signals.then_some((0.0, 0.0)),
        name: hello.controller.clone(),
        trigger: hello.trigger.clone(),
        counters: ControllerCounters {
            min_inter_event: f64::INFINITY,
            ..Default::default()
        },
        last_tx: None,
    };
    let channel: Box<dyn Channel> = match mode {
        Mode::Lockstep => c.channel(),
        Mode::RealTime => Box::new(UdpChannel::new(arrival)),
    };
    let mut sim = Simulation::with_port(c.run.clone(), c.plant_kind(), port, channel)?;
    let t0 = Instant::now();
    {
        let mut n = lock(&net);
        n.start = t0;
        n.last_heard = t0;
    }
    while sim.step() == Status::Running {
        if lock(&net).outcome.is_some() {
            break;
        }
    }
    let run_wall = t0.elapsed().as_secs_f64();
    let outcome = lock(&net).outcome.clone().unwrap_or(match sim.status() {
        Status::Diverged => Outcome::Diverged,
        _ => Outcome::Finished,
    });

    // End: tell the controller, collect its report.
    let report = {
        let mut n = lock(&net);
        finish_session(&mut n, &outcome, sim.trace().nrows() as u64)
    };

    let (mut output, comm) = sim.finish();
    c.add_metrics(&mut output, &comm);
    let n = lock(&net);
    let counters = n.ep.counters.clone();
    if let Some(cm) = output.summary.communication.as_mut() {
        cm.extra = counters.rejected_map();
    }
    output.summary.deployment = Some(deployment_json(
        &n, &outcome, &counters, report, opts, run_wall,
    ));
    Ok(Served::Ran(Box::new(PlantRun {
        output,
        comm,
        outcome,
        peer,
    })))
}

/// Send End (repeated every [`RTO`]) until the controller's Bye, answer ByeAck; the report. In
/// real time a torque frame that arrives meanwhile (the answer to the last samples, late) is a
/// deadline miss, as during the run.
fn finish_session(n: &mut PlantNet, outcome: &Outcome, samples: u64) -> Option<Value> {
    let status = match outcome {
        Outcome::Finished => EndStatus::Finished,
        Outcome::Diverged => EndStatus::Diverged,
        Outcome::Interrupted => EndStatus::Interrupted,
        Outcome::LostPeer | Outcome::PeerStopped(_) => EndStatus::PeerLost,
    };
    let end = Message::End { status, samples };
    let peer = n.peer;
    n.ep.send(peer, &end);
    let mut report = None;
    if matches!(
        outcome,
        Outcome::Finished | Outcome::Diverged | Outcome::Interrupted
    ) {
        let limit = Instant::now() + n.timeout.min(Duration::from_secs(2));
        let mut next = Instant::now() + RTO;
        while Instant::now() < limit {
            match n.ep.poll(next.min(limit)) {
                Some(inc) => match inc.msg {
                    Message::Bye(text) => {
                        n.ep.send(peer, &Message::ByeAck);
                        report = Some(serde_json::from_str(&text).unwrap_or_else(
                            |e| json!({ "error": format!("unreadable report: {e}") }),
                        ));
                        break;
                    }
                    Message::Abort(_) => break,
                    // An answer that comes after the last sample: its deadline has passed.
                    Message::Torque(_) if n.mode == Mode::RealTime => {
                        n.deadline_misses += 1;
                        n.ep.ignore();
                    }
                    _ => n.ep.ignore(),
                },
                None => {
                    if Instant::now() >= next {
                        n.ep.send(peer, &end);
                        next = Instant::now() + RTO;
                    }
                }
            }
        }
    }
    n.ep.drain(Duration::from_millis(200));
    report
}

/// Timing fields of a controller report (dropped with `--no-wall-time`).
pub const TIMING_KEYS: &[&str] = &["latency_plant_to_controller", "compute"];

fn deployment_json(
    n: &PlantNet,
    outcome: &Outcome,
    counters: &Counters,
    report: Option<Value>,
    opts: &PlantOptions,
    run_wall: f64,
) -> Value {
    let imp = n.ep.impairer();
    let cfg = imp.config();
    let mut plant = json!({
        "session_counters": counters,
        "impairment": {
            "loss": cfg.loss,
            "dup": cfg.dup,
            "reorder": cfg.reorder,
            "delay_s": cfg.delay.as_secs_f64(),
            "jitter_s": cfg.jitter.as_secs_f64(),
            "hold_s": cfg.hold.as_secs_f64(),
            "counters": imp.counters,
        },
        "datagrams_on_wire": imp.counters.sent,
        "retransmissions": n.retransmissions,
        "stale_answers": n.stale_answers,
        "deadline_misses": n.deadline_misses,
        "overruns": n.overruns,
    });
    let mut controller = report.unwrap_or(Value::Null);
    if opts.wall_time {
        if let Value::Object(o) = &mut plant {
            o.insert("latency_controller_to_plant".into(), json!(n.c2p.summary()));
            o.insert("round_trip".into(), json!(n.rtt.summary()));
            if n.mode == Mode::RealTime {
                o.insert("pacing_lateness".into(), json!(n.lateness.summary()));
            }
            o.insert("run_wall_time_s".into(), json!(run_wall));
        }
    } else if let Value::Object(o) = &mut controller {
        for k in TIMING_KEYS {
            o.remove(*k);
        }
    }
    let torque_n = controller
        .get("transmissions")
        .and_then(Value::as_u64)
        .unwrap_or(0);
    let c_wire = controller
        .pointer("/impairment/counters/sent")
        .and_then(Value::as_u64);
    let torque_wire = controller
        .pointer("/session_counters/wire_by_kind/torque")
        .and_then(Value::as_u64);
    json!({
        "mode": n.mode.name(),
        "outcome": outcome.name(),
        "peer_stop_reason": match outcome { Outcome::PeerStopped(r) => Some(r.clone()), _ => None },
        "protocol": {
            "frame_version": crate::frame::VERSION,
            "handshake": crate::handshake::PROTOCOL,
            "aead": "XChaCha20-Poly1305",
            "replay_window": crate::replay::WINDOW,
        },
        "datagrams_on_wire": {
            "plant_to_controller": imp.counters.sent,
            "controller_to_plant": c_wire,
            "torque": torque_wire,
            "torque_received": Counters::by_kind(&counters.received_by_kind, Kind::Torque),
            "trigger_transmissions": torque_n,
        },
        "plant": plant,
        "controller": controller,
    })
}
