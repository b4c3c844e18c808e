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
pub mod adaptation;
pub mod adaptive_backstepping;
pub mod backstepping_steps;
pub mod et_ac;
pub mod et_smc;
pub mod gravity_compensation;
pub mod object_space;
pub mod passive;
pub mod planar_task_space;
pub mod regressor;
pub mod spatial_backstepping;
pub mod spatial_task_space;
pub mod task_space;

use crate::error::SimError;
use nalgebra::DMatrix;

/// The reference a tracking law needs, or the configuration error naming the law (`law` is
/// called only then: no allocation on the sampling path).
pub fn required_reference(
    r: Option<&Reference>,
    law: impl FnOnce() -> String,
) -> Result<&Reference, SimError> {
    r.ok_or_else(|| {
        SimError::Config(format!(
            "controller `{}` needs a reference trajectory",
            law()
        ))
    })
}

/// Quantities an event-triggering rule may need from the controller (theory §8), refreshed at
/// every update. Controllers that do not compute a quantity leave it at its default.
#[derive(Clone, Debug, Default)]
pub struct TriggerSignals {
    /// `η e3` (Σn): the joint-space direction along which a torque error changes `V̇`.
    pub eta_e3: Vec<f64>,
    /// Dissipation `D(e) ≥ 0` of the time-triggered law (`V̇ ≤ −D − (ηe3)ᵀ(e_m + τ_d)`).
    pub dissipation: f64,
    /// Lyapunov function value `V` (excluding the parameter-error term, which is unknown).
    pub lyapunov: f64,
    /// `(I − W†W) J⁻ᵀ` (3k × Σn): maps a joint-torque error to the internal wrench it causes.
    pub internal_map: DMatrix<f64>,
    /// `‖e_F‖ = ‖F_Id − F_I‖`, N.
    pub internal_force_error: f64,
    /// Joint-space state error `x̃ = (q − q_d, q̇ − q̇_d)` stacked per arm (ET-SMC's rule).
    pub state_error: Vec<f64>,
}

/// What the sensors report at a sample instant.
#[derive(Clone, Copy, Debug)]
pub struct Measurement<'a> {
    /// Sample time, s.
    pub t: f64,
    /// Joint positions (Σn), rad.
    pub q: &'a [f64],
    /// Joint velocities (Σn), rad/s.
    pub qd: &'a [f64],
    /// Object pose `(p_x, p_z, φ)` (for a spatial plant: its x–z-plane projection, with
    /// `φ = atan2(R_zx, R_xx)` the angle of the object's x axis above the horizontal).
    pub xo: [f64; 3],
    /// Object twist (for a spatial plant: `(v_x, v_z, −ω_y)`).
    pub xod: [f64; 3],
    /// Wrist wrenches `F` (3k planar, 6k spatial: `(f, n)` per arm, world axes), applied by each
    /// end-effector on the object.
    pub wrench: &'a [f64],
    /// The torque the actuator holds (Σn), reported with the sensor data (the paper's Remark 1:
    /// τ̄ is what drives the arms); empty when unknown.
    pub tau_applied: &'a [f64],
    /// The full 3-D object state of a spatial plant (`None` for a planar one).
    pub spatial: Option<SpatialMeasurement>,
}

/// The 3-D object state a spatial plant's sensors report.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SpatialMeasurement {
    /// Centre-of-mass position, world, m.
    pub position: [f64; 3],
    /// Orientation as a unit quaternion `(w, x, y, z)`.
    pub quaternion: [f64; 4],
    /// Twist `(v_o, ω_o)`: centre-of-mass velocity and angular velocity, world axes.
    pub twist: [f64; 6],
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

/// A named slice of a controller's state vector (for reading, e.g. the parameter estimates).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StatePart {
    /// Name: `zeta` (ζ, the augmented integral state), `z_f` (force-loop integrator),
    /// `lambda_hat` (Λ̂, the parameter estimates).
    pub name: &'static str,
    /// Indices into the state vector.
    pub range: std::ops::Range<usize>,
}

impl StatePart {
    /// Consecutive parts with these names and lengths, starting at index 0.
    pub fn layout(parts: &[(&'static str, usize)]) -> Vec<StatePart> {
        let mut o = 0;
        parts
            .iter()
            .map(|&(name, n)| {
                o += n;
                StatePart {
                    name,
                    range: o - n..o,
                }
            })
            .collect()
    }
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
    /// Names of the parts of the state vector (they cover it in order; none by default).
    fn state_parts(&self) -> Vec<StatePart> {
        Vec::new()
    }
    /// Compute `tau` (Σn) from the measurement and advance the state `x` by `dt`.
    fn update(
        &mut self,
        m: &Measurement,
        r: Option<&Reference>,
        x: &mut [f64],
        dt: f64,
        tau: &mut [f64],
    ) -> Result<(), SimError>;
    /// Trigger signals of the last update, for controllers that expose them.
    fn signals(&self) -> Option<&TriggerSignals> {
        None
    }
    /// Names of the parameter estimates Λ̂, the state part `lambda_hat`, in its order (the
    /// trace's `lambda_hat_{name}` columns, docs/outputs.md); empty for a law that does not
    /// adapt.
    fn estimate_names(&self) -> Vec<String> {
        Vec::new()
    }
    /// The true value of each estimate from the plant's own parameters (`plant`: the true
    /// model and disturbance), in the order of [`Controller::estimate_names`]; `None` when the
    /// estimates have no constant truth (the lumped regressor's torques) or the law does not
    /// adapt.
    fn estimate_truth(&self, _plant: &crate::plant_kind::PlantKind) -> Option<Vec<f64>> {
        None
    }
}
