//! **ET-AC** (Xing et al. style; theory §7): an object-space Slotine–Li adaptive controller with
//! the shared cooperative regressor, adaptation law and null-space force loop. The paper pairs
//! it with Xing's switching threshold (`trigger.kind = "switching"`).
//!
//! ## Interface
//! - inputs: q, q̇, x_o, ẋ_o, F (measurement); x_d, ẋ_d, ẍ_d (reference, required);
//! - output: τ (Σn);
//! - state: `[z_F (3k), Λ̂ (p)]`, advanced by explicit Euler over dt;
//! - parameters: [`EtAcParams`];
//! - trigger signals: `eta_e3 = η s`, `dissipation = Σ K_j s_j²`, `lyapunov = ½ sᵀM̄s`,
//!   `internal_map`, `internal_force_error` (so the Lyapunov rule can be used as well).
//!
//! ## Equations (angles wrapped)
//! `e = x_o − x_d`, `ẋ_r = ẋ_d − λe`, `ẍ_r = ẍ_d − λ(ẋ_o − ẋ_d)`, `s = ẋ_o − ẋ_r`;
//! `q̇_r = ηẋ_r`, `q̈_r = ηẍ_r + η̇ẋ_r`; `τ = ΦΛ̂ − (ηᵀ)⁺(K s) + τ_f` with `Φ` the cooperative
//! regressor at `(t, q̇_r, q̈_r, ẍ_r)` ([`super::regressor`]); `Λ̂̇ = Proj(−ΓΦᵀηs)`
//! ([`super::adaptation`]), `Λ̂(0)` the belief.
//! With `V = ½sᵀM̄s + ½Λ̃ᵀΓ⁻¹Λ̃`: `V̇ ≤ −sᵀKs − (ηs)ᵀ(e_m + δ_d)` (δ_d: the part of τ_d outside
//! the regressor's span).
use super::adaptation::{Adaptation, AdaptationParams};
use super::object_space::{v3, ForceLoop, ForceLoopParams, ObjectSpace};
use super::regressor::{Regressor, RegressorKind, RegressorTerms};
use super::{Controller, Measurement, Reference, TriggerSignals};
use crate::error::SimError;
use etcoop_model::algorithms::sr_inverse::SrInverse;
use etcoop_model::{wrap_angle, SystemModel};
use serde::{Deserialize, Serialize};

/// Parameters of ET-AC. The defaults match the loop rates of the default proposed law
/// (`λ = 11 s⁻¹`, near `c2 + δc1 = 13 s⁻¹`; `K = c3 + damping_max = 80`; the paper prints no
/// ET-AC gains).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EtAcParams {
    /// λ of the reference velocity (per task axis), 1/s.
    pub lambda: [f64; 3],
    /// K of the sliding variable (per task axis, task-space weighting).
    pub k: [f64; 3],
    /// Friction and disturbance groups of the regressor.
    pub regressor_terms: RegressorTerms,
    /// Adaptation law (the same structure as the backstepping family's).
    pub adaptation: AdaptationParams,
    /// Force loop.
    pub force: ForceLoopParams,
    /// Singularity-robust inverse (absent: exact inverse).
    pub sr_inverse: Option<SrInverse>,
    /// Extra belief error of this controller (on top of the scenario's `[belief]`).
    pub model_error: f64,
}

impl Default for EtAcParams {
    fn default() -> Self {
        EtAcParams {
            lambda: [11.0; 3],
            k: [80.0; 3],
            regressor_terms: RegressorTerms::default(),
            adaptation: AdaptationParams::default(),
            force: ForceLoopParams::default(),
            sr_inverse: Some(SrInverse::default()),
            model_error: 0.0,
        }
    }
}

/// The controller.
#[derive(Clone, Debug)]
pub struct EtAc {
    /// Gains.
    pub p: EtAcParams,
    os: ObjectSpace,
    reg: Regressor,
    adapt: Adaptation,
    force: ForceLoop,
    theta0: Vec<f64>,
    sig: TriggerSignals,
    qd_r: Vec<f64>,
    qdd_r: Vec<f64>,
    tmp: Vec<f64>,
}

impl EtAc {
    /// Build from the belief model.
    pub fn new(p: EtAcParams, belief: SystemModel) -> Self {
        let os = ObjectSpace::new(belief, p.sr_inverse);
        let nj = os.n_joints();
        let reg = Regressor::new(RegressorKind::Cooperative, &p.regressor_terms, &os.belief);
        let mut theta0 = reg.parameters(&os.belief, None);
        let adapt = Adaptation::new(&p.adaptation, &reg, &theta0, nj);
        adapt.project(&mut theta0);
        EtAc {
            force: ForceLoop::new(p.force.clone(), nj, os.n_wrench()),
            p,
            sig: os.signals(),
            reg,
            adapt,
            theta0,
            os,
            qd_r: vec![0.0; nj],
            qdd_r: vec![0.0; nj],
            tmp: vec![0.0; nj],
        }
    }

    /// The belief-model machinery (for tests and diagnostics).
    pub fn object_space(&self) -> &ObjectSpace {
        &self.os
    }

    /// The regressor (layout and names of Λ̂).
    pub fn regressor(&self) -> &Regressor {
        &self.reg
    }
}

impl Controller for EtAc {
    fn name(&self) -> String {
        "et-ac".into()
    }

    fn state_len(&self) -> usize {
        self.os.n_wrench() + self.theta0.len() + self.adapt.state_len()
    }

    fn init_state(&mut self, x: &mut [f64]) {
        x.iter_mut().for_each(|v| *v = 0.0);
        let o = self.os.n_wrench();
        x[o..o + self.theta0.len()].copy_from_slice(&self.theta0);
    }

    fn state_parts(&self) -> Vec<super::StatePart> {
        super::StatePart::layout(&[
            ("z_f", self.os.n_wrench()),
            ("lambda_hat", self.theta0.len()),
            ("prediction", self.adapt.state_len()),
        ])
    }

    fn signals(&self) -> Option<&TriggerSignals> {
        Some(&self.sig)
    }

    fn estimate_names(&self) -> Vec<String> {
        self.reg.names().to_vec()
    }

    fn estimate_truth(&self, plant: &crate::plant_kind::PlantKind) -> Option<Vec<f64>> {
        super::regressor::planar_truth(&self.reg, plant)
    }

    fn update(
        &mut self,
        m: &Measurement,
        r: Option<&Reference>,
        x: &mut [f64],
        dt: f64,
        tau: &mut [f64],
    ) -> Result<(), SimError> {
        let r = self.os.begin("et-ac", m, r)?;
        let k3 = self.os.n_wrench();
        let nj = self.os.n_joints();
        let p = &self.p;
        let xod = v3(m.xod);
        let vd = v3(r.v);
        let mut e = v3(m.xo) - v3(r.x);
        e[2] = wrap_angle(e[2]);
        let lam = v3(p.lambda);
        let xr_d = vd - lam.component_mul(&e);
        let xr_dd = v3(r.a) - lam.component_mul(&(xod - vd));
        let s = xod - xr_d;
        // Reference joint motion and Φ Λ̂.
        self.os.reference_motion(
            xr_d,
            xr_dd,
            m.xod,
            &mut self.qd_r,
            &mut self.qdd_r,
            &mut self.tmp,
        );
        let th_off = k3;
        let nt = self.theta0.len();
        self.reg.fill(&self.os, m.t, &self.qd_r, &self.qdd_r, xr_dd);
        self.reg.times(&x[th_off..th_off + nt], &mut tau[..nj]);
        // − (ηᵀ)⁺ (K s).
        let ks = v3(p.k).component_mul(&s);
        self.os.eta_t_pinv_mul(ks, &mut self.tmp);
        for j in 0..nj {
            tau[j] -= self.tmp[j];
        }
        // Trigger signals.
        self.os.eta_mul(s, &mut self.sig.eta_e3);
        self.sig.dissipation = (0..3).map(|i| p.k[i] * s[i] * s[i]).sum();
        self.sig.lyapunov = 0.5 * (s.transpose() * self.os.rd.mbar * s)[0];
        // Force loop, then Λ̂̇ = Proj(−Γ Φᵀ η s).
        self.force
            .apply(&self.os, m.wrench, &mut x[..k3], dt, tau, &mut self.sig);
        let (theta, xs) = x[th_off..].split_at_mut(nt);
        self.adapt
            .step(&mut self.reg, &self.os, m, &self.sig.eta_e3, dt, theta, xs);
        Ok(())
    }
}
