//! IEEE 802.11b CSMA/CA shared wireless medium, after TrueTime 2.0's `wireless` network
//! ("802.11b" in `ttnetwork`), with optional interference nodes.
//!
//! # Interface
//! - Inputs: user frames through [`Channel::send`]; interference frames generated internally.
//! - Outputs: one [`Delivery`] per successfully received user frame (per receiving node for a
//!   broadcast, with `frame.dst = Some(receiver)`), at the end of the frame's airtime.
//! - State: per-node FIFO queue and MAC state (backoff counter, contention window, retry
//!   count), the set of transmissions on the air, the event queue, the counters.
//! - Parameters ([`WlanParams`], TrueTime's defaults): data rate `R` = 800 000 bit/s, minimum
//!   frame 272 bit, header 0 bit, transmit power 20 dBm, receiver threshold −48 dBm, path-loss
//!   exponent 3.5, noise floor 1e-10 mW (−100 dBm), ACK timeout 40 µs, retry limit 5,
//!   error-coding threshold 0.03, random loss probability 0, slot 20 µs, SIFS 10 µs,
//!   DIFS 50 µs, contention window 31 … 1023, ACK frame 272 bit. Node positions `(x, y)` in m.
//!
//! # Equations
//! - Airtime of a frame of `b = header_bits + payload_bits`: `T = max(b, min_frame_bits) / R`
//!   (100-bit payload: 272/800 000 = 340 µs; 1000 bit: 1.25 ms). The header defaults to 0
//!   because TrueTime's minimum frame (272 bit) already stands for the 802.11 MAC header and
//!   PHY preamble of a short control frame: small control payloads are then charged exactly the
//!   TrueTime airtime. Set `header_bits` to model a header on top of large payloads.
//! - Power at node `j` from transmitter `i`: `P_ij = P_tx / (d_ij + 1)^a` (mW).
//! - Carrier sense: node `j` senses the medium busy while it transmits itself or while the
//!   total power it receives, `Σ_i P_ij` over the transmitters on the air, is >= the receiver
//!   threshold.
//! - Reception of a frame from `i` at `r`: signal `S = P_ir`, interference
//!   `I(t) = N0 + Σ_{k ≠ i, k ≠ r} P_kr` over the other transmitters on the air at `t`;
//!   `BER(t) = ½ erfc(sqrt(S / I(t)))` (BPSK, see [`crate::phy`] for the mapping to TrueTime's
//!   `SNR = 2S/(I − S)`). The expected number of bit errors is `∫ BER(t) R dt` over the
//!   airtime, piecewise constant between transmission starts/ends. The frame is received iff
//!   no random loss hit the attempt (`loss_prob`, one draw per attempt), `S >=` threshold, the
//!   receiver did not itself transmit during the frame (half duplex), and
//!   `errors / (T R) <= error_threshold`.
//!
//! # MAC (the fixed sequence)
//! 1. A frame arriving at an idle node (empty queue) starts channel access with
//!    `cw = cw_min`: if the medium is idle the node waits DIFS and transmits if it stayed idle;
//!    if the medium is (or becomes) busy it draws a backoff `k = below(cw + 1)` slots.
//! 2. With a backoff pending, the node waits until the medium has been idle for DIFS, then
//!    counts `k` slots down while the medium stays idle; a busy medium freezes the count (a
//!    slot only counts when completed) and another DIFS is needed after it; at `k = 0` it
//!    transmits.
//! 3. Unicast: if the frame is received, the receiver sends an ACK (airtime `ack_bits / R`,
//!    272 bit = 340 µs by default, a real transmission that occupies and interferes with the
//!    medium) SIFS after the frame end; ACKs are assumed to reach the sender (not checked), and
//!    the attempt succeeds when the ACK ends. If the frame was not received the sender notices
//!    `ack_timeout` after the frame end, sets `cw = min(2(cw + 1) − 1, cw_max)`, draws a new
//!    backoff and goes to 2; after `retry_limit` retries the frame is dropped
//!    (`lost_retry_limit`). Broadcasts are never acknowledged nor retried.
//! 4. When a frame is done the next queued frame starts at 1 (no post-backoff).
//!
//! Tie rules: events at equal times run in insertion order (FIFO). A node whose transmission
//! timer expires within 1 ns ([`TIE_EPS`]) of another node's transmission start is not frozen
//! by it: the two transmit simultaneously (they cannot sense each other within a slot), which
//! is how same-instant contenders collide.
//!
//! Random streams (all forked from the model seed, see [`Rng::fork`]): node `j`'s backoff
//! draws use stream `j` ([`Wlan::backoff_rng`]); the per-attempt random loss uses stream
//! [`LOSS_STREAM`]; interferer `m` uses stream `INTERFERER_STREAM + m`.
//!
//! Interference nodes ([`InterfererParams`], TrueTime's interference block): every `period`
//! (1 ms) starting at `offset`, with probability `bw_share`, the node queues a frame of `bits`
//! (80) bit to `dst` (broadcast by default) that goes through the same MAC as user frames.
//! Interference frames are never delivered and are counted apart (`interferer_frames`,
//! `interferer_bits`); `busy_time` counts any transmission, ACKs included.
//!
//! References: A. Cervin, D. Henriksson, M. Ohlin, *TrueTime 2.0 — Reference Manual*, Lund
//! University, 2016 (wireless network block); IEEE Std 802.11-1999, §9.2 (DCF);
//! M. Andersson, D. Henriksson, A. Cervin, K.-E. Årzén, "Simulation of wireless networked
//! control systems", IEEE CDC-ECC 2005.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use crate::channel::{Channel, Delivery, Frame, NetStats, NodeId};
use crate::error::{check, non_negative, positive, probability, NetError};
use crate::phy::{bpsk_ber_sinr, dbm_to_mw, received_power_mw};
use crate::queue::EventQueue;
use crate::rng::Rng;

/// Two transmission starts closer than this (s) are simultaneous (no carrier sense between them).
pub const TIE_EPS: f64 = 1e-9;
/// Rng stream of the per-attempt random loss draws.
pub const LOSS_STREAM: u64 = 1 << 32;
/// First Rng stream of the interferers (interferer `m` uses `INTERFERER_STREAM + m`).
pub const INTERFERER_STREAM: u64 = 1 << 33;

/// Parameters of the 802.11b model (defaults: TrueTime 2.0's).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WlanParams {
    /// Data rate `R` (bit/s). Default 800 000.
    pub data_rate: f64,
    /// Minimum frame size on the air (bit). Default 272.
    pub min_frame_bits: u32,
    /// Header added to every payload (bit). Default 0 (see the module doc).
    pub header_bits: u32,
    /// Transmit power (dBm). Default 20.
    pub tx_power_dbm: f64,
    /// Receiver signal threshold, also the carrier-sense threshold (dBm). Default −48.
    pub rx_threshold_dbm: f64,
    /// Path-loss exponent `a` in `P_tx / (d + 1)^a`. Default 3.5.
    pub path_loss_exponent: f64,
    /// Noise floor `N0` added to the interference (mW). Default 1e-10 (−100 dBm).
    pub noise_floor_mw: f64,
    /// Time after a frame's end at which a sender without ACK gives the attempt up (s). Default 40e-6.
    pub ack_timeout: f64,
    /// Retransmissions before a unicast frame is dropped. Default 5.
    pub retry_limit: u32,
    /// Largest tolerated fraction of bit errors in a frame. Default 0.03.
    pub error_threshold: f64,
    /// Random loss probability per transmission attempt. Default 0.
    pub loss_prob: f64,
    /// Backoff slot (s). Default 20e-6.
    pub slot_time: f64,
    /// Short interframe space before an ACK (s). Default 10e-6.
    pub sifs: f64,
    /// Distributed interframe space (s). Default 50e-6.
    pub difs: f64,
    /// Initial contention window (slots). Default 31.
    pub cw_min: u32,
    /// Largest contention window (slots). Default 1023.
    pub cw_max: u32,
    /// ACK frame size on the air (bit). Default 272 (the minimum frame).
    pub ack_bits: u32,
}

impl Default for WlanParams {
    fn default() -> Self {
        Self {
            data_rate: 800_000.0,
            min_frame_bits: 272,
            header_bits: 0,
            tx_power_dbm: 20.0,
            rx_threshold_dbm: -48.0,
            path_loss_exponent: 3.5,
            noise_floor_mw: 1e-10,
            ack_timeout: 40e-6,
            retry_limit: 5,
            error_threshold: 0.03,
            loss_prob: 0.0,
            slot_time: 20e-6,
            sifs: 10e-6,
            difs: 50e-6,
            cw_min: 31,
            cw_max: 1023,
            ack_bits: 272,
        }
    }
}

impl WlanParams {
    /// Check every field.
    pub fn validate(&self) -> Result<(), NetError> {
        positive(self.data_rate, "wlan.data_rate")?;
        check(self.tx_power_dbm.is_finite(), "wlan.tx_power_dbm", || {
            format!("must be finite, got {}", self.tx_power_dbm)
        })?;
        check(
            self.rx_threshold_dbm.is_finite(),
            "wlan.rx_threshold_dbm",
            || format!("must be finite, got {}", self.rx_threshold_dbm),
        )?;
        non_negative(self.path_loss_exponent, "wlan.path_loss_exponent")?;
        non_negative(self.noise_floor_mw, "wlan.noise_floor_mw")?;
        non_negative(self.ack_timeout, "wlan.ack_timeout")?;
        check(self.retry_limit <= 1000, "wlan.retry_limit", || {
            format!("must be <= 1000, got {}", self.retry_limit)
        })?;
        probability(self.error_threshold, "wlan.error_threshold")?;
        probability(self.loss_prob, "wlan.loss_prob")?;
        positive(self.slot_time, "wlan.slot_time")?;
        non_negative(self.sifs, "wlan.sifs")?;
        non_negative(self.difs, "wlan.difs")?;
        check(self.cw_min <= self.cw_max, "wlan.cw_min", || {
            format!("must be <= cw_max = {}, got {}", self.cw_max, self.cw_min)
        })?;
        check(self.cw_max <= 1 << 20, "wlan.cw_max", || {
            format!("must be <= 1048576, got {}", self.cw_max)
        })?;
        check(
            self.ack_bits > 0 || self.min_frame_bits > 0,
            "wlan.ack_bits",
            || "ACK airtime must be positive (ack_bits or min_frame_bits > 0)".to_string(),
        )
    }

    /// Bits on the air for a payload: `max(header + payload, min_frame)`.
    pub fn air_bits(&self, payload_bits: u32) -> u64 {
        (u64::from(self.header_bits) + u64::from(payload_bits)).max(u64::from(self.min_frame_bits))
    }

    /// Airtime of a payload (s): `max(header + payload, min_frame) / rate`.
    pub fn airtime(&self, payload_bits: u32) -> f64 {
        self.air_bits(payload_bits) as f64 / self.data_rate
    }

    /// Airtime of an ACK (s): `max(ack_bits, min_frame) / rate`.
    pub fn ack_airtime(&self) -> f64 {
        u64::from(self.ack_bits).max(u64::from(self.min_frame_bits)) as f64 / self.data_rate
    }
}

/// Position of a node in the plane (m).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodePos {
    /// x coordinate (m).
    pub x: f64,
    /// y coordinate (m).
    pub y: f64,
}

impl NodePos {
    /// Node at `(x, y)` (m).
    pub fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }

    /// Euclidean distance (m).
    pub fn distance(&self, other: &NodePos) -> f64 {
        (self.x - other.x).hypot(self.y - other.y)
    }
}

/// An interference node (TrueTime: every `period`, with probability `bw_share`, one frame).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InterfererParams {
    /// Node that sends the interference frames (a node of the model). Default 0.
    pub node: NodeId,
    /// Period of the send decisions (s). Default 1e-3.
    pub period: f64,
    /// Probability of sending in each period. Default 0.
    pub bw_share: f64,
    /// Payload of each interference frame (bit). Default 80.
    pub bits: u32,
    /// Destination; `None` (default) = broadcast, never retried.
    pub dst: Option<NodeId>,
    /// Time of the first send decision (s). Default 0.
    pub offset: f64,
}

impl Default for InterfererParams {
    fn default() -> Self {
        Self {
            node: 0,
            period: 1e-3,
            bw_share: 0.0,
            bits: 80,
            dst: None,
            offset: 0.0,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Origin {
    User,
    Interferer,
}

#[derive(Clone, Copy, Debug)]
struct Queued {
    frame: Frame,
    submit: f64,
    origin: Origin,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mac {
    Idle,
    Access,
    Tx,
    WaitAck,
}

#[derive(Clone, Debug)]
struct NodeState {
    queue: VecDeque<Queued>,
    mac: Mac,
    cw: u32,
    retries: u32,
    slots_left: u32,
    backoff_drawn: bool,
    busy: bool,
    own_tx: u32,
    timer_gen: u64,
    timer_at: f64,
    count_start: f64,
    rng: Rng,
}

#[derive(Clone, Copy, Debug)]
struct Reception {
    node: NodeId,
    signal_mw: f64,
    interference_mw: f64,
    err_bits: f64,
    last_t: f64,
    blocked: bool,
}

#[derive(Clone, Copy, Debug)]
enum TxKind {
    Data(Queued),
    Ack { to: NodeId },
}

#[derive(Clone, Debug)]
struct Tx {
    id: u64,
    src: NodeId,
    kind: TxKind,
    air_bits: f64,
    random_lost: bool,
    rx: Vec<Reception>,
}

#[derive(Clone, Copy, Debug)]
enum Ev {
    Arrival(Queued),
    Timer { node: NodeId, gen: u64 },
    TxEnd { id: u64 },
    AckStart { node: NodeId, to: NodeId },
    AckTimeout { node: NodeId },
    Tick { idx: usize },
}

#[derive(Clone, Debug)]
struct Interferer {
    params: InterfererParams,
    rng: Rng,
    ticks: u64,
    seq: u64,
}

/// Why a data attempt failed at one receiver.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum RxOutcome {
    Ok,
    Random,
    BelowThreshold,
    BitErrors,
}

/// The 802.11b CSMA/CA channel (see the module doc).
#[derive(Clone, Debug)]
pub struct Wlan {
    p: WlanParams,
    positions: Vec<NodePos>,
    /// `gain[i * n + j]`: power (mW) at node `j` while node `i` transmits.
    gain: Vec<f64>,
    thr_mw: f64,
    seed: u64,
    nodes: Vec<NodeState>,
    interferers: Vec<Interferer>,
    active: Vec<Tx>,
    rx_pool: Vec<Vec<Reception>>,
    sensed: Vec<f64>,
    q: EventQueue<Ev>,
    clock: f64,
    pending: VecDeque<Delivery>,
    stats: NetStats,
    loss_rng: Rng,
    busy_since: f64,
    next_tx_id: u64,
    events: u64,
}

impl Wlan {
    /// Model with the given parameters, node positions (m) and seed. Validates everything.
    pub fn new(params: WlanParams, nodes: Vec<NodePos>, seed: u64) -> Result<Self, NetError> {
        params.validate()?;
        for (i, pos) in nodes.iter().enumerate() {
            check(
                pos.x.is_finite() && pos.y.is_finite(),
                &format!("wlan.nodes[{i}]"),
                || format!("position must be finite, got ({}, {})", pos.x, pos.y),
            )?;
        }
        let n = nodes.len();
        let p_tx = dbm_to_mw(params.tx_power_dbm);
        let mut gain = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                gain[i * n + j] = received_power_mw(
                    p_tx,
                    nodes[i].distance(&nodes[j]),
                    params.path_loss_exponent,
                );
            }
        }
        let root = Rng::new(seed);
        let states = (0..n)
            .map(|j| NodeState {
                queue: VecDeque::with_capacity(8),
                mac: Mac::Idle,
                cw: params.cw_min,
                retries: 0,
                slots_left: 0,
                backoff_drawn: false,
                busy: false,
                own_tx: 0,
                timer_gen: 0,
                timer_at: f64::INFINITY,
                count_start: 0.0,
                rng: root.fork(j as u64),
            })
            .collect();
        Ok(Self {
            thr_mw: dbm_to_mw(params.rx_threshold_dbm),
            p: params,
            positions: nodes,
            gain,
            seed,
            nodes: states,
            interferers: Vec::new(),
            active: Vec::with_capacity(8),
            rx_pool: Vec::new(),
            sensed: vec![0.0; n],
            q: EventQueue::with_capacity(64),
            clock: 0.0,
            pending: VecDeque::with_capacity(8),
            stats: NetStats::default(),
            loss_rng: root.fork(LOSS_STREAM),
            busy_since: 0.0,
            next_tx_id: 0,
            events: 0,
        })
    }

    /// Add an interference node (builder style). Its first send decision is at
    /// `offset + k period`, the first such time not before the current clock.
    pub fn with_interferer(mut self, params: InterfererParams) -> Result<Self, NetError> {
        self.add_interferer(params)?;
        Ok(self)
    }

    /// Add an interference node (see [`Wlan::with_interferer`]).
    pub fn add_interferer(&mut self, params: InterfererParams) -> Result<(), NetError> {
        let m = self.interferers.len();
        let n = self.nodes.len();
        let field = |f: &str| format!("wlan.interferers[{m}].{f}");
        if params.node >= n {
            return Err(NetError::UnknownNode {
                field: field("node"),
                node: params.node,
                nodes: n,
            });
        }
        if let Some(d) = params.dst {
            if d >= n {
                return Err(NetError::UnknownNode {
                    field: field("dst"),
                    node: d,
                    nodes: n,
                });
            }
            check(d != params.node, &field("dst"), || {
                format!("must differ from node {}, got {d}", params.node)
            })?;
        }
        positive(params.period, &field("period"))?;
        probability(params.bw_share, &field("bw_share"))?;
        non_negative(params.offset, &field("offset"))?;
        let ticks = if params.offset >= self.clock {
            0
        } else {
            ((self.clock - params.offset) / params.period).ceil() as u64
        };
        let first = params.offset + ticks as f64 * params.period;
        self.interferers.push(Interferer {
            params,
            rng: Rng::new(self.seed).fork(INTERFERER_STREAM + m as u64),
            ticks,
            seq: 0,
        });
        self.q.push(first, Ev::Tick { idx: m });
        Ok(())
    }

    /// The backoff generator node `node` starts with under `seed` (for hand-computed tests).
    pub fn backoff_rng(seed: u64, node: NodeId) -> Rng {
        Rng::new(seed).fork(node as u64)
    }

    /// The parameters.
    pub fn params(&self) -> &WlanParams {
        &self.p
    }

    /// Node positions (m).
    pub fn positions(&self) -> &[NodePos] {
        &self.positions
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Power (mW) received at `to` while `from` transmits.
    pub fn received_power_mw(&self, from: NodeId, to: NodeId) -> f64 {
        self.gain[from * self.nodes.len() + to]
    }

    /// Current clock (s).
    pub fn clock(&self) -> f64 {
        self.clock
    }

    /// Internal events processed so far (for throughput measurements).
    pub fn events_processed(&self) -> u64 {
        self.events
    }

    /// Frames waiting or in service at `node` (0 for an unknown node).
    pub fn queue_len(&self, node: NodeId) -> usize {
        self.nodes.get(node).map_or(0, |s| s.queue.len())
    }

    // ----- event handling -------------------------------------------------------------

    fn handle(&mut self, now: f64, ev: Ev) {
        match ev {
            Ev::Arrival(qd) => {
                let j = qd.frame.src;
                self.nodes[j].queue.push_back(qd);
                if self.nodes[j].mac == Mac::Idle {
                    self.start_access(j, now, false);
                }
            }
            Ev::Timer { node, gen } => {
                let st = &mut self.nodes[node];
                if gen == st.timer_gen && st.mac == Mac::Access {
                    st.timer_at = f64::INFINITY;
                    self.transmit_data(node, now);
                }
            }
            Ev::TxEnd { id } => self.tx_end(id, now),
            Ev::AckStart { node, to } => {
                self.stats.acks += 1;
                let air = self.p.ack_airtime();
                let bits = air * self.p.data_rate;
                self.start_tx(node, TxKind::Ack { to }, bits, false, now, air);
            }
            Ev::AckTimeout { node } => self.attempt_failed(node, now),
            Ev::Tick { idx } => self.tick(idx, now),
        }
    }

    fn tick(&mut self, idx: usize, now: f64) {
        let it = &mut self.interferers[idx];
        let ip = it.params;
        let send = it.rng.bernoulli(ip.bw_share);
        it.ticks += 1;
        let next = ip.offset + it.ticks as f64 * ip.period;
        let seq = it.seq;
        if send {
            it.seq += 1;
        }
        self.q.push(next, Ev::Tick { idx });
        if send {
            self.stats.interferer_frames += 1;
            let qd = Queued {
                frame: Frame {
                    src: ip.node,
                    dst: ip.dst,
                    seq,
                    stamp: now,
                    payload_bits: ip.bits,
                },
                submit: now,
                origin: Origin::Interferer,
            };
            self.nodes[ip.node].queue.push_back(qd);
            if self.nodes[ip.node].mac == Mac::Idle {
                self.start_access(ip.node, now, false);
            }
        }
    }

    /// Begin channel access for the head frame of `j` (`retry`: after a failed attempt).
    fn start_access(&mut self, j: NodeId, now: f64, retry: bool) {
        let st = &mut self.nodes[j];
        st.mac = Mac::Access;
        if retry {
            st.slots_left = st.rng.below(u64::from(st.cw) + 1) as u32;
            st.backoff_drawn = true;
        } else {
            st.slots_left = 0;
            st.backoff_drawn = false;
        }
        if st.busy {
            if !st.backoff_drawn {
                st.slots_left = st.rng.below(u64::from(st.cw) + 1) as u32;
                st.backoff_drawn = true;
            }
        } else {
            self.arm(j, now);
        }
    }

    /// Medium idle at `j` from `from`: transmit after DIFS + remaining slots.
    fn arm(&mut self, j: NodeId, from: f64) {
        let st = &mut self.nodes[j];
        st.count_start = from + self.p.difs;
        st.timer_at = st.count_start + f64::from(st.slots_left) * self.p.slot_time;
        st.timer_gen += 1;
        let ev = Ev::Timer {
            node: j,
            gen: st.timer_gen,
        };
        self.q.push(st.timer_at, ev);
    }

    fn on_busy(&mut self, j: NodeId, now: f64) {
        let slot = self.p.slot_time;
        let st = &mut self.nodes[j];
        if st.mac != Mac::Access || !st.timer_at.is_finite() {
            return;
        }
        if st.timer_at <= now + TIE_EPS {
            // Transmits in the same instant: cannot sense the other start.
            return;
        }
        st.timer_gen += 1;
        st.timer_at = f64::INFINITY;
        if !st.backoff_drawn {
            st.slots_left = st.rng.below(u64::from(st.cw) + 1) as u32;
            st.backoff_drawn = true;
        } else if now > st.count_start {
            let elapsed = ((now - st.count_start) / slot + 1e-6).floor() as u64;
            st.slots_left -= elapsed.min(u64::from(st.slots_left)) as u32;
        }
    }

    fn on_idle(&mut self, j: NodeId, now: f64) {
        let st = &self.nodes[j];
        if st.mac == Mac::Access && !st.timer_at.is_finite() {
            self.arm(j, now);
        }
    }

    fn transmit_data(&mut self, j: NodeId, now: f64) {
        let Some(&qd) = self.nodes[j].queue.front() else {
            self.nodes[j].mac = Mac::Idle;
            return;
        };
        self.nodes[j].mac = Mac::Tx;
        let wire_bits = u64::from(self.p.header_bits) + u64::from(qd.frame.payload_bits);
        match qd.origin {
            Origin::User => self.stats.bits_sent += wire_bits,
            Origin::Interferer => self.stats.interferer_bits += wire_bits,
        }
        let air_bits = self.p.air_bits(qd.frame.payload_bits);
        let random_lost = self.p.loss_prob > 0.0 && self.loss_rng.bernoulli(self.p.loss_prob);
        let air = air_bits as f64 / self.p.data_rate;
        self.start_tx(j, TxKind::Data(qd), air_bits as f64, random_lost, now, air);
    }

    fn start_tx(
        &mut self,
        j: NodeId,
        kind: TxKind,
        air_bits: f64,
        random_lost: bool,
        now: f64,
        air: f64,
    ) {
        let n = self.nodes.len();
        let mut rx = self.rx_pool.pop().unwrap_or_default();
        rx.clear();
        if let TxKind::Data(qd) = kind {
            let mut add = |r: NodeId, nodes: &[NodeState]| {
                rx.push(Reception {
                    node: r,
                    signal_mw: self.gain[j * n + r],
                    interference_mw: 0.0,
                    err_bits: 0.0,
                    last_t: now,
                    blocked: nodes[r].own_tx > 0,
                })
            };
            match qd.frame.dst {
                Some(d) => add(d, &self.nodes),
                None if qd.origin == Origin::User => {
                    for r in (0..n).filter(|&r| r != j) {
                        add(r, &self.nodes);
                    }
                }
                None => {}
            }
        }
        self.accumulate(now);
        let id = self.next_tx_id;
        self.next_tx_id += 1;
        if self.active.is_empty() {
            self.busy_since = now;
        }
        self.active.push(Tx {
            id,
            src: j,
            kind,
            air_bits,
            random_lost,
            rx,
        });
        self.nodes[j].own_tx += 1;
        self.recompute(now);
        self.q.push(now + air, Ev::TxEnd { id });
    }

    /// Integrate the expected bit errors of every reception up to `now`.
    fn accumulate(&mut self, now: f64) {
        let rate = self.p.data_rate;
        for tx in &mut self.active {
            for r in &mut tx.rx {
                let dt = now - r.last_t;
                if dt > 0.0 {
                    r.err_bits += bpsk_ber_sinr(r.signal_mw, r.interference_mw) * rate * dt;
                    r.last_t = now;
                }
            }
        }
    }

    /// After the set of transmissions changed at `now`: sensed power, interference at each
    /// reception, half-duplex blocking, busy/idle transitions.
    fn recompute(&mut self, now: f64) {
        let n = self.nodes.len();
        self.sensed.iter_mut().for_each(|s| *s = 0.0);
        for tx in &self.active {
            let row = &self.gain[tx.src * n..(tx.src + 1) * n];
            for (k, s) in self.sensed.iter_mut().enumerate() {
                if k != tx.src {
                    *s += row[k];
                }
            }
        }
        let noise = self.p.noise_floor_mw;
        for a in 0..self.active.len() {
            if self.active[a].rx.is_empty() {
                continue;
            }
            for ri in 0..self.active[a].rx.len() {
                let r = self.active[a].rx[ri].node;
                let mut i_mw = noise;
                for (b, other) in self.active.iter().enumerate() {
                    if b != a && other.src != r {
                        i_mw += self.gain[other.src * n + r];
                    }
                }
                let blocked = self.nodes[r].own_tx > 0;
                let rec = &mut self.active[a].rx[ri];
                rec.interference_mw = i_mw;
                rec.blocked |= blocked;
            }
        }
        for j in 0..n {
            let busy = self.nodes[j].own_tx > 0 || self.sensed[j] >= self.thr_mw;
            if busy != self.nodes[j].busy {
                self.nodes[j].busy = busy;
                if busy {
                    self.on_busy(j, now);
                } else {
                    self.on_idle(j, now);
                }
            }
        }
    }

    fn tx_end(&mut self, id: u64, now: f64) {
        let Some(pos) = self.active.iter().position(|t| t.id == id) else {
            return;
        };
        self.accumulate(now);
        let tx = self.active.swap_remove(pos);
        if self.active.is_empty() {
            self.stats.busy_time += now - self.busy_since;
        }
        self.nodes[tx.src].own_tx -= 1;
        self.recompute(now);
        match tx.kind {
            TxKind::Ack { to } => self.finish_frame(to, now),
            TxKind::Data(qd) => self.data_end(&tx, qd, now),
        }
        let mut rx = tx.rx;
        rx.clear();
        self.rx_pool.push(rx);
    }

    fn outcome(&self, tx: &Tx, r: &Reception) -> RxOutcome {
        if tx.random_lost {
            RxOutcome::Random
        } else if r.signal_mw < self.thr_mw {
            RxOutcome::BelowThreshold
        } else if r.blocked || r.err_bits > self.p.error_threshold * tx.air_bits {
            RxOutcome::BitErrors
        } else {
            RxOutcome::Ok
        }
    }

    fn data_end(&mut self, tx: &Tx, qd: Queued, now: f64) {
        let j = tx.src;
        let user = qd.origin == Origin::User;
        match qd.frame.dst {
            Some(d) => {
                let out = tx
                    .rx
                    .first()
                    .map_or(RxOutcome::BelowThreshold, |r| self.outcome(tx, r));
                self.nodes[j].mac = Mac::WaitAck;
                if out == RxOutcome::Ok {
                    if user {
                        self.deliver(now, qd, d);
                    }
                    self.q
                        .push(now + self.p.sifs, Ev::AckStart { node: d, to: j });
                } else {
                    if user && out == RxOutcome::BitErrors {
                        self.stats.collisions += 1;
                    }
                    self.q
                        .push(now + self.p.ack_timeout, Ev::AckTimeout { node: j });
                }
            }
            None => {
                if user {
                    let mut any_ok = false;
                    let mut all_below = true;
                    let mut collided = false;
                    for r in &tx.rx {
                        match self.outcome(tx, r) {
                            RxOutcome::Ok => {
                                any_ok = true;
                                all_below = false;
                                self.deliver(now, qd, r.node);
                            }
                            RxOutcome::BitErrors => {
                                collided = true;
                                all_below = false;
                            }
                            RxOutcome::Random => all_below = false,
                            RxOutcome::BelowThreshold => {}
                        }
                    }
                    if collided && !tx.random_lost {
                        self.stats.collisions += 1;
                    }
                    if !any_ok {
                        self.stats.lost += 1;
                        if tx.random_lost {
                            self.stats.lost_random += 1;
                        } else if all_below {
                            self.stats.lost_below_threshold += 1;
                        } else {
                            self.stats.lost_bit_errors += 1;
                        }
                    }
                }
                self.finish_frame(j, now);
            }
        }
    }

    fn deliver(&mut self, now: f64, qd: Queued, receiver: NodeId) {
        let mut frame = qd.frame;
        frame.dst = Some(receiver);
        self.stats.delivered += 1;
        self.stats.delays.push(now - qd.submit);
        self.pending.push_back(Delivery { at: now, frame });
    }

    fn attempt_failed(&mut self, j: NodeId, now: f64) {
        let limit = self.p.retry_limit;
        let cw_max = self.p.cw_max;
        let st = &mut self.nodes[j];
        let user = st.queue.front().is_some_and(|q| q.origin == Origin::User);
        if st.retries < limit {
            st.retries += 1;
            st.cw = (2 * (st.cw + 1) - 1).min(cw_max);
            if user {
                self.stats.retries += 1;
            }
            self.start_access(j, now, true);
        } else {
            if user {
                self.stats.lost += 1;
                self.stats.lost_retry_limit += 1;
            }
            self.finish_frame(j, now);
        }
    }

    /// The head frame of `j` is done (delivered, acknowledged, dropped): serve the next one.
    fn finish_frame(&mut self, j: NodeId, now: f64) {
        let st = &mut self.nodes[j];
        st.queue.pop_front();
        st.cw = self.p.cw_min;
        st.retries = 0;
        if st.queue.is_empty() {
            st.mac = Mac::Idle;
        } else {
            self.start_access(j, now, false);
        }
    }
}

impl Channel for Wlan {
    /// Queues the frame at node `src` at time `max(t, clock)`. A frame naming a node the model
    /// does not have (or `dst == src`) is counted in `lost_invalid` and dropped. Wire size =
    /// `header_bits + payload_bits`, airtime `max(that, min_frame_bits) / data_rate`.
    fn send(&mut self, t: f64, frame: Frame) {
        let t = t.max(self.clock);
        self.stats.frames_sent += 1;
        let n = self.nodes.len();
        let bad_dst = frame.dst.is_some_and(|d| d >= n || d == frame.src);
        if frame.src >= n || bad_dst {
            self.stats.lost += 1;
            self.stats.lost_invalid += 1;
            return;
        }
        self.q.push(
            t,
            Ev::Arrival(Queued {
                frame,
                submit: t,
                origin: Origin::User,
            }),
        );
    }

    fn advance_until(&mut self, t_limit: f64) -> Option<Delivery> {
        loop {
            if let Some(d) = self.pending.pop_front() {
                return Some(d);
            }
            match self.q.peek_time() {
                Some(t) if t <= t_limit => {
                    let (t, ev) = self.q.pop()?;
                    self.clock = self.clock.max(t);
                    self.events += 1;
                    self.handle(self.clock, ev);
                }
                _ => {
                    self.clock = self.clock.max(t_limit);
                    return None;
                }
            }
        }
    }

    fn stats(&self) -> &NetStats {
        &self.stats
    }

    fn name(&self) -> &'static str {
        "802.11b"
    }
}
