//! Scenarios from Python: a built-in name or a file path, or a dict (an `etcoop.Scenario`), plus
//! overrides; validated by `etcoop_scenario` with the CLI's field-path errors.
use crate::convert::{py_to_toml, toml_to_py};
use crate::errors::scenario_error;
use etcoop_scenario::{override_error, Compiled};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};
use toml::Value as Toml;

/// Where a dict scenario came from, for errors: its `origin` attribute, or `scenario dict`.
fn origin_of(obj: &Bound<'_, PyAny>) -> String {
    obj.getattr("origin")
        .ok()
        .and_then(|o| o.extract::<String>().ok())
        .unwrap_or_else(|| "scenario dict".to_string())
}

/// Apply overrides: a mapping `{path: value}` (Python values) or a sequence of `"path=value"`
/// strings (parsed exactly as `--set`).
pub fn apply_sets(origin: &str, tree: &mut Toml, set: &Bound<'_, PyAny>) -> PyResult<()> {
    let py = set.py();
    if set.is_none() {
        return Ok(());
    }
    if set.is_instance_of::<PyList>() || set.is_instance_of::<PyTuple>() {
        for s in set.try_iter()? {
            let s: String = s?.extract()?;
            etcoop_scenario::overrides::apply(tree, &s)
                .map_err(|m| scenario_error(py, &override_error(&s, &m)))?;
        }
        return Ok(());
    }
    let Ok(d) = set.cast::<PyDict>() else {
        return Err(pyo3::exceptions::PyTypeError::new_err(
            "set: expected a dict {\"path\": value} or a list of \"path=value\" strings",
        ));
    };
    for (k, v) in d.iter() {
        let key: String = k.extract()?;
        let value = py_to_toml(&v, &key, origin)?;
        let text = format!("{key}={value}");
        etcoop_scenario::overrides::apply_value(tree, &key, value)
            .map_err(|m| scenario_error(py, &override_error(&text, &m)))?;
    }
    Ok(())
}

/// `(origin, tree)` of a scenario argument with overrides, not validated.
pub fn resolve(obj: &Bound<'_, PyAny>, set: Option<&Bound<'_, PyAny>>) -> PyResult<(String, Toml)> {
    let py = obj.py();
    let name: Option<String> = if let Ok(s) = obj.cast::<PyString>() {
        Some(s.extract::<String>()?)
    } else if obj.hasattr("__fspath__")? {
        Some(obj.call_method0("__fspath__")?.extract()?)
    } else {
        None
    };
    let (origin, mut tree) = match name {
        Some(n) => etcoop_scenario::tree(&n, &[]).map_err(|e| scenario_error(py, &e))?,
        None => {
            let origin = origin_of(obj);
            let tree = py_to_toml(obj, "", &origin)?;
            if !tree.is_table() {
                return Err(pyo3::exceptions::PyTypeError::new_err(
                    "scenario: expected a built-in name, a file path or a dict (etcoop.Scenario)",
                ));
            }
            (origin, tree)
        }
    };
    if let Some(s) = set {
        apply_sets(&origin, &mut tree, s)?;
    }
    Ok((origin, tree))
}

/// Validate and compile.
pub fn compile(py: Python<'_>, origin: &str, tree: Toml) -> PyResult<Compiled> {
    etcoop_scenario::load_value(origin, tree).map_err(|e| scenario_error(py, &e))
}

/// `resolve` then `compile`.
pub fn compiled(obj: &Bound<'_, PyAny>, set: Option<&Bound<'_, PyAny>>) -> PyResult<Compiled> {
    let (origin, tree) = resolve(obj, set)?;
    compile(obj.py(), &origin, tree)
}

/// The built-in scenarios: `[(name, description)]`.
#[pyfunction]
pub fn scenarios() -> Vec<(&'static str, &'static str)> {
    etcoop_scenario::builtins::BUILTINS
        .iter()
        .map(|b| (b.0, b.1))
        .collect()
}

/// The commented TOML source of a built-in (what `etcoop scenarios --print NAME` prints).
#[pyfunction]
pub fn scenario_source(name: &str) -> PyResult<&'static str> {
    etcoop_scenario::builtins::BUILTINS
        .iter()
        .find(|b| b.0 == name)
        .map(|b| b.2)
        .ok_or_else(|| {
            pyo3::exceptions::PyKeyError::new_err(format!(
                "{name}: not a built-in scenario (known: {})",
                etcoop_scenario::builtins::names().join(", ")
            ))
        })
}

/// `(origin, tree as dict)` of a scenario with overrides; validated when `validate`.
#[pyfunction]
#[pyo3(signature = (scenario, set=None, validate=true))]
pub fn tree<'py>(
    scenario: &Bound<'py, PyAny>,
    set: Option<&Bound<'py, PyAny>>,
    validate: bool,
) -> PyResult<(String, Bound<'py, PyAny>)> {
    let py = scenario.py();
    let (origin, tree) = resolve(scenario, set)?;
    if validate {
        compile(py, &origin, tree.clone())?;
    }
    Ok((origin, toml_to_py(py, &tree)?))
}

/// Validate a scenario (raises `ScenarioError`).
#[pyfunction]
#[pyo3(signature = (scenario, set=None))]
pub fn validate(scenario: &Bound<'_, PyAny>, set: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
    compiled(scenario, set).map(|_| ())
}

/// The scenario as TOML text (a file `etcoop run` reads).
#[pyfunction]
#[pyo3(signature = (scenario, set=None))]
pub fn to_toml(scenario: &Bound<'_, PyAny>, set: Option<&Bound<'_, PyAny>>) -> PyResult<String> {
    let (_, tree) = resolve(scenario, set)?;
    toml::to_string(&tree).map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))
}
