//! `etcoop._etcoop`: the native part of the `etcoop` Python package (pyo3, abi3 for CPython
//! ≥ 3.9). The Python layer (`python/etcoop/__init__.py`) adds `Scenario`, `load` and the
//! distributed `sweep`; docs/python.md documents the API.
mod blocks;
mod convert;
mod errors;
mod figure;
mod gym;
mod linearize;
mod model;
mod scenario;
mod simulation;
mod sweep;

use pyo3::prelude::*;

/// The names of the trace.csv columns of a scenario (in order).
#[pyfunction]
#[pyo3(signature = (scenario, set=None))]
fn trace_columns(
    scenario: &Bound<'_, PyAny>,
    set: Option<&Bound<'_, PyAny>>,
) -> PyResult<Vec<String>> {
    let c = scenario::compiled(scenario, set)?;
    let sim = c
        .simulation()
        .map_err(|e| errors::sim_error(scenario.py(), &e))?;
    Ok(sim.trace().names.clone())
}

#[pymodule]
fn _etcoop(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(scenario::scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::scenario_source, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::tree, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::validate, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::to_toml, m)?)?;
    m.add_function(wrap_pyfunction!(simulation::run, m)?)?;
    m.add_function(wrap_pyfunction!(model::dynamics, m)?)?;
    m.add_function(wrap_pyfunction!(model::export_urdf, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_size, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_run, m)?)?;
    m.add_function(wrap_pyfunction!(trace_columns, m)?)?;
    m.add_function(wrap_pyfunction!(linearize::linearize, m)?)?;
    m.add_class::<gym::TransmissionCore>()?;
    m.add_class::<simulation::Simulation>()?;
    m.add_class::<simulation::RunResult>()?;
    m.add_class::<model::Model>()?;
    m.add_class::<blocks::Measurement>()?;
    m.add_class::<blocks::Reference>()?;
    m.add_class::<blocks::TriggerContext>()?;
    Ok(())
}
