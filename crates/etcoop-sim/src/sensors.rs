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
//!
//! Two halves, one per side of the loop: the [`SensorSampler`] sits with the plant (it reads the
//! plant and adds the noise), the [`SensorInbox`] with the controller (it keeps the sensor frames
//! in flight and the newest delivered [`SensorSnapshot`]).
use crate::controllers::{Measurement, SpatialMeasurement};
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

/// One sensor reading: what a sensor frame carries.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorSnapshot {
    /// Sampling time, s.
    pub t: f64,
    /// Joint positions (Σn), rad.
    pub q: Vec<f64>,
    /// Joint velocities (Σn), rad/s.
    pub qd: Vec<f64>,
    /// Object pose.
    pub xo: [f64; 3],
    /// Object twist.
    pub xod: [f64; 3],
    /// Wrist wrenches (3k).
    pub f: Vec<f64>,
    /// The 3-D object state (spatial plants only).
    pub spatial: Option<SpatialMeasurement>,
    /// The torque the actuator held at the sampling time (Σn; exact, no noise). It rides with
    /// the frame for the trigger's `e_m = τ_a − τ̄` (trigger_reference = "applied") and is not
    /// counted in [`SensorSnapshot::payload_bits`].
    pub tau: Vec<f64>,
}

impl SensorSnapshot {
    /// Zeros for `nj` joints and `k3` wrench components.
    pub fn new(nj: usize, k3: usize) -> Self {
        SensorSnapshot {
            t: 0.0,
            q: vec![0.0; nj],
            qd: vec![0.0; nj],
            xo: [0.0; 3],
            xod: [0.0; 3],
            f: vec![0.0; k3],
            spatial: None,
            tau: vec![0.0; nj],
        }
    }

    /// Copy `o` into `self` (no allocation).
    pub fn copy_from(&mut self, o: &SensorSnapshot) {
        self.t = o.t;
        self.q.copy_from_slice(&o.q);
        self.qd.copy_from_slice(&o.qd);
        self.xo = o.xo;
        self.xod = o.xod;
        self.f.copy_from_slice(&o.f);
        self.spatial = o.spatial;
        self.tau.copy_from_slice(&o.tau);
    }

    /// The snapshot as the controller's input at time `t`.
    pub fn measurement(&self, t: f64) -> Measurement<'_> {
        Measurement {
            t,
            q: &self.q,
            qd: &self.qd,
            xo: self.xo,
            xod: self.xod,
            wrench: &self.f,
            spatial: self.spatial,
            tau_applied: &self.tau,
        }
    }

    /// Payload bits of a sensor frame carrying it: all values as 32-bit floats plus a 32-bit
    /// sequence number and a 32-bit stamp.
    pub fn payload_bits(&self) -> u32 {
        let pose = if self.spatial.is_some() { 13 } else { 6 };
        32 * (self.q.len() + self.qd.len() + pose + self.f.len()) as u32 + 64
    }
}

/// The plant half of the sensors: reads the plant and adds the seeded noise (preallocated; no
/// allocation per sample).
pub struct SensorSampler {
    noise: SensorNoise,
    rng: Rng,
    now: SensorSnapshot,
}

impl SensorSampler {
    /// Sampler for `nj` joints and `k3` wrench components; the noise stream is forked from `seed`.
    pub fn new(noise: SensorNoise, seed: u64, nj: usize, k3: usize) -> Self {
        SensorSampler {
            noise,
            // Stream 0x5e45 keeps the noise independent of the channel's stream.
            rng: Rng::new(seed).fork(0x5e45),
            now: SensorSnapshot::new(nj, k3),
        }
    }

    /// Sample the plant at `t` (adds noise).
    pub fn sample(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        xo: [f64; 3],
        xod: [f64; 3],
        f: &[f64],
    ) {
        let n = self.noise;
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
    }

    /// Record the torque the actuator holds with the last sample (exact, no noise).
    pub fn set_held(&mut self, held: &[f64]) {
        self.now.tau.copy_from_slice(held);
    }

    /// The last sample.
    pub fn snapshot(&self) -> &SensorSnapshot {
        &self.now
    }

    /// Sample a spatial plant at `t`: q, q̇, the object's position, orientation and twist, and the
    /// 6-D wrenches, with noise (`pose` on the position in m and on the orientation as a random
    /// rotation vector in rad; `twist` on all six twist components). The planar fields `xo`, `xod`
    /// get the x–z-plane projection of the noisy values.
    #[allow(clippy::too_many_arguments)]
    pub fn sample_spatial(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        position: [f64; 3],
        quaternion: [f64; 4],
        twist: [f64; 6],
        f: &[f64],
    ) {
        use etcoop_model::spatial::se3::{
            quat_mul, quat_normalise, quat_to_rotation, rotation_to_quat, so3_exp, Vec3,
        };
        let n = self.noise;
        let rng = &mut self.rng;
        let mut noisy = |v: f64, s: f64| if s > 0.0 { v + s * rng.normal() } else { v };
        self.now.t = t;
        for (o, v) in self.now.q.iter_mut().zip(q) {
            *o = noisy(*v, n.q);
        }
        for (o, v) in self.now.qd.iter_mut().zip(qd) {
            *o = noisy(*v, n.qd);
        }
        let p = position.map(|v| noisy(v, n.pose));
        let quat = if n.pose > 0.0 {
            let w = Vec3::new(noisy(0.0, n.pose), noisy(0.0, n.pose), noisy(0.0, n.pose));
            quat_normalise(quat_mul(rotation_to_quat(&so3_exp(&w)), quaternion))
        } else {
            quaternion
        };
        let tw = twist.map(|v| noisy(v, n.twist));
        for (o, v) in self.now.f.iter_mut().zip(f) {
            *o = noisy(*v, n.wrench);
        }
        let r = quat_to_rotation(quat);
        self.now.xo = [p[0], p[2], r[(2, 0)].atan2(r[(0, 0)])];
        self.now.xod = [tw[0], tw[2], -tw[4]];
        self.now.spatial = Some(SpatialMeasurement {
            position: p,
            quaternion: quat,
            twist: tw,
        });
    }
}

/// The controller half of a networked sensor link: the payloads of the sensor frames in flight
/// (a ring indexed by sequence number) and the newest delivered snapshot.
pub struct SensorInbox {
    latest: SensorSnapshot,
    pool: Vec<SensorSnapshot>,
    seq: u64,
    latest_seq: Option<u64>,
    started: bool,
    /// Sensor frames sent.
    pub sent: u64,
    /// Sensor frames the controller used.
    pub applied: u64,
}

const POOL: usize = 256;

impl SensorInbox {
    /// Empty inbox for `nj` joints and `k3` wrench components.
    pub fn new(nj: usize, k3: usize) -> Self {
        SensorInbox {
            latest: SensorSnapshot::new(nj, k3),
            // Filled by the first `store`: most runs never send a sensor frame, and building
            // 256 snapshots (1 024 allocations) costs a tenth of a short run's start-up
            // (callgrind, docs/benchmarks.md "Whole runs").
            pool: Vec::new(),
            seq: 0,
            latest_seq: None,
            started: false,
            sent: 0,
            applied: 0,
        }
    }

    /// The first sample is known to the controller (the initial state) before any frame arrives.
    pub fn start(&mut self, first: &SensorSnapshot) {
        if !self.started {
            self.latest.copy_from(first);
            self.started = true;
        }
    }

    /// Keep `now` as the payload of the next sensor frame; returns its sequence number (1, 2, …).
    pub fn store(&mut self, now: &SensorSnapshot) -> u64 {
        if self.pool.is_empty() {
            let (nj, k3) = (self.latest.q.len(), self.latest.f.len());
            self.pool = vec![SensorSnapshot::new(nj, k3); POOL];
        }
        self.seq += 1;
        let slot = (self.seq as usize) % POOL;
        self.pool[slot].copy_from(now);
        self.sent += 1;
        self.seq
    }

    /// Send `now` to the controller node over `channel` at `t` (frame from [`ACTUATOR_NODE`] to
    /// [`CONTROLLER_NODE`]).
    pub fn transmit(&mut self, channel: &mut dyn Channel, t: f64, now: &SensorSnapshot) {
        self.store(now);
        channel.send(
            t,
            Frame {
                src: ACTUATOR_NODE,
                dst: Some(CONTROLLER_NODE),
                seq: self.seq,
                stamp: t,
                payload_bits: now.payload_bits(),
            },
        );
    }

    /// A sensor frame arrived at the controller: keep it if it is newer than the held one.
    /// Returns whether it was used.
    pub fn deliver(&mut self, d: &Delivery) -> bool {
        self.deliver_seq(d.frame.seq)
    }

    /// Sensor frame `s` arrived (see [`SensorInbox::deliver`]).
    /// A frame that was never stored (sequence 0, or newer than the newest `store`), one whose
    /// payload the ring has overwritten, or one older than the newest delivered is ignored.
    pub fn deliver_seq(&mut self, s: u64) -> bool {
        if self.latest_seq.is_none_or(|h| s > h) && self.get(s).is_some() {
            let slot = (s as usize) % POOL;
            let (pool, latest) = (&self.pool, &mut self.latest);
            latest.copy_from(&pool[slot]);
            self.latest_seq = Some(s);
            self.applied += 1;
            true
        } else {
            false
        }
    }

    /// The newest delivered snapshot (the initial one before any delivery).
    pub fn latest(&self) -> &SensorSnapshot {
        &self.latest
    }

    /// The payload of sensor frame `seq`, unless it is older than the pool's capacity.
    pub fn get(&self, seq: u64) -> Option<&SensorSnapshot> {
        (seq >= 1 && seq <= self.seq && self.seq - seq < POOL as u64)
            .then(|| &self.pool[(seq as usize) % POOL])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn snap(v: f64) -> SensorSnapshot {
        let mut s = SensorSnapshot::new(2, 3);
        s.q[0] = v;
        s
    }

    #[test]
    fn inbox_delivers_stored_frames_in_order_only() {
        let mut inbox = SensorInbox::new(2, 3);
        // Nothing stored: no frame can be delivered (and none panics).
        assert!(!inbox.deliver_seq(0));
        assert!(!inbox.deliver_seq(1));
        assert_eq!(inbox.store(&snap(1.0)), 1);
        assert_eq!(inbox.store(&snap(2.0)), 2);
        // Sequence 0 and frames newer than the newest stored are not frames of this link.
        assert!(!inbox.deliver_seq(0));
        assert!(!inbox.deliver_seq(3));
        assert!(!inbox.deliver_seq(u64::MAX));
        assert!(inbox.deliver_seq(2));
        assert_eq!(inbox.latest().q[0], 2.0);
        // Older than the newest delivered: a late frame is dropped.
        assert!(!inbox.deliver_seq(1));
        assert_eq!(inbox.latest().q[0], 2.0);
        assert_eq!(inbox.applied, 1);
    }

    #[test]
    fn inbox_drops_frames_the_ring_overwrote() {
        let mut inbox = SensorInbox::new(2, 3);
        for i in 1..=(POOL as u64 + 1) {
            inbox.store(&snap(i as f64));
        }
        // Frame 1's slot now holds frame POOL + 1.
        assert!(inbox.get(1).is_none());
        assert!(!inbox.deliver_seq(1));
        assert!(inbox.deliver_seq(2));
        assert_eq!(inbox.latest().q[0], 2.0);
        assert!(inbox.deliver_seq(POOL as u64 + 1));
        assert_eq!(inbox.latest().q[0], (POOL + 1) as f64);
    }
}
