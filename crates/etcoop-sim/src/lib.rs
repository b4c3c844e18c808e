//! # etcoop-sim
//!
//! The sampled-data closed loop around the closed-chain plant of `etcoop-model`:
//! [`plant`] (state, derivative, divergence checks), [`integrator`] (fixed-step RK4 that stops
//! exactly at event instants), [`disturbance`], [`controllers`] (one per file behind the
//! [`controllers::Controller`] trait), [`closed_loop`] (the documented step sequence),
//! [`trace`] (what a run produces) and [`summary`].
#![warn(missing_docs)]
#![allow(clippy::needless_range_loop)]

pub mod closed_loop;
pub mod controllers;
pub mod disturbance;
pub mod error;
pub mod integrator;
pub mod metrics;
pub mod plant;
pub mod reference;
pub mod sensors;
pub mod summary;
pub mod trace;
pub mod triggers;

pub use closed_loop::{run, Blocks, CommStats, RunConfig, RunOutput};
pub use error::SimError;
