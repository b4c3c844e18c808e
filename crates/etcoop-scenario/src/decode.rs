//! Decoding TOML value trees with the full field path in every error.
//!
//! serde's internally tagged enums (`kind = "…"`) buffer their content, so a type error inside
//! `[trigger]` would name only `trigger`, and a kind without parameters (`tt`, `ideal`,
//! `none`) would silently accept any key. The scenario loader therefore decodes in two phases:
//!
//! 1. [`numbers`] checks every number of the tree against the magnitude limits, and [`tagged`]
//!    checks each tagged table: `kind` must be a known string, and the other keys are decoded
//!    into the kind's parameter type through [`serde_path_to_error`] with the table's path as
//!    prefix ([`params`]); a kind without parameters accepts no key ([`no_params`]).
//! 2. The checked tree is deserialised into the spec structs (which can then no longer fail
//!    inside a tagged table).
//!
//! A tagged section is described by a [`Kinds`] table, one line per kind, so a new controller,
//! trigger or channel is one more line: `("my-law", params::<MyLawParams>)`.
use serde::de::DeserializeOwned;
use toml::Value;

/// `(field path, message)`: the path in the spec's notation (`arms[0].links[1].mass`).
pub type FieldError = (String, String);

/// Checks the parameter table of one kind (the table without `kind`) at a path.
pub type Check = fn(Value, &str) -> Result<(), FieldError>;

/// The kinds of a tagged section: `(kind, checker)`.
pub type Kinds = &'static [(&'static str, Check)];

/// Largest magnitude of any number in a scenario (SI units), see the limits table.
pub const MAX_MAGNITUDE: f64 = 1e12;
/// Smallest non-zero magnitude of any number in a scenario (smaller values are below the
/// simulation's numerical resolution, and their reciprocals overflow).
pub const MIN_MAGNITUDE: f64 = 1e-15;
/// Longest string value, bytes.
pub const MAX_STRING_BYTES: usize = 4096;
/// Integer fields exempt from [`MAX_MAGNITUDE`] (any 64-bit value is meaningful).
const UNBOUNDED_INTEGERS: &[&str] = &["seed"];

/// `prefix` + a serde path (`.` is the root, `[i]` an index).
pub fn join(prefix: &str, inner: &str) -> String {
    match (prefix, inner) {
        (p, ".") | (p, "") => p.to_string(),
        ("", i) => i.to_string(),
        (p, i) if i.starts_with('[') => format!("{p}{i}"),
        (p, i) => format!("{p}.{i}"),
    }
}

/// Deserialise `v` as `T`; an error names `prefix` + the path inside `v`.
pub fn at<T: DeserializeOwned>(v: Value, prefix: &str) -> Result<T, FieldError> {
    serde_path_to_error::deserialize(crate::strict::Strict(v)).map_err(|e| {
        let inner = e.path().to_string();
        let message = e.inner().message().trim().to_string();
        let mut path = join(prefix, &inner);
        // serde reports a missing field at its table: name the field itself.
        if let Some(f) = message
            .strip_prefix("missing field `")
            .and_then(|r| r.split('`').next())
        {
            path = join(&path, f);
        }
        (path, message)
    })
}

/// A [`Check`] that decodes the parameters as `T`.
pub fn params<T: DeserializeOwned>(v: Value, path: &str) -> Result<(), FieldError> {
    at::<T>(v, path).map(|_| ())
}

/// A [`Check`] for a kind without parameters: any key is an unknown field.
pub fn no_params(v: Value, path: &str) -> Result<(), FieldError> {
    match v.as_table().and_then(|t| t.keys().next()) {
        None => Ok(()),
        Some(k) => Err((
            join(path, k),
            format!("unknown field `{k}`: this kind has no parameters"),
        )),
    }
}

/// Check the tagged table `v` at `path` against `kinds` (see the module doc).
pub fn tagged(v: &Value, path: &str, kinds: Kinds) -> Result<(), FieldError> {
    let names = || {
        kinds
            .iter()
            .map(|k| format!("`{}`", k.0))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let Some(t) = v.as_table() else {
        return Err((
            path.to_string(),
            format!(
                "expected a table with `kind` (one of {}), got {}",
                names(),
                v.type_str()
            ),
        ));
    };
    let kind_path = join(path, "kind");
    let kind = match t.get("kind") {
        None => return Err((kind_path, format!("missing: one of {}", names()))),
        Some(Value::String(s)) => s.as_str(),
        Some(other) => {
            return Err((
                kind_path,
                format!(
                    "expected a string (one of {}), got {}",
                    names(),
                    other.type_str()
                ),
            ))
        }
    };
    let Some((_, check)) = kinds.iter().find(|k| k.0 == kind) else {
        return Err((
            kind_path,
            format!("unknown kind `{}`, expected one of {}", clip(kind), names()),
        ));
    };
    let mut rest = t.clone();
    rest.remove("kind");
    check(Value::Table(rest), path).map_err(|(p, m)| {
        let m = if m.starts_with("unknown field") && !m.contains("(kind `") {
            format!("{m} (kind `{kind}`)")
        } else {
            m
        };
        (p, m)
    })
}

/// A string for an error message, cut to 60 characters.
pub fn clip(s: &str) -> String {
    if s.chars().count() <= 60 {
        s.to_string()
    } else {
        format!("{}…", s.chars().take(60).collect::<String>())
    }
}

/// Check every number and string of the tree: floats finite with magnitude 0 or in
/// [[`MIN_MAGNITUDE`], [`MAX_MAGNITUDE`]], integers within [`MAX_MAGNITUDE`] (except `seed`),
/// strings at most [`MAX_STRING_BYTES`] long.
pub fn numbers(v: &Value, path: &str) -> Result<(), FieldError> {
    match v {
        Value::Float(x) => float(*x, path),
        Value::Integer(i) => {
            let last = path.rsplit('.').next().unwrap_or(path);
            if UNBOUNDED_INTEGERS.contains(&last) || (*i as f64).abs() <= MAX_MAGNITUDE {
                Ok(())
            } else {
                Err((
                    path.to_string(),
                    format!("{i} exceeds the magnitude limit {MAX_MAGNITUDE:e}"),
                ))
            }
        }
        Value::String(s) if s.len() > MAX_STRING_BYTES => Err((
            path.to_string(),
            format!(
                "string of {} bytes exceeds the limit of {MAX_STRING_BYTES} bytes",
                s.len()
            ),
        )),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .try_for_each(|(i, x)| numbers(x, &format!("{path}[{i}]"))),
        Value::Table(t) => t.iter().try_for_each(|(k, x)| numbers(x, &join(path, k))),
        _ => Ok(()),
    }
}

/// The magnitude rule for one float (see [`numbers`]).
pub fn float(x: f64, path: &str) -> Result<(), FieldError> {
    let m = if x.is_nan() {
        "must be a number, got NaN".to_string()
    } else if x.is_infinite() {
        format!("must be finite, got {x}")
    } else if x.abs() > MAX_MAGNITUDE {
        format!("{x:e} exceeds the magnitude limit {MAX_MAGNITUDE:e}")
    } else if x != 0.0 && x.abs() < MIN_MAGNITUDE {
        format!("{x:e} is below the smallest non-zero magnitude {MIN_MAGNITUDE:e} (use 0 or a larger value)")
    } else {
        return Ok(());
    };
    Err((path.to_string(), m))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_join_like_serde() {
        assert_eq!(join("trigger", "."), "trigger");
        assert_eq!(join("network", "[0].bits"), "network[0].bits");
        assert_eq!(
            join("network", "interferers[0].bits"),
            "network.interferers[0].bits"
        );
        assert_eq!(join("", "a.b"), "a.b");
    }

    #[test]
    fn numbers_name_the_element() {
        let v: Value = toml::from_str("a = { b = [1.0, nan] }").unwrap();
        let (p, m) = numbers(&v, "").unwrap_err();
        assert_eq!(p, "a.b[1]");
        assert!(m.contains("NaN"), "{m}");
        let v: Value = toml::from_str("seed = 9223372036854775807").unwrap();
        assert!(numbers(&v, "").is_ok());
        let v: Value = toml::from_str("x = { seed = 1, y = 9223372036854775807 }").unwrap();
        assert_eq!(numbers(&v, "").unwrap_err().0, "x.y");
        for bad in [1e13, -1e300, 1e-320, -1e-16] {
            assert!(float(bad, "f").is_err(), "{bad}");
        }
        for ok in [0.0, -0.0, 1e12, -1e-15, 9.8] {
            assert!(float(ok, "f").is_ok(), "{ok}");
        }
    }
}
