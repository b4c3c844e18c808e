//! **ET-SMC** (Kumari et al.; theory §7): a joint-space sliding-mode controller per arm, with the
//! shared null-space force loop, written once over [`TaskSpace`] (planar and spatial systems).
//! It is the paper's chattering comparison, so `sign` is *not* smoothed (sign(0) = 0).
//!
//! ## Interface
//! - inputs: q, q̇, x_o, ẋ_o, F (measurement); x_d, ẋ_d, ẍ_d (reference, required);
//! - output: τ (Σn);
//! - state: `[z_F (3k or 6k)]` (force-loop integrator), advanced by explicit Euler over dt;
//! - parameters: [`EtSmcParams`] (planar), [`SpatialEtSmcParams`] (spatial);
//! - trigger signals: `state_error` = `x̃` stacked per arm `[q_i − q_d,i (n), q̇_i − q̇_d,i (n)]`
//!   (the `state-error` rule compares blocks of 2n per arm), `internal_map`,
//!   `internal_force_error`; `eta_e3`/`dissipation` stay zero.
//!
//! ## Equations (per arm i, on the belief model)
//! The desired joint motion of the task reference ([`TaskSpace::desired_joint_motion`]): on the
//! planar system by closed-form inverse kinematics, `q_d,i = IK_i(g_i(x_d))`,
//! `q̇_d,i = J_i(q_d)⁻¹ W_iᵀ(x_d) ẋ_d`, `q̈_d,i = J_i(q_d)⁻¹(W_iᵀ ẍ_d + Ẇ_iᵀ ẋ_d − J̇_i(q_d, q̇_d) q̇_d,i)`;
//! on a spatial one to first order on the motion manifold, `q_d = q − η(ξ − ξ_d)`, `q̇_d = ηξ̇_d`,
//! `q̈_d = ηξ̈_d + η̇ξ̇_d`. Then
//! `x̃_1 = q − q_d` (wrapped), `x̃_2 = q̇ − q̇_d`, `s = c x̃_1 + x̃_2`, `q̇_r = q̇_d − c x̃_1`,
//! `q̈_r = q̈_d − c x̃_2`,
//! `τ_i = M̂_i q̈_r + Ĉ_i(q, q̇) q̇_r + Ĝ_i + B̂_i(q̇_r) + J_iᵀ [W†(M̂_o ẍ_d + Ĉ_o ν_d + Ĝ_o)]_i − K s − β sign(s) + τ_f`
//! (`Ĉ_o ν_d = ω × Î_W ω_d` in 3-D, zero in the plane).
use super::object_space::{ForceLoop, ForceLoopParams, ObjectSpace};
use super::spatial_task_space::SpatialTaskSpace;
use super::task_space::{TaskSpace, MAX_TASK_DIM};
use super::{Controller, Measurement, Reference, TriggerSignals};
use crate::error::SimError;
use etcoop_model::algorithms::sr_inverse::SrInverse;
use etcoop_model::spatial::algorithms::reduced_model::TaskChart;
use etcoop_model::spatial::SpatialSystem;
use etcoop_model::{wrap_angle, SystemModel};
use serde::{Deserialize, Serialize};

/// Parameters of ET-SMC (the paper's gains as defaults: c = 150, K = 5, β = 0.5).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EtSmcParams {
    /// Sliding-surface slope c (per joint of an arm, same for all arms), 1/s.
    pub c: [f64; 3],
    /// Linear gain K (per joint), N·m·s/rad.
    pub k: [f64; 3],
    /// Switching gain β, N·m.
    pub beta: f64,
    /// Force loop.
    pub force: ForceLoopParams,
    /// Extra belief error of this controller (on top of the scenario's `[belief]`).
    pub model_error: f64,
}

impl Default for EtSmcParams {
    fn default() -> Self {
        EtSmcParams {
            c: [150.0; 3],
            k: [5.0; 3],
            beta: 0.5,
            force: ForceLoopParams::default(),
            model_error: 0.0,
        }
    }
}

/// Parameters of ET-SMC on a spatial system (task `(p_x, p_z, φ, ϱ)`, every joint driven).
/// `c` and `k` hold one value per joint of an arm (the same for every arm) or one value for all
/// joints. The defaults keep `c·dt` small at the 3-D scenarios' dt = 0.05 s.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpatialEtSmcParams {
    /// Sliding-surface slope c, 1/s.
    pub c: Vec<f64>,
    /// Linear gain K, N·m·s/rad.
    pub k: Vec<f64>,
    /// Switching gain β, N·m.
    pub beta: f64,
    /// The regulated roll ϱ_d, rad.
    pub roll_reference: f64,
    /// Force loop (`desired`: F_Id, 6k; empty = 0).
    pub force: ForceLoopParams,
    /// Extra belief error of this controller (on top of the scenario's `[belief]`).
    pub model_error: f64,
}

impl Default for SpatialEtSmcParams {
    fn default() -> Self {
        SpatialEtSmcParams {
            c: vec![5.0],
            k: vec![2.0],
            beta: 0.05,
            roll_reference: 0.0,
            force: ForceLoopParams {
                kfi: 2.0,
                ..ForceLoopParams::default()
            },
            model_error: 0.0,
        }
    }
}

/// The controller on a task space `T`.
#[derive(Clone, Debug)]
pub struct EtSmc<T: TaskSpace = ObjectSpace> {
    /// c per joint of an arm.
    c: Vec<f64>,
    /// K per joint of an arm.
    k: Vec<f64>,
    beta: f64,
    ts: T,
    sig: TriggerSignals,
    q_d: Vec<f64>,
    qd_d: Vec<f64>,
    qdd_d: Vec<f64>,
    f_load: Vec<f64>,
    force: ForceLoop,
    qd_r: Vec<f64>,
    qdd_r: Vec<f64>,
    s: Vec<f64>,
}

/// sign with sign(0) = 0 (not smoothed).
fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

impl EtSmc<ObjectSpace> {
    /// Build from the belief of a planar system.
    pub fn new(p: EtSmcParams, belief: SystemModel) -> Self {
        let os = ObjectSpace::new(belief, Some(SrInverse::default()));
        Self::on(os, &p.c, &p.k, p.beta, p.force)
    }
}

impl EtSmc<SpatialTaskSpace> {
    /// Build from the belief of a spatial system.
    pub fn spatial(p: SpatialEtSmcParams, belief: SpatialSystem) -> Self {
        let driven = vec![true; belief.n_joints()];
        let mut ts = SpatialTaskSpace::new(belief, TaskChart::XzPitchRoll, driven);
        ts.roll_reference = p.roll_reference;
        Self::on(ts, &p.c, &p.k, p.beta, p.force)
    }
}

impl<T: TaskSpace> EtSmc<T> {
    /// On a task space, with per-joint gains `c`, `k` (one per joint of an arm, or one for all).
    fn on(ts: T, c: &[f64], k: &[f64], beta: f64, force: ForceLoopParams) -> Self {
        let nj = ts.n_joints();
        let k3 = ts.n_wrench();
        let nmax = (0..ts.n_arms()).map(|i| ts.arm_dof(i)).max().unwrap_or(0);
        let per_joint = |g: &[f64]| -> Vec<f64> {
            (0..nmax)
                .map(|j| match g.len() {
                    0 => 0.0,
                    1 => g[0],
                    _ => g[j.min(g.len() - 1)],
                })
                .collect()
        };
        let sig = TriggerSignals {
            state_error: vec![0.0; 2 * nj],
            ..ts.signals()
        };
        EtSmc {
            c: per_joint(c),
            k: per_joint(k),
            beta,
            force: ForceLoop::new(force, nj, k3),
            ts,
            sig,
            q_d: vec![0.0; nj],
            qd_d: vec![0.0; nj],
            qdd_d: vec![0.0; nj],
            f_load: vec![0.0; k3],
            qd_r: vec![0.0; nmax],
            qdd_r: vec![0.0; nmax],
            s: vec![0.0; nmax],
        }
    }

    /// Desired joint motion `(q_d, q̇_d, q̈_d)` of the last update (stacked, Σn each).
    pub fn desired(&self) -> (&[f64], &[f64], &[f64]) {
        (&self.q_d, &self.qd_d, &self.qdd_d)
    }
}

impl<T: TaskSpace> Controller for EtSmc<T> {
    fn name(&self) -> String {
        "et-smc".into()
    }

    fn state_len(&self) -> usize {
        self.ts.n_wrench()
    }

    fn init_state(&mut self, x: &mut [f64]) {
        x.iter_mut().for_each(|v| *v = 0.0);
    }

    fn state_parts(&self) -> Vec<super::StatePart> {
        super::StatePart::layout(&[("z_f", self.ts.n_wrench())])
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
        let r = *super::required_reference(r, || "et-smc".to_string())?;
        self.ts.evaluate(m)?;
        let k3 = self.ts.n_wrench();
        let (mut xd, mut vd, mut ad) = (
            [0.0; MAX_TASK_DIM],
            [0.0; MAX_TASK_DIM],
            [0.0; MAX_TASK_DIM],
        );
        self.ts.task_reference(&r, &mut xd, &mut vd, &mut ad);
        let md = self.ts.dim();
        self.ts.desired_joint_motion(
            m,
            &xd[..md],
            &vd[..md],
            &ad[..md],
            &mut self.q_d,
            &mut self.qd_d,
            &mut self.qdd_d,
        )?;
        // Load share: W†(M̂_o ẍ_d + Ĉ_o ν_d + Ĝ_o) at the measured object pose.
        self.ts.desired_load(&ad[..md], &mut self.f_load);
        let mut off = 0;
        for i in 0..self.ts.n_arms() {
            let n = self.ts.arm_dof(i);
            for j in 0..n {
                let e1 = wrap_angle(m.q[off + j] - self.q_d[off + j]);
                let e2 = m.qd[off + j] - self.qd_d[off + j];
                self.sig.state_error[2 * off + j] = e1;
                self.sig.state_error[2 * off + n + j] = e2;
                self.s[j] = self.c[j] * e1 + e2;
                self.qd_r[j] = self.qd_d[off + j] - self.c[j] * e1;
                self.qdd_r[j] = self.qdd_d[off + j] - self.c[j] * e2;
            }
            self.ts.arm_model_torque(
                i,
                &self.qd_r[..n],
                &self.qdd_r[..n],
                &self.f_load,
                &mut tau[off..off + n],
            );
            for j in 0..n {
                tau[off + j] -= self.k[j] * self.s[j] + self.beta * sign(self.s[j]);
            }
            off += n;
        }
        // Force loop.
        self.force
            .apply(&self.ts, m.wrench, &mut x[..k3], dt, tau, &mut self.sig);
        Ok(())
    }
}
