//! The plant a run drives, whichever it is: the planar closed chain ([`Plant`]) or the spatial
//! one ([`SpatialPlant`]). The loop's plant side ([`crate::simulation::PlantSide`]) talks to this
//! enum only: initial state, evaluation and divergence checks, integration to the next event,
//! sensor sampling, trace columns and rows, wrenches. Dispatch happens once per call (a match on
//! the variant), so the planar code path is the one it always was; inside, the integrator is
//! generic over [`OdePlant`](crate::integrator::OdePlant). An external engine (a physics
//! library stepping its own multibody, such as rapier in `etcoop-rapier`) is the boxed
//! [`PlantKind::Engine`] variant behind the [`SpatialEngine`] trait, dynamically dispatched; the
//! planar and the exact spatial plant stay unboxed and statically dispatched.
use crate::config::RunConfig;
use crate::engine::SpatialEngine;
use crate::error::SimError;
use crate::integrator::Rk4;
use crate::plant::Plant;
use crate::sensors::SensorSampler;
use crate::simulation::record::{
    fill_row, fill_row_spatial, spatial_trace_columns, trace_columns, Record,
};
use crate::spatial_plant::SpatialPlant;
use etcoop_model::algorithms::grasp_map::internal_wrench;

/// A plant of any kind. (The exact plants unboxed: one plant per run, and the planar variant
/// keeps its direct layout.)
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)]
pub enum PlantKind {
    /// Planar arms in the x–z plane, object pose `(p_x, p_z, φ)`.
    Planar(Plant),
    /// Spatial arms, 6-DOF object.
    Spatial(SpatialPlant),
    /// The spatial system on an external engine (e.g. `plant.engine = "rapier"`), with its
    /// exact plant as a shadow for kinematics, checks and trace rows (crate::engine).
    Engine(Box<dyn SpatialEngine>),
}

impl From<Plant> for PlantKind {
    fn from(p: Plant) -> Self {
        PlantKind::Planar(p)
    }
}

impl From<SpatialPlant> for PlantKind {
    fn from(p: SpatialPlant) -> Self {
        PlantKind::Spatial(p)
    }
}

impl From<Box<dyn SpatialEngine>> for PlantKind {
    fn from(p: Box<dyn SpatialEngine>) -> Self {
        PlantKind::Engine(p)
    }
}

impl PlantKind {
    /// Total joints `Σn`.
    pub fn nj(&self) -> usize {
        match self {
            PlantKind::Planar(p) => p.nj(),
            PlantKind::Spatial(p) => p.nj(),
            PlantKind::Engine(p) => p.exact().nj(),
        }
    }

    /// Joint counts per arm.
    pub fn dofs(&self) -> &[usize] {
        match self {
            PlantKind::Planar(p) => p.dofs(),
            PlantKind::Spatial(p) => p.dofs(),
            PlantKind::Engine(p) => p.exact().dofs(),
        }
    }

    /// Number of arms.
    pub fn n_arms(&self) -> usize {
        self.dofs().len()
    }

    /// Task (object pose) dimension: 3 planar, 6 spatial.
    pub fn task_dim(&self) -> usize {
        match self {
            PlantKind::Planar(_) => 3,
            PlantKind::Spatial(_) | PlantKind::Engine(_) => 6,
        }
    }

    /// Length of the stacked wrench vector `F` (3k planar, 6k spatial).
    pub fn wrench_len(&self) -> usize {
        self.task_dim() * self.n_arms()
    }

    /// Length of the flat state.
    pub fn state_len(&self) -> usize {
        match self {
            PlantKind::Planar(p) => p.state_len(),
            PlantKind::Spatial(p) => p.state_len(),
            PlantKind::Engine(p) => p.exact().state_len(),
        }
    }

    /// Consistent initial state: planar from `cfg.x0`, `cfg.v0`; spatial from its own start.
    pub fn initial_state(&mut self, cfg: &RunConfig) -> Result<Vec<f64>, SimError> {
        match self {
            PlantKind::Planar(p) => p.initial_state(cfg.x0, cfg.v0),
            PlantKind::Spatial(p) => p.initial_state(),
            PlantKind::Engine(p) => p.initial_state(),
        }
    }

    /// Evaluate the plant at `(t, y, τ)`.
    #[inline]
    pub fn evaluate(&mut self, t: f64, y: &[f64], tau: &[f64]) -> Result<(), SimError> {
        match self {
            PlantKind::Planar(p) => p.evaluate(t, y, tau),
            PlantKind::Spatial(p) => p.evaluate(t, y, tau),
            PlantKind::Engine(p) => p.evaluate(t, y, tau),
        }
    }

    /// Check the last evaluation against the divergence limits.
    pub fn check(&mut self, t: f64, y: &[f64]) -> Result<(), SimError> {
        match self {
            PlantKind::Planar(p) => p.check(t, y),
            PlantKind::Spatial(p) => {
                p.check(t, y)?;
                p.check_sigma(t)
            }
            PlantKind::Engine(p) => p.check(t, y),
        }
    }

    /// Integrate from `t0` to exactly `t1` under `tau`; ends with the evaluation at `t1` and its
    /// check.
    pub fn integrate(
        &mut self,
        rk: &mut Rk4,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        tau: &[f64],
    ) -> Result<(), SimError> {
        match self {
            PlantKind::Planar(p) => rk.integrate(p, t0, t1, y, tau),
            PlantKind::Spatial(p) => rk.integrate(p, t0, t1, y, tau),
            PlantKind::Engine(p) => p.integrate(rk, t0, t1, y, tau),
        }
    }

    /// Sample the sensors at `(t, y)` from the last evaluation.
    pub fn sample(&self, sampler: &mut SensorSampler, t: f64, y: &[f64]) {
        match self {
            PlantKind::Planar(p) => {
                let (q, qd, xo, xod) = p.split(y);
                sampler.sample(t, q, qd, xo, xod, &p.ws.wrench);
            }
            PlantKind::Spatial(_) | PlantKind::Engine(_) => {
                let p = self.spatial().expect("a spatial plant");
                let (q, qd, x, nu) = p.split(y);
                let t3 = x.translation;
                sampler.sample_spatial(
                    t,
                    q,
                    qd,
                    [t3.x, t3.y, t3.z],
                    p.quaternion(y),
                    nu,
                    &p.ws.wrench,
                );
            }
        }
    }

    /// The stacked wrenches `F` of the last evaluation.
    pub fn wrench(&self) -> &[f64] {
        match self {
            PlantKind::Planar(p) => &p.ws.wrench,
            PlantKind::Spatial(p) => &p.ws.wrench,
            PlantKind::Engine(p) => &p.exact().ws.wrench,
        }
    }

    /// Internal wrenches `F_I = (I − W†W) F` of the last evaluation into `out`.
    pub fn internal_wrench(&self, out: &mut [f64]) {
        match self {
            PlantKind::Planar(p) => internal_wrench(&p.ws.wt, &p.ws.wrench, out),
            PlantKind::Spatial(p) => p.internal_wrench(out),
            PlantKind::Engine(p) => p.exact().internal_wrench(out),
        }
    }

    /// Largest grasp position error of the last evaluation, m.
    pub fn constraint_residual(&self) -> f64 {
        match self {
            PlantKind::Planar(p) => p.constraint_residual(),
            PlantKind::Spatial(p) => p.constraint_residual(),
            PlantKind::Engine(p) => p.exact().constraint_residual(),
        }
    }

    /// Trace column names (docs/outputs.md).
    pub fn trace_columns(&self, with_reference: bool, with_signals: bool) -> Vec<String> {
        match self {
            PlantKind::Planar(p) => trace_columns(p.dofs(), with_reference, with_signals),
            PlantKind::Spatial(p) => spatial_trace_columns(p.dofs(), with_reference, with_signals),
            PlantKind::Engine(p) => {
                spatial_trace_columns(p.exact().dofs(), with_reference, with_signals)
            }
        }
    }

    /// Fill one trace row from the last evaluation.
    pub(crate) fn fill_row(&self, row: &mut [f64], y: &[f64], rec: &Record) {
        match self {
            PlantKind::Planar(p) => fill_row(row, p, y, rec),
            PlantKind::Spatial(p) => fill_row_spatial(row, p, y, rec),
            PlantKind::Engine(p) => fill_row_spatial(row, p.exact(), y, rec),
        }
    }

    /// Joint positions and velocities of a state.
    pub fn joints<'a>(&self, y: &'a [f64]) -> (&'a [f64], &'a [f64]) {
        let nj = self.nj();
        (&y[..nj], &y[nj..2 * nj])
    }

    /// Object pose `(p_x, p_z, φ)` and twist `(v_x, v_z, ω)` of a state; for a spatial plant the
    /// x–z-plane projection (`φ = atan2(R_zx, R_xx)`, `ω = −ω_y`).
    pub fn planar_object_state(&self, y: &[f64]) -> ([f64; 3], [f64; 3]) {
        match self {
            PlantKind::Planar(p) => {
                let (_, _, xo, xod) = p.split(y);
                (xo, xod)
            }
            PlantKind::Spatial(_) | PlantKind::Engine(_) => {
                let p = self.spatial().expect("a spatial plant");
                let (_, _, x, nu) = p.split(y);
                let r = x.rotation;
                let t = x.translation;
                (
                    [t.x, t.z, r[(2, 0)].atan2(r[(0, 0)])],
                    [nu[0], nu[2], -nu[4]],
                )
            }
        }
    }

    /// The planar plant, if it is one.
    pub fn planar(&self) -> Option<&Plant> {
        match self {
            PlantKind::Planar(p) => Some(p),
            PlantKind::Spatial(_) | PlantKind::Engine(_) => None,
        }
    }

    /// The spatial plant, if it is one.
    pub fn spatial(&self) -> Option<&SpatialPlant> {
        match self {
            PlantKind::Spatial(p) => Some(p),
            PlantKind::Engine(p) => Some(p.exact()),
            PlantKind::Planar(_) => None,
        }
    }

    /// The spatial system on an external engine.
    pub fn from_engine(engine: impl SpatialEngine + 'static) -> Self {
        PlantKind::Engine(Box::new(engine))
    }

    /// The external engine, if the plant runs on one.
    pub fn engine(&self) -> Option<&dyn SpatialEngine> {
        match self {
            PlantKind::Engine(p) => Some(p.as_ref()),
            _ => None,
        }
    }

    /// The name of the engine that advances the state: `exact` for the closed-chain plants,
    /// else the external engine's.
    pub fn engine_name(&self) -> &'static str {
        match self {
            PlantKind::Planar(_) | PlantKind::Spatial(_) => "exact",
            PlantKind::Engine(p) => p.name(),
        }
    }
}
