//! Event-triggering rules: one per file behind the small [`TriggerRule`] trait (theory §8).
//! At every controller sample the loop asks the rule whether to transmit the freshly computed
//! torque `τ_a(t_k)`; the actuator otherwise keeps the last value it received.
//!
//! Interface: inputs [`TriggerContext`] (τ_a, the last transmitted τ̄, the controller's
//! [`TriggerSignals`]); state: a flat vector owned by the loop (e.g. the dynamic rule's ν, the
//! ET-SMC rule's state at the last event); output: transmit or not. The measurement error is
//! `e_m = τ_a − τ̄` with τ̄ the command the actuator applies (default, the paper's Remark 1) or
//! the last transmitted one (`trigger_reference = "sent"`); see `config::TriggerReference`.
//!
//! | rule | file | fires when |
//! |---|---|---|
//! | time-triggered | `time_triggered.rs` | every sample |
//! | Lyapunov (proposed) | `lyapunov.rs` | `|(ηe3)ᵀe_m| ≥ ξD + ε` (or Cauchy–Schwarz form), or the internal-force companion |
//! | dynamic (Girard) | `dynamic.rs` | `ν + θ s < 0` with `s = ξD + ε − |(ηe3)ᵀe_m|`, `ν̇ = −λν + s` |
//! | fixed threshold | `fixed.rs` | `|e_m,j| ≥ m` for some j |
//! | relative threshold | `relative.rs` | `|e_m,j| ≥ δ|τ̄_j| + m1` |
//! | switching threshold (Xing) | `switching.rs` | relative while `|τ̄_j| < D`, fixed `|e_m,j| ≥ m2` otherwise |
//! | state error (ET-SMC) | `state_error.rs` | `‖x̃_i(t_j) − x̃_i(t)‖ ≥ σ_i` for some arm |
pub mod dynamic;
pub mod fixed;
pub mod lyapunov;
pub mod relative;
pub mod state_error;
pub mod switching;
pub mod time_triggered;

use crate::controllers::TriggerSignals;
use crate::error::SimError;

/// What a rule sees at a sample instant.
#[derive(Clone, Copy, Debug)]
pub struct TriggerContext<'a> {
    /// Sample time, s.
    pub t: f64,
    /// Sample period, s.
    pub dt: f64,
    /// Freshly computed command τ_a(t_k) (Σn).
    pub tau: &'a [f64],
    /// The reference command τ̄ (Σn): applied by the actuator, or last transmitted.
    pub tau_sent: &'a [f64],
    /// Controller signals, if it exposes them.
    pub signals: Option<&'a TriggerSignals>,
    /// Nothing has been transmitted yet (the first sample always transmits).
    pub first: bool,
}

impl TriggerContext<'_> {
    /// `e_m,j = τ_a,j − τ̄_j`.
    pub fn em(&self, j: usize) -> f64 {
        self.tau[j] - self.tau_sent[j]
    }

    /// `‖e_m‖`.
    pub fn em_norm(&self) -> f64 {
        (0..self.tau.len())
            .map(|j| self.em(j).powi(2))
            .sum::<f64>()
            .sqrt()
    }

    /// The controller signals, or an error naming the rule that needs them.
    pub fn need_signals(&self, rule: &str) -> Result<&TriggerSignals, SimError> {
        self.signals.ok_or_else(|| {
            SimError::Config(format!("trigger `{rule}` needs a controller that exposes its Lyapunov signals (proposed, ab, auab)"))
        })
    }
}

/// An event-triggering rule.
pub trait TriggerRule: Send {
    /// Name for reports.
    fn name(&self) -> String;
    /// Length of the rule's state vector.
    fn state_len(&self) -> usize {
        0
    }
    /// Transmit at this sample? `x` is the rule's state (advance it by `ctx.dt` if it has
    /// dynamics).
    fn decide(&mut self, ctx: &TriggerContext, x: &mut [f64]) -> Result<bool, SimError>;
    /// Called after a transmission at this sample.
    fn on_sent(&mut self, _ctx: &TriggerContext, _x: &mut [f64]) {}
}
