//! Typed errors of a deployment. Every one is an input or configuration error (exit 2 in the
//! CLI): the run never started. How a started run ended is an [`crate::Outcome`], not an error.
use thiserror::Error;

/// Why a deployment could not start.
#[derive(Debug, Error)]
pub enum DeployError {
    /// The key file is missing, malformed or too widely readable.
    #[error("key file {path}: {reason}")]
    Key {
        /// The file.
        path: String,
        /// What is wrong.
        reason: String,
    },
    /// A malformed `--impair` specification.
    #[error("--impair {spec}: {reason}")]
    Impair {
        /// The specification (clipped).
        spec: String,
        /// What is wrong.
        reason: String,
    },
    /// The socket could not be bound or configured.
    #[error("{what} {addr}: {source}")]
    Socket {
        /// What was being done.
        what: &'static str,
        /// The address.
        addr: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The plant refused this controller (different scenario, mode or dimensions).
    #[error("the plant refused this controller: {0}")]
    Refused(String),
    /// The scenario cannot be deployed (e.g. frames too large).
    #[error("{0}")]
    Config(String),
    /// The Noise handshake could not be set up (its library refused the parameters, or the
    /// random source failed).
    #[error("{0}")]
    Handshake(String),
    /// The operating system's random source failed.
    #[error("random source: {0}")]
    Random(String),
    /// The loop could not start (unreachable or singular initial pose).
    #[error(transparent)]
    Sim(#[from] etcoop_sim::SimError),
}
