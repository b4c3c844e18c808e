//! The error recursion of the backstepping family (theory §6–7), for any task dimension `N`:
//! given the measured task state `(x, ẋ)`, the reference `(x_d, ẋ_d, ẍ_d)` and the integral
//! state `ζ`, the errors `e1, e2, e3`, the virtual controls `α2, α̇2` and `E = x_d − x`
//! (angles wrapped).
//!
//! AUAB / proposed: `e1 = ζ`, `α1 = x_d + δc1e1`, `e2 = x − α1`, `α2 = ẋ_d + δc1E − c2e2 + e1/δ`,
//! `e3 = ẋ − α2`, `α̇2 = ẍ_d + δc1(ẋ_d − ẋ) − c2(ẋ − ẋ_d − δc1E) + E/δ`, `ζ̇ = E`.
//! AB: `e1 = 0`, `e2 = x − x_d`, `α2 = ẋ_d − c2e2`, `α̇2 = ẍ_d − c2(ẋ − ẋ_d)`.
//! With them `V2 = e1ᵀe1/(2δ) + ½e2ᵀe2` has `V̇2 = −Σc1e1² − Σc2e2² + e2ᵀe3` (AB: no e1 terms).
use super::adaptive_backstepping::Variant;
use etcoop_model::wrap_angle;
use nalgebra::SVector;

/// Errors and virtual controls of one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Steps<const N: usize> {
    /// `E = x_d − x` (angles wrapped).
    pub big_e: SVector<f64, N>,
    /// `e1 = ζ` (zero for AB).
    pub e1: SVector<f64, N>,
    /// `e2`.
    pub e2: SVector<f64, N>,
    /// `e3 = ẋ − α2`.
    pub e3: SVector<f64, N>,
    /// `α2`.
    pub alpha2: SVector<f64, N>,
    /// `α̇2`.
    pub alpha2_dot: SVector<f64, N>,
}

/// Gains of the recursion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepGains<const N: usize> {
    /// c1 (AUAB, proposed).
    pub c1: SVector<f64, N>,
    /// c2 (= k1 of AB).
    pub c2: SVector<f64, N>,
    /// δ > 0.
    pub delta: f64,
}

/// The recursion; `angle[i]` marks coordinates whose error is wrapped to (−π, π].
#[allow(clippy::too_many_arguments)]
pub fn backstepping_steps<const N: usize>(
    variant: Variant,
    g: &StepGains<N>,
    zeta: &SVector<f64, N>,
    x: &SVector<f64, N>,
    xd: &SVector<f64, N>,
    x_ref: &SVector<f64, N>,
    v_ref: &SVector<f64, N>,
    a_ref: &SVector<f64, N>,
    angle: &[bool; N],
) -> Steps<N> {
    let mut big_e = x_ref - x;
    for i in 0..N {
        if angle[i] {
            big_e[i] = wrap_angle(big_e[i]);
        }
    }
    let (e1, e2, alpha2, alpha2_dot) = match variant {
        Variant::Ab => {
            let e2 = -big_e;
            let a2 = v_ref - g.c2.component_mul(&e2);
            let a2d = a_ref - g.c2.component_mul(&(xd - v_ref));
            (SVector::zeros(), e2, a2, a2d)
        }
        Variant::Auab | Variant::Proposed => {
            let e1 = *zeta;
            let d = g.delta;
            let e2 = -big_e - g.c1.component_mul(&e1) * d;
            let a1d = v_ref + g.c1.component_mul(&big_e) * d;
            let a2 = a1d - g.c2.component_mul(&e2) + e1 / d;
            let e_dot = v_ref - xd;
            let e2_dot = xd - a1d;
            let a2d =
                a_ref + g.c1.component_mul(&e_dot) * d - g.c2.component_mul(&e2_dot) + big_e / d;
            (e1, e2, a2, a2d)
        }
    };
    Steps {
        big_e,
        e1,
        e2,
        e3: xd - alpha2,
        alpha2,
        alpha2_dot,
    }
}

impl<const N: usize> Steps<N> {
    /// `Σc1e1² + Σc2e2²` (AB: `Σk1e2²`), the dissipation of the first two steps.
    pub fn dissipation12(&self, variant: Variant, g: &StepGains<N>) -> f64 {
        let d2: f64 = (0..N).map(|i| g.c2[i] * self.e2[i] * self.e2[i]).sum();
        if variant == Variant::Ab {
            d2
        } else {
            d2 + (0..N)
                .map(|i| g.c1[i] * self.e1[i] * self.e1[i])
                .sum::<f64>()
        }
    }

    /// `V2 = e1ᵀe1/(2δ) + ½e2ᵀe2` (AB: `½e2ᵀe2`).
    pub fn lyapunov12(&self, variant: Variant, g: &StepGains<N>) -> f64 {
        let v1 = if variant == Variant::Ab {
            0.0
        } else {
            self.e1.norm_squared() / (2.0 * g.delta)
        };
        v1 + 0.5 * self.e2.norm_squared()
    }
}
