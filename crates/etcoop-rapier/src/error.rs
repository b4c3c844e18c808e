//! Typed errors of the rapier engine.
use thiserror::Error;

/// What can go wrong when building or stepping the rapier world.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum RapierError {
    /// An engine option is out of range; `field` is its path (e.g. `plant.rapier.dt`).
    #[error("{field}: {reason}, got {value}")]
    InvalidOption {
        /// Path of the offending option.
        field: String,
        /// What was expected.
        reason: String,
        /// The value found.
        value: f64,
    },
    /// The model or the initial configuration cannot be turned into a rapier world.
    #[error("rapier world: {0}")]
    Build(String),
    /// The state became non-finite.
    #[error("rapier run diverged at t = {t:.4} s: {reason}")]
    Diverged {
        /// Simulated time of the failing step, s.
        t: f64,
        /// What was non-finite.
        reason: String,
    },
}
