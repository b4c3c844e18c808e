//! Model-based gravity compensation: `τ = G_r(q) + Jᵀ(q) W†(x_o) G_o` (theory §4), computed from
//! the controller's *belief* model (which may differ from the plant). With an exact belief it
//! holds the object still with `F_i = W_i† G_o` (for the paper: `(0, 24.5 N, 0)` per arm).
//! Inputs: q, x_o. No state. No allocation per update.
use super::{Controller, Measurement, Reference};
use crate::error::SimError;
use etcoop_model::algorithms::forward_kinematics::forward_kinematics;
use etcoop_model::algorithms::grasp_map::{grasp_pinv_apply, grasp_transpose};
use etcoop_model::algorithms::gravity::gravity_torque;
use etcoop_model::algorithms::jacobian::tool_jacobian;
use etcoop_model::{SystemData, SystemModel};

/// Gravity compensation with its belief model and scratch.
#[derive(Clone, Debug)]
pub struct GravityCompensation {
    belief: SystemModel,
    ws: SystemData,
    f: Vec<f64>,
}

impl GravityCompensation {
    /// From the controller's belief of the system.
    pub fn new(belief: SystemModel) -> Self {
        let ws = belief.data();
        let k = belief.n_arms();
        GravityCompensation {
            belief,
            ws,
            f: vec![0.0; 3 * k],
        }
    }
}

impl Controller for GravityCompensation {
    fn name(&self) -> String {
        "gravity-compensation".into()
    }

    fn update(
        &mut self,
        m: &Measurement,
        _r: Option<&Reference>,
        _x: &mut [f64],
        _dt: f64,
        tau: &mut [f64],
    ) -> Result<(), SimError> {
        let k = self.belief.n_arms();
        for i in 0..k {
            self.ws.wt[i] = grasp_transpose(m.xo, &self.belief.grasps[i]);
        }
        let go = self.belief.object.gravity_wrench(self.belief.gravity);
        grasp_pinv_apply(&self.ws.wt, go, &mut self.f);
        let mut off = 0;
        for i in 0..k {
            let arm = &self.belief.arms[i];
            let n = arm.dof();
            let d = &mut self.ws.arms[i];
            forward_kinematics(arm, d, &m.q[off..off + n]);
            tool_jacobian(arm, d);
            gravity_torque(arm, d, self.belief.gravity);
            for j in 0..n {
                let mut s = d.gravity[j];
                for r in 0..3 {
                    s += d.jac[(r, j)] * self.f[3 * i + r];
                }
                tau[off + j] = s;
            }
            off += n;
        }
        Ok(())
    }
}
