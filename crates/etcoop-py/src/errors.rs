//! Rust errors as Python exceptions: `etcoop.ScenarioError` (a `ValueError` with `.field`,
//! `.kind`, `.origin`, `.line`, `.detail`, `.point`) and `etcoop.SimulationError`. Both are
//! defined in `etcoop/_errors.py` (plain Python classes, so they pickle across Dask workers).
use etcoop_scenario::ScenarioError;
use etcoop_sim::SimError;
use etcoop_sweep::SweepError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

fn make<'py>(py: Python<'py>, class: &str, args: Bound<'py, PyTuple>) -> PyErr {
    match py
        .import("etcoop._errors")
        .and_then(|m| m.getattr(class))
        .and_then(|c| c.call1(args))
    {
        Ok(v) => PyErr::from_value(v),
        Err(e) => e,
    }
}

/// The parts of a scenario error: `(kind, field, origin, line, detail)`.
fn parts(
    e: &ScenarioError,
) -> (
    &'static str,
    Option<String>,
    Option<String>,
    Option<usize>,
    String,
) {
    match e {
        ScenarioError::NotFound(name, why) => {
            ("not_found", None, Some(name.clone()), None, why.clone())
        }
        ScenarioError::Parse {
            origin,
            message,
            line,
        } => ("parse", None, Some(origin.clone()), *line, message.clone()),
        ScenarioError::Field {
            origin,
            field,
            message,
        } => (
            "field",
            Some(field.clone()),
            Some(origin.clone()),
            None,
            message.clone(),
        ),
        ScenarioError::Override { set, message } => (
            "override",
            Some(
                set.split_once('=')
                    .map(|s| s.0)
                    .unwrap_or(set)
                    .trim()
                    .to_string(),
            ),
            None,
            None,
            message.clone(),
        ),
    }
}

fn scenario_error_at(
    py: Python<'_>,
    e: &ScenarioError,
    message: String,
    point: Option<String>,
) -> PyErr {
    let (kind, field, origin, line, detail) = parts(e);
    let args = (message, kind, field, origin, line, detail, point);
    match args.into_pyobject(py) {
        Ok(t) => make(py, "ScenarioError", t),
        Err(e) => e,
    }
}

/// `etcoop.ScenarioError` of a scenario error (its message is the CLI's).
pub fn scenario_error(py: Python<'_>, e: &ScenarioError) -> PyErr {
    scenario_error_at(py, e, e.to_string(), None)
}

/// `etcoop.ScenarioError` for a bad value at `field`.
pub fn field_error(py: Python<'_>, origin: &str, field: &str, message: &str) -> PyErr {
    scenario_error(
        py,
        &ScenarioError::Field {
            origin: origin.to_string(),
            field: field.to_string(),
            message: message.to_string(),
        },
    )
}

/// `etcoop.SimulationError`: the run could not start.
pub fn sim_error(py: Python<'_>, e: &SimError) -> PyErr {
    sim_error_text(py, e.to_string())
}

/// `etcoop.SimulationError` with this message.
pub fn sim_error_text(py: Python<'_>, message: String) -> PyErr {
    match (message,).into_pyobject(py) {
        Ok(t) => make(py, "SimulationError", t),
        Err(e) => e,
    }
}

/// A sweep that cannot start: a grid point's `ScenarioError` (with `.point`), or a `ValueError`.
pub fn sweep_error(py: Python<'_>, e: &SweepError) -> PyErr {
    match e {
        SweepError::Range(r) => pyo3::exceptions::PyValueError::new_err(r.to_string()),
        SweepError::Scenario(s) => scenario_error(py, s),
        SweepError::GridPoint { point, source } => scenario_error_at(
            py,
            source,
            format!("sweep grid point {point}: {source}"),
            Some(point.clone()),
        ),
    }
}
