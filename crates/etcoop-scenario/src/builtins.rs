//! Built-in scenarios: the files under `scenarios/` compiled into the binary, so
//! `etcoop run paper` works from anywhere. `source(x)` returns a built-in by name or reads `x`
//! as a file path.
use crate::error::ScenarioError;

/// (name, one-line description, TOML text).
pub const BUILTINS: &[(&str, &str, &str)] = &[
    ("paper", "the paper's two-arm lemniscate study (default controller)", include_str!("../../../scenarios/paper.toml")),
    (
        "paper-passive",
        "the paper's system with zero torque (the chain falls and swings)",
        include_str!("../../../scenarios/paper-passive.toml"),
    ),
];

/// Names of the built-ins.
pub fn names() -> Vec<&'static str> {
    BUILTINS.iter().map(|b| b.0).collect()
}

/// `(origin, text)` of a built-in name or a file path.
pub fn source(name_or_path: &str) -> Result<(String, String), ScenarioError> {
    if let Some(b) = BUILTINS.iter().find(|b| b.0 == name_or_path) {
        return Ok((format!("built-in `{}`", b.0), b.2.to_string()));
    }
    std::fs::read_to_string(name_or_path)
        .map(|t| (name_or_path.to_string(), t))
        .map_err(|e| ScenarioError::NotFound(name_or_path.to_string(), e.to_string()))
}
