//! The shared checks of every section (one function per rule). Each returns the field path and
//! a message naming the value, `(path, message)` ([`FieldError`]); `?` turns it into a
//! [`ScenarioError::Field`](crate::ScenarioError::Field) where a section returns that.
//!
//! Use them for new parameters, e.g. `positive("controller.my_gain", p.my_gain)?`,
//! `gains("my_gains", &p.k, true)?` (`controller.` is prepended), `unit_open("trigger.rho", r)?`.
//! Every number has already passed the magnitude rule of [`crate::decode::numbers`] (finite,
//! 0 or within [1e-15, 1e12]) when a section is checked.
use crate::decode::FieldError;
use crate::validate::MAX_NAME_BYTES;

fn fail(path: impl Into<String>, message: String) -> Result<(), FieldError> {
    Err((path.into(), message))
}

/// `v` finite and > 0.
pub fn positive(path: impl Into<String>, v: f64) -> Result<(), FieldError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        fail(path, format!("must be positive and finite, got {v}"))
    }
}

/// `v` finite and ≥ 0.
pub fn non_negative(path: impl Into<String>, v: f64) -> Result<(), FieldError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        fail(path, format!("must be non-negative and finite, got {v}"))
    }
}

/// `v` finite and > -1 (a relative error of a belief: `(1 + v)` times the true value).
pub fn above_minus_one(path: impl Into<String>, v: f64) -> Result<(), FieldError> {
    if v.is_finite() && v > -1.0 {
        Ok(())
    } else {
        fail(path, format!("must be finite and > -1, got {v}"))
    }
}

/// `v` in the open interval (0, 1).
pub fn unit_open(path: impl Into<String>, v: f64) -> Result<(), FieldError> {
    if v > 0.0 && v < 1.0 {
        Ok(())
    } else {
        fail(path, format!("must lie in (0, 1), got {v}"))
    }
}

/// `v` a probability, in the closed interval [0, 1].
pub fn probability(path: impl Into<String>, v: f64) -> Result<(), FieldError> {
    if (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        fail(path, format!("must be a probability in [0, 1], got {v}"))
    }
}

/// `v` finite and within `[lo, hi]`; `what` says what the range is (appended in parentheses).
pub fn in_range(
    path: impl Into<String>,
    v: f64,
    lo: f64,
    hi: f64,
    what: &str,
) -> Result<(), FieldError> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(())
    } else if what.is_empty() {
        fail(path, format!("must be in [{lo:e}, {hi:e}], got {v}"))
    } else {
        fail(
            path,
            format!("must be in [{lo:e}, {hi:e}] ({what}), got {v}"),
        )
    }
}

/// Every element finite (`path[i]` in the message).
pub fn finite(path: &str, vs: &[f64]) -> Result<(), FieldError> {
    match vs.iter().position(|v| !v.is_finite()) {
        Some(i) => fail(
            format!("{path}[{i}]"),
            format!("must be finite, got {}", vs[i]),
        ),
        None => Ok(()),
    }
}

/// `v` at most `limit` (the field `limit_name`, e.g. `sample_time` at most `duration`); `unit`
/// follows the limit in the message (`" s"` or empty).
pub fn at_most(
    path: impl Into<String>,
    v: f64,
    limit_name: &str,
    limit: f64,
    unit: &str,
) -> Result<(), FieldError> {
    if v <= limit {
        Ok(())
    } else {
        fail(
            path,
            format!("must not exceed {limit_name} ({limit}{unit}), got {v}"),
        )
    }
}

/// `total / period` a whole number (relative tolerance 1e-6): a run of whole periods. The
/// message names both fields, e.g. `duration / sample_time`.
pub fn whole_multiple(
    path: impl Into<String>,
    total: f64,
    period: f64,
    period_name: &str,
) -> Result<(), FieldError> {
    let n = total / period;
    if (n - n.round()).abs() > 1e-6 * n.max(1.0) {
        fail(
            path,
            format!(
                "must be a whole number of {period_name} periods, got {total} / {period} = {n}"
            ),
        )
    } else {
        Ok(())
    }
}

/// `controller.<name>[i]` must be finite and ≥ 0 (or > 0 with `strict`); a one-element slice
/// is reported as `controller.<name>`.
pub fn gains(name: &str, vs: &[f64], strict: bool) -> Result<(), FieldError> {
    for (i, v) in vs.iter().enumerate() {
        if !v.is_finite() || *v < 0.0 || (strict && *v == 0.0) {
            let what = if strict { "positive" } else { "non-negative" };
            let path = if vs.len() == 1 {
                format!("controller.{name}")
            } else {
                format!("controller.{name}[{i}]")
            };
            return fail(path, format!("must be {what} and finite, got {v}"));
        }
    }
    Ok(())
}

/// A display name: non-empty, at most [`MAX_NAME_BYTES`], no control characters (it goes into
/// one-line reports, CSV headers and figure titles).
pub fn name(path: &str, s: &str) -> Result<(), FieldError> {
    if s.trim().is_empty() {
        return fail(path, "must not be empty".into());
    }
    if s.len() > MAX_NAME_BYTES {
        return fail(
            path,
            format!(
                "{} bytes exceed the limit of {MAX_NAME_BYTES} bytes",
                s.len()
            ),
        );
    }
    if let Some(c) = s.chars().find(|c| c.is_control()) {
        return fail(
            path,
            format!("must not contain control characters, got {c:?}"),
        );
    }
    Ok(())
}

/// A singularity-robust inverse at `path` (`controller.sr_inverse`): `0 ≤ λ⁻ ≤ λ⁺`, `ς > 0`.
pub fn sr_inverse(
    path: &str,
    s: &etcoop_model::algorithms::sr_inverse::SrInverse,
) -> Result<(), FieldError> {
    non_negative(format!("{path}.lambda_minus"), s.lambda_minus)?;
    non_negative(format!("{path}.lambda_plus"), s.lambda_plus)?;
    if s.lambda_plus < s.lambda_minus {
        return fail(
            format!("{path}.lambda_plus"),
            format!(
                "must be >= lambda_minus ({}), got {}",
                s.lambda_minus, s.lambda_plus
            ),
        );
    }
    positive(format!("{path}.damping"), s.damping)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_rule_names_the_field_and_the_value() {
        assert!(positive("a", 1.0).is_ok());
        assert_eq!(
            positive("a", 0.0).unwrap_err(),
            ("a".into(), "must be positive and finite, got 0".into())
        );
        assert!(non_negative("b", 0.0).is_ok());
        assert_eq!(non_negative("b", -1.0).unwrap_err().0, "b");
        assert!(non_negative("b", f64::NAN).is_err());
        assert!(above_minus_one("c", -0.5).is_ok());
        assert!(above_minus_one("c", -1.0).is_err());
        assert!(unit_open("d", 1.0).is_err());
        assert!(probability("e", 1.0).is_ok());
        assert!(probability("e", 1.5).is_err());
        assert_eq!(
            finite("f", &[0.0, f64::INFINITY]).unwrap_err(),
            ("f[1]".into(), "must be finite, got inf".into())
        );
        assert!(whole_multiple("g", 1.0, 0.25, "h").is_ok());
        assert_eq!(
            whole_multiple("g", 1.0, 0.3, "h").unwrap_err().1,
            "must be a whole number of h periods, got 1 / 0.3 = 3.3333333333333335"
        );
        assert!(
            at_most("i", 2.0, "j", 1.0, " s").unwrap_err().1 == "must not exceed j (1 s), got 2"
        );
        assert!(in_range("k", 1e-3, 1e-14, 1e-2, "").is_ok());
        assert!(in_range("k", 1.0, 1e-14, 1e-2, "").is_err());
        assert_eq!(
            gains("l", &[1.0, 0.0], true).unwrap_err().0,
            "controller.l[1]"
        );
        assert_eq!(gains("l", &[-1.0], false).unwrap_err().0, "controller.l");
        assert!(name("m", " ").is_err());
        assert!(name("m", "a\nb").is_err());
    }
}
