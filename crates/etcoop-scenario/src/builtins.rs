//! Built-in scenarios: the files under `scenarios/` compiled into the binary, so
//! `etcoop run paper` works from anywhere. `source(x)` returns a built-in by name or reads `x`
//! as a file path.
use crate::error::ScenarioError;

/// (name, one-line description, TOML text).
pub const BUILTINS: &[(&str, &str, &str)] = &[
    (
        "paper",
        "the paper's two-arm lemniscate study (default controller)",
        include_str!("../../../scenarios/paper.toml"),
    ),
    (
        "paper-passive",
        "the paper's system with zero torque (the chain falls and swings)",
        include_str!("../../../scenarios/paper-passive.toml"),
    ),
    (
        "paper-tt-ab",
        "Case 1: TT-AB, time-triggered adaptive backstepping",
        include_str!("../../../scenarios/paper-tt-ab.toml"),
    ),
    (
        "paper-tt-auab",
        "Case 1: TT-AUAB, time-triggered state-augmented adaptive backstepping",
        include_str!("../../../scenarios/paper-tt-auab.toml"),
    ),
    (
        "paper-et-ab",
        "Case 2: ET-AB, AB with the proposed Lyapunov rule",
        include_str!("../../../scenarios/paper-et-ab.toml"),
    ),
    (
        "paper-et-auab",
        "Case 2: ET-AUAB, AUAB with the proposed Lyapunov rule",
        include_str!("../../../scenarios/paper-et-auab.toml"),
    ),
    (
        "paper-drop40",
        "Case 2: the proposed law with Bernoulli packet drop 0.4",
        include_str!("../../../scenarios/paper-drop40.toml"),
    ),
    (
        "paper-et-smc",
        "Case 3: ET-SMC with its state-error rule (paper gains but c = 100, see docs/theory.md)",
        include_str!("../../../scenarios/paper-et-smc.toml"),
    ),
    (
        "paper-et-ac",
        "Case 3: ET-AC with Xing's switching threshold",
        include_str!("../../../scenarios/paper-et-ac.toml"),
    ),
    (
        "paper-gains",
        "the proposed law with the paper's literal gains (diverges on this plant)",
        include_str!("../../../scenarios/paper-gains.toml"),
    ),
    (
        "paper-wlan",
        "the paper scenario over TrueTime's 802.11b WLAN with an interference node (BWshare 0.2)",
        include_str!("../../../scenarios/paper-wlan.toml"),
    ),
    (
        "paper-3d-passive",
        "two SCORBOT-ER VPlus arms and the 5 kg bar with zero torque: the 3-D chain falls and swings",
        include_str!("../../../scenarios/paper-3d-passive.toml"),
    ),
    (
        "paper-3d",
        "the paper's 3-D system (two 5-DOF SCORBOT-ER VPlus arms, 5 kg bar) with the proposed 3-D ET law (payload unknown)",
        include_str!("../../../scenarios/paper-3d.toml"),
    ),
    (
        "paper-truetime",
        "paper-wlan with TrueTime kernel nodes: periodic sensor, event-driven controller and actuator (CPUs, execution times)",
        include_str!("../../../scenarios/paper-truetime.toml"),
    ),
];

/// Names of the built-ins.
pub fn names() -> Vec<&'static str> {
    BUILTINS.iter().map(|b| b.0).collect()
}

/// A file name for messages: control characters (a newline in a path) escaped, so an error
/// stays one line.
fn origin_of(path: &str) -> String {
    if path.chars().any(char::is_control) {
        path.chars()
            .flat_map(|c| {
                if c.is_control() {
                    c.escape_default().collect::<Vec<_>>()
                } else {
                    vec![c]
                }
            })
            .collect()
    } else {
        path.to_string()
    }
}

/// `(origin, text)` of a built-in name or a file path. A file is read through a bound of
/// [`MAX_FILE_BYTES`](crate::validate::MAX_FILE_BYTES) + 1 bytes whatever it is (regular file,
/// FIFO, `/dev/stdin`, a device), so `/dev/zero` or a 5 MB pipe is rejected after reading at
/// most that much; it must be UTF-8 text.
pub fn source(name_or_path: &str) -> Result<(String, String), ScenarioError> {
    use std::io::Read as _;
    if let Some(b) = BUILTINS.iter().find(|b| b.0 == name_or_path) {
        return Ok((format!("built-in `{}`", b.0), b.2.to_string()));
    }
    let origin = origin_of(name_or_path);
    let not_found = |e: std::io::Error| ScenarioError::NotFound(origin.clone(), e.to_string());
    let limit = crate::validate::MAX_FILE_BYTES;
    let too_large = |what: String| ScenarioError::Parse {
        origin: origin.clone(),
        message: format!("{what} exceeds the limit of {limit} bytes (1 MiB)"),
        line: None,
    };
    let file = std::fs::File::open(name_or_path).map_err(not_found)?;
    // A regular file's size is known without reading it.
    if let Ok(m) = file.metadata() {
        if m.is_file() && m.len() > limit {
            return Err(too_large(format!("file of {} bytes", m.len())));
        }
    }
    let mut bytes = Vec::new();
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(not_found)?;
    if bytes.len() as u64 > limit {
        return Err(too_large(format!("input of more than {limit} bytes")));
    }
    match String::from_utf8(bytes) {
        Ok(t) => Ok((origin, t)),
        Err(e) => {
            let at = e.utf8_error().valid_up_to();
            let b = e.as_bytes();
            let line = b[..at].iter().filter(|&&c| c == b'\n').count() + 1;
            Err(ScenarioError::Parse {
                origin,
                message: format!(
                    "not UTF-8 text: byte 0x{:02x} at offset {at}",
                    b.get(at).copied().unwrap_or(0)
                ),
                line: Some(line),
            })
        }
    }
}
