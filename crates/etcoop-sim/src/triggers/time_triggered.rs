//! Time-triggered transmission: every sample (N_TT = T/dt).
use super::{TriggerContext, TriggerRule};
use crate::error::SimError;

/// Transmit at every sample.
#[derive(Clone, Debug, Default)]
pub struct TimeTriggered;

impl TriggerRule for TimeTriggered {
    fn name(&self) -> String {
        "tt".into()
    }
    fn decide(&mut self, _ctx: &TriggerContext, _x: &mut [f64]) -> Result<bool, SimError> {
        Ok(true)
    }
}
