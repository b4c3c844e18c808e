//! Ideal channel: every frame is delivered at its submit time, nothing is lost.
//!
//! Model: delivery time `t_d = t_s` (zero delay), loss probability 0.
//! Parameters: `header_bits` (bit, default 0) only enters `bits_sent`
//! (wire size = header + payload). Deliveries come out in submit order.
//!
//! Reference: the "perfect network" baseline of networked-control analyses, e.g.
//! W. P. M. H. Heemels, K. H. Johansson, P. Tabuada, "An introduction to event-triggered and
//! self-triggered control", IEEE CDC 2012.

use crate::channel::{Channel, Delivery, Frame, NetStats};
use crate::queue::ScheduledDeliveries;

/// Zero-delay, lossless channel.
#[derive(Debug, Clone, Default)]
pub struct IdealChannel {
    header_bits: u32,
    pending: ScheduledDeliveries,
    stats: NetStats,
}

impl IdealChannel {
    /// Ideal channel with no header.
    pub fn new() -> Self {
        Self::default()
    }

    /// Ideal channel counting `header_bits` (bit) per frame in `bits_sent`.
    pub fn with_header_bits(header_bits: u32) -> Self {
        Self {
            header_bits,
            ..Self::default()
        }
    }
}

impl Channel for IdealChannel {
    fn send(&mut self, t: f64, frame: Frame) {
        let t = t.max(self.pending.clock());
        self.stats.frames_sent += 1;
        self.stats.bits_sent += u64::from(self.header_bits) + u64::from(frame.payload_bits);
        self.pending.schedule(t, t, frame);
    }

    fn advance_until(&mut self, t_limit: f64) -> Option<Delivery> {
        self.pending.advance(t_limit, &mut self.stats)
    }

    fn stats(&self) -> &NetStats {
        &self.stats
    }

    fn name(&self) -> &'static str {
        "ideal"
    }
}
