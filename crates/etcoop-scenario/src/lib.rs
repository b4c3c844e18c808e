//! # etcoop-scenario
//!
//! Scenario files: TOML → [`toml::Value`] → `--set` overrides ([`overrides`]) → spec structs with
//! `deny_unknown_fields` ([`spec`], errors carry the field path) → [`compile()`] (validation once,
//! at the boundary) → a [`Compiled`] scenario the simulator runs. Built-in scenarios in
//! [`builtins`]. The format is documented in `docs/scenarios.md`.
//!
//! Cargo feature `rapier` (off by default): `plant.engine = "rapier"` builds the rapier3d engine
//! of `etcoop-rapier` ([`spatial::ENGINES`] lists the engines of a build). Without it such a
//! scenario is an error at `plant.engine` naming the feature; the CLI and the Python package turn
//! it on.
#![warn(missing_docs)]

pub mod builtins;
pub mod check;
pub mod compile;
pub mod compiled;
pub mod decode;
pub mod error;
pub mod inspect;
pub mod kernels;
pub mod network;
pub mod overrides;
pub mod range;
pub mod sections;
pub mod spatial;
pub mod spec;
pub mod strict;
pub mod validate;

pub use compile::{compile, Compiled};
pub use error::ScenarioError;

/// Load a scenario by built-in name or file path, apply `key=value` overrides, compile.
/// A scenario file's relative `arms[].urdf` paths are read from the file's directory.
/// The notes of the overrides (a section's kind changed, fields dropped) are in
/// [`Compiled::notes`].
pub fn load(name_or_path: &str, sets: &[String]) -> Result<Compiled, ScenarioError> {
    let (origin, value, notes) = tree_noted(name_or_path, sets)?;
    let mut c = load_value(&origin, value)?;
    c.notes = notes;
    Ok(c)
}

/// [`load`] from the TOML text itself; `origin` names it in errors (a file name, `built-in x`).
/// Relative `arms[].urdf` paths are read from the current directory.
pub fn load_text(origin: &str, text: &str, sets: &[String]) -> Result<Compiled, ScenarioError> {
    let (value, notes) = tree_text_noted(origin, text, sets)?;
    let mut c = load_value(origin, value)?;
    c.notes = notes;
    Ok(c)
}

/// The value tree of a built-in or a file after the `key=value` overrides, not yet validated
/// (for callers that edit it further: sweeps, the Python bindings). Returns `(origin, tree)`.
/// A file's relative `arms[].urdf` paths are resolved against the file's directory, as by
/// [`load`].
/// The notes of the overrides are dropped ([`tree_noted`] keeps them).
pub fn tree(name_or_path: &str, sets: &[String]) -> Result<(String, toml::Value), ScenarioError> {
    tree_noted(name_or_path, sets).map(|(origin, value, _)| (origin, value))
}

/// [`tree`] and the notes of the overrides (see [`overrides::apply`]).
pub fn tree_noted(
    name_or_path: &str,
    sets: &[String],
) -> Result<(String, toml::Value, Vec<String>), ScenarioError> {
    let (origin, text) = builtins::source(name_or_path)?;
    let (mut value, notes) = tree_text_noted(&origin, &text, sets)?;
    if !builtins::names().contains(&name_or_path) {
        if let Some(d) = std::path::Path::new(name_or_path).parent() {
            spatial::resolve_urdf_paths(&mut value, d);
        }
    }
    Ok((origin, value, notes))
}

/// [`tree`] from the TOML text itself (no path is resolved).
pub fn tree_text(origin: &str, text: &str, sets: &[String]) -> Result<toml::Value, ScenarioError> {
    tree_text_noted(origin, text, sets).map(|(value, _)| value)
}

/// [`tree_text`] and the notes of the overrides (see [`overrides::apply`]).
pub fn tree_text_noted(
    origin: &str,
    text: &str,
    sets: &[String],
) -> Result<(toml::Value, Vec<String>), ScenarioError> {
    let mut value: toml::Value = toml::from_str(text).map_err(|e| parse_error(origin, text, &e))?;
    let mut notes = Vec::new();
    for s in sets {
        let note = overrides::apply(&mut value, s).map_err(|m| override_error(s, &m))?;
        notes.extend(note.map(|n| format!("--set {}: {n}", decode::clip(s))));
    }
    Ok((value, notes))
}

/// A TOML syntax error: the parser's message, or, where the parser gives none (a control
/// character or a bare carriage return in a comment or string), what character it stopped at;
/// the line in the error's position, the column in its message.
fn parse_error(origin: &str, text: &str, e: &toml::de::Error) -> ScenarioError {
    let start = e.span().map(|s| s.start.min(text.len()));
    let at = start.map(|s| {
        let s = (0..=s)
            .rev()
            .find(|&i| text.is_char_boundary(i))
            .unwrap_or(0);
        // At the end of a file that ends with a newline: the end of its last line.
        let p = if s == text.len() && text.ends_with('\n') {
            s - 1
        } else {
            s
        };
        let before = &text[..p];
        let line = before.matches('\n').count() + 1;
        let column = before.rsplit('\n').next().unwrap_or("").chars().count() + 1;
        (s, line, column)
    });
    let mut message = one_line(e.message());
    if message.is_empty() {
        message = match at.and_then(|(s, ..)| text[s..].chars().next()) {
            None => "unexpected end of the file".to_string(),
            Some('\r') => "a carriage return (U+000D) that does not end a line: TOML lines end with LF or CRLF".to_string(),
            Some(c) if c.is_control() => format!(
                "control character U+{:04X} is not allowed here (TOML allows only tab in comments and strings)",
                c as u32
            ),
            Some(c) => format!("unexpected character {c:?} (U+{:04X})", c as u32),
        };
    }
    if let Some((_, _, column)) = at {
        message = format!("{message} (column {column})");
    }
    ScenarioError::Parse {
        origin: origin.to_string(),
        message,
        line: at.map(|(_, l, _)| l),
    }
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
