//! Relative threshold: transmit when `|e_m,j| ≥ δ|τ̄_j| + m1` for some joint j (0 < δ < 1).
use super::{TriggerContext, TriggerRule};
use crate::error::SimError;

/// Relative-threshold rule.
#[derive(Clone, Debug)]
pub struct Relative {
    /// δ ∈ (0, 1).
    pub delta: f64,
    /// m1 > 0, N·m.
    pub m1: f64,
}

impl TriggerRule for Relative {
    fn name(&self) -> String {
        "relative".into()
    }
    fn decide(&mut self, ctx: &TriggerContext, _x: &mut [f64]) -> Result<bool, SimError> {
        Ok(ctx.first
            || (0..ctx.tau.len())
                .any(|j| ctx.em(j).abs() >= self.delta * ctx.tau_sent[j].abs() + self.m1))
    }
}
