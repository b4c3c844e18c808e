//! The passive controller: `τ = 0` (no state, no parameters).
use super::{Controller, Measurement, Reference};
use crate::error::SimError;

/// Zero torque.
#[derive(Clone, Debug, Default)]
pub struct Passive;

impl Controller for Passive {
    fn name(&self) -> String {
        "none".into()
    }
    fn update(
        &mut self,
        _m: &Measurement,
        _r: Option<&Reference>,
        _x: &mut [f64],
        _dt: f64,
        tau: &mut [f64],
    ) -> Result<(), SimError> {
        tau.iter_mut().for_each(|t| *t = 0.0);
        Ok(())
    }
}
