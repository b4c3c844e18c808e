//! # etcoop-sim
//!
//! The sampled-data closed loop around the closed-chain plant of `etcoop-model`:
//! [`plant`] (state, derivative, divergence checks), [`spatial_plant`] (the 3-D one),
//! [`engine`] (the interface of an external 3-D engine), [`plant_kind`] (the plant a run drives), [`integrator`] (fixed-step RK4 that stops
//! exactly at event instants), [`disturbance`], [`controllers`] (one per file behind the
//! [`controllers::Controller`] trait), [`triggers`], [`sensors`], [`kernels`] (TrueTime-class node CPUs and schedulers), [`simulation`] (the steppable
//! loop and its documented step sequence: plant side, controller side, link), [`config`] (what a
//! run is), [`trace`] (what a run produces), [`metrics`] and [`summary`].
#![warn(missing_docs)]
#![allow(clippy::needless_range_loop)]

pub mod config;
pub mod controllers;
pub mod disturbance;
pub mod engine;
pub mod error;
pub mod identifiability;
pub mod integrator;
pub mod kernels;
pub mod linearize;
pub mod metrics;
pub mod plant;
pub mod plant_kind;
pub mod reference;
pub mod sensors;
pub mod simulation;
pub mod spatial_plant;
pub mod summary;
pub mod trace;
pub mod triggers;

pub use config::{RunConfig, StepInputs, TriggerReference};
pub use error::SimError;
pub use simulation::{Blocks, CommStats, RunOutput, Simulation, Status};
