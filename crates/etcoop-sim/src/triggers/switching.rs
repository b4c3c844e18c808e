//! Switching threshold (Xing et al., IEEE TAC 2017): per joint, the relative rule
//! `|e_m,j| ≥ δ|τ̄_j| + m1` while the control is small (`|τ̄_j| < D`), and the fixed rule
//! `|e_m,j| ≥ m2` when it is large (`|τ̄_j| ≥ D`). The branch direction matters: a relative
//! threshold grows with |τ̄|, so for large controls it would allow a large absolute error; the
//! fixed branch caps it.
use super::{TriggerContext, TriggerRule};
use crate::error::SimError;

/// Switching-threshold rule.
#[derive(Clone, Debug)]
pub struct Switching {
    /// δ ∈ (0, 1).
    pub delta: f64,
    /// m1 > 0, N·m.
    pub m1: f64,
    /// m2 > 0, N·m.
    pub m2: f64,
    /// Switching level D, N·m.
    pub level: f64,
}

impl TriggerRule for Switching {
    fn name(&self) -> String {
        "switching".into()
    }
    fn decide(&mut self, ctx: &TriggerContext, _x: &mut [f64]) -> Result<bool, SimError> {
        if ctx.first {
            return Ok(true);
        }
        Ok((0..ctx.tau.len()).any(|j| {
            let held = ctx.tau_sent[j].abs();
            let e = ctx.em(j).abs();
            if held < self.level {
                e >= self.delta * held + self.m1
            } else {
                e >= self.m2
            }
        }))
    }
}
