//! # etcoop-scenario
//!
//! Scenario files: TOML → [`toml::Value`] → `--set` overrides ([`overrides`]) → spec structs with
//! `deny_unknown_fields` ([`spec`], errors carry the field path) → [`compile()`] (validation once,
//! at the boundary) → a [`Compiled`] scenario the simulator runs. Built-in scenarios in
//! [`builtins`]. The format is documented in `docs/scenarios.md`.
#![warn(missing_docs)]

pub mod builtins;
pub mod compile;
pub mod decode;
pub mod error;
pub mod inspect;
pub mod kernels;
pub mod network;
pub mod overrides;
pub mod range;
pub mod spatial;
pub mod spec;
pub mod validate;

pub use compile::{compile, Compiled};
pub use error::ScenarioError;

/// Load a scenario by built-in name or file path, apply `key=value` overrides, compile.
/// A scenario file's relative `arms[].urdf` paths are read from the file's directory.
pub fn load(name_or_path: &str, sets: &[String]) -> Result<Compiled, ScenarioError> {
    let (origin, value) = tree(name_or_path, sets)?;
    load_value(&origin, value)
}

/// [`load`] from the TOML text itself; `origin` names it in errors (a file name, `built-in x`).
/// Relative `arms[].urdf` paths are read from the current directory.
pub fn load_text(origin: &str, text: &str, sets: &[String]) -> Result<Compiled, ScenarioError> {
    load_value(origin, tree_text(origin, text, sets)?)
}

/// The value tree of a built-in or a file after the `key=value` overrides, not yet validated
/// (for callers that edit it further: sweeps, the Python bindings). Returns `(origin, tree)`.
/// A file's relative `arms[].urdf` paths are resolved against the file's directory, as by
/// [`load`].
pub fn tree(name_or_path: &str, sets: &[String]) -> Result<(String, toml::Value), ScenarioError> {
    let (origin, text) = builtins::source(name_or_path)?;
    let mut value = tree_text(&origin, &text, sets)?;
    if !builtins::names().contains(&name_or_path) {
        if let Some(d) = std::path::Path::new(name_or_path).parent() {
            spatial::resolve_urdf_paths(&mut value, d);
        }
    }
    Ok((origin, value))
}

/// [`tree`] from the TOML text itself (no path is resolved).
pub fn tree_text(origin: &str, text: &str, sets: &[String]) -> Result<toml::Value, ScenarioError> {
    let mut value: toml::Value = toml::from_str(text).map_err(|e| ScenarioError::Parse {
        origin: origin.to_string(),
        message: one_line(e.message()),
        line: e.span().map(|s| text[..s.start].lines().count().max(1)),
    })?;
    for s in sets {
        overrides::apply(&mut value, s).map_err(|m| override_error(s, &m))?;
    }
    Ok(value)
}

/// The error of an override `set` (`key=value` text) that could not be applied.
pub fn override_error(set: &str, message: &str) -> ScenarioError {
    ScenarioError::Override {
        set: decode::clip(set),
        message: one_line(message),
    }
}

/// [`load`] from a value tree (after overrides); `origin` names it in errors.
pub fn load_value(origin: &str, value: toml::Value) -> Result<Compiled, ScenarioError> {
    let origin = origin.to_string();
    let spec = spec::from_value(value).map_err(|(field, message)| ScenarioError::Field {
        origin: origin.clone(),
        field,
        message: one_line(&message),
    })?;
    compile(spec).map_err(|e| match e {
        ScenarioError::Field { field, message, .. } => ScenarioError::Field {
            origin,
            field,
            message,
        },
        other => other,
    })
}

/// Collapse a parser's multi-line message into one line: drop the `in `path`` context lines
/// serde/toml append (the field path is reported separately) and join the rest with `: `.
fn one_line(message: &str) -> String {
    let is_context = |l: &str| l.starts_with("in `") && l.ends_with('`');
    let parts: Vec<&str> = message
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !is_context(l))
        .collect();
    let s = parts.join(": ");
    // User text (keys, values) is echoed in messages: keep them readable.
    if s.len() > 1000 {
        let cut = (0..=1000)
            .rev()
            .find(|&i| s.is_char_boundary(i))
            .unwrap_or(0);
        format!("{}…", &s[..cut])
    } else {
        s
    }
}
