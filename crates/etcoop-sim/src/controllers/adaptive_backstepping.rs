//! The adaptive backstepping family in object space (theory §6–7, docs/theory.md §5): **AB**
//! (traditional, two steps), **AUAB** (state-augmented: integral state ζ) and the **proposed**
//! law (AUAB plus the nonlinear damping term κ‖Φ‖²). All three share the null-space force loop,
//! the regressor, the adaptation law and the gain weighting; the paper's fairness rule (equal
//! shared gains) is kept by using the same parameter struct.
//!
//! ## Interface
//! - inputs: q, q̇, x_o, ẋ_o, F (measurement); x_d, ẋ_d, ẍ_d (reference, required);
//! - output: τ = τ_p + τ_f (Σn);
//! - state: `[ζ (3), z_F (3k), Λ̂ (p)]`, advanced by explicit Euler over dt;
//! - parameters: [`BacksteppingParams`].
//!
//! ## Equations (E = x_d − x_o; angles wrapped)
//! AUAB / proposed: `e1 = ζ`, `α1 = x_d + δc1e1`, `e2 = x_o − α1`, `α2 = ẋ_d + δc1E − c2e2 + e1/δ`,
//! `e3 = ẋ_o − α2`, `α̇2 = ẍ_d + δc1(ẋ_d − ẋ_o) − c2(ẋ_o − ẋ_d − δc1E) + E/δ`, `ζ̇ = E`.
//! AB: `e2 = x_o − x_d`, `α2 = ẋ_d − k1e2`, `e3 = ẋ_o − α2`, `α̇2 = ẍ_d − k1(ẋ_o − ẋ_d)` (k1 = c2).
//! Then `q̇_r = ηα2`, `q̈_r = ηα̇2 + η̇α2`, `τ_p = ΦΛ̂ − (ηᵀ)⁺e2 − k(t) g(e3)` with
//! `k(t) = c3 + min(κ‖Φ‖², damping_max)` (κ = 0 for AB and AUAB), `g(e3) = (ηᵀ)⁺e3` (task
//! weighting) or `ηe3` (the paper's literal joint weighting), Φ the cooperative regressor
//! ([`super::regressor`]) and the projected gradient law `Λ̂̇ = Proj(−ΓΦᵀηe3)`
//! ([`super::adaptation`]).
//! `D = Σc1e1² + Σc2e2² + k(t)(ηe3)ᵀg(e3)` (AB: `Σk1e2² + k2(ηe3)ᵀg(e3)`),
//! `V = e1ᵀe1/(2δ) + ½e2ᵀe2 + ½e3ᵀM̄e3` (AB: without the e1 term; M̄ of the belief). With
//! `V_Λ = V + ½Λ̃ᵀΓ⁻¹Λ̃` the law gives `V̇_Λ ≤ −D − (ηe3)ᵀ(e_m + δ_d)`, δ_d the part of τ_d
//! outside the regressor's span (docs/theory.md §5).
use super::adaptation::{Adaptation, AdaptationParams};
use super::object_space::{v3, ForceLoop, ForceLoopParams, ObjectSpace};
use super::regressor::{Regressor, RegressorKind, RegressorTerms};
use super::{Controller, Measurement, Reference, TriggerSignals};
use crate::error::SimError;
use etcoop_model::algorithms::sr_inverse::SrInverse;
use etcoop_model::{wrap_angle, SystemModel};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Which member of the family.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Variant {
    /// Traditional adaptive backstepping.
    Ab,
    /// State-augmented adaptive backstepping.
    Auab,
    /// AUAB + nonlinear damping (the paper's proposed law).
    Proposed,
}

impl Variant {
    /// Controller name (`ab`, `auab`, `proposed`).
    pub fn name(self) -> &'static str {
        match self {
            Variant::Ab => "ab",
            Variant::Auab => "auab",
            Variant::Proposed => "proposed",
        }
    }
}

/// Gain weighting of the e3 feedback.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Weighting {
    /// `g(e3) = (ηᵀ)⁺e3`: the gain acts in task space (theory §11: needed at dt = 0.01 s).
    Task,
    /// `g(e3) = ηe3`: the paper's literal form.
    Joint,
}

pub use super::task_space::InitialEstimate;

/// Parameters of the backstepping family (the shared gains of the fairness rule). The defaults
/// are etcoop's preset for the paper's plant (docs/theory.md lists each change from the paper's
/// printed gains; the literal set is the built-in scenario `paper-gains`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BacksteppingParams {
    /// c1 (AUAB, proposed).
    pub c1: [f64; 3],
    /// c2 (= k1 of AB), 1/s.
    pub c2: [f64; 3],
    /// c3 (= k2 of AB), N·s/m in task space with the task weighting.
    pub c3: f64,
    /// κ of the nonlinear damping (proposed only).
    pub kappa: f64,
    /// δ > 0 (AUAB, proposed).
    pub delta: f64,
    /// e3 gain weighting.
    pub weighting: Weighting,
    /// Regressor.
    pub regressor: RegressorKind,
    /// Friction and disturbance groups of the cooperative regressor.
    pub regressor_terms: RegressorTerms,
    /// Initial estimate.
    pub initial_estimate: InitialEstimate,
    /// Adaptation law.
    pub adaptation: AdaptationParams,
    /// Force loop.
    pub force: ForceLoopParams,
    /// Singularity-robust inverse (absent: exact inverse).
    pub sr_inverse: Option<SrInverse>,
    /// `‖Φ‖` used in the damping term: Frobenius norm scaled by this factor.
    pub phi_norm_scale: f64,
    /// Extra belief error of this controller: on top of the scenario's `[belief]`, its masses
    /// and inertias are scaled by `1 + model_error`.
    pub model_error: f64,
    /// Upper bound of the nonlinear damping gain κ‖Φ‖² (N·s/m in task space).
    pub damping_max: f64,
}

impl Default for BacksteppingParams {
    fn default() -> Self {
        BacksteppingParams {
            c1: [0.1; 3],
            c2: [8.0; 3],
            c3: 50.0,
            kappa: 0.5,
            delta: 50.0,
            weighting: Weighting::Task,
            regressor: RegressorKind::Cooperative,
            regressor_terms: RegressorTerms::default(),
            initial_estimate: InitialEstimate::Belief,
            adaptation: AdaptationParams::default(),
            force: ForceLoopParams::default(),
            sr_inverse: Some(SrInverse::default()),
            phi_norm_scale: 1.0,
            model_error: 0.0,
            damping_max: 30.0,
        }
    }
}

/// The controller.
#[derive(Clone, Debug)]
pub struct Backstepping {
    /// Which law.
    pub variant: Variant,
    /// Gains.
    pub p: BacksteppingParams,
    os: ObjectSpace,
    reg: Regressor,
    adapt: Adaptation,
    force: ForceLoop,
    theta0: Vec<f64>,
    sig: TriggerSignals,
    qd_r: Vec<f64>,
    qdd_r: Vec<f64>,
    tmp: Vec<f64>,
    tmp2: Vec<f64>,
}

impl Backstepping {
    /// Build from the belief model (`p.regressor_terms.frequency` must be set when the
    /// regressor has harmonics; the scenario compiler fills it from the reference).
    pub fn new(variant: Variant, p: BacksteppingParams, belief: SystemModel) -> Self {
        let os = ObjectSpace::new(belief, p.sr_inverse);
        let nj = os.n_joints();
        let reg = Regressor::new(p.regressor, &p.regressor_terms, &os.belief);
        let belief_params = reg.parameters(&os.belief, None);
        let adapt = Adaptation::new(&p.adaptation, &reg, &belief_params, nj);
        let mut theta0 = match p.initial_estimate {
            InitialEstimate::Belief => belief_params,
            InitialEstimate::Zero => vec![0.0; reg.len()],
        };
        adapt.project(&mut theta0);
        Backstepping {
            variant,
            force: ForceLoop::new(p.force.clone(), nj, os.n_wrench()),
            p,
            sig: super::task_space::TaskSpace::signals(&os),
            reg,
            adapt,
            theta0,
            os,
            qd_r: vec![0.0; nj],
            qdd_r: vec![0.0; nj],
            tmp: vec![0.0; nj],
            tmp2: vec![0.0; nj],
        }
    }

    fn n_theta(&self) -> usize {
        self.theta0.len()
    }

    /// The belief-model machinery (for tests and diagnostics).
    pub fn object_space(&self) -> &ObjectSpace {
        &self.os
    }

    /// The regressor (layout and names of Λ̂).
    pub fn regressor(&self) -> &Regressor {
        &self.reg
    }

    /// The adaptation law (Γ and the projection box).
    pub fn adaptation(&self) -> &Adaptation {
        &self.adapt
    }
}

impl Controller for Backstepping {
    fn name(&self) -> String {
        self.variant.name().into()
    }

    fn state_len(&self) -> usize {
        3 + self.os.n_wrench() + self.n_theta() + self.adapt.state_len()
    }

    fn init_state(&mut self, x: &mut [f64]) {
        x.iter_mut().for_each(|v| *v = 0.0);
        let o = 3 + self.os.n_wrench();
        x[o..o + self.n_theta()].copy_from_slice(&self.theta0);
    }

    fn state_parts(&self) -> Vec<super::StatePart> {
        super::StatePart::layout(&[
            ("zeta", 3),
            ("z_f", self.os.n_wrench()),
            ("lambda_hat", self.n_theta()),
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
        let r = self.os.begin(self.variant.name(), m, r)?;
        let k3 = self.os.n_wrench();
        let nj = self.os.n_joints();
        let p = &self.p;
        let xo = v3(m.xo);
        let xod = v3(m.xod);
        let xd = v3(r.x);
        let vd = v3(r.v);
        let ad = v3(r.a);
        let mut big_e = xd - xo;
        big_e[2] = wrap_angle(big_e[2]);
        let c1 = v3(p.c1);
        let c2 = v3(p.c2);
        let (e1, e2, alpha2, alpha2_dot) = match self.variant {
            Variant::Ab => {
                let e2 = -big_e;
                let a2 = vd - c2.component_mul(&e2);
                let a2d = ad - c2.component_mul(&(xod - vd));
                (Vector3::zeros(), e2, a2, a2d)
            }
            Variant::Auab | Variant::Proposed => {
                let e1 = Vector3::new(x[0], x[1], x[2]);
                let d = p.delta;
                let e2 = -big_e - c1.component_mul(&e1) * d;
                let a1d = vd + c1.component_mul(&big_e) * d;
                let a2 = a1d - c2.component_mul(&e2) + e1 / d;
                let e_dot = vd - xod;
                let e2_dot = xod - a1d;
                let a2d = ad + c1.component_mul(&e_dot) * d - c2.component_mul(&e2_dot) + big_e / d;
                (e1, e2, a2, a2d)
            }
        };
        let e3 = xod - alpha2;
        // Reference joint motion and Φ Λ̂.
        self.os.reference_motion(
            alpha2,
            alpha2_dot,
            m.xod,
            &mut self.qd_r,
            &mut self.qdd_r,
            &mut self.tmp,
        );
        let th_off = 3 + k3;
        self.reg
            .fill(&self.os, m.t, &self.qd_r, &self.qdd_r, alpha2_dot);
        let nt = self.theta0.len();
        self.reg.times(&x[th_off..th_off + nt], &mut tau[..nj]);
        let phi_norm2 = match p.regressor {
            RegressorKind::Cooperative => self.reg.norm_squared(),
            // The paper's scalar reading of ‖Φ‖ for Φ = I.
            RegressorKind::Lumped => 1.0,
        } * p.phi_norm_scale
            * p.phi_norm_scale;
        let kappa = if self.variant == Variant::Proposed {
            p.kappa
        } else {
            0.0
        };
        // Nonlinear damping κ‖Φ‖², saturated at `damping_max`: any positive extra damping keeps
        // V̇ ≤ −D, and the cap keeps the sampled loop inside its stability region (docs/theory.md).
        let k_damp = p.c3 + (kappa * phi_norm2).min(p.damping_max);
        // − (ηᵀ)⁺ e2 − k g(e3)
        self.os.eta_t_pinv_mul(e2, &mut self.tmp);
        match p.weighting {
            Weighting::Task => self.os.eta_t_pinv_mul(e3, &mut self.tmp2),
            Weighting::Joint => self.os.eta_mul(e3, &mut self.tmp2),
        }
        for j in 0..nj {
            tau[j] -= self.tmp[j] + k_damp * self.tmp2[j];
        }
        // η e3, D and V.
        self.os.eta_mul(e3, &mut self.sig.eta_e3);
        let e3_g: f64 = (0..nj).map(|j| self.sig.eta_e3[j] * self.tmp2[j]).sum();
        let d_e1: f64 = (0..3).map(|i| c1[i] * e1[i] * e1[i]).sum();
        let d_e2: f64 = (0..3).map(|i| c2[i] * e2[i] * e2[i]).sum();
        self.sig.dissipation = if self.variant == Variant::Ab {
            d_e2
        } else {
            d_e1 + d_e2
        } + k_damp * e3_g;
        let v1 = if self.variant == Variant::Ab {
            0.0
        } else {
            e1.norm_squared() / (2.0 * p.delta)
        };
        self.sig.lyapunov =
            v1 + 0.5 * e2.norm_squared() + 0.5 * (e3.transpose() * self.os.rd.mbar * e3)[0];
        // Force loop (state slice z_F).
        self.force.apply(
            &self.os,
            m.wrench,
            &mut x[3..3 + k3],
            dt,
            tau,
            &mut self.sig,
        );
        // Adaptation Λ̂̇ = Proj(−Γ(Φᵀ η e3 + ρ P_fᵀ ε)).
        let (theta, xs) = x[th_off..].split_at_mut(nt);
        self.adapt
            .step(&mut self.reg, &self.os, m, &self.sig.eta_e3, dt, theta, xs);
        // ζ̇ = E.
        if self.variant != Variant::Ab {
            for i in 0..3 {
                x[i] += dt * big_e[i];
            }
        }
        Ok(())
    }
}
