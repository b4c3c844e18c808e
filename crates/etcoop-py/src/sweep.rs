//! Sweeps from Python over `etcoop_sweep` (the plan, run order and runner `etcoop sweep` uses):
//! `sweep_size` validates a plan, `sweep_run` runs a range of its indices on rayon with the
//! GIL released. `etcoop.sweep` (Python) calls `sweep_run` once locally, or once per chunk on
//! the workers of a Dask or Ray cluster.
use crate::convert::{json_to_py, py_to_toml, toml_to_py};
use crate::errors::sweep_error;
use crate::scenario::resolve;
use etcoop_sweep::{Axis, Plan, Record};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Duration;

/// The axes of `params`: a dict `{path: values}` (in its order) or a list of `(path, values)`.
fn axes(params: &Bound<'_, PyAny>, origin: &str) -> PyResult<Vec<Axis>> {
    let pairs: Vec<(String, Bound<'_, PyAny>)> = if let Ok(d) = params.cast::<PyDict>() {
        d.iter()
            .map(|(k, v)| Ok((k.extract::<String>()?, v)))
            .collect::<PyResult<_>>()?
    } else if params.is_none() {
        Vec::new()
    } else {
        params
            .try_iter()?
            .map(|p| p?.extract::<(String, Bound<'_, PyAny>)>())
            .collect::<PyResult<_>>()?
    };
    pairs
        .into_iter()
        .map(|(path, vals)| {
            if vals.is_instance_of::<PyString>() {
                return Err(pyo3::exceptions::PyTypeError::new_err(format!(
                    "params[{path:?}]: expected a sequence of values, got a str"
                )));
            }
            let values = vals
                .try_iter()?
                .enumerate()
                .map(|(i, v)| py_to_toml(&v?, &format!("{path}[{i}]"), origin))
                .collect::<PyResult<Vec<_>>>()?;
            Ok(Axis::new(path, values))
        })
        .collect()
}

fn plan(
    scenario: &Bound<'_, PyAny>,
    params: &Bound<'_, PyAny>,
    seeds: u64,
    set: Option<&Bound<'_, PyAny>>,
) -> PyResult<Plan> {
    let py = scenario.py();
    let (origin, tree) = resolve(scenario, set)?;
    let axes = axes(params, &origin)?;
    Plan::new(origin, tree, axes, seeds).map_err(|e| sweep_error(py, &e))
}

fn record<'py>(py: Python<'py>, plan: &Plan, r: &Record) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("index", r.index)?;
    d.set_item("point", r.point)?;
    let params = PyDict::new(py);
    for (a, i) in plan.axes().iter().zip(plan.coordinates(r.point)) {
        params.set_item(&a.path, toml_to_py(py, &a.values[i])?)?;
    }
    d.set_item("params", params)?;
    d.set_item("seed", r.seed)?;
    d.set_item("diverged", r.diverged())?;
    d.set_item("diverged_at_s", r.diverged_at())?;
    d.set_item("error", r.error.as_deref())?;
    if let Some(s) = &r.summary {
        let v = serde_json::to_value(s)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
        if let serde_json::Value::Object(o) = v {
            for (k, x) in &o {
                if k != "wall_time_s" && !d.contains(k)? {
                    d.set_item(k, json_to_py(py, x)?)?;
                }
            }
        }
    }
    Ok(d)
}

/// Validate a sweep (every grid point, as `etcoop sweep` does before any run) and return
/// `(grid points, runs)`.
#[pyfunction]
#[pyo3(signature = (scenario, params, seeds=1, set=None, validate=true))]
pub fn sweep_size(
    scenario: &Bound<'_, PyAny>,
    params: &Bound<'_, PyAny>,
    seeds: u64,
    set: Option<&Bound<'_, PyAny>>,
    validate: bool,
) -> PyResult<(usize, usize)> {
    let p = plan(scenario, params, seeds, set)?;
    if validate {
        p.validate().map_err(|e| sweep_error(scenario.py(), &e))?;
    }
    Ok((p.points(), p.runs()))
}

/// Run the indices `start..stop` (default: all) of a sweep on `jobs` threads (0: all cores)
/// with the GIL released; one record (a dict) per run, in index order. Ctrl-C stops launching
/// runs and raises `KeyboardInterrupt`. `progress`, if given, is called as `progress(done,
/// total)` from the calling thread whenever runs have finished (at most every 50 ms, and once
/// at the end); an exception it raises stops the sweep like Ctrl-C.
#[pyfunction]
#[pyo3(signature = (scenario, params, seeds=1, set=None, start=0, stop=None, jobs=0, validate=true, progress=None))]
#[allow(clippy::too_many_arguments)]
pub fn sweep_run<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    params: &Bound<'py, PyAny>,
    seeds: u64,
    set: Option<&Bound<'py, PyAny>>,
    start: usize,
    stop: Option<usize>,
    jobs: usize,
    validate: bool,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyList>> {
    let p = plan(scenario, params, seeds, set)?;
    if validate {
        p.validate().map_err(|e| sweep_error(py, &e))?;
    }
    let range = start..stop.unwrap_or(p.runs()).min(p.runs());
    let total = range.len();
    let halt = AtomicBool::new(false);
    let finished = AtomicUsize::new(0);
    let progress = progress.filter(|p| !p.is_none());
    let mut reported = usize::MAX;
    let mut report = |n: usize| -> PyResult<()> {
        match progress {
            Some(f) if n != reported => {
                reported = n;
                f.call1((n, total)).map(|_| ())
            }
            _ => Ok(()),
        }
    };
    let count = |_: &Record| {
        finished.fetch_add(1, Ordering::Relaxed);
    };
    let records = std::thread::scope(|s| -> PyResult<Vec<Record>> {
        let worker = s.spawn(|| p.run_range(range, jobs, &halt, &count));
        // Wait with the GIL released; wake up to let Python see Ctrl-C (and show progress).
        while !worker.is_finished() {
            py.detach(|| {
                for _ in 0..10 {
                    if worker.is_finished() {
                        break;
                    }
                    std::thread::sleep(Duration::from_millis(5));
                }
            });
            if let Err(e) = py
                .check_signals()
                .and_then(|_| report(finished.load(Ordering::Relaxed)))
            {
                halt.store(true, Ordering::SeqCst);
                let _ = py.detach(|| worker.join());
                return Err(e);
            }
        }
        report(finished.load(Ordering::Relaxed))?;
        match py.detach(|| worker.join()) {
            Ok(Ok(r)) => Ok(r),
            Ok(Err(e)) => Err(pyo3::exceptions::PyRuntimeError::new_err(e.to_string())),
            Err(_) => Err(pyo3::exceptions::PyRuntimeError::new_err(
                "a sweep worker thread panicked",
            )),
        }
    })?;
    let out = PyList::empty(py);
    for r in &records {
        out.append(record(py, &p, r)?)?;
    }
    Ok(out)
}
