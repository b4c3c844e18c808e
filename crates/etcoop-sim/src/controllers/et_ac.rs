//! **ET-AC** (Xing et al. style; theory §7): an object-space Slotine–Li adaptive controller with
//! the shared cooperative regressor and null-space force loop. The paper pairs it with Xing's
//! switching threshold (`trigger.kind = "switching"`).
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
//! regressor at `(q̇_r, q̈_r, ẍ_r)`; `Λ̂̇ = −ΓΦᵀηs / (1 + ‖Φ‖²‖η‖²)` projected onto
//! `[(1 − b)Λ_0, (1 + b)Λ_0]`, `Λ_0` the belief parameters (also the initial estimate).
//! With `V = ½sᵀM̄s + ½Λ̃ᵀΓ⁻¹Λ̃`: `V̇ = −sᵀKs − (ηs)ᵀ(e_m + τ_d)` (un-normalised law).
use super::object_space::{force_loop, ForceLoopParams, ObjectSpace};
use super::{Controller, Measurement, Reference, TriggerSignals};
use crate::error::SimError;
use etcoop_model::algorithms::sr_inverse::SrInverse;
use etcoop_model::{wrap_angle, SystemModel};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Parameters of ET-AC.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EtAcParams {
    /// λ of the reference velocity (per task axis), 1/s.
    pub lambda: [f64; 3],
    /// K of the sliding variable (per task axis, task-space weighting).
    pub k: [f64; 3],
    /// Adaptation gain Γ (scalar times identity); 0 switches adaptation off.
    pub gamma: f64,
    /// Divide the gradient by `1 + ‖Φ‖²‖η‖²`.
    pub normalised: bool,
    /// Relative projection band b.
    pub bound: f64,
    /// Force loop.
    pub force: ForceLoopParams,
    /// Singularity-robust inverse (absent: exact inverse).
    pub sr_inverse: Option<SrInverse>,
    /// Belief error: the controller's masses and inertias are the plant's × (1 + model_error).
    pub model_error: f64,
}

impl Default for EtAcParams {
    fn default() -> Self {
        EtAcParams {
            lambda: [20.0; 3],
            k: [500.0; 3],
            gamma: 1.0,
            normalised: true,
            bound: 0.5,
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
    theta0: Vec<f64>,
    sig: TriggerSignals,
    qd_r: Vec<f64>,
    qdd_r: Vec<f64>,
    tmp: Vec<f64>,
    tau_f: Vec<f64>,
    s3k: Vec<f64>,
    s3k2: Vec<f64>,
    grad: Vec<f64>,
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

impl EtAc {
    /// Build from the belief model.
    pub fn new(p: EtAcParams, belief: SystemModel) -> Self {
        let os = ObjectSpace::new(belief, p.sr_inverse);
        let nj = os.belief.n_joints();
        let k3 = 3 * os.belief.n_arms();
        let theta0 = os.belief_parameters();
        let sig = TriggerSignals {
            eta_e3: vec![0.0; nj],
            internal_map: nalgebra::DMatrix::zeros(k3, nj),
            ..Default::default()
        };
        EtAc {
            p,
            grad: vec![0.0; theta0.len()],
            theta0,
            os,
            sig,
            qd_r: vec![0.0; nj],
            qdd_r: vec![0.0; nj],
            tmp: vec![0.0; nj],
            tau_f: vec![0.0; nj],
            s3k: vec![0.0; k3],
            s3k2: vec![0.0; k3],
        }
    }

    /// The belief-model machinery (for tests and diagnostics).
    pub fn object_space(&self) -> &ObjectSpace {
        &self.os
    }
}

impl Controller for EtAc {
    fn name(&self) -> String {
        "et-ac".into()
    }

    fn state_len(&self) -> usize {
        3 * self.os.belief.n_arms() + self.theta0.len()
    }

    fn init_state(&mut self, x: &mut [f64]) {
        x.iter_mut().for_each(|v| *v = 0.0);
        let o = 3 * self.os.belief.n_arms();
        x[o..].copy_from_slice(&self.theta0);
    }

    fn state_parts(&self) -> Vec<super::StatePart> {
        super::StatePart::layout(&[
            ("z_f", 3 * self.os.belief.n_arms()),
            ("lambda_hat", self.theta0.len()),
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
            SimError::Config("controller `et-ac` needs a reference trajectory".into())
        })?;
        let k3 = 3 * self.os.belief.n_arms();
        let nj = self.os.belief.n_joints();
        self.os.update(m.q, m.qd, m.xo, m.xod)?;
        let p = &self.p;
        let xod = v3(m.xod);
        let vd = v3(r.v);
        let mut e = v3(m.xo) - v3(r.x);
        e[2] = wrap_angle(e[2]);
        let lam = v3(p.lambda);
        let xr_d = vd - lam.component_mul(&e);
        let xr_dd = v3(r.a) - lam.component_mul(&(xod - vd));
        let s = xod - xr_d;
        // Reference joint motion.
        self.os.reference_motion(
            xr_d,
            xr_dd,
            m.xod,
            &mut self.qd_r,
            &mut self.qdd_r,
            &mut self.tmp,
        );
        // Φ Λ̂.
        let th_off = k3;
        let nt = self.theta0.len();
        self.os.regressor(&self.qd_r, &self.qdd_r, xr_dd);
        self.os.phi_times(&x[th_off..th_off + nt], &mut tau[..nj]);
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
        // Force loop.
        let ef = force_loop(
            &self.os,
            &p.force,
            m.wrench,
            &mut x[..k3],
            dt,
            &mut self.s3k,
            &mut self.s3k2,
            &mut self.tau_f,
        );
        for j in 0..nj {
            tau[j] += self.tau_f[j];
        }
        self.sig.internal_force_error = ef;
        self.sig.internal_map.copy_from(&self.os.internal_map);
        // Adaptation Λ̂̇ = −Γ Φᵀ η s / (1 + ‖Φ‖²‖η‖²), projected around the belief Λ0.
        if p.gamma > 0.0 {
            self.os.adapt_cooperative(
                &mut x[th_off..th_off + nt],
                &self.theta0,
                &self.sig.eta_e3,
                p.gamma,
                p.normalised,
                p.bound,
                dt,
                &mut self.grad,
            );
        }
        Ok(())
    }
}
