//! Model-based gravity compensation for a spatial plant: `τ = G_r(q) + Jᵀ(q) W†(x_o) G_o`
//! (theory §4 in 3-D), computed from the controller's *belief* [`SpatialSystem`]. With an exact
//! belief it holds the object still with `F_i = W_i† G_o` (for the paper-3d system with its
//! symmetric grasps: `(0, 0, m_o g/2, 0, 0, 0)` per arm).
//!
//! Inputs: q and the 3-D object pose of the measurement ([`Measurement::spatial`]; an error if
//! absent). No state. No allocation per update.
use super::{Controller, Measurement, Reference};
use crate::error::SimError;
use etcoop_model::spatial::algorithms::forward_kinematics::forward_kinematics;
use etcoop_model::spatial::algorithms::grasp_map::{grasp_pinv_apply, grasp_transpose};
use etcoop_model::spatial::algorithms::gravity::gravity_torque;
use etcoop_model::spatial::algorithms::jacobian::tool_jacobian;
use etcoop_model::spatial::se3::{quat_to_rotation, Pose, Vec3};
use etcoop_model::spatial::{SpatialSystem, SpatialSystemData};

/// Spatial gravity compensation with its belief model and scratch.
#[derive(Clone, Debug)]
pub struct SpatialGravityCompensation {
    belief: SpatialSystem,
    ws: SpatialSystemData,
    f: Vec<f64>,
}

impl SpatialGravityCompensation {
    /// From the controller's belief of the system.
    pub fn new(belief: SpatialSystem) -> Self {
        let ws = belief.data();
        let k = belief.n_arms();
        SpatialGravityCompensation {
            belief,
            ws,
            f: vec![0.0; 6 * k],
        }
    }
}

impl Controller for SpatialGravityCompensation {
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
        let s = m.spatial.ok_or_else(|| {
            SimError::Config("spatial gravity compensation needs a spatial plant".into())
        })?;
        let x = Pose::new(
            quat_to_rotation(s.quaternion),
            Vec3::new(s.position[0], s.position[1], s.position[2]),
        );
        for (i, g) in self.belief.grasps.iter().enumerate() {
            self.ws.wt[i] = grasp_transpose(&x, g);
        }
        let go = self.belief.object.gravity_wrench(self.belief.gravity);
        grasp_pinv_apply(&self.ws.wt, &go, &mut self.f);
        let mut off = 0;
        for i in 0..self.belief.n_arms() {
            let arm = &self.belief.arms[i];
            let n = arm.dof();
            let d = &mut self.ws.arms[i];
            forward_kinematics(arm, d, &m.q[off..off + n]);
            tool_jacobian(arm, d);
            gravity_torque(arm, d, self.belief.gravity);
            for j in 0..n {
                let mut t = d.gravity[j];
                for r in 0..6 {
                    t += d.jac[(r, j)] * self.f[6 * i + r];
                }
                tau[off + j] = t;
            }
            off += n;
        }
        Ok(())
    }
}
