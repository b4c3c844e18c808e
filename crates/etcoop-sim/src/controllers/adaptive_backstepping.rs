//! The adaptive backstepping family in object space (theory §6–7): **AB** (traditional, two
//! steps), **AUAB** (state-augmented: integral state ζ) and the **proposed** law (AUAB plus the
//! nonlinear damping term κ‖Φ‖²). All three share the null-space force loop, the regressor, the
//! adaptation law and the gain weighting; the paper's fairness rule (equal shared gains) is kept
//! by using the same parameter struct.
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
//! Then `q̇_r = ηα2`, `q̈_r = ηα̇2 + η̇α2`, `τ_p = ΦΛ̂ − (ηᵀ)⁺e2 − (c3 + κ‖Φ‖²)g(e3)` (κ = 0 for AB
//! and AUAB), `g(e3) = (ηᵀ)⁺e3` (task weighting) or `ηe3` (the paper's literal joint weighting),
//! `Λ̂̇ = −ΩΦᵀηe3 / (1 + ν‖Φ‖²‖η‖²)` (ν = 1 when normalised) with projection onto
//! `[(1 − b)Λ_0, (1 + b)Λ_0]` (cooperative regressor) or `|Λ̂_j| ≤ b` (lumped).
//! `D = Σc1e1² + Σc2e2² + (c3 + κ‖Φ‖²)(ηe3)ᵀg(e3)` (AB: `Σk1e2² + k2(ηe3)ᵀg(e3)`),
//! `V = e1ᵀe1/(2δ) + ½e2ᵀe2 + ½e3ᵀM̄e3` (AB: without the e1 term).
use super::object_space::{force_loop, ForceLoopParams, ObjectSpace};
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

/// Gain weighting of the e3 feedback.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Weighting {
    /// `g(e3) = (ηᵀ)⁺e3`: the gain acts in task space (theory §11: needed at dt = 0.01 s).
    Task,
    /// `g(e3) = ηe3`: the paper's literal form.
    Joint,
}

/// Regressor choice.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RegressorKind {
    /// Slotine–Li arms + object columns (physical parameters).
    Cooperative,
    /// `Φ = I` (one lumped torque estimate per joint, the paper's Ω = 6500 I6 reading).
    Lumped,
}

/// Initial parameter estimate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InitialEstimate {
    /// The controller's belief of the physical parameters.
    Belief,
    /// Zero (the paper's Λ̂(0) = 0).
    Zero,
}

/// Adaptation law parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AdaptationParams {
    /// Ω (scalar times identity); 0 switches adaptation off.
    pub gain: f64,
    /// Divide the gradient by `1 + ‖Φ‖²‖η‖²`.
    pub normalised: bool,
    /// Projection bound b (relative band for the cooperative regressor, absolute for lumped).
    pub bound: f64,
}

impl Default for AdaptationParams {
    fn default() -> Self {
        AdaptationParams {
            gain: 1.0,
            normalised: true,
            bound: 0.5,
        }
    }
}

/// Parameters of the backstepping family (the shared gains of the fairness rule). The defaults
/// are etcoop's tuned preset for the paper's plant (docs/theory.md lists each change from the
/// paper's printed gains; the literal set is the built-in scenario `paper-gains`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BacksteppingParams {
    /// c1 (AUAB, proposed).
    pub c1: [f64; 3],
    /// c2 (= k1 of AB).
    pub c2: [f64; 3],
    /// c3 (= k2 of AB).
    pub c3: f64,
    /// κ of the nonlinear damping (proposed only).
    pub kappa: f64,
    /// δ > 0 (AUAB, proposed).
    pub delta: f64,
    /// e3 gain weighting.
    pub weighting: Weighting,
    /// Regressor.
    pub regressor: RegressorKind,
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
    /// Belief error: the controller's masses and inertias are the plant's × (1 + model_error).
    pub model_error: f64,
    /// Upper bound of the nonlinear damping gain κ‖Φ‖² (N·s/m in task space).
    pub damping_max: f64,
}

impl Default for BacksteppingParams {
    fn default() -> Self {
        BacksteppingParams {
            c1: [0.1; 3],
            c2: [30.0; 3],
            c3: 200.0,
            kappa: 0.5,
            delta: 50.0,
            weighting: Weighting::Task,
            regressor: RegressorKind::Cooperative,
            initial_estimate: InitialEstimate::Belief,
            adaptation: AdaptationParams::default(),
            force: ForceLoopParams::default(),
            sr_inverse: Some(SrInverse::default()),
            phi_norm_scale: 1.0,
            model_error: 0.0,
            damping_max: 100.0,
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
    theta0: Vec<f64>,
    /// Belief parameters: the centre of the projection band (cooperative regressor).
    belief_params: Vec<f64>,
    sig: TriggerSignals,
    qd_r: Vec<f64>,
    qdd_r: Vec<f64>,
    tmp: Vec<f64>,
    tmp2: Vec<f64>,
    tau_f: Vec<f64>,
    s3k: Vec<f64>,
    s3k2: Vec<f64>,
    grad: Vec<f64>,
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

impl Backstepping {
    /// Build from the belief model.
    pub fn new(variant: Variant, p: BacksteppingParams, belief: SystemModel) -> Self {
        let os = ObjectSpace::new(belief, p.sr_inverse);
        let nj = os.belief.n_joints();
        let k3 = 3 * os.belief.n_arms();
        let theta0 = match p.regressor {
            RegressorKind::Cooperative => match p.initial_estimate {
                InitialEstimate::Belief => os.belief_parameters(),
                InitialEstimate::Zero => vec![0.0; os.n_params],
            },
            RegressorKind::Lumped => vec![0.0; nj],
        };
        let sig = TriggerSignals {
            eta_e3: vec![0.0; nj],
            internal_map: nalgebra::DMatrix::zeros(k3, nj),
            ..Default::default()
        };
        Backstepping {
            variant,
            p,
            grad: vec![0.0; theta0.len()],
            belief_params: os.belief_parameters(),
            theta0,
            os,
            sig,
            qd_r: vec![0.0; nj],
            qdd_r: vec![0.0; nj],
            tmp: vec![0.0; nj],
            tmp2: vec![0.0; nj],
            tau_f: vec![0.0; nj],
            s3k: vec![0.0; k3],
            s3k2: vec![0.0; k3],
        }
    }

    fn n_theta(&self) -> usize {
        self.theta0.len()
    }

    /// The belief-model machinery (for tests and diagnostics).
    pub fn object_space(&self) -> &ObjectSpace {
        &self.os
    }
}

impl Controller for Backstepping {
    fn name(&self) -> String {
        match self.variant {
            Variant::Ab => "ab",
            Variant::Auab => "auab",
            Variant::Proposed => "proposed",
        }
        .into()
    }

    fn state_len(&self) -> usize {
        3 + 3 * self.os.belief.n_arms() + self.n_theta()
    }

    fn init_state(&mut self, x: &mut [f64]) {
        x.iter_mut().for_each(|v| *v = 0.0);
        let o = 3 + 3 * self.os.belief.n_arms();
        x[o..].copy_from_slice(&self.theta0);
    }

    fn state_parts(&self) -> Vec<super::StatePart> {
        super::StatePart::layout(&[
            ("zeta", 3),
            ("z_f", 3 * self.os.belief.n_arms()),
            ("lambda_hat", self.n_theta()),
        ])
    }

    fn signals(&self) -> Option<&TriggerSignals> {
        Some(&self.sig)
    }

    fn update(
        &mut self,
        m: &Measurement,
        r: Option<&Reference>,
        x: &mut [f64],
        dt: f64,
        tau: &mut [f64],
    ) -> Result<(), SimError> {
        let r = r.ok_or_else(|| {
            SimError::Config(format!(
                "controller `{}` needs a reference trajectory",
                self.name()
            ))
        })?;
        let k3 = 3 * self.os.belief.n_arms();
        let nj = self.os.belief.n_joints();
        self.os.update(m.q, m.qd, m.xo, m.xod)?;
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
        // Reference joint motion.
        self.os.reference_motion(
            alpha2,
            alpha2_dot,
            m.xod,
            &mut self.qd_r,
            &mut self.qdd_r,
            &mut self.tmp,
        );
        let th_off = 3 + k3;
        // Φ Λ̂ and ‖Φ‖².
        let phi_norm2 = match p.regressor {
            RegressorKind::Cooperative => {
                self.os.regressor(&self.qd_r, &self.qdd_r, alpha2_dot);
                self.os.phi_times(&x[th_off..], &mut tau[..nj]);
                self.os.phi.norm_squared() * p.phi_norm_scale * p.phi_norm_scale
            }
            RegressorKind::Lumped => {
                tau[..nj].copy_from_slice(&x[th_off..th_off + nj]);
                p.phi_norm_scale * p.phi_norm_scale
            }
        };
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
        // η e3 and D.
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
        // Force loop.
        let ef = {
            let (z, _) = x[3..].split_at_mut(k3);
            force_loop(
                &self.os,
                &p.force,
                m.wrench,
                z,
                dt,
                &mut self.s3k,
                &mut self.s3k2,
                &mut self.tau_f,
            )
        };
        for j in 0..nj {
            tau[j] += self.tau_f[j];
        }
        self.sig.internal_force_error = ef;
        self.sig.internal_map.copy_from(&self.os.internal_map);
        // Adaptation Λ̂̇ = −Ω Φᵀ η e3 / (1 + ‖Φ‖²‖η‖²), projected.
        let a = &p.adaptation;
        if a.gain > 0.0 {
            match p.regressor {
                RegressorKind::Cooperative => self.os.adapt_cooperative(
                    &mut x[th_off..],
                    &self.belief_params,
                    &self.sig.eta_e3,
                    a.gain,
                    a.normalised,
                    a.bound,
                    dt,
                    &mut self.grad,
                ),
                RegressorKind::Lumped => {
                    let norm = if a.normalised {
                        1.0 + self.os.rd.eta.norm_squared()
                    } else {
                        1.0
                    };
                    for c in 0..nj {
                        let th = x[th_off + c] - dt * a.gain * self.sig.eta_e3[c] / norm;
                        x[th_off + c] = th.clamp(-a.bound, a.bound);
                    }
                }
            }
        }
        // ζ̇ = E.
        if self.variant != Variant::Ab {
            for i in 0..3 {
                x[i] += dt * big_e[i];
            }
        }
        Ok(())
    }
}
