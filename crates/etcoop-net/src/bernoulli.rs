//! Bernoulli loss channel: each frame is lost independently with probability `p`.
//!
//! Model: for frame `k`, `L_k ~ Bernoulli(loss_prob)` i.i.d. (one draw of the seeded [`Rng`]
//! per frame, in submit order); a frame that is not lost is delivered at `t_s + delay`.
//! Parameters: `loss_prob` (1, default 0), `delay` (s, default 0), `header_bits` (bit, default
//! 0, counted in `bits_sent`). Lost frames count in `lost` and `lost_random` at submit time.
//! Expected loss fraction `p`, standard deviation of the fraction over `n` frames
//! `sqrt(p (1 − p) / n)`.
//!
//! Reference: the i.i.d. packet-drop model of L. Schenato et al., "Foundations of control and
//! estimation over lossy networks", Proc. IEEE 95(1), 2007.

use serde::{Deserialize, Serialize};

use crate::channel::{Channel, Delivery, Frame, NetStats};
use crate::error::{non_negative, probability, NetError};
use crate::queue::ScheduledDeliveries;
use crate::rng::Rng;

/// Parameters of [`BernoulliChannel`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BernoulliParams {
    /// Loss probability per frame, in [0, 1]. Default 0.
    pub loss_prob: f64,
    /// Constant delay of delivered frames (s). Default 0.
    pub delay: f64,
    /// Header size (bit) counted in `bits_sent`. Default 0.
    pub header_bits: u32,
}

impl BernoulliParams {
    /// Check every field.
    pub fn validate(&self) -> Result<(), NetError> {
        probability(self.loss_prob, "bernoulli.loss_prob")?;
        non_negative(self.delay, "bernoulli.delay")
    }
}

/// Independent-loss channel.
#[derive(Debug, Clone)]
pub struct BernoulliChannel {
    params: BernoulliParams,
    rng: Rng,
    pending: ScheduledDeliveries,
    stats: NetStats,
}

impl BernoulliChannel {
    /// Build from validated parameters and a seed for the loss draws.
    pub fn new(params: BernoulliParams, seed: u64) -> Result<Self, NetError> {
        params.validate()?;
        Ok(Self {
            params,
            rng: Rng::new(seed),
            pending: ScheduledDeliveries::default(),
            stats: NetStats::default(),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &BernoulliParams {
        &self.params
    }
}

impl Channel for BernoulliChannel {
    fn send(&mut self, t: f64, frame: Frame) {
        let t = t.max(self.pending.clock());
        self.stats.frames_sent += 1;
        self.stats.bits_sent += u64::from(self.params.header_bits) + u64::from(frame.payload_bits);
        if self.rng.bernoulli(self.params.loss_prob) {
            self.stats.lost += 1;
            self.stats.lost_random += 1;
        } else {
            self.pending.schedule(t + self.params.delay, t, frame);
        }
    }

    fn advance_until(&mut self, t_limit: f64) -> Option<Delivery> {
        self.pending.advance(t_limit, &mut self.stats)
    }

    fn stats(&self) -> &NetStats {
        &self.stats
    }

    fn name(&self) -> &'static str {
        "bernoulli"
    }
}
