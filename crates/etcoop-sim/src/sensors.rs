//! The sensor side of the loop: what the controller gets to see.
//!
//! At every control instant the sensors sample q, q̇, x_o, ẋ_o and the wrist wrenches F, add
//! zero-mean Gaussian noise with the configured standard deviations (seeded stream, independent of
//! the channel's), and either hand the snapshot to the controller directly (`link = "ideal"`, the
//! paper's setup) or send it over the same network as the control frames (`link = "network"`):
//! a frame from the sensor node (co-located with the actuator, node 1) to the controller (node 0)
//! carrying all values as 32-bit floats plus a 32-bit sequence number and a 32-bit stamp. The
//! controller then uses the newest snapshot delivered so far (before the first delivery: the
//! initial state, which is known); older or duplicate deliveries are ignored.
use crate::controllers::Measurement;
use etcoop_net::{Channel, Delivery, Frame, Rng};
use serde::{Deserialize, Serialize};

/// Standard deviations of the additive measurement noise (0 = exact).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorNoise {
    /// Joint positions, rad.
    pub q: f64,
    /// Joint velocities, rad/s.
    pub qd: f64,
    /// Object pose (m, m, rad).
    pub pose: f64,
    /// Object twist (m/s, m/s, rad/s).
    pub twist: f64,
    /// Wrist wrenches (N, N, N·m).
    pub wrench: f64,
}

/// How measurements reach the controller.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SensorLink {
    /// Instantly and without loss (the paper's setup).
    #[default]
    Ideal,
    /// Over the scenario's network, sharing it with the control frames.
    Network,
}

/// Sensor configuration of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorConfig {
    /// Measurement noise.
    pub noise: SensorNoise,
    /// Sensor→controller link.
    pub link: SensorLink,
}

/// Node ids of the loop's two end points.
pub const CONTROLLER_NODE: usize = 0;
/// The actuator node (the sensors sit with it).
pub const ACTUATOR_NODE: usize = 1;

#[derive(Clone, Debug)]
struct Snapshot {
    t: f64,
    q: Vec<f64>,
    qd: Vec<f64>,
    xo: [f64; 3],
    xod: [f64; 3],
    f: Vec<f64>,
}

impl Snapshot {
    fn new(nj: usize, k3: usize) -> Self {
        Snapshot {
            t: 0.0,
            q: vec![0.0; nj],
            qd: vec![0.0; nj],
            xo: [0.0; 3],
            xod: [0.0; 3],
            f: vec![0.0; k3],
        }
    }
    fn copy_from(&mut self, o: &Snapshot) {
        self.t = o.t;
        self.q.copy_from_slice(&o.q);
        self.qd.copy_from_slice(&o.qd);
        self.xo = o.xo;
        self.xod = o.xod;
        self.f.copy_from_slice(&o.f);
    }
}

/// Sensor state of a run (preallocated; no allocation per sample).
pub(crate) struct Sensors {
    cfg: SensorConfig,
    rng: Rng,
    now: Snapshot,
    latest: Snapshot,
    pool: Vec<Snapshot>,
    seq: u64,
    latest_seq: Option<u64>,
    started: bool,
    /// Sensor frames sent.
    pub sent: u64,
    /// Sensor frames the controller used.
    pub applied: u64,
    bits: u32,
}

const POOL: usize = 256;

impl Sensors {
    pub(crate) fn new(cfg: SensorConfig, seed: u64, nj: usize, k3: usize) -> Self {
        Sensors {
            cfg,
            // Stream 0x5e45 keeps the noise independent of the channel's stream.
            rng: Rng::new(seed).fork(0x5e45),
            now: Snapshot::new(nj, k3),
            latest: Snapshot::new(nj, k3),
            pool: vec![Snapshot::new(nj, k3); POOL],
            seq: 0,
            latest_seq: None,
            started: false,
            sent: 0,
            applied: 0,
            bits: 32 * (2 * nj + 6 + k3) as u32 + 64,
        }
    }

    /// Payload bits of one sensor frame.
    pub(crate) fn payload_bits(&self) -> u32 {
        self.bits
    }

    /// Sample the plant at `t` (adds noise).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn sample(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        xo: [f64; 3],
        xod: [f64; 3],
        f: &[f64],
    ) {
        let n = self.cfg.noise;
        let rng = &mut self.rng;
        let mut noisy = |v: f64, s: f64| if s > 0.0 { v + s * rng.normal() } else { v };
        self.now.t = t;
        for (o, v) in self.now.q.iter_mut().zip(q) {
            *o = noisy(*v, n.q);
        }
        for (o, v) in self.now.qd.iter_mut().zip(qd) {
            *o = noisy(*v, n.qd);
        }
        for c in 0..3 {
            self.now.xo[c] = noisy(xo[c], n.pose);
            self.now.xod[c] = noisy(xod[c], n.twist);
        }
        for (o, v) in self.now.f.iter_mut().zip(f) {
            *o = noisy(*v, n.wrench);
        }
        if !self.started {
            // The initial state is known to the controller.
            self.latest.copy_from(&self.now);
            self.started = true;
        }
    }

    /// Send the current snapshot over `channel` when the link is the network.
    pub(crate) fn transmit(&mut self, channel: &mut dyn Channel, t: f64) {
        if self.cfg.link != SensorLink::Network {
            return;
        }
        self.seq += 1;
        let slot = (self.seq as usize) % POOL;
        let now = &self.now;
        self.pool[slot].copy_from(now);
        channel.send(
            t,
            Frame {
                src: ACTUATOR_NODE,
                dst: Some(CONTROLLER_NODE),
                seq: self.seq,
                stamp: t,
                payload_bits: self.bits,
            },
        );
        self.sent += 1;
    }

    /// A sensor frame arrived at the controller.
    pub(crate) fn deliver(&mut self, d: &Delivery) {
        let s = d.frame.seq;
        if self.latest_seq.is_none_or(|h| s > h) && self.seq - s < POOL as u64 {
            let slot = (s as usize) % POOL;
            let (pool, latest) = (&self.pool, &mut self.latest);
            latest.copy_from(&pool[slot]);
            self.latest_seq = Some(s);
            self.applied += 1;
        }
    }

    /// What the controller sees at `t`.
    pub(crate) fn measurement(&self, t: f64) -> Measurement<'_> {
        let s = if self.cfg.link == SensorLink::Network {
            &self.latest
        } else {
            &self.now
        };
        Measurement {
            t,
            q: &s.q,
            qd: &s.qd,
            xo: s.xo,
            xod: s.xod,
            wrench: &s.f,
        }
    }
}
