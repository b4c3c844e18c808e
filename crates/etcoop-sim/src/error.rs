//! Typed errors of a simulation run.
use etcoop_model::ModelError;
use thiserror::Error;

/// Why a run stopped early or could not start.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SimError {
    /// The model rejected a parameter or a configuration (e.g. unreachable or singular start).
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The simulation diverged: state not finite, constraint blow-up, or state out of bounds.
    #[error("diverged at t = {t:.4} s: {reason}")]
    Diverged {
        /// Time of detection, s.
        t: f64,
        /// What was detected.
        reason: String,
    },
    /// An arm reached a singular configuration during the run.
    #[error("singular configuration at t = {t:.4} s: arm {} has smallest singular value {sigma_min:.3e}", arm + 1)]
    Singular {
        /// Time, s.
        t: f64,
        /// Arm index (0-based).
        arm: usize,
        /// Smallest singular value of its Jacobian.
        sigma_min: f64,
    },
    /// Invalid run configuration.
    #[error("{0}")]
    Config(String),
}
