//! The backstepping family on the 3-D chain (theory §12, docs/theory.md §13): **AB**, **AUAB**
//! and the **proposed** law (AUAB + nonlinear damping) in the task coordinates of the chain's
//! motion manifold, with the null-space force loop acting on the 6-D internal part.
//!
//! ## Interface
//! - inputs: q, q̇, the 3-D object state ([`Measurement::spatial`]), F (6k); the reference
//!   `(p_x, p_z, φ)_d` with two derivatives (required); the fourth coordinate (roll ϱ) is
//!   regulated to `roll_reference`;
//! - output: τ (Σn; zero on joints held by local servos in [`SpatialMode::WristServo`]);
//! - state: `[ζ (4), z_F (6k), Λ̂ (p)]`, explicit Euler over dt;
//! - parameters: [`SpatialBacksteppingParams`].
//!
//! ## Equations
//! Task coordinates `ξ = (p_x, p_z, φ, ϱ)` ([`TaskChart::XzPitchRoll`], full mode) or
//! `(p_x, p_z, φ)` ([`TaskChart::XzPitch`], wrist-servo mode: the servos hold joints 1 and 5,
//! the law drives joints 2–4 of each arm). The recursion of [`super::backstepping_steps`]
//! gives `e1, e2, e3, α2, α̇2`; with `q̇_r = ηα2`, `q̈_r = ηα̇2 + η̇α2`, `ν_r = Sα2`,
//! `ν̇_r = Sα̇2 + Ṡα2` ([`SpatialTaskSpace`]):
//! `τ = ΦΛ̂ − (ηᵀ)⁺e2 − k(t) g(e3) + τ_f`, `k(t) = c3 + min(κ‖Φ‖², damping_max)` (κ = 0 for AB
//! and AUAB), `g(e3) = (ηᵀ)⁺M̄e3` (inertia weighting, default: `k` is a rate in 1/s, the same
//! for the object's translation, its pitch and its light roll), `(ηᵀ)⁺e3` (task weighting) or
//! `ηe3` (joint weighting); `τ_f = JᵀP(F_Id + k_fp e_F + k_fi z_F)`, `e_F = F_Id − PF`,
//! `ż_F = e_F`, `P = I − W†W`, so `ηᵀτ_f = SᵀWP(·) = 0`; `Λ̂̇ = Proj(−ΓΦᵀηe3)`.
//! `V = e1ᵀe1/(2δ) + ½e2ᵀe2 + ½e3ᵀM̄e3` (AB without the e1 term),
//! `D = Σc1e1² + Σc2e2² + k (ηe3)ᵀg(e3)`; along the time-triggered law with the true
//! parameters `V̇ ≤ −D − (ηe3)ᵀ(e_m + τ_d)`.
use super::adaptive_backstepping::{InitialEstimate, Variant};
use super::backstepping_steps::{backstepping_steps, StepGains};
use super::object_space::{ForceLoop, ForceLoopParams};
use super::spatial_task_space::{SpatialEstimator, SpatialTaskSpace};
use super::task_space::{Estimator, TaskSpace};
use super::{Controller, Measurement, Reference, StatePart, TriggerSignals};
use crate::error::SimError;
use etcoop_model::spatial::algorithms::reduced_model::TaskChart;
use etcoop_model::spatial::SpatialSystem;
use nalgebra::SVector;
use serde::{Deserialize, Serialize};

/// Which joints the law drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SpatialMode {
    /// The law drives all five joints of each arm; task `(p_x, p_z, φ, ϱ)`.
    #[default]
    Full,
    /// Joints 1 (base) and 5 (roll) of each arm are held by local position servos at the
    /// actuator (`plant.servos`); the law drives joints 2–4, task `(p_x, p_z, φ)`.
    WristServo,
}

/// Gain weighting of the e3 feedback.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SpatialWeighting {
    /// `g(e3) = (ηᵀ)⁺M̄e3`: `k` is a rate (1/s) for every task coordinate.
    #[default]
    Inertia,
    /// `g(e3) = (ηᵀ)⁺e3`: `k` in N·s/m (and N·m·s/rad), the planar default.
    Task,
    /// `g(e3) = ηe3`: the paper's literal form.
    Joint,
}

pub use super::spatial_task_space::SpatialAdaptationParams;

/// Parameters of the 3-D backstepping family (shared gains of the fairness rule).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpatialBacksteppingParams {
    /// Which joints the law drives.
    pub mode: SpatialMode,
    /// c1 per task coordinate `(p_x, p_z, φ, ϱ)`.
    pub c1: [f64; 4],
    /// c2 (= k1 of AB), 1/s.
    pub c2: [f64; 4],
    /// c3 (= k2 of AB); 1/s with the inertia weighting.
    pub c3: f64,
    /// κ of the nonlinear damping (proposed only).
    pub kappa: f64,
    /// Upper bound of κ‖Φ‖².
    pub damping_max: f64,
    /// δ > 0 (AUAB, proposed).
    pub delta: f64,
    /// e3 weighting.
    pub weighting: SpatialWeighting,
    /// The regulated roll ϱ_d, rad (full mode).
    pub roll_reference: f64,
    /// Initial estimate Λ̂(0).
    pub initial_estimate: InitialEstimate,
    /// Adaptation law.
    pub adaptation: SpatialAdaptationParams,
    /// Force loop (`desired`: F_Id, 6k; empty = 0).
    pub force: ForceLoopParams,
    /// Belief error of the arms: masses and inertias × (1 + model_error).
    pub model_error: f64,
    /// Wrist-servo mode: stiffness of the local servos of joint 1 (base) and joint 5 (roll),
    /// N·m/rad.
    pub servo_kp: [f64; 2],
    /// Wrist-servo mode: damping of the local servos, N·m·s/rad.
    pub servo_kd: [f64; 2],
}

impl Default for SpatialBacksteppingParams {
    fn default() -> Self {
        SpatialBacksteppingParams {
            mode: SpatialMode::Full,
            c1: [0.06; 4],
            c2: [4.0; 4],
            c3: 12.0,
            kappa: 1e-4,
            damping_max: 4.0,
            delta: 50.0,
            weighting: SpatialWeighting::Inertia,
            roll_reference: 0.0,
            initial_estimate: InitialEstimate::Belief,
            adaptation: SpatialAdaptationParams::default(),
            // k_fi = 2 (not the planar 20): at dt = 0.05 s a per-sample integrator gain
            // k_fi·dt = 1 makes the internal wrench ring (docs/theory.md §13).
            force: ForceLoopParams {
                kfi: 2.0,
                ..ForceLoopParams::default()
            },
            model_error: 0.0,
            servo_kp: [400.0, 20.0],
            servo_kd: [20.0, 0.5],
        }
    }
}

/// The joints a mode drives (Σn): all, or all but the first and the last of each arm.
pub fn driven_joints(sys: &SpatialSystem, mode: SpatialMode) -> Vec<bool> {
    sys.arms
        .iter()
        .flat_map(|a| {
            let n = a.dof();
            (0..n).map(move |j| mode == SpatialMode::Full || (j != 0 && j + 1 != n))
        })
        .collect()
}

/// The controller.
#[derive(Clone, Debug)]
pub struct SpatialBackstepping {
    /// Which law.
    pub variant: Variant,
    /// Gains.
    pub p: SpatialBacksteppingParams,
    ts: SpatialTaskSpace,
    est: SpatialEstimator,
    force: ForceLoop,
    sig: TriggerSignals,
    qd_r: Vec<f64>,
    qdd_r: Vec<f64>,
    tmp: Vec<f64>,
    tmp2: Vec<f64>,
}

impl SpatialBackstepping {
    /// Build from the controller's belief of the system (in a scenario: the plant scaled by
    /// `[belief]`, e.g. `object_mass = 0` for an unknown payload).
    pub fn new(variant: Variant, p: SpatialBacksteppingParams, belief: SpatialSystem) -> Self {
        let chart = match p.mode {
            SpatialMode::Full => TaskChart::XzPitchRoll,
            SpatialMode::WristServo => TaskChart::XzPitch,
        };
        let driven = driven_joints(&belief, p.mode);
        let ts = SpatialTaskSpace::new(belief, chart, driven);
        let nj = ts.belief.n_joints();
        let k6 = 6 * ts.belief.n_arms();
        let est = SpatialEstimator::new(&ts, &p.adaptation, p.initial_estimate);
        let sig = TaskSpace::signals(&ts);
        SpatialBackstepping {
            variant,
            force: ForceLoop::new(p.force.clone(), nj, k6),
            p,
            ts,
            est,
            sig,
            qd_r: vec![0.0; nj],
            qdd_r: vec![0.0; nj],
            tmp: vec![0.0; nj],
            tmp2: vec![0.0; nj],
        }
    }

    /// The belief-model machinery (for tests and diagnostics).
    pub fn task_space(&self) -> &SpatialTaskSpace {
        &self.ts
    }

    fn n_wrench(&self) -> usize {
        6 * self.ts.belief.n_arms()
    }
}

impl Controller for SpatialBackstepping {
    fn name(&self) -> String {
        self.variant.name().into()
    }

    fn state_len(&self) -> usize {
        4 + self.n_wrench() + self.est.theta0().len()
    }

    fn init_state(&mut self, x: &mut [f64]) {
        x.iter_mut().for_each(|v| *v = 0.0);
        let o = 4 + self.n_wrench();
        x[o..].copy_from_slice(self.est.theta0());
    }

    fn state_parts(&self) -> Vec<StatePart> {
        StatePart::layout(&[
            ("zeta", 4),
            ("z_f", self.n_wrench()),
            ("lambda_hat", self.est.theta0().len()),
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
        let r = super::required_reference(r, || self.name())?;
        self.ts.update(m)?;
        let md = self.ts.dim();
        let nj = tau.len();
        let k6 = self.n_wrench();
        let p = &self.p;
        let sv = |a: [f64; 4]| SVector::<f64, 4>::from_column_slice(&a);
        let gains = StepGains {
            c1: sv(p.c1),
            c2: sv(p.c2),
            delta: p.delta,
        };
        let zeta = SVector::<f64, 4>::from_column_slice(&x[..4]);
        let mut s = backstepping_steps(
            self.variant,
            &gains,
            &zeta,
            &sv(self.ts.xi),
            &sv(self.ts.xi_dot),
            &sv([r.x[0], r.x[1], r.x[2], p.roll_reference]),
            &sv([r.v[0], r.v[1], r.v[2], 0.0]),
            &sv([r.a[0], r.a[1], r.a[2], 0.0]),
            &[false, false, true, true],
        );
        if md == 3 {
            for v in [
                &mut s.big_e,
                &mut s.e1,
                &mut s.e2,
                &mut s.e3,
                &mut s.alpha2,
                &mut s.alpha2_dot,
            ] {
                v[3] = 0.0;
            }
        }
        TaskSpace::reference_motion(
            &mut self.ts,
            m,
            s.alpha2.as_slice(),
            s.alpha2_dot.as_slice(),
            &mut self.qd_r,
            &mut self.qdd_r,
        );
        self.est.fill(
            &mut self.ts,
            m,
            &self.qd_r,
            &self.qdd_r,
            s.alpha2_dot.as_slice(),
        );
        let th_off = 4 + k6;
        self.est.times(&self.ts, &x[th_off..], tau);
        let kappa = if self.variant == Variant::Proposed {
            p.kappa
        } else {
            0.0
        };
        let k_damp = p.c3 + (kappa * self.est.norm_squared(&self.ts)).min(p.damping_max);
        // − (ηᵀ)⁺ e2 − k g(e3)
        self.ts.eta_t_pinv_mul(s.e2.as_slice(), &mut self.tmp);
        match p.weighting {
            SpatialWeighting::Inertia => {
                let me3 = self.ts.mbar_mul(s.e3.as_slice());
                self.ts.eta_t_pinv_mul(&me3, &mut self.tmp2);
            }
            SpatialWeighting::Task => self.ts.eta_t_pinv_mul(s.e3.as_slice(), &mut self.tmp2),
            SpatialWeighting::Joint => self.ts.eta_mul(s.e3.as_slice(), &mut self.tmp2),
        }
        for j in 0..nj {
            tau[j] -= self.tmp[j] + k_damp * self.tmp2[j];
        }
        // η e3, D and V.
        self.ts.eta_mul(s.e3.as_slice(), &mut self.sig.eta_e3);
        let e3_g: f64 = (0..nj).map(|j| self.sig.eta_e3[j] * self.tmp2[j]).sum();
        self.sig.dissipation = s.dissipation12(self.variant, &gains) + k_damp * e3_g;
        let me3 = self.ts.mbar_mul(s.e3.as_slice());
        self.sig.lyapunov = s.lyapunov12(self.variant, &gains)
            + 0.5 * (0..md).map(|i| s.e3[i] * me3[i]).sum::<f64>();
        // Force loop on the internal wrenches (state slice z_F).
        self.force.apply(
            &self.ts,
            m.wrench,
            &mut x[4..4 + k6],
            dt,
            tau,
            &mut self.sig,
        );
        // Adaptation Λ̂̇ = Proj(−Γ Φᵀ η e3).
        let nt = self.est.theta0().len();
        let (theta, xs) = x[th_off..].split_at_mut(nt);
        self.est.step(&self.ts, m, &self.sig.eta_e3, dt, theta, xs);
        // ζ̇ = E.
        if self.variant != Variant::Ab {
            for i in 0..md {
                x[i] += dt * s.big_e[i];
            }
        }
        Ok(())
    }
}
