//! Fixed threshold: transmit when `|e_m,j| ≥ m` for some joint j.
use super::{TriggerContext, TriggerRule};
use crate::error::SimError;

/// Fixed-threshold rule.
#[derive(Clone, Debug)]
pub struct Fixed {
    /// Threshold m, N·m.
    pub m: f64,
}

impl TriggerRule for Fixed {
    fn name(&self) -> String {
        "fixed".into()
    }
    fn decide(&mut self, ctx: &TriggerContext, _x: &mut [f64]) -> Result<bool, SimError> {
        Ok(ctx.first || (0..ctx.tau.len()).any(|j| ctx.em(j).abs() >= self.m))
    }
}
