//! # etcoop-rapier
//!
//! rapier3d (f64) as an independent 3-D engine for the spatial cooperative system, like the
//! paper's V-REP: the arms of a [`SpatialSystem`](etcoop_model::spatial::SpatialSystem) become
//! reduced-coordinate multibodies with armature, joint friction and effort limits, the object is
//! welded to every tool, and [`RapierPlant`] steps the world with held joint torques. It offers
//! the state the exact spatial plant offers (q, q̇, object pose and twist), the interaction
//! wrenches of the impulse welds and the weld error. See [`engine`] for how the world is built
//! and docs/theory.md ("rapier3d engine") for what differs from the exact model.
//!
//! [`RapierSpatialPlant`] ([`in_the_loop`]) puts the engine in the closed loop: it implements
//! the simulator's engine interface (`etcoop_sim::engine::SpatialEngine`) with the exact spatial
//! plant as its shadow, and becomes the loop's plant with `PlantKind::from`. This crate depends
//! on the simulator, not the reverse: `etcoop-sim` builds without rapier, and
//! `etcoop-scenario` builds this engine for `plant.engine = "rapier"` with its cargo feature
//! `rapier`.
#![warn(missing_docs)]

pub mod convert;
pub mod engine;
pub mod error;
pub mod in_the_loop;

pub use engine::{pose_error, RapierOptions, RapierPlant, Weld, MAX_DT};
pub use error::RapierError;
pub use in_the_loop::RapierSpatialPlant;
