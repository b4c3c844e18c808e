//! **ET-SMC** (Kumari et al.; theory §7): a joint-space sliding-mode controller per arm, with the
//! shared null-space force loop. It is the paper's chattering comparison, so `sign` is *not*
//! smoothed (sign(0) = 0).
//!
//! ## Interface
//! - inputs: q, q̇, x_o, ẋ_o, F (measurement); x_d, ẋ_d, ẍ_d (reference, required);
//! - output: τ (Σn);
//! - state: `[z_F (3k)]` (force-loop integrator), advanced by explicit Euler over dt;
//! - parameters: [`EtSmcParams`];
//! - trigger signals: `state_error` = `x̃` stacked per arm `[q_i − q_d,i (n), q̇_i − q̇_d,i (n)]`
//!   (the `state-error` rule compares blocks of 2n per arm), `internal_map`,
//!   `internal_force_error`; `eta_e3`/`dissipation` stay zero.
//!
//! ## Equations (per arm i, on the belief model)
//! `q_d,i = IK_i(g_i(x_d))`, `q̇_d,i = J_i(q_d)⁻¹ W_iᵀ(x_d) ẋ_d`,
//! `q̈_d,i = J_i(q_d)⁻¹(W_iᵀ ẍ_d + Ẇ_iᵀ ẋ_d − J̇_i(q_d, q̇_d) q̇_d,i)`;
//! `x̃_1 = q − q_d` (wrapped), `x̃_2 = q̇ − q̇_d`, `s = c x̃_1 + x̃_2`, `q̇_r = q̇_d − c x̃_1`,
//! `q̈_r = q̈_d − c x̃_2`,
//! `τ_i = M̂_i q̈_r + Ĉ_i(q, q̇) q̇_r + Ĝ_i + B̂_i(q̇_r) + J_iᵀ [W†(M̂_o ẍ_d + Ĝ_o)]_i − K s − β sign(s) + τ_f`.
use super::object_space::{v3, ForceLoop, ForceLoopParams, ObjectSpace};
use super::{Controller, Measurement, Reference, TriggerSignals};
use crate::error::SimError;
use etcoop_model::algorithms::forward_kinematics::update_kinematics;
use etcoop_model::algorithms::grasp_map::{
    grasp_bias, grasp_pinv_apply, grasp_pose, grasp_transpose,
};
use etcoop_model::algorithms::gravity::gravity_torque;
use etcoop_model::algorithms::inverse_kinematics::inverse_kinematics_3r;
use etcoop_model::algorithms::jacobian::tool_jacobian;
use etcoop_model::algorithms::jacobian_derivative::tool_jacobian_derivative;
use etcoop_model::algorithms::sr_inverse::SrInverse;
use etcoop_model::{wrap_angle, SystemData, SystemModel};
use nalgebra::{Matrix3, Vector3};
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

/// The controller.
#[derive(Clone, Debug)]
pub struct EtSmc {
    /// Gains.
    pub p: EtSmcParams,
    os: ObjectSpace,
    /// Belief scratch evaluated at the desired configuration q_d.
    wsd: SystemData,
    sig: TriggerSignals,
    q_d: Vec<f64>,
    qd_d: Vec<f64>,
    qdd_d: Vec<f64>,
    f_load: Vec<f64>,
    force: ForceLoop,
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

impl EtSmc {
    /// Build from the belief model.
    pub fn new(p: EtSmcParams, belief: SystemModel) -> Self {
        let os = ObjectSpace::new(belief, Some(SrInverse::default()));
        let nj = os.n_joints();
        let k3 = os.n_wrench();
        let wsd = os.belief.data();
        let sig = TriggerSignals {
            state_error: vec![0.0; 2 * nj],
            ..os.signals()
        };
        EtSmc {
            force: ForceLoop::new(p.force.clone(), nj, k3),
            p,
            os,
            wsd,
            sig,
            q_d: vec![0.0; nj],
            qd_d: vec![0.0; nj],
            qdd_d: vec![0.0; nj],
            f_load: vec![0.0; k3],
        }
    }

    /// Desired joint motion `(q_d, q̇_d, q̈_d)` of the last update (stacked, Σn each).
    pub fn desired(&self) -> (&[f64], &[f64], &[f64]) {
        (&self.q_d, &self.qd_d, &self.qdd_d)
    }

    /// q_d, q̇_d, q̈_d from the object reference (closed-form IK on the belief model).
    fn desired_joint_motion(&mut self, r: &Reference) -> Result<(), SimError> {
        let mut off = 0;
        for i in 0..self.os.belief.n_arms() {
            let arm = &self.os.belief.arms[i];
            let n = arm.dof();
            let g = &self.os.belief.grasps[i];
            let qi = inverse_kinematics_3r(arm, i, grasp_pose(r.x, g))
                .map_err(|e| SimError::Config(format!("et-smc: desired configuration: {e}")))?;
            self.q_d[off..off + n].copy_from_slice(&qi);
            let d = &mut self.wsd.arms[i];
            // J(q_d) (velocities zero for now), then q̇_d = J⁻¹ Wᵀ ẋ_d.
            let zero = [0.0; 3];
            update_kinematics(arm, d, &qi, &zero[..n]);
            tool_jacobian(arm, d);
            let mut jm = Matrix3::zeros();
            for rr in 0..3 {
                for c in 0..n {
                    jm[(rr, c)] = d.jac[(rr, c)];
                }
            }
            let ji = jm.try_inverse().ok_or_else(|| {
                SimError::Config(format!(
                    "et-smc: arm {} singular at the desired configuration",
                    i + 1
                ))
            })?;
            let wt = grasp_transpose(r.x, g);
            let mul = |m: &[[f64; 3]; 3], v: [f64; 3]| {
                Vector3::new(
                    m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
                    m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
                    m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
                )
            };
            let qdi = ji * mul(&wt, r.v);
            let qdi_a = [qdi[0], qdi[1], qdi[2]];
            update_kinematics(arm, d, &qi, &qdi_a[..n]);
            tool_jacobian_derivative(arm, d, &qdi_a[..n]);
            let acc = mul(&wt, r.a) + v3(grasp_bias(r.x, r.v, g)) - v3(d.jdot_qd);
            let qddi = ji * acc;
            for j in 0..n {
                self.qd_d[off + j] = qdi[j];
                self.qdd_d[off + j] = qddi[j];
            }
            off += n;
        }
        Ok(())
    }
}

impl Controller for EtSmc {
    fn name(&self) -> String {
        "et-smc".into()
    }

    fn state_len(&self) -> usize {
        3 * self.os.belief.n_arms()
    }

    fn init_state(&mut self, x: &mut [f64]) {
        x.iter_mut().for_each(|v| *v = 0.0);
    }

    fn state_parts(&self) -> Vec<super::StatePart> {
        super::StatePart::layout(&[("z_f", 3 * self.os.belief.n_arms())])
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
        let r = self.os.begin("et-smc", m, r)?;
        let k = self.os.belief.n_arms();
        let k3 = 3 * k;
        self.desired_joint_motion(&r)?;
        // Load share: W†(M̂_o ẍ_d + Ĝ_o) at the measured object pose.
        let obj = &self.os.belief.object;
        let go = obj.gravity_wrench(self.os.belief.gravity);
        let wo = [
            obj.mass * r.a[0] + go[0],
            obj.mass * r.a[1] + go[1],
            obj.inertia * r.a[2] + go[2],
        ];
        grasp_pinv_apply(&self.os.ws.wt, wo, &mut self.f_load);
        let p = &self.p;
        let mut off = 0;
        for i in 0..k {
            let arm = &self.os.belief.arms[i];
            let n = arm.dof();
            let d = &mut self.os.ws.arms[i];
            gravity_torque(arm, d, self.os.belief.gravity);
            let mut qd_r = [0.0; 3];
            let mut qdd_r = [0.0; 3];
            let mut s = [0.0; 3];
            for j in 0..n {
                let e1 = wrap_angle(m.q[off + j] - self.q_d[off + j]);
                let e2 = m.qd[off + j] - self.qd_d[off + j];
                self.sig.state_error[2 * off + j] = e1;
                self.sig.state_error[2 * off + n + j] = e2;
                s[j] = p.c[j] * e1 + e2;
                qd_r[j] = self.qd_d[off + j] - p.c[j] * e1;
                qdd_r[j] = self.qdd_d[off + j] - p.c[j] * e2;
            }
            for j in 0..n {
                let mut t = d.gravity[j] + arm.links[j].friction_torque(qd_r[j]);
                for c in 0..n {
                    t += d.mass[(j, c)] * qdd_r[c] + d.coriolis[(j, c)] * qd_r[c];
                }
                for rr in 0..3 {
                    t += d.jac[(rr, j)] * self.f_load[3 * i + rr];
                }
                t -= p.k[j] * s[j] + p.beta * sign(s[j]);
                tau[off + j] = t;
            }
            off += n;
        }
        // Force loop.
        self.force
            .apply(&self.os, m.wrench, &mut x[..k3], dt, tau, &mut self.sig);
        Ok(())
    }
}
