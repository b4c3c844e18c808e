//! The proposed Lyapunov-based rule (theory §8). Along the time-triggered law
//! `V̇ ≤ −D(e) − (ηe3)ᵀ(e_m + τ_d)`; keeping `|(ηe3)ᵀe_m| < ξD + ε` preserves the fraction
//! `(1 − ξ)` of the dissipation between events: `V̇ ≤ −(1 − ξ)D + ε − (ηe3)ᵀτ_d`.
//! Transmit at the first sample where `ψ = |(ηe3)ᵀe_m| − ξD − ε ≥ 0`. The conservative
//! Cauchy–Schwarz variant uses `‖ηe3‖‖e_m‖`. `(ηe3)ᵀe_m` cannot see the part of `e_m` that only
//! squeezes the object (`ηᵀ` annihilates it), so a companion condition bounds the internal
//! wrench the held torque error causes: transmit also when
//! `‖(I − W†W)J⁻ᵀe_m‖ ≥ ξ_F‖e_F‖ + ε_F` (disabled with `internal_force = false`).
use super::{TriggerContext, TriggerRule};
use crate::error::SimError;
use serde::{Deserialize, Serialize};

/// Parameters of the Lyapunov rule.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LyapunovParams {
    /// ξ ∈ (0, 1): share of the dissipation the ET error may use.
    pub xi: f64,
    /// ε ≥ 0: floor (N·m·m/s) that also bounds the inter-event time away from zero.
    pub epsilon: f64,
    /// Use `‖ηe3‖‖e_m‖` (conservative) instead of `|(ηe3)ᵀe_m|`.
    pub cauchy_schwarz: bool,
    /// ξ_F ≥ 0 of the internal-force companion.
    pub xi_f: f64,
    /// ε_F ≥ 0 of the companion, N.
    pub epsilon_f: f64,
    /// Use the internal-force companion (default true).
    pub internal_force: bool,
}

impl Default for LyapunovParams {
    fn default() -> Self {
        LyapunovParams {
            xi: 0.9,
            epsilon: 1e-3,
            cauchy_schwarz: true,
            xi_f: 0.3,
            epsilon_f: 0.5,
            internal_force: true,
        }
    }
}

/// The Lyapunov rule.
#[derive(Clone, Debug)]
pub struct Lyapunov {
    /// Parameters.
    pub p: LyapunovParams,
    fi: Vec<f64>,
}

impl Lyapunov {
    /// New rule.
    pub fn new(p: LyapunovParams) -> Self {
        Lyapunov { p, fi: Vec::new() }
    }
}

/// `|(ηe3)ᵀe_m|` (or `‖ηe3‖‖e_m‖`) for a context.
pub fn lyapunov_term(ctx: &TriggerContext, eta_e3: &[f64], cauchy_schwarz: bool) -> f64 {
    if cauchy_schwarz {
        let a = eta_e3.iter().map(|v| v * v).sum::<f64>().sqrt();
        a * ctx.em_norm()
    } else {
        eta_e3
            .iter()
            .enumerate()
            .map(|(j, v)| v * ctx.em(j))
            .sum::<f64>()
            .abs()
    }
}

/// `‖(I − W†W)J⁻ᵀe_m‖` with the controller's map, using `buf` as scratch.
pub fn internal_term(
    ctx: &TriggerContext,
    map: &nalgebra::DMatrix<f64>,
    buf: &mut Vec<f64>,
) -> f64 {
    buf.resize(map.nrows(), 0.0);
    for (r, b) in buf.iter_mut().enumerate() {
        *b = (0..map.ncols()).map(|c| map[(r, c)] * ctx.em(c)).sum();
    }
    buf.iter().map(|v| v * v).sum::<f64>().sqrt()
}

impl TriggerRule for Lyapunov {
    fn name(&self) -> String {
        "lyapunov".into()
    }
    fn decide(&mut self, ctx: &TriggerContext, _x: &mut [f64]) -> Result<bool, SimError> {
        if ctx.first {
            return Ok(true);
        }
        let s = ctx.need_signals("lyapunov")?;
        let psi = lyapunov_term(ctx, &s.eta_e3, self.p.cauchy_schwarz)
            - self.p.xi * s.dissipation
            - self.p.epsilon;
        if psi >= 0.0 {
            return Ok(true);
        }
        if self.p.internal_force && s.internal_map.nrows() > 0 {
            let fi = internal_term(ctx, &s.internal_map, &mut self.fi);
            if fi >= self.p.xi_f * s.internal_force_error + self.p.epsilon_f {
                return Ok(true);
            }
        }
        Ok(false)
    }
}
