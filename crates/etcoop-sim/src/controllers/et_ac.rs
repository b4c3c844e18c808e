//! **ET-AC** (Xing et al. style; theory §7): a task-space Slotine–Li adaptive controller with
//! the system's regressor, adaptation law and the null-space force loop, written once over
//! [`TaskSpace`]: on the planar system (task `(p_x, p_z, φ)`, the cooperative regressor of
//! [`super::regressor`]) and on a spatial one (task `(p_x, p_z, φ, ϱ)`, the spatial regressor of
//! [`super::spatial_task_space`]). The paper pairs it with Xing's switching threshold
//! (`trigger.kind = "switching"`).
//!
//! ## Interface
//! - inputs: q, q̇, x_o, ẋ_o, F (measurement); x_d, ẋ_d, ẍ_d (reference, required);
//! - output: τ (Σn);
//! - state: `[z_F (3k or 6k), Λ̂ (p), prediction]`, advanced by explicit Euler over dt;
//! - parameters: [`EtAcParams`] (planar), [`SpatialEtAcParams`] (spatial);
//! - trigger signals: `eta_e3 = η s`, `dissipation = Σ K_j s_j²`, `lyapunov = ½ sᵀM̄s`,
//!   `internal_map`, `internal_force_error` (so the Lyapunov rule can be used as well).
//!
//! ## Equations (angles wrapped)
//! `e = x_o − x_d`, `ẋ_r = ẋ_d − λe`, `ẍ_r = ẍ_d − λ(ẋ_o − ẋ_d)`, `s = ẋ_o − ẋ_r`;
//! `q̇_r = ηẋ_r`, `q̈_r = ηẍ_r + η̇ẋ_r`; `τ = ΦΛ̂ − (ηᵀ)⁺w + τ_f` with `Φ` the system's
//! regressor at `(t, q̇_r, q̈_r, ẍ_r)`; `Λ̂̇ = Proj(−ΓΦᵀηs)`, `Λ̂(0)` the belief. The feedback
//! `w` is `K s` on the planar system (K in N·s/m and N·m·s/rad) and `√K M̄ √K s` on a spatial one
//! (K a rate in 1/s for every task coordinate, as the 3-D backstepping laws' inertia weighting).
//! With `V = ½sᵀM̄s + ½Λ̃ᵀΓ⁻¹Λ̃`: `V̇ ≤ −D − (ηs)ᵀ(e_m + δ_d)`, `D = sᵀw ≥ 0` (δ_d: the part of
//! τ_d outside the regressor's span).
use super::adaptation::AdaptationParams;
use super::object_space::{ForceLoop, ForceLoopParams, ObjectSpace};
use super::planar_task_space::PlanarEstimator;
use super::regressor::{RegressorKind, RegressorTerms};
use super::spatial_task_space::{SpatialAdaptationParams, SpatialEstimator, SpatialTaskSpace};
use super::task_space::{Estimator, InitialEstimate, TaskSpace, MAX_TASK_DIM};
use super::{Controller, Measurement, Reference, TriggerSignals};
use crate::error::SimError;
use etcoop_model::algorithms::sr_inverse::SrInverse;
use etcoop_model::spatial::algorithms::reduced_model::TaskChart;
use etcoop_model::spatial::SpatialSystem;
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

/// Parameters of ET-AC on a spatial system (task `(p_x, p_z, φ, ϱ)`, every joint driven). The
/// defaults match the loop rates of the default 3-D proposed law (`λ = 6 s⁻¹`, near
/// `c2 + δc1 = 7 s⁻¹`; `K = c3 = 12 s⁻¹`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpatialEtAcParams {
    /// λ of the reference velocity (per task coordinate), 1/s.
    pub lambda: [f64; 4],
    /// K of the sliding variable (per task coordinate), a rate in 1/s (`w = √K M̄ √K s`).
    pub k: [f64; 4],
    /// The regulated roll ϱ_d, rad.
    pub roll_reference: f64,
    /// Initial estimate Λ̂(0).
    pub initial_estimate: InitialEstimate,
    /// Adaptation law (the same as the 3-D backstepping laws').
    pub adaptation: SpatialAdaptationParams,
    /// Force loop (`desired`: F_Id, 6k; empty = 0).
    pub force: ForceLoopParams,
    /// Extra belief error of this controller (on top of the scenario's `[belief]`).
    pub model_error: f64,
}

impl Default for SpatialEtAcParams {
    fn default() -> Self {
        SpatialEtAcParams {
            lambda: [6.0; 4],
            k: [12.0; 4],
            roll_reference: 0.0,
            initial_estimate: InitialEstimate::Belief,
            adaptation: SpatialAdaptationParams::default(),
            // k_fi·dt must stay well below 1 at the 3-D scenarios' dt = 0.05 s.
            force: ForceLoopParams {
                kfi: 2.0,
                ..ForceLoopParams::default()
            },
            model_error: 0.0,
        }
    }
}

/// How the sliding variable's gain acts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Feedback {
    /// `w = K s` (K in task-space units).
    Task,
    /// `w = √K M̄ √K s` (K a rate).
    Inertia,
}

/// The controller on a task space `T`.
#[derive(Clone, Debug)]
pub struct EtAc<T: TaskSpace = ObjectSpace> {
    lambda: [f64; MAX_TASK_DIM],
    k: [f64; MAX_TASK_DIM],
    feedback: Feedback,
    ts: T,
    est: T::Estimator,
    force: ForceLoop,
    sig: TriggerSignals,
    qd_r: Vec<f64>,
    qdd_r: Vec<f64>,
    tmp: Vec<f64>,
}

fn pad(a: &[f64]) -> [f64; MAX_TASK_DIM] {
    std::array::from_fn(|i| a.get(i).copied().unwrap_or(0.0))
}

impl EtAc<ObjectSpace> {
    /// Build from the belief of a planar system.
    pub fn new(p: EtAcParams, belief: SystemModel) -> Self {
        let os = ObjectSpace::new(belief, p.sr_inverse);
        let est = PlanarEstimator::new(
            &os,
            RegressorKind::Cooperative,
            &p.regressor_terms,
            &p.adaptation,
            InitialEstimate::Belief,
        );
        Self::on(os, est, &p.lambda, &p.k, Feedback::Task, p.force)
    }

    /// The belief-model machinery (for tests and diagnostics).
    pub fn object_space(&self) -> &ObjectSpace {
        &self.ts
    }

    /// The regressor (layout and names of Λ̂).
    pub fn regressor(&self) -> &super::regressor::Regressor {
        &self.est.reg
    }
}

impl EtAc<SpatialTaskSpace> {
    /// Build from the belief of a spatial system.
    pub fn spatial(p: SpatialEtAcParams, belief: SpatialSystem) -> Self {
        let driven = vec![true; belief.n_joints()];
        let mut ts = SpatialTaskSpace::new(belief, TaskChart::XzPitchRoll, driven);
        ts.roll_reference = p.roll_reference;
        let est = SpatialEstimator::new(&ts, &p.adaptation, p.initial_estimate);
        Self::on(ts, est, &p.lambda, &p.k, Feedback::Inertia, p.force)
    }

    /// The belief-model machinery (for tests and diagnostics).
    pub fn task_space(&self) -> &SpatialTaskSpace {
        &self.ts
    }
}

impl<T: TaskSpace> EtAc<T> {
    fn on(
        ts: T,
        est: T::Estimator,
        lambda: &[f64],
        k: &[f64],
        feedback: Feedback,
        force: ForceLoopParams,
    ) -> Self {
        let nj = ts.n_joints();
        EtAc {
            lambda: pad(lambda),
            k: pad(k),
            feedback,
            force: ForceLoop::new(force, nj, ts.n_wrench()),
            sig: ts.signals(),
            est,
            ts,
            qd_r: vec![0.0; nj],
            qdd_r: vec![0.0; nj],
            tmp: vec![0.0; nj],
        }
    }

    fn n_theta(&self) -> usize {
        self.est.theta0().len()
    }
}

impl<T: TaskSpace> Controller for EtAc<T> {
    fn name(&self) -> String {
        "et-ac".into()
    }

    fn state_len(&self) -> usize {
        self.ts.n_wrench() + self.n_theta() + self.est.state_len()
    }

    fn init_state(&mut self, x: &mut [f64]) {
        x.iter_mut().for_each(|v| *v = 0.0);
        let o = self.ts.n_wrench();
        x[o..o + self.n_theta()].copy_from_slice(self.est.theta0());
    }

    fn state_parts(&self) -> Vec<super::StatePart> {
        super::StatePart::layout(&[
            ("z_f", self.ts.n_wrench()),
            ("lambda_hat", self.n_theta()),
            ("prediction", self.est.state_len()),
        ])
    }

    fn signals(&self) -> Option<&TriggerSignals> {
        Some(&self.sig)
    }

    fn estimate_names(&self) -> Vec<String> {
        self.est.names(&self.ts)
    }

    fn estimate_truth(&self, plant: &crate::plant_kind::PlantKind) -> Option<Vec<f64>> {
        self.est.truth(&self.ts, plant)
    }

    fn update(
        &mut self,
        m: &Measurement,
        r: Option<&Reference>,
        x: &mut [f64],
        dt: f64,
        tau: &mut [f64],
    ) -> Result<(), SimError> {
        let r = *super::required_reference(r, || "et-ac".to_string())?;
        self.ts.evaluate(m)?;
        let k3 = self.ts.n_wrench();
        let nj = self.ts.n_joints();
        let md = self.ts.dim();
        let (mut xo, mut xod) = ([0.0; MAX_TASK_DIM], [0.0; MAX_TASK_DIM]);
        self.ts.measured(m, &mut xo, &mut xod);
        let (mut xd, mut vd, mut ad) = (
            [0.0; MAX_TASK_DIM],
            [0.0; MAX_TASK_DIM],
            [0.0; MAX_TASK_DIM],
        );
        self.ts.task_reference(&r, &mut xd, &mut vd, &mut ad);
        let lam = &self.lambda;
        let mut xr_d = [0.0; MAX_TASK_DIM];
        let mut xr_dd = [0.0; MAX_TASK_DIM];
        let mut s = [0.0; MAX_TASK_DIM];
        for i in 0..md {
            let mut e = xo[i] - xd[i];
            if self.ts.is_angle(i) {
                e = wrap_angle(e);
            }
            xr_d[i] = vd[i] - lam[i] * e;
            xr_dd[i] = ad[i] - lam[i] * (xod[i] - vd[i]);
            s[i] = xod[i] - xr_d[i];
        }
        let (xr_d, xr_dd, s) = (&xr_d[..md], &xr_dd[..md], &s[..md]);
        // Reference joint motion and Φ Λ̂.
        self.ts
            .reference_motion(m, xr_d, xr_dd, &mut self.qd_r, &mut self.qdd_r);
        let th_off = k3;
        let nt = self.n_theta();
        self.est
            .fill(&mut self.ts, m, &self.qd_r, &self.qdd_r, xr_dd);
        self.est
            .times(&self.ts, &x[th_off..th_off + nt], &mut tau[..nj]);
        // − (ηᵀ)⁺ w.
        let mut w = [0.0; MAX_TASK_DIM];
        match self.feedback {
            Feedback::Task => {
                for i in 0..md {
                    w[i] = self.k[i] * s[i];
                }
            }
            Feedback::Inertia => {
                let mut u = [0.0; MAX_TASK_DIM];
                for i in 0..md {
                    u[i] = self.k[i].sqrt() * s[i];
                }
                self.ts.mbar_mul(&u[..md], &mut w);
                for i in 0..md {
                    w[i] *= self.k[i].sqrt();
                }
            }
        }
        self.ts.eta_t_pinv_mul(&w[..md], &mut self.tmp);
        for j in 0..nj {
            tau[j] -= self.tmp[j];
        }
        // Trigger signals.
        self.ts.eta_mul(s, &mut self.sig.eta_e3);
        self.sig.dissipation = (0..md).map(|i| w[i] * s[i]).sum();
        self.sig.lyapunov = 0.5 * self.ts.mbar_quadratic(s);
        // Force loop, then Λ̂̇ = Proj(−Γ Φᵀ η s).
        self.force
            .apply(&self.ts, m.wrench, &mut x[..k3], dt, tau, &mut self.sig);
        let (theta, xs) = x[th_off..].split_at_mut(nt);
        self.est.step(&self.ts, m, &self.sig.eta_e3, dt, theta, xs);
        Ok(())
    }
}
