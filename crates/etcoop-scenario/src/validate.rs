//! The limits of the scenario format (docs/cli.md, "Limits") and the field error of a section
//! check; the checks themselves are in `check.rs`.
use crate::error::ScenarioError;

/// Most controller samples of one run (`duration / sample_time`).
pub const MAX_SAMPLES: f64 = 1e6;
/// Most plant RK4 steps of one run (`duration / plant_step`).
pub const MAX_PLANT_STEPS: f64 = 1e7;
/// Most arms of a scenario.
pub const MAX_ARMS: usize = 16;
/// Longest scenario or arm name, bytes.
pub const MAX_NAME_BYTES: usize = 128;
/// Most interference send decisions of one run (Σ over interferers of `duration / period`).
pub const MAX_INTERFERER_DECISIONS: f64 = 2e6;
/// Largest scenario file, bytes.
pub const MAX_FILE_BYTES: u64 = 1 << 20;

/// A field error (the origin is filled in by `load`).
pub fn field(field: impl Into<String>, message: impl Into<String>) -> ScenarioError {
    ScenarioError::Field {
        origin: String::new(),
        field: field.into(),
        message: message.into(),
    }
}
