//! The channel between the two sides: the network model (`etcoop_net::Channel`) plus what the
//! frames carry. The channel models only timing and loss (a frame is a sequence number, a stamp
//! and a size), so the link keeps the payloads: the torque of every control frame in flight
//! (a ring indexed by sequence number) and, with a networked sensor link, the sensor snapshots
//! ([`SensorInbox`]).
//!
//! Node ids on the network: the controller is node 0 ([`CONTROLLER_NODE`]), the actuator and
//! the sensors (co-located) node 1 ([`ACTUATOR_NODE`]); a frame to node 0 is a sensor frame,
//! any other a control frame ([`Link::route`]).
use crate::sensors::{SensorInbox, SensorLink, SensorSnapshot, ACTUATOR_NODE, CONTROLLER_NODE};
use etcoop_net::{Channel, Delivery, Frame};

/// Bits of one control frame's payload: the torque vector as 32-bit floats plus a 32-bit
/// sequence number and a 32-bit time stamp.
pub fn payload_bits(n_joints: usize) -> u32 {
    32 * n_joints as u32 + 64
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
    fn slot(&self, seq: u64) -> &[f64] {
        let o = (seq as usize % Self::CAP) * self.nj;
        &self.cmds[o..o + self.nj]
    }
    fn slot_mut(&mut self, seq: u64) -> &mut [f64] {
        let o = (seq as usize % Self::CAP) * self.nj;
        &mut self.cmds[o..o + self.nj]
    }
}

/// Where a delivery goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Route {
    /// A sensor frame for the controller, already taken into the inbox; `fresh`: newer than
    /// every one delivered before (it is now the newest snapshot).
    Sensor {
        /// Newer than the held snapshot.
        fresh: bool,
    },
    /// A control frame for the actuator: offer it with [`Link::payload`].
    Command,
}

/// Channel, payloads and the sensor inbox.
pub struct Link {
    channel: Box<dyn Channel>,
    pool: CommandPool,
    newest_sent: u64,
    bits: u32,
    inbox: SensorInbox,
    networked_sensors: bool,
}

impl Link {
    /// A link over `channel` for `nj` joints and `k3` wrench components; sensor frames go over
    /// the channel when `sensors` is [`SensorLink::Network`].
    pub fn new(channel: Box<dyn Channel>, nj: usize, k3: usize, sensors: SensorLink) -> Self {
        Link {
            channel,
            pool: CommandPool::new(nj),
            newest_sent: 0,
            bits: payload_bits(nj),
            inbox: SensorInbox::new(nj, k3),
            networked_sensors: sensors == SensorLink::Network,
        }
    }

    /// Submit control frame `seq` carrying `tau` at `t` (controller → actuator).
    pub fn send_command(&mut self, t: f64, seq: u64, tau: &[f64]) {
        self.pool.slot_mut(seq).copy_from_slice(tau);
        self.newest_sent = self.newest_sent.max(seq);
        self.channel.send(
            t,
            Frame {
                src: CONTROLLER_NODE,
                dst: Some(ACTUATOR_NODE),
                seq,
                stamp: t,
                payload_bits: self.bits,
            },
        );
    }

    /// A new sensor sample at `t`: the first one is known to the controller; with a networked
    /// sensor link the sample is sent (except at the run's last instant, `send = false`).
    pub fn sensor_sample(&mut self, t: f64, now: &SensorSnapshot, send: bool) {
        self.inbox.start(now);
        if send && self.networked_sensors {
            self.inbox.transmit(self.channel.as_mut(), t, now);
        }
    }

    /// Send a sensor frame carrying `now` at `t`: over the channel with a networked sensor
    /// link, else only keep its payload (a dedicated link carries it). Returns its sequence
    /// number.
    pub fn send_sensors(&mut self, t: f64, now: &SensorSnapshot) -> u64 {
        if self.networked_sensors {
            self.inbox.transmit(self.channel.as_mut(), t, now);
            self.inbox.sent
        } else {
            self.inbox.store(now)
        }
    }

    /// Sensor frame `seq` arrived at the controller by a dedicated link: whether it is newer
    /// than the held one (then it is the newest snapshot).
    pub fn deliver_sensors(&mut self, seq: u64) -> bool {
        self.inbox.deliver_seq(seq)
    }

    /// The controller knows `first` before any sensor frame arrives.
    pub fn start_sensors(&mut self, first: &SensorSnapshot) {
        self.inbox.start(first);
    }

    /// Whether sensor frames share the channel with the control frames.
    pub fn networked_sensors(&self) -> bool {
        self.networked_sensors
    }

    /// Advance the channel to at most `t_limit`; the next delivery, if any is due by then.
    pub fn next_delivery(&mut self, t_limit: f64) -> Option<Delivery> {
        self.channel.advance_until(t_limit)
    }

    /// Route a delivery: a sensor frame is taken into the inbox; a control frame is for the
    /// actuator.
    pub fn route(&mut self, d: &Delivery) -> Route {
        if d.frame.dst == Some(CONTROLLER_NODE) {
            Route::Sensor {
                fresh: self.inbox.deliver(d),
            }
        } else {
            Route::Command
        }
    }

    /// The torque of control frame `seq`, unless it is older than the pool's capacity.
    pub fn payload(&self, seq: u64) -> Option<&[f64]> {
        (self.newest_sent - seq < CommandPool::CAP as u64).then(|| self.pool.slot(seq))
    }

    /// What the controller sees: the newest delivered sensor snapshot with a networked link,
    /// `now` (the fresh sample) with the ideal one.
    pub fn measurement_source<'a>(&'a self, now: &'a SensorSnapshot) -> &'a SensorSnapshot {
        if self.networked_sensors {
            self.inbox.latest()
        } else {
            now
        }
    }

    /// The channel model.
    pub fn channel(&self) -> &dyn Channel {
        self.channel.as_ref()
    }

    /// The sensor inbox (frames sent and used).
    pub fn inbox(&self) -> &SensorInbox {
        &self.inbox
    }

    /// Control-frame payload bits.
    pub fn payload_bits(&self) -> u32 {
        self.bits
    }
}
