//! Typed errors of the network models: parameter validation at construction time.
//!
//! Every constructor validates its parameters once and returns [`NetError`] naming the
//! offending field (`wlan.retry_limit: must be <= 64, got 100`); the models never re-validate.

use thiserror::Error;

/// Error building a channel model.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum NetError {
    /// A parameter is out of its domain.
    #[error("{field}: {reason}")]
    InvalidParam {
        /// Dotted path of the parameter, e.g. `wlan.data_rate`.
        field: String,
        /// What is wrong, including the offending value.
        reason: String,
    },
    /// A node index is not a node of the model.
    #[error("{field}: node {node} does not exist (the model has {nodes} nodes)")]
    UnknownNode {
        /// Dotted path of the parameter.
        field: String,
        /// The offending index.
        node: usize,
        /// Number of nodes of the model.
        nodes: usize,
    },
}

/// Check helpers used by the constructors.
pub(crate) fn check(
    ok: bool,
    field: &str,
    reason: impl FnOnce() -> String,
) -> Result<(), NetError> {
    if ok {
        Ok(())
    } else {
        Err(NetError::InvalidParam {
            field: field.to_string(),
            reason: reason(),
        })
    }
}

/// `x` finite and `>= 0`.
pub(crate) fn non_negative(x: f64, field: &str) -> Result<(), NetError> {
    check(x.is_finite() && x >= 0.0, field, || {
        format!("must be finite and >= 0, got {x}")
    })
}

/// `x` finite and `> 0`.
pub(crate) fn positive(x: f64, field: &str) -> Result<(), NetError> {
    check(x.is_finite() && x > 0.0, field, || {
        format!("must be finite and > 0, got {x}")
    })
}

/// `p` in `[0, 1]`.
pub(crate) fn probability(p: f64, field: &str) -> Result<(), NetError> {
    check((0.0..=1.0).contains(&p), field, || {
        format!("must be a probability in [0, 1], got {p}")
    })
}
