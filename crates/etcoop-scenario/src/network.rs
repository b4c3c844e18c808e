//! The `[network]` section: which channel carries the controller→actuator frames.
use etcoop_net::{BernoulliChannel, BernoulliParams, Channel, IdealChannel};
use serde::Deserialize;

/// Channel models.
#[derive(Clone, Debug, Deserialize, PartialEq, Default)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum NetworkSpec {
    /// Zero delay, no loss.
    #[default]
    Ideal,
    /// Independent loss with probability `loss_prob`, constant `delay`.
    Bernoulli(BernoulliParams),
}

impl NetworkSpec {
    /// Build the channel with the run's seed.
    pub fn build(&self, seed: u64) -> Result<Box<dyn Channel>, String> {
        Ok(match self {
            NetworkSpec::Ideal => Box::new(IdealChannel::new()),
            NetworkSpec::Bernoulli(p) => Box::new(BernoulliChannel::new(p.clone(), seed).map_err(|e| e.to_string())?),
        })
    }
}
