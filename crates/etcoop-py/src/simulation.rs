//! `etcoop.run` and `etcoop.Simulation`: the Rust loop (`etcoop_sim::Simulation`) driven from
//! Python, with the scenario's blocks or custom Python ones.
use crate::blocks::{self, PyController, PyTrigger, Slot};
use crate::convert::{array1, json_to_py, trace_to_py};
use crate::errors::{sim_error, sim_error_text};
use crate::figure::{key_figure, Format, KEY_COLUMNS};
use crate::scenario::compiled;
use etcoop_scenario::Compiled;
use etcoop_sim::{RunOutput, Status};
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use std::collections::HashMap;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The outcome of a run: `.trace` (column → array) and `.summary` (the summary.json dict).
#[pyclass(frozen, module = "etcoop._etcoop")]
pub struct RunResult {
    /// `{column: numpy array}`, the columns of trace.csv in their order.
    #[pyo3(get)]
    trace: Py<PyDict>,
    /// The summary.json of the run, as a dict.
    #[pyo3(get)]
    summary: Py<PyDict>,
    /// Column names, in trace.csv order.
    #[pyo3(get)]
    columns: Py<PyList>,
    diverged: bool,
}

impl RunResult {
    /// From a finished run.
    pub fn new(py: Python<'_>, out: &RunOutput) -> PyResult<Self> {
        let v = serde_json::to_value(&out.summary)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
        let summary = json_to_py(py, &v)?.cast_into::<PyDict>()?.unbind();
        Ok(RunResult {
            trace: trace_to_py(py, &out.trace)?.unbind(),
            summary,
            columns: PyList::new(py, &out.trace.names)?.unbind(),
            diverged: out.summary.diverged,
        })
    }
}

#[pymethods]
impl RunResult {
    /// The run stopped early (divergence): the trace holds the rows before it.
    #[getter]
    fn diverged(&self) -> bool {
        self.diverged
    }

    /// The trace as a `pandas.DataFrame` indexed by time (`t`), the other columns in
    /// trace.csv order (`df.reset_index()` has trace.csv's columns). Needs pandas (imported
    /// here, not with the package).
    fn to_pandas<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        slf.py()
            .import("etcoop._notebook")?
            .call_method1("to_pandas", (slf,))
    }

    /// The key figure of the run (object path against the desired one, tracking errors,
    /// cumulative transmissions against time-triggered), drawn from the trace by the
    /// repository's figure code: `"png"` bytes (default) or `"svg"` text as UTF-8 bytes.
    #[pyo3(signature = (format="png"))]
    fn figure<'py>(&self, py: Python<'py>, format: &str) -> PyResult<Bound<'py, PyBytes>> {
        let fmt = Format::parse(format).ok_or_else(|| {
            pyo3::exceptions::PyValueError::new_err(format!(
                "figure(format={format:?}): expected \"png\" or \"svg\""
            ))
        })?;
        let trace = self.trace.bind(py);
        let col = |n: &str| -> Option<Vec<f64>> {
            let a = trace.get_item(n).ok()??;
            let a = a.extract::<PyReadonlyArray1<f64>>().ok()?;
            a.as_slice().ok().map(|s| s.to_vec())
        };
        let s = self.summary.bind(py);
        let text = |k: &str| -> String {
            s.get_item(k)
                .ok()
                .flatten()
                .and_then(|v| v.str().ok().map(|x| x.to_string()))
                .unwrap_or_else(|| "?".into())
        };
        let trigger = s
            .get_item("communication")
            .ok()
            .flatten()
            .and_then(|c| c.get_item("trigger").ok())
            .and_then(|v| v.str().ok().map(|x| x.to_string()));
        let mut title = format!("{}: controller {}", text("scenario"), text("controller"));
        if let Some(tr) = trigger {
            title.push_str(&format!(", trigger {tr}"));
        }
        if self.diverged {
            title.push_str(" (diverged)");
        }
        let cols: HashMap<&str, Vec<f64>> = KEY_COLUMNS
            .iter()
            .filter_map(|n| col(n).map(|v| (*n, v)))
            .collect();
        let bytes = py
            .detach(|| key_figure(&|n| cols.get(n).cloned(), &title, fmt))
            .map_err(pyo3::exceptions::PyRuntimeError::new_err)?;
        Ok(PyBytes::new(py, &bytes))
    }

    /// An HTML summary for notebooks: scenario, controller, trigger, N / N_TT, saving, the
    /// errors after the transient window, divergence, and the key figure as an inline PNG.
    fn _repr_html_(slf: &Bound<'_, Self>) -> PyResult<String> {
        slf.py()
            .import("etcoop._notebook")?
            .call_method1("result_html", (slf,))?
            .extract()
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let s = self.summary.bind(py);
        let get = |k: &str| -> PyResult<String> {
            Ok(match s.get_item(k)? {
                Some(v) => v.str()?.to_string(),
                None => "?".into(),
            })
        };
        Ok(format!(
            "RunResult(scenario={}, controller={}, samples={}, diverged={})",
            get("scenario")?,
            get("controller")?,
            get("samples")?,
            if self.diverged { "True" } else { "False" }
        ))
    }
}

/// A Python controller exposes no Lyapunov signals: a built-in trigger rule that needs them
/// (`lyapunov`, `dynamic`, `state-error`) could only stop the run at its second sample. Ask a
/// fresh copy of the rule for a decision without signals (a non-first sample, τ_a = τ̄ = 0):
/// the error it gives is why the run cannot start.
fn check_trigger_without_signals(c: &Compiled, n: usize, controller: &str) -> Result<(), String> {
    let mut rule = c.trigger();
    let mut x = vec![0.0; rule.state_len()];
    let zeros = vec![0.0; n];
    let ctx = etcoop_sim::triggers::TriggerContext {
        t: c.run.sample_time,
        dt: c.run.sample_time,
        tau: &zeros,
        tau_sent: &zeros,
        signals: None,
        first: false,
    };
    match rule.decide(&ctx, &mut x) {
        Ok(_) => Ok(()),
        Err(e) => Err(format!(
            "controller `{controller}` cannot run with the scenario's trigger: {e}; pair a \
             Python controller with a trigger that needs no signals (tt, fixed, relative, \
             switching) or a Python trigger"
        )),
    }
}

/// The scenario's blocks with the Python ones swapped in; `true` when any is Python.
fn blocks_with(
    c: &Compiled,
    controller: Option<&Bound<'_, PyAny>>,
    trigger: Option<&Bound<'_, PyAny>>,
    slot: &Slot,
) -> PyResult<(etcoop_sim::Blocks, bool)> {
    let mut b = c.blocks();
    let mut python = false;
    if let Some(o) = controller.filter(|o| !o.is_none()) {
        b.controller = Box::new(PyController::new(o, slot.clone())?);
        python = true;
    }
    let py_controller = python;
    if let Some(o) = trigger.filter(|o| !o.is_none()) {
        b.trigger = Box::new(PyTrigger::new(o, slot.clone())?);
        python = true;
    } else if let Some(o) = controller.filter(|_| py_controller) {
        let n = match &c.spatial {
            Some(s) => s.model.arms.iter().map(|a| a.dof()).sum(),
            None => c.model.arms.iter().map(|a| a.dof()).sum(),
        };
        check_trigger_without_signals(c, n, &b.controller.name())
            .map_err(|m| sim_error_text(o.py(), m))?;
    }
    Ok((b, python))
}

fn raise_slot(slot: &Slot) -> PyResult<()> {
    match blocks::take(slot) {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// How often `run(progress=…)` reports.
const PROGRESS_EVERY: Duration = Duration::from_millis(100);

/// Run a scenario to the end: `etcoop.run(scenario_or_name, set=..., controller=..., trigger=...)`.
///
/// `progress`, if given, is called as `progress(steps_done, total_steps)` about every 100 ms of
/// the run and once at its end (the loop is stepped in pieces, which gives the same bits); an
/// exception it raises stops the run.
#[pyfunction]
#[pyo3(signature = (scenario, set=None, controller=None, trigger=None, wall_time=true, progress=None))]
pub fn run(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    set: Option<&Bound<'_, PyAny>>,
    controller: Option<&Bound<'_, PyAny>>,
    trigger: Option<&Bound<'_, PyAny>>,
    wall_time: bool,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<RunResult> {
    let c = compiled(scenario, set)?;
    let slot = blocks::slot();
    let custom = controller.is_some_and(|o| !o.is_none()) || trigger.is_some_and(|o| !o.is_none());
    let progress = progress.filter(|p| !p.is_none());
    // As `etcoop run`: the wall time is the loop alone (`Compiled::run`), no conversion.
    let t0 = Instant::now();
    let res = if custom {
        let (b, _) = blocks_with(&c, controller, trigger, &slot)?;
        // The callbacks need the interpreter: keep it attached (re-attaching is then free).
        let mut sim = c.simulation_with(b).map_err(|e| sim_error(py, &e))?;
        let total = sim.total_steps();
        let mut last = Instant::now();
        while sim.step() == Status::Running {
            raise_slot(&slot)?;
            if let Some(f) = progress {
                if last.elapsed() >= PROGRESS_EVERY {
                    f.call1((sim.steps_done(), total))?;
                    last = Instant::now();
                }
            }
        }
        raise_slot(&slot)?;
        if let Some(f) = progress {
            f.call1((sim.steps_done(), total))?;
        }
        let (mut out, comm) = sim.finish();
        c.add_metrics(&mut out, &comm);
        out
    } else if let Some(f) = progress {
        let mut sim = c.simulation().map_err(|e| sim_error(py, &e))?;
        let total = sim.total_steps();
        loop {
            let status = py.detach(|| {
                let start = Instant::now();
                loop {
                    let s = sim.step();
                    if s != Status::Running || start.elapsed() >= PROGRESS_EVERY {
                        break s;
                    }
                }
            });
            f.call1((sim.steps_done(), total))?;
            if status != Status::Running {
                break;
            }
        }
        let (mut out, comm) = sim.finish();
        c.add_metrics(&mut out, &comm);
        out
    } else {
        let r = py.detach(|| c.run());
        r.map_err(|e| sim_error(py, &e))?.0
    };
    let wall = t0.elapsed().as_secs_f64();
    let mut out = res;
    if wall_time {
        out.summary.wall_time_s = Some(wall);
    }
    RunResult::new(py, &out)
}

struct Inner {
    sim: etcoop_sim::Simulation,
    compiled: Compiled,
}

/// The closed loop of a scenario, stepped from Python.
///
/// `Simulation(scenario, set=None, controller=None, trigger=None)`: `scenario` is a built-in
/// name, a file path or a dict (`etcoop.Scenario`); `controller` an object with
/// `update(measurement, reference) -> tau`, `trigger` one with `decide(ctx) -> bool`, both
/// optional (default: the scenario's).
#[pyclass(module = "etcoop._etcoop")]
pub struct Simulation {
    inner: Mutex<Inner>,
    slot: Slot,
    python: bool,
}

fn status_str(s: Status) -> &'static str {
    match s {
        Status::Running => "running",
        Status::Finished => "finished",
        Status::Diverged => "diverged",
    }
}

impl Simulation {
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, Inner>> {
        self.inner.try_lock().map_err(|_| {
            pyo3::exceptions::PyRuntimeError::new_err(
                "the Simulation is busy (used from a callback or another thread)",
            )
        })
    }

    fn drive(&self, py: Python<'_>, until: Option<f64>, one: bool) -> PyResult<&'static str> {
        let mut g = self.lock()?;
        let more = |sim: &etcoop_sim::Simulation| match until {
            Some(t) => sim.status() == Status::Running && sim.t() < t,
            None => sim.status() == Status::Running,
        };
        if self.python {
            while more(&g.sim) {
                g.sim.step();
                raise_slot(&self.slot)?;
                if one {
                    break;
                }
            }
        } else {
            let inner = &mut *g;
            py.detach(|| {
                while more(&inner.sim) {
                    inner.sim.step();
                    if one {
                        break;
                    }
                }
            });
        }
        Ok(status_str(g.sim.status()))
    }
}

#[pymethods]
impl Simulation {
    #[new]
    #[pyo3(signature = (scenario, set=None, controller=None, trigger=None))]
    fn new(
        py: Python<'_>,
        scenario: &Bound<'_, PyAny>,
        set: Option<&Bound<'_, PyAny>>,
        controller: Option<&Bound<'_, PyAny>>,
        trigger: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let c = compiled(scenario, set)?;
        let slot = blocks::slot();
        let (b, python) = blocks_with(&c, controller, trigger, &slot)?;
        let sim = c.simulation_with(b).map_err(|e| sim_error(py, &e))?;
        raise_slot(&slot)?;
        Ok(Simulation {
            inner: Mutex::new(Inner { sim, compiled: c }),
            slot,
            python,
        })
    }

    /// Advance one sample (one control period with continuous evaluation); returns the status
    /// `"running"`, `"finished"` or `"diverged"`. An exception in a Python block is raised here.
    fn step(&self, py: Python<'_>) -> PyResult<&'static str> {
        self.drive(py, None, true)
    }

    /// Step until the plant time reaches `t` (the first step boundary at or after it) or the
    /// run is over; returns the status.
    fn run_until(&self, py: Python<'_>, t: f64) -> PyResult<&'static str> {
        self.drive(py, Some(t), false)
    }

    /// Step to the end of the run; returns the status.
    fn run(&self, py: Python<'_>) -> PyResult<&'static str> {
        self.drive(py, None, false)
    }

    /// `"running"`, `"finished"` or `"diverged"`.
    #[getter]
    fn status(&self) -> PyResult<&'static str> {
        Ok(status_str(self.lock()?.sim.status()))
    }

    /// Why the run stopped early, if it did.
    #[getter]
    fn error(&self) -> PyResult<Option<String>> {
        Ok(self.lock()?.sim.error().map(|e| e.to_string()))
    }

    /// Steps done.
    #[getter]
    fn steps_done(&self) -> PyResult<usize> {
        Ok(self.lock()?.sim.steps_done())
    }

    /// Steps of a complete run (N + 1).
    #[getter]
    fn total_steps(&self) -> PyResult<usize> {
        Ok(self.lock()?.sim.total_steps())
    }

    /// Time of the plant state, s.
    #[getter]
    fn t(&self) -> PyResult<f64> {
        Ok(self.lock()?.sim.t())
    }

    /// Joint positions q (Σn), rad.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(array1(py, self.lock()?.sim.q()))
    }

    /// Joint velocities q̇ (Σn), rad/s.
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(array1(py, self.lock()?.sim.qd()))
    }

    /// Object pose (p_x, p_z, φ).
    #[getter]
    fn object_pose<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(array1(py, &self.lock()?.sim.object_pose()))
    }

    /// Object twist (v_x, v_z, ω).
    #[getter]
    fn object_twist<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(array1(py, &self.lock()?.sim.object_twist()))
    }

    /// Wrist wrenches F (3 per arm) at the current time under the held torque.
    #[getter]
    fn wrenches<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(array1(py, self.lock()?.sim.wrenches()))
    }

    /// Internal wrenches F_I = (I − W†W)F (3 per arm).
    #[getter]
    fn internal_wrenches<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_vec(py, self.lock()?.sim.internal_wrenches()))
    }

    /// The torque the actuator holds (Σn).
    #[getter]
    fn held_torque<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(array1(py, self.lock()?.sim.held_torque()))
    }

    /// The flat plant state y = [q, q̇, x_o, ẋ_o].
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(array1(py, self.lock()?.sim.state()))
    }

    /// The controller state vector (empty for a Python controller).
    #[getter]
    fn controller_state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(array1(py, self.lock()?.sim.controller_state()))
    }

    /// The named parts of the controller state: `{name: array}` (`zeta`, `z_f`, `lambda_hat`).
    #[getter]
    fn state_parts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let g = self.lock()?;
        let d = PyDict::new(py);
        let side = g.sim.controller_side();
        for p in side.state_parts() {
            d.set_item(
                p.name,
                array1(py, &side.controller_state()[p.range.clone()]),
            )?;
        }
        Ok(d)
    }

    /// The parameter estimates Λ̂ of an adaptive controller (`None` for the others).
    #[getter]
    fn lambda_hat<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray1<f64>>>> {
        Ok(self
            .lock()?
            .sim
            .controller_state_part("lambda_hat")
            .map(|x| array1(py, x)))
    }

    /// The trigger rule's state vector (e.g. ν of the dynamic rule).
    #[getter]
    fn trigger_state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(array1(py, self.lock()?.sim.trigger_state()))
    }

    /// The last computed command τ_cmd (Σn), sent or not.
    #[getter]
    fn commanded<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(array1(py, self.lock()?.sim.controller_side().commanded()))
    }

    /// Communication counters so far: transmissions, applied, stale, evaluations, ….
    #[getter]
    fn comm<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = self.lock()?.sim.comm();
        let d = PyDict::new(py);
        d.set_item("transmissions", c.transmissions)?;
        d.set_item("applied", c.applied)?;
        d.set_item("stale", c.stale)?;
        d.set_item("evaluations", c.evaluations)?;
        d.set_item("min_inter_event_s", c.min_inter_event)?;
        d.set_item("payload_bits", c.payload_bits)?;
        d.set_item("sensor_frames", c.sensor_frames)?;
        d.set_item("sensor_applied", c.sensor_applied)?;
        Ok(d)
    }

    /// The trace recorded so far: `{column: array}`.
    #[getter]
    fn trace<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        trace_to_py(py, self.lock()?.sim.trace())
    }

    /// The summary so far (a dict like summary.json; `metrics` once the run is over).
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let out = self.output()?;
        let v = serde_json::to_value(&out.summary)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
        json_to_py(py, &v)
    }

    /// The run's result (trace and summary with metrics), like `etcoop.run`; the run must be
    /// over.
    fn result(&self, py: Python<'_>) -> PyResult<RunResult> {
        if self.lock()?.sim.status() == Status::Running {
            return Err(pyo3::exceptions::PyRuntimeError::new_err(
                "the run is not over: call run() (or step() until it returns \"finished\")",
            ));
        }
        RunResult::new(py, &self.output()?)
    }

    fn __repr__(&self) -> PyResult<String> {
        let g = self.lock()?;
        Ok(format!(
            "Simulation(t={:.4}, steps={}/{}, status={})",
            g.sim.t(),
            g.sim.steps_done(),
            g.sim.total_steps(),
            status_str(g.sim.status())
        ))
    }
}

impl Simulation {
    fn output(&self) -> PyResult<RunOutput> {
        let g = self.lock()?;
        let mut out = RunOutput {
            trace: g.sim.trace().clone(),
            summary: g.sim.summary(),
            schedule: g.sim.schedule_log(),
        };
        if g.sim.status() != Status::Running && out.trace.nrows() > 0 {
            g.compiled.add_metrics(&mut out, &g.sim.comm());
        }
        Ok(out)
    }
}
