//! The ET-SMC rule (Kumari et al.): per arm i, transmit when the joint-space state error has
//! moved since the last event by `‖x̃_i(t_j) − x̃_i(t)‖ ≥ σ_i`, with `σ_i = ρ_i β_i / L_i`
//! (ρ_i ∈ (0, 1) the share of the switching gain β_i the event error may consume, L_i the
//! Lipschitz constant of the closed loop; see docs/theory.md for the derivation).
//! State: `x̃` at the last event (stacked, 2·Σn).
use super::{TriggerContext, TriggerRule};
use crate::error::SimError;

/// State-error rule.
#[derive(Clone, Debug)]
pub struct StateError {
    /// Threshold per arm, σ_i.
    pub sigma: Vec<f64>,
    /// Joints per arm.
    pub dofs: Vec<usize>,
}

impl TriggerRule for StateError {
    fn name(&self) -> String {
        "state-error".into()
    }
    fn state_len(&self) -> usize {
        2 * self.dofs.iter().sum::<usize>()
    }
    fn decide(&mut self, ctx: &TriggerContext, x: &mut [f64]) -> Result<bool, SimError> {
        if ctx.first {
            return Ok(true);
        }
        let s = ctx.need_signals("state-error")?;
        if s.state_error.len() != x.len() {
            return Err(SimError::Config("trigger `state-error` needs a controller that exposes the joint state error (et-smc)".into()));
        }
        let mut o = 0;
        for (i, &n) in self.dofs.iter().enumerate() {
            let d2: f64 = (o..o + 2 * n)
                .map(|j| (s.state_error[j] - x[j]).powi(2))
                .sum();
            if d2.sqrt() >= self.sigma[i] {
                return Ok(true);
            }
            o += 2 * n;
        }
        Ok(false)
    }
    fn on_sent(&mut self, ctx: &TriggerContext, x: &mut [f64]) {
        if let Some(s) = ctx.signals {
            if s.state_error.len() == x.len() {
                x.copy_from_slice(&s.state_error);
            }
        }
    }
}
