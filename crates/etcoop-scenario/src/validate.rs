//! Validation helpers for `compile` (one per rule, every message names the field and the value)
//! and the limits of the scenario format (docs/cli.md, "Limits").
//!
//! Use them for new parameters, e.g. `positive("controller.my_gain", p.my_gain)?`,
//! `gains("my_gains", &p.k, true)?` (`controller.` is prepended), `unit_open("trigger.rho", r)?`.
//! Every number has already passed the magnitude rule of [`crate::decode::numbers`] (finite,
//! 0 or within [1e-15, 1e12]) when `compile` runs.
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

/// `v` finite and > 0.
pub fn positive(name: &str, v: f64) -> Result<(), ScenarioError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(field(name, format!("must be positive and finite, got {v}")))
    }
}

/// `v` finite and ≥ 0.
pub fn non_negative(name: &str, v: f64) -> Result<(), ScenarioError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(field(
            name,
            format!("must be non-negative and finite, got {v}"),
        ))
    }
}

/// `v` in the open interval (0, 1).
pub fn unit_open(name: &str, v: f64) -> Result<(), ScenarioError> {
    if v > 0.0 && v < 1.0 {
        Ok(())
    } else {
        Err(field(name, format!("must lie in (0, 1), got {v}")))
    }
}

/// Every element finite (`name[i]` in the message).
pub fn finite(name: &str, vs: &[f64]) -> Result<(), ScenarioError> {
    for (i, v) in vs.iter().enumerate() {
        if !v.is_finite() {
            return Err(field(
                format!("{name}[{i}]"),
                format!("must be finite, got {v}"),
            ));
        }
    }
    Ok(())
}

/// `controller.<name>[i]` must be finite and ≥ 0 (or > 0 with `strict`); a one-element slice
/// is reported as `controller.<name>`.
pub fn gains(name: &str, vs: &[f64], strict: bool) -> Result<(), ScenarioError> {
    for (i, v) in vs.iter().enumerate() {
        if !v.is_finite() || *v < 0.0 || (strict && *v == 0.0) {
            let what = if strict { "positive" } else { "non-negative" };
            let path = if vs.len() == 1 {
                format!("controller.{name}")
            } else {
                format!("controller.{name}[{i}]")
            };
            return Err(field(path, format!("must be {what} and finite, got {v}")));
        }
    }
    Ok(())
}

/// A display name: non-empty, at most [`MAX_NAME_BYTES`], no control characters (it goes into
/// one-line reports, CSV headers and figure titles).
pub fn name(path: &str, s: &str) -> Result<(), ScenarioError> {
    if s.trim().is_empty() {
        return Err(field(path, "must not be empty"));
    }
    if s.len() > MAX_NAME_BYTES {
        return Err(field(
            path,
            format!(
                "{} bytes exceed the limit of {MAX_NAME_BYTES} bytes",
                s.len()
            ),
        ));
    }
    if let Some(c) = s.chars().find(|c| c.is_control()) {
        return Err(field(
            path,
            format!("must not contain control characters, got {c:?}"),
        ));
    }
    Ok(())
}

/// A singularity-robust inverse at `path` (`controller.sr_inverse`): `0 ≤ λ⁻ ≤ λ⁺`, `ς > 0`.
pub fn sr_inverse(
    path: &str,
    s: &etcoop_model::algorithms::sr_inverse::SrInverse,
) -> Result<(), ScenarioError> {
    non_negative(&format!("{path}.lambda_minus"), s.lambda_minus)?;
    non_negative(&format!("{path}.lambda_plus"), s.lambda_plus)?;
    if s.lambda_plus < s.lambda_minus {
        return Err(field(
            format!("{path}.lambda_plus"),
            format!(
                "must be >= lambda_minus ({}), got {}",
                s.lambda_minus, s.lambda_plus
            ),
        ));
    }
    positive(&format!("{path}.damping"), s.damping)
}
