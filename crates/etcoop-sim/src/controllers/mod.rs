//! Controllers: one per file behind the small [`Controller`] trait. A controller's *parameters*
//! and *scratch memory* live in the struct; its *state* (integrators, parameter estimates) is a
//! flat vector owned by the simulation and passed in, so a run's state is all in one place.
//!
//! Interface of every controller (inputs → outputs):
//! - inputs: a [`Measurement`] at the sample instant `t_k` (q, q̇, x_o, ẋ_o, wrist wrenches F),
//!   the [`Reference`] at `t_k` if the scenario has one, the controller state `x`, the sample
//!   period `dt`;
//! - output: the commanded joint torques `τ` (Σn), written into a buffer;
//! - state update: `x(t_{k+1})` written in place (explicit Euler over `dt` where the law has
//!   integrators).
pub mod gravity_compensation;
pub mod passive;

use crate::error::SimError;

/// What the sensors report at a sample instant.
#[derive(Clone, Copy, Debug)]
pub struct Measurement<'a> {
    /// Sample time, s.
    pub t: f64,
    /// Joint positions (Σn), rad.
    pub q: &'a [f64],
    /// Joint velocities (Σn), rad/s.
    pub qd: &'a [f64],
    /// Object pose `(p_x, p_z, φ)`.
    pub xo: [f64; 3],
    /// Object twist.
    pub xod: [f64; 3],
    /// Wrist wrenches `F` (3k), applied by each end-effector on the object.
    pub wrench: &'a [f64],
}

/// Desired object motion at a sample instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Reference {
    /// Desired pose `x_d`.
    pub x: [f64; 3],
    /// `ẋ_d`.
    pub v: [f64; 3],
    /// `ẍ_d`.
    pub a: [f64; 3],
}

/// A sampled-data controller.
pub trait Controller: Send {
    /// Short name for reports.
    fn name(&self) -> String;
    /// Length of the controller state vector.
    fn state_len(&self) -> usize {
        0
    }
    /// Initial state.
    fn init_state(&mut self, _x: &mut [f64]) {}
    /// Compute `tau` (Σn) from the measurement and advance the state `x` by `dt`.
    fn update(
        &mut self,
        m: &Measurement,
        r: Option<&Reference>,
        x: &mut [f64],
        dt: f64,
        tau: &mut [f64],
    ) -> Result<(), SimError>;
}
