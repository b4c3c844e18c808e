//! Gilbert–Elliott burst-loss channel: a two-state Markov chain over frames.
//!
//! Model: state `S_k ∈ {Good, Bad}`. Frame `k` is lost with probability `loss_good` in Good and
//! `loss_bad` in Bad (one uniform draw); then the state moves Good→Bad with probability `p_gb`
//! and Bad→Good with probability `p_bg` (one uniform draw per frame). Frames not lost are
//! delivered at `t_s + delay`.
//!
//! Stationary law: `π_B = p_gb / (p_gb + p_bg)`, `π_G = 1 − π_B`, long-run loss
//! `π_G loss_good + π_B loss_bad` ([`GilbertElliottChannel::stationary_loss`]); mean burst
//! (Bad sojourn) length `1 / p_bg` frames. If `p_gb = p_bg = 0` the chain never leaves its
//! initial state and the "stationary" loss is that state's loss probability.
//!
//! Parameters (defaults): `p_gb` (0.01), `p_bg` (0.1), `loss_good` (0), `loss_bad` (1),
//! `delay` (s, 0), `start_bad` (false), `header_bits` (bit, 0; counted in `bits_sent`).
//! Losses in Good count as `lost_random`, in Bad as `lost_burst`.
//!
//! References: E. N. Gilbert, "Capacity of a burst-noise channel", Bell Syst. Tech. J. 39, 1960;
//! E. O. Elliott, "Estimates of error rates for codes on burst-noise channels", Bell Syst.
//! Tech. J. 42, 1963.

use serde::{Deserialize, Serialize};

use crate::channel::{Channel, Delivery, Frame, NetStats};
use crate::error::{non_negative, probability, NetError};
use crate::queue::ScheduledDeliveries;
use crate::rng::Rng;

/// Parameters of [`GilbertElliottChannel`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GilbertElliottParams {
    /// Probability of moving Good → Bad after a frame. Default 0.01.
    pub p_gb: f64,
    /// Probability of moving Bad → Good after a frame. Default 0.1.
    pub p_bg: f64,
    /// Loss probability in the Good state. Default 0.
    pub loss_good: f64,
    /// Loss probability in the Bad state. Default 1.
    pub loss_bad: f64,
    /// Constant delay of delivered frames (s). Default 0.
    pub delay: f64,
    /// Start in the Bad state. Default false.
    pub start_bad: bool,
    /// Header size (bit) counted in `bits_sent`. Default 0.
    pub header_bits: u32,
}

impl Default for GilbertElliottParams {
    fn default() -> Self {
        Self {
            p_gb: 0.01,
            p_bg: 0.1,
            loss_good: 0.0,
            loss_bad: 1.0,
            delay: 0.0,
            start_bad: false,
            header_bits: 0,
        }
    }
}

impl GilbertElliottParams {
    /// Check every field.
    pub fn validate(&self) -> Result<(), NetError> {
        probability(self.p_gb, "gilbert_elliott.p_gb")?;
        probability(self.p_bg, "gilbert_elliott.p_bg")?;
        probability(self.loss_good, "gilbert_elliott.loss_good")?;
        probability(self.loss_bad, "gilbert_elliott.loss_bad")?;
        non_negative(self.delay, "gilbert_elliott.delay")
    }

    /// Long-run loss probability `π_G loss_good + π_B loss_bad`.
    pub fn stationary_loss(&self) -> f64 {
        let s = self.p_gb + self.p_bg;
        if s == 0.0 {
            return if self.start_bad {
                self.loss_bad
            } else {
                self.loss_good
            };
        }
        let pi_b = self.p_gb / s;
        (1.0 - pi_b) * self.loss_good + pi_b * self.loss_bad
    }
}

/// Two-state Markov burst-loss channel.
#[derive(Debug, Clone)]
pub struct GilbertElliottChannel {
    params: GilbertElliottParams,
    bad: bool,
    rng: Rng,
    pending: ScheduledDeliveries,
    stats: NetStats,
}

impl GilbertElliottChannel {
    /// Build from validated parameters and a seed.
    pub fn new(params: GilbertElliottParams, seed: u64) -> Result<Self, NetError> {
        params.validate()?;
        Ok(Self {
            bad: params.start_bad,
            params,
            rng: Rng::new(seed),
            pending: ScheduledDeliveries::default(),
            stats: NetStats::default(),
        })
    }

    /// Long-run loss probability (see the module doc).
    pub fn stationary_loss(&self) -> f64 {
        self.params.stationary_loss()
    }

    /// `true` while the chain is in the Bad state (the state the next frame will see).
    pub fn is_bad(&self) -> bool {
        self.bad
    }

    /// The parameters.
    pub fn params(&self) -> &GilbertElliottParams {
        &self.params
    }
}

impl Channel for GilbertElliottChannel {
    fn send(&mut self, t: f64, frame: Frame) {
        let t = t.max(self.pending.clock());
        self.stats.frames_sent += 1;
        self.stats.bits_sent += u64::from(self.params.header_bits) + u64::from(frame.payload_bits);
        let p_loss = if self.bad {
            self.params.loss_bad
        } else {
            self.params.loss_good
        };
        if self.rng.bernoulli(p_loss) {
            self.stats.lost += 1;
            if self.bad {
                self.stats.lost_burst += 1;
            } else {
                self.stats.lost_random += 1;
            }
        } else {
            self.pending.schedule(t + self.params.delay, t, frame);
        }
        let p_switch = if self.bad {
            self.params.p_bg
        } else {
            self.params.p_gb
        };
        if self.rng.bernoulli(p_switch) {
            self.bad = !self.bad;
        }
    }

    fn advance_until(&mut self, t_limit: f64) -> Option<Delivery> {
        self.pending.advance(t_limit, &mut self.stats)
    }

    fn stats(&self) -> &NetStats {
        &self.stats
    }

    fn name(&self) -> &'static str {
        "gilbert-elliott"
    }
}
