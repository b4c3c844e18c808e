//! The validated scenario: what `compile` makes of a spec ([`Compiled`]), with the spatial
//! system and start of a spatial scenario ([`SpatialScenario`]).
use crate::spec::ScenarioSpec;
use etcoop_model::spatial::SpatialSystem;
use etcoop_model::SystemModel;
use etcoop_sim::plant::DivergenceLimits;
use etcoop_sim::spatial_plant::SpatialStart;
use etcoop_sim::RunConfig;

/// A validated scenario, ready to run.
#[derive(Clone, Debug)]
pub struct Compiled {
    /// The spec it came from (after overrides).
    pub spec: ScenarioSpec,
    /// The true planar system (for a spatial scenario: no arms; its model is in `spatial`).
    pub model: SystemModel,
    /// The true spatial system and its start (spatial scenarios only).
    pub spatial: Option<SpatialScenario>,
    /// Timing and initial state.
    pub run: RunConfig,
    /// Divergence limits.
    pub limits: DivergenceLimits,
    /// Notes for the user about how the overrides were applied (a section's kind changed and
    /// fields of the old kind dropped), one line each; the CLI prints them on stderr.
    pub notes: Vec<String>,
}

/// The spatial part of a compiled scenario: the true system and the start.
#[derive(Clone, Debug, PartialEq)]
pub struct SpatialScenario {
    /// The true spatial system.
    pub model: SpatialSystem,
    /// Initial object pose and twist, and the inverse-kinematics guesses.
    pub start: SpatialStart,
    /// The rapier engine's options when `plant.engine = "rapier"`.
    pub rapier: Option<RapierOptions>,
}

/// The rapier engine's options in this build: `etcoop_rapier::RapierOptions` with the cargo
/// feature `rapier`; without it a type with no value (no scenario can select the engine).
#[cfg(feature = "rapier")]
pub use etcoop_rapier::RapierOptions;
/// The rapier engine's options in this build: `etcoop_rapier::RapierOptions` with the cargo
/// feature `rapier`; without it a type with no value (no scenario can select the engine).
#[cfg(not(feature = "rapier"))]
#[derive(Clone, Debug, PartialEq)]
pub enum RapierOptions {}
