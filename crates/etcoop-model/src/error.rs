//! Typed errors of the model crate.
use thiserror::Error;

/// What can go wrong when building a model or evaluating it.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelError {
    /// A parameter is out of its physical range; `field` is its path inside the model.
    #[error("{field}: {reason}, got {value}")]
    InvalidParameter {
        /// Path of the offending parameter, e.g. `arms[0].links[1].mass`.
        field: String,
        /// What was expected.
        reason: String,
        /// The value found.
        value: f64,
    },
    /// Inverse kinematics has no solution for the requested tool pose.
    #[error("arm {}: tool pose ({x:.4}, {z:.4}, {phi:.4}) is unreachable (wrist distance {dist:.4} m, reach {reach:.4} m)", arm + 1)]
    Unreachable {
        /// Arm index (0-based; messages print it 1-based).
        arm: usize,
        /// Requested tool x (m).
        x: f64,
        /// Requested tool z (m).
        z: f64,
        /// Requested tool angle (rad).
        phi: f64,
        /// Distance from the shoulder to the wrist point (m).
        dist: f64,
        /// Maximum shoulder–wrist reach (m).
        reach: f64,
    },
    /// The configuration is (numerically) singular.
    #[error("arm {}: singular configuration (smallest singular value of J = {sigma_min:.3e}, limit {limit:.1e})", arm + 1)]
    Singular {
        /// Arm index.
        arm: usize,
        /// Smallest singular value of the tool Jacobian.
        sigma_min: f64,
        /// The limit it fell below.
        limit: f64,
    },
    /// A matrix that must be symmetric positive definite was not (constraint system, mass matrix).
    #[error("{what} is not positive definite (pivot {pivot:.3e} at row {row})")]
    NotPositiveDefinite {
        /// Which matrix.
        what: &'static str,
        /// Row where the Cholesky factorisation failed.
        row: usize,
        /// The offending pivot.
        pivot: f64,
    },
    /// The model has an unsupported shape (e.g. IK asked for a chain that is not 3R).
    #[error("{0}")]
    Unsupported(String),
}
