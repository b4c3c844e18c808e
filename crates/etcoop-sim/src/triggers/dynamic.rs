//! Dynamic event triggering (Girard, IEEE TAC 2015) on the Lyapunov slack (theory §8):
//! `s = ξD + ε − |(ηe3)ᵀe_m|` (the static rule fires when `s ≤ 0`), internal state
//! `ν̇ = −λν + s` (explicit Euler over dt, ν(0) = ν0 ≥ 0), transmit when `ν + θ s < 0`.
//! The internal-force companion of the static rule applies unchanged.
use super::lyapunov::{internal_term, lyapunov_term, LyapunovParams};
use super::{TriggerContext, TriggerRule};
use crate::error::SimError;
use serde::{Deserialize, Serialize};

/// Parameters of the dynamic rule.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DynamicParams {
    /// The static rule's parameters (ξ, ε, form, companion).
    #[serde(flatten)]
    pub base: LyapunovParams,
    /// λ_ν > 0, 1/s.
    pub lambda: f64,
    /// θ > 0.
    pub theta: f64,
    /// ν(0) ≥ 0.
    pub nu0: f64,
}

impl Default for DynamicParams {
    fn default() -> Self {
        DynamicParams {
            base: LyapunovParams::default(),
            lambda: 10.0,
            theta: 1.0,
            nu0: 0.0,
        }
    }
}

/// The dynamic rule. State: `[ν]`.
#[derive(Clone, Debug)]
pub struct Dynamic {
    /// Parameters.
    pub p: DynamicParams,
    buf: Vec<f64>,
}

impl Dynamic {
    /// New rule.
    pub fn new(p: DynamicParams) -> Self {
        Dynamic { p, buf: Vec::new() }
    }
}

impl TriggerRule for Dynamic {
    fn name(&self) -> String {
        "dynamic".into()
    }
    fn state_len(&self) -> usize {
        1
    }
    fn decide(&mut self, ctx: &TriggerContext, x: &mut [f64]) -> Result<bool, SimError> {
        if ctx.first {
            x[0] = self.p.nu0;
            return Ok(true);
        }
        let s_sig = ctx.need_signals("dynamic")?;
        let b = &self.p.base;
        let s = b.xi * s_sig.dissipation + b.epsilon
            - lyapunov_term(ctx, &s_sig.eta_e3, b.cauchy_schwarz);
        let fire = x[0] + self.p.theta * s < 0.0;
        x[0] = (x[0] + ctx.dt * (-self.p.lambda * x[0] + s)).max(0.0);
        if fire {
            return Ok(true);
        }
        if b.internal_force && s_sig.internal_map.nrows() > 0 {
            let fi = internal_term(ctx, &s_sig.internal_map, &mut self.buf);
            if fi >= b.xi_f * s_sig.internal_force_error + b.epsilon_f {
                return Ok(true);
            }
        }
        Ok(false)
    }
}
