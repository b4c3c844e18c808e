//! Delay channel: constant delay plus optional random jitter, lossless.
//!
//! Model: a frame submitted at `t_s` is delivered at `t_d = t_s + d + J`, with
//! - `d` = `delay` (s, default 0),
//! - `J` = 0 ([`Jitter::None`]), `J ~ U[0, max]` ([`Jitter::Uniform`], `max` in s) or
//!   `J ~ Exp(mean)` ([`Jitter::Exponential`], `mean` in s).
//!
//! With `fifo = true` (default) a frame never overtakes the previous one:
//! `t_d,k = max(t_s,k + d + J_k, t_d,k−1)` (a single-server-like order-preserving link);
//! with `fifo = false` frames are delivered in order of `t_d` (ties: submit order).
//! `header_bits` (bit, default 0) only enters `bits_sent`. One jitter draw per frame from the
//! seeded [`Rng`].
//!
//! Reference: the random-delay network model of J. Nilsson, *Real-Time Control Systems with
//! Delays*, PhD thesis, Lund Institute of Technology, 1998, ch. 2.

use serde::{Deserialize, Serialize};

use crate::channel::{Channel, Delivery, Frame, NetStats};
use crate::error::{non_negative, NetError};
use crate::queue::ScheduledDeliveries;
use crate::rng::Rng;

/// Random part of the delay.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Jitter {
    /// No jitter.
    #[default]
    None,
    /// Uniform on `[0, max]` (s).
    Uniform {
        /// Upper bound (s).
        max: f64,
    },
    /// Exponential with the given mean (s).
    Exponential {
        /// Mean (s).
        mean: f64,
    },
}

/// Parameters of [`DelayChannel`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DelayParams {
    /// Constant delay `d` (s). Default 0.
    pub delay: f64,
    /// Random part. Default none.
    pub jitter: Jitter,
    /// Keep submit order (no overtaking). Default true.
    pub fifo: bool,
    /// Header size (bit) counted in `bits_sent`. Default 0.
    pub header_bits: u32,
}

impl Default for DelayParams {
    fn default() -> Self {
        Self {
            delay: 0.0,
            jitter: Jitter::None,
            fifo: true,
            header_bits: 0,
        }
    }
}

impl DelayParams {
    /// Check every field.
    pub fn validate(&self) -> Result<(), NetError> {
        non_negative(self.delay, "delay.delay")?;
        match self.jitter {
            Jitter::None => Ok(()),
            Jitter::Uniform { max } => non_negative(max, "delay.jitter.max"),
            Jitter::Exponential { mean } => non_negative(mean, "delay.jitter.mean"),
        }
    }
}

/// Constant-plus-jitter delay channel.
#[derive(Debug, Clone)]
pub struct DelayChannel {
    params: DelayParams,
    rng: Rng,
    last_delivery: f64,
    pending: ScheduledDeliveries,
    stats: NetStats,
}

impl DelayChannel {
    /// Build from validated parameters and a seed for the jitter.
    pub fn new(params: DelayParams, seed: u64) -> Result<Self, NetError> {
        params.validate()?;
        Ok(Self {
            params,
            rng: Rng::new(seed),
            last_delivery: f64::NEG_INFINITY,
            pending: ScheduledDeliveries::default(),
            stats: NetStats::default(),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &DelayParams {
        &self.params
    }
}

impl Channel for DelayChannel {
    fn send(&mut self, t: f64, frame: Frame) {
        let t = t.max(self.pending.clock());
        self.stats.frames_sent += 1;
        self.stats.bits_sent += u64::from(self.params.header_bits) + u64::from(frame.payload_bits);
        let jitter = match self.params.jitter {
            Jitter::None => 0.0,
            Jitter::Uniform { max } => max * self.rng.uniform(),
            Jitter::Exponential { mean } => {
                if mean > 0.0 {
                    self.rng.exponential(1.0 / mean)
                } else {
                    0.0
                }
            }
        };
        let mut at = t + self.params.delay + jitter;
        if self.params.fifo {
            at = at.max(self.last_delivery);
        }
        self.last_delivery = self.last_delivery.max(at);
        self.pending.schedule(at, t, frame);
    }

    fn advance_until(&mut self, t_limit: f64) -> Option<Delivery> {
        self.pending.advance(t_limit, &mut self.stats)
    }

    fn stats(&self) -> &NetStats {
        &self.stats
    }

    fn name(&self) -> &'static str {
        "delay"
    }
}
