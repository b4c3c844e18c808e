//! Model-based gravity compensation: `τ = G_r(q) + Jᵀ(q) W†(x_o) G_o` (theory §4), computed from
//! the controller's *belief* model (which may differ from the plant), on any [`TaskSpace`]: the
//! planar system ([`ObjectSpace`]) or a spatial one ([`SpatialTaskSpace`], which needs the 3-D
//! object pose of the measurement, [`Measurement::spatial`]). With an exact belief it holds the
//! object still with `F_i = W_i† G_o` (for the paper: `(0, 24.5 N, 0)` per arm; for the paper-3d
//! system with its symmetric grasps: `(0, 0, m_o g/2, 0, 0, 0)` per arm).
//! Inputs: q and the object pose. No state. No allocation per update.
use super::object_space::ObjectSpace;
use super::spatial_task_space::SpatialTaskSpace;
use super::task_space::TaskSpace;
use super::{Controller, Measurement, Reference};
use crate::error::SimError;
use etcoop_model::spatial::SpatialSystem;
use etcoop_model::SystemModel;

/// Gravity compensation with its belief model and scratch.
#[derive(Clone, Debug)]
pub struct GravityCompensation<T: TaskSpace = ObjectSpace> {
    ts: T,
    f: Vec<f64>,
}

impl GravityCompensation<ObjectSpace> {
    /// From the controller's belief of a planar system.
    pub fn new(belief: SystemModel) -> Self {
        Self::on(ObjectSpace::new(belief, None))
    }
}

impl GravityCompensation<SpatialTaskSpace> {
    /// From the controller's belief of a spatial system.
    pub fn spatial(belief: SpatialSystem) -> Self {
        let driven = vec![true; belief.n_joints()];
        let chart = etcoop_model::spatial::algorithms::reduced_model::TaskChart::XzPitchRoll;
        Self::on(SpatialTaskSpace::new(belief, chart, driven))
    }
}

impl<T: TaskSpace> GravityCompensation<T> {
    /// On a task space (its belief model).
    pub fn on(ts: T) -> Self {
        let f = vec![0.0; ts.n_wrench()];
        GravityCompensation { ts, f }
    }
}

impl<T: TaskSpace> Controller for GravityCompensation<T> {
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
        self.ts.statics(m)?;
        self.ts.gravity_share(&mut self.f);
        self.ts.gravity_plus_jt(&self.f, tau);
        Ok(())
    }
}
