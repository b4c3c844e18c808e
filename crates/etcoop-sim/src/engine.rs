//! The interface of an external 3-D engine: a physics library that steps the spatial system in
//! its own world (rapier3d in `etcoop-rapier`, docs/theory.md §12), behind the loop's plant
//! interface ([`PlantKind::Engine`](crate::plant_kind::PlantKind::Engine)).
//!
//! An engine keeps the exact spatial plant ([`SpatialPlant`]) as a *shadow*: it holds the true
//! system, the start, the joint disturbance, the local servos and the divergence limits, gives
//! the initial state, and is evaluated at the engine's state so that sensors, trace rows, the
//! grasp residual and the checks read the same flat layout `y = [q, q̇, p_o, quat_o, ν_o]` as
//! with the exact plant. What the engine changes is how the state advances
//! ([`SpatialEngine::integrate`]) and, once it has stepped, the wrenches in the shadow's
//! workspace (the engine's own constraint forces).
//!
//! The simulator does not depend on any engine: an engine crate implements this trait and
//! converts itself into a [`PlantKind`](crate::plant_kind::PlantKind) with
//! [`PlantKind::from_engine`](crate::plant_kind::PlantKind::from_engine).
use crate::error::SimError;
use crate::integrator::Rk4;
use crate::spatial_plant::SpatialPlant;

/// An external engine for the spatial system, with its exact-plant shadow (see the module doc).
pub trait SpatialEngine: Send + std::fmt::Debug {
    /// The engine's name (the value of `plant.engine`, e.g. `rapier`).
    fn name(&self) -> &'static str;

    /// The exact plant evaluated at the engine's state: model, start, disturbance, servos,
    /// limits, and after [`evaluate`](Self::evaluate) the kinematics and the wrenches.
    fn exact(&self) -> &SpatialPlant;

    /// The initial state (the shadow's: inverse kinematics and an admissible twist), with the
    /// engine's world built at it.
    fn initial_state(&mut self) -> Result<Vec<f64>, SimError>;

    /// Evaluate the shadow at `(t, y, τ)`; once the engine has stepped, its wrenches replace
    /// the shadow's in its workspace.
    fn evaluate(&mut self, t: f64, y: &[f64], tau: &[f64]) -> Result<(), SimError>;

    /// The divergence checks of the last evaluation (those of the exact plant, σ_min included).
    fn check(&mut self, t: f64, y: &[f64]) -> Result<(), SimError>;

    /// Advance the engine from `t0` to exactly `t1` under the held torque `tau`, write its state
    /// into `y`, and end with the evaluation at `t1` and its check. The engine's steps are
    /// counted in `rk.steps` and the grasp residual in `rk.max_residual`.
    fn integrate(
        &mut self,
        rk: &mut Rk4,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        tau: &[f64],
    ) -> Result<(), SimError>;

    /// A copy that starts over: the engine's world is rebuilt by
    /// [`initial_state`](Self::initial_state) (a running world is not cloned).
    fn restart(&self) -> Box<dyn SpatialEngine>;
}

impl Clone for Box<dyn SpatialEngine> {
    fn clone(&self) -> Self {
        self.restart()
    }
}
