//! The channel interface the closed loop is coded against, and the statistics every model keeps.
//!
//! Model of time: a channel owns a clock (s). [`Channel::send`] submits a frame at time `t`
//! (`t` never decreases between calls); [`Channel::advance_until`] runs the channel's internal
//! events up to `t_limit` and hands back deliveries one at a time, in nondecreasing delivery
//! time. Deliveries with equal times come out in the order their events were inserted into the
//! model's event queue (the FIFO tie rule of [`crate::queue::EventQueue`]); for the simple
//! models that is submit order.
//!
//! Units: times and delays in s, sizes in bit. The frame size on the wire is
//! `header_bits + payload_bits`, where `header_bits` is a parameter of each model.
//!
//! Statistics ([`NetStats`]): `frames_sent` counts frames submitted by the user; `delivered`
//! counts deliveries handed out; `lost` counts user frames given up, split by cause; `delays`
//! holds one sample `delivery time − submit time` per delivery. Frames generated inside a model
//! (interference traffic, acknowledgements) are counted separately and never delivered.
//!
//! Reference: the channel abstraction follows TrueTime 2.0's network block (A. Cervin,
//! D. Henriksson, M. Ohlin, *TrueTime 2.0 beta — Reference Manual*, Lund University, 2016).

use serde::Serialize;

/// Index of a node (station) on a network.
pub type NodeId = usize;

/// A frame handed to a channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Sending node.
    pub src: NodeId,
    /// Receiving node; `None` = broadcast.
    pub dst: Option<NodeId>,
    /// Sequence number chosen by the user (carried unchanged).
    pub seq: u64,
    /// Time the payload was produced (s), carried unchanged.
    pub stamp: f64,
    /// Payload size (bit); the wire size adds the model's header.
    pub payload_bits: u32,
}

/// A frame coming out of a channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Delivery {
    /// Delivery time (s).
    pub at: f64,
    /// The delivered frame. For a broadcast over a model with nodes (the WLAN) one delivery is
    /// produced per receiving node, in ascending node order, with `frame.dst` set to
    /// `Some(receiver)`.
    pub frame: Frame,
}

/// A network channel model.
pub trait Channel: Send {
    /// Submit a frame at time `t` (s). `t` is >= every time passed before. Frame size on the
    /// wire = header + payload (documented per model).
    fn send(&mut self, t: f64, frame: Frame);
    /// Advance the channel's internal clock toward `t_limit`, processing its internal events in
    /// time order. Returns the first delivery whose time is <= t_limit (the clock then stands at
    /// that delivery time; call again to continue); otherwise processes every event with time
    /// <= t_limit, sets the clock to t_limit and returns None.
    fn advance_until(&mut self, t_limit: f64) -> Option<Delivery>;
    /// Counters and delay samples so far.
    fn stats(&self) -> &NetStats;
    /// Short model name for reports.
    fn name(&self) -> &'static str;
}

impl<C: Channel + ?Sized> Channel for Box<C> {
    fn send(&mut self, t: f64, frame: Frame) {
        (**self).send(t, frame)
    }
    fn advance_until(&mut self, t_limit: f64) -> Option<Delivery> {
        (**self).advance_until(t_limit)
    }
    fn stats(&self) -> &NetStats {
        (**self).stats()
    }
    fn name(&self) -> &'static str {
        (**self).name()
    }
}

/// Summary of the delivery delays (s).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct DelaySummary {
    /// Smallest delay (s); 0 when empty.
    pub min: f64,
    /// Mean delay (s); 0 when empty.
    pub mean: f64,
    /// 99th percentile by nearest rank, `sorted[ceil(0.99 n) − 1]` (s); 0 when empty.
    pub p99: f64,
    /// Largest delay (s); 0 when empty.
    pub max: f64,
    /// Number of samples.
    pub count: usize,
}

/// Counters and delay samples of a channel.
///
/// Invariant: `lost == lost_random + lost_burst + lost_below_threshold + lost_bit_errors +
/// lost_retry_limit + lost_invalid`.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct NetStats {
    /// Frames submitted by the user through [`Channel::send`].
    pub frames_sent: u64,
    /// Deliveries handed out (per receiver for WLAN broadcasts).
    pub delivered: u64,
    /// User frames lost, all causes.
    pub lost: u64,
    /// Lost to independent random loss (Bernoulli; WLAN loss probability; Gilbert–Elliott Good state).
    pub lost_random: u64,
    /// Lost in the Bad state of a burst-loss model.
    pub lost_burst: u64,
    /// Lost because the received power was below the receiver threshold (WLAN broadcast).
    pub lost_below_threshold: u64,
    /// Lost because the fraction of bit errors exceeded the error-coding threshold (WLAN broadcast).
    pub lost_bit_errors: u64,
    /// Dropped after the retry limit (WLAN unicast; the attempts failed by any cause).
    pub lost_retry_limit: u64,
    /// Dropped because `src` or `dst` names no node of the model.
    pub lost_invalid: u64,
    /// Retransmissions of user frames.
    pub retries: u64,
    /// User-frame transmission attempts destroyed by interference (bit-error fraction above
    /// threshold at an intended receiver whose signal was above the power threshold).
    pub collisions: u64,
    /// Time the medium carried at least one transmission (s).
    pub busy_time: f64,
    /// Bits of user frames put on the medium, header + payload, every attempt.
    pub bits_sent: u64,
    /// Frames generated by interference nodes.
    pub interferer_frames: u64,
    /// Bits of interference frames put on the medium.
    pub interferer_bits: u64,
    /// Acknowledgement frames sent.
    pub acks: u64,
    /// One sample per delivery: delivery time − submit time (s). Not serialised (use
    /// [`NetStats::delay_summary`]).
    #[serde(skip)]
    pub delays: Vec<f64>,
}

impl NetStats {
    /// Min, mean, nearest-rank p99, max and count of [`NetStats::delays`].
    pub fn delay_summary(&self) -> DelaySummary {
        let n = self.delays.len();
        if n == 0 {
            return DelaySummary::default();
        }
        let mut sorted = self.delays.clone();
        sorted.sort_by(f64::total_cmp);
        let rank = ((0.99 * n as f64).ceil() as usize).clamp(1, n);
        DelaySummary {
            min: sorted[0],
            mean: sorted.iter().sum::<f64>() / n as f64,
            p99: sorted[rank - 1],
            max: sorted[n - 1],
            count: n,
        }
    }

    /// Fraction of `horizon` (s) during which the medium was busy, clamped to [0, 1]; 0 for a
    /// non-positive horizon.
    pub fn utilisation(&self, horizon: f64) -> f64 {
        if horizon > 0.0 {
            (self.busy_time / horizon).clamp(0.0, 1.0)
        } else {
            0.0
        }
    }

    /// `lost / frames_sent`, 0 when nothing was sent.
    pub fn loss_fraction(&self) -> f64 {
        if self.frames_sent == 0 {
            0.0
        } else {
            self.lost as f64 / self.frames_sent as f64
        }
    }

    /// Sum of the per-cause loss counters (equals `lost`).
    pub fn lost_by_cause_total(&self) -> u64 {
        self.lost_random
            + self.lost_burst
            + self.lost_below_threshold
            + self.lost_bit_errors
            + self.lost_retry_limit
            + self.lost_invalid
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_summary_is_zero() {
        let s = NetStats::default();
        assert_eq!(s.delay_summary(), DelaySummary::default());
        assert_eq!(s.utilisation(0.0), 0.0);
        assert_eq!(s.loss_fraction(), 0.0);
    }

    #[test]
    fn nearest_rank_p99() {
        let s = NetStats {
            delays: (1..=200).rev().map(|k| k as f64).collect(),
            ..Default::default()
        };
        let d = s.delay_summary();
        // ceil(0.99 * 200) = 198 -> 198th smallest = 198
        assert_eq!(d.p99, 198.0);
        assert_eq!(d.min, 1.0);
        assert_eq!(d.max, 200.0);
        assert_eq!(d.mean, 100.5);
        assert_eq!(d.count, 200);
        let one = NetStats {
            delays: vec![0.25],
            ..Default::default()
        };
        assert_eq!(one.delay_summary().p99, 0.25);
    }
}
