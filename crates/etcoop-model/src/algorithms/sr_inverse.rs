//! Singularity-robust inverse (theory §9). From the SVD `J = Σ λ_i u_i v_iᵀ`,
//! `J^# = Σ_i w(λ_i) v_i u_iᵀ` with `w(λ) = s(λ)/λ + (1 − s(λ)) λ/(λ² + ς)`, `s = 1` for
//! `λ ≥ λ⁺`, `s = 0` for `λ ≤ λ⁻`, and in between the smooth blend `s = exp(1 − 1/(1 − u²))`,
//! `u = (λ⁺ − λ)/(λ⁺ − λ⁻)`. For `λ_min ≥ λ⁺` it is exactly `J⁻¹`; near a singularity the
//! damped term keeps it bounded by `1/(2√ς)`.
use nalgebra::Matrix3;
use serde::{Deserialize, Serialize};

/// Parameters of the singularity-robust inverse.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SrInverse {
    /// Singular value above which the plain inverse is used.
    pub lambda_plus: f64,
    /// Singular value below which only the damped term is used.
    pub lambda_minus: f64,
    /// Damping `ς` (0 < ς ≪ 1).
    pub damping: f64,
}

impl Default for SrInverse {
    fn default() -> Self {
        SrInverse {
            lambda_plus: 0.02,
            lambda_minus: 0.005,
            damping: 1e-4,
        }
    }
}

impl SrInverse {
    /// Blend `s(λ)`.
    pub fn blend(&self, lambda: f64) -> f64 {
        if lambda >= self.lambda_plus {
            1.0
        } else if lambda <= self.lambda_minus {
            0.0
        } else {
            let u = (self.lambda_plus - lambda) / (self.lambda_plus - self.lambda_minus);
            (1.0 - 1.0 / (1.0 - u * u)).exp()
        }
    }

    /// Weight `w(λ)` replacing `1/λ`.
    pub fn weight(&self, lambda: f64) -> f64 {
        let s = self.blend(lambda);
        let damped = lambda / (lambda * lambda + self.damping);
        if s >= 1.0 {
            1.0 / lambda
        } else if s <= 0.0 {
            damped
        } else {
            s / lambda + (1.0 - s) * damped
        }
    }

    /// `J^#` of a 3 × 3 Jacobian and its smallest singular value. Stack-only.
    pub fn invert3(&self, j: &Matrix3<f64>) -> (Matrix3<f64>, f64) {
        let svd = j.svd(true, true);
        let u = svd.u.expect("u requested");
        let vt = svd.v_t.expect("v_t requested");
        let mut out = Matrix3::zeros();
        let mut smin = f64::INFINITY;
        for i in 0..3 {
            let l = svd.singular_values[i];
            smin = smin.min(l);
            let w = self.weight(l);
            out += vt.row(i).transpose() * u.column(i).transpose() * w;
        }
        (out, smin)
    }
}
