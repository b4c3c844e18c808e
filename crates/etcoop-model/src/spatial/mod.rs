//! The spatial model (theory §12): arms as kinematic trees of revolute joints with any axis and
//! origin, a free 6-DOF object, rigid 6-D grasps, and their algorithms (one per file in
//! [`algorithms`]). Beside the planar model, with the same model/state/workspace split.
//!
//! Conventions (docs/theory.md, spatial model): world frame with gravity along −z; poses on SE(3)
//! ([`se3::Pose`]); twists and wrenches **linear part first** — a tool twist is `(ṗ, ω)` (tool
//! point velocity, angular velocity), a wrench `(f, n)` (force, moment about the tool point), both
//! in world axes (Pinocchio's `LOCAL_WORLD_ALIGNED`); spatial vectors inside the algorithms are
//! Featherstone's, in world coordinates at the world origin, also linear first
//! ([`algebra`]). Task dimension 6.
pub mod algebra;
pub mod algorithms;
pub mod arm;
pub mod object;
pub mod presets;
pub mod scene;
pub mod se3;
pub mod system;
pub mod urdf;
#[cfg(feature = "urdf-import")]
pub mod urdf_import;

pub use arm::{SpatialArm, SpatialArmData, SpatialBody, ToolFrame};
pub use object::{SpatialGrasp, SpatialObject};
pub use se3::Pose;
pub use system::{SpatialSystem, SpatialSystemData};
