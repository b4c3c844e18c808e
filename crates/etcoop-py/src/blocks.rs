//! Custom blocks written in Python, run inside the Rust loop: [`PyController`] implements
//! `etcoop_sim::controllers::Controller` over an object with `update(measurement, reference)
//! -> tau`, [`PyTrigger`] implements `etcoop_sim::triggers::TriggerRule` over an object with
//! `decide(ctx) -> bool`.
//!
//! An exception in a callback stops the run (the loop sees a configuration error, so the run
//! ends as diverged with the exception's text as the reason) and is kept in a [`Slot`]; the
//! Python entry point (`Simulation.step`, `run`, …) then raises the original exception, with
//! its traceback.
use crate::convert::{array1, floats};
use etcoop_sim::controllers::{
    Controller, Measurement as SimMeasurement, Reference as SimReference,
};
use etcoop_sim::triggers::{TriggerContext as SimContext, TriggerRule};
use etcoop_sim::SimError;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyBool;
use std::sync::{Arc, Mutex};

/// The first exception raised by a callback of a run.
pub type Slot = Arc<Mutex<Option<PyErr>>>;

/// A new, empty slot.
pub fn slot() -> Slot {
    Arc::new(Mutex::new(None))
}

/// Take the exception out of the slot.
pub fn take(slot: &Slot) -> Option<PyErr> {
    slot.lock().ok().and_then(|mut s| s.take())
}

fn keep(slot: &Slot, e: PyErr, py: Python<'_>, who: &str) -> SimError {
    let text = format!("{who} raised {}", e.value(py));
    if let Ok(mut s) = slot.lock() {
        if s.is_none() {
            *s = Some(e);
        }
    }
    SimError::Config(text)
}

fn name_of(obj: &Bound<'_, PyAny>, default: &str) -> String {
    obj.getattr("name")
        .ok()
        .and_then(|n| n.extract::<String>().ok())
        .unwrap_or_else(|| {
            format!(
                "{default} {}",
                obj.get_type()
                    .name()
                    .map(|n| n.to_string())
                    .unwrap_or_default()
            )
        })
}

/// What the sensors report, as the Python controller sees it (arrays are copies).
#[pyclass(frozen, module = "etcoop._etcoop")]
pub struct Measurement {
    /// Sample time, s.
    #[pyo3(get)]
    t: f64,
    /// Control period, s (the controller's state advances by it).
    #[pyo3(get)]
    dt: f64,
    q: Vec<f64>,
    qd: Vec<f64>,
    xo: [f64; 3],
    xod: [f64; 3],
    wrench: Vec<f64>,
}

#[pymethods]
impl Measurement {
    /// Joint positions (Σn), rad.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.q)
    }
    /// Joint velocities (Σn), rad/s.
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.qd)
    }
    /// Object pose (p_x, p_z, φ).
    #[getter]
    fn xo<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.xo)
    }
    /// Object twist (v_x, v_z, ω).
    #[getter]
    fn xod<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.xod)
    }
    /// Wrist wrenches F (3 per arm), applied by each end-effector on the object.
    #[getter]
    fn wrench<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.wrench)
    }
    fn __repr__(&self) -> String {
        format!("Measurement(t={}, xo={:?})", self.t, self.xo)
    }
}

/// The desired object motion at a sample instant.
#[pyclass(frozen, module = "etcoop._etcoop")]
pub struct Reference {
    x: [f64; 3],
    v: [f64; 3],
    a: [f64; 3],
}

#[pymethods]
impl Reference {
    /// Desired pose x_d.
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.x)
    }
    /// ẋ_d.
    #[getter]
    fn v<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.v)
    }
    /// ẍ_d.
    #[getter]
    fn a<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.a)
    }
    fn __repr__(&self) -> String {
        format!("Reference(x={:?})", self.x)
    }
}

/// What a Python trigger sees at a sample instant.
#[pyclass(frozen, module = "etcoop._etcoop")]
pub struct TriggerContext {
    /// Sample time, s.
    #[pyo3(get)]
    t: f64,
    /// Sample period, s.
    #[pyo3(get)]
    dt: f64,
    /// Nothing has been transmitted yet (the first sample transmits whatever `decide` says).
    #[pyo3(get)]
    first: bool,
    /// The controller's Lyapunov function V, if it exposes it.
    #[pyo3(get)]
    lyapunov: Option<f64>,
    /// The controller's dissipation D(e), if it exposes it.
    #[pyo3(get)]
    dissipation: Option<f64>,
    tau: Vec<f64>,
    tau_sent: Vec<f64>,
}

#[pymethods]
impl TriggerContext {
    /// Freshly computed command τ_a (Σn).
    #[getter]
    fn tau<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.tau)
    }
    /// The reference command τ̄ (applied by the actuator, or last sent).
    #[getter]
    fn tau_sent<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.tau_sent)
    }
    /// The measurement error e_m = τ_a − τ̄.
    #[getter]
    fn em<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let e: Vec<f64> = self
            .tau
            .iter()
            .zip(&self.tau_sent)
            .map(|(a, b)| a - b)
            .collect();
        PyArray1::from_vec(py, e)
    }
    fn __repr__(&self) -> String {
        format!("TriggerContext(t={}, first={})", self.t, self.first)
    }
}

/// A controller written in Python.
pub struct PyController {
    obj: Py<PyAny>,
    name: String,
    slot: Slot,
}

impl PyController {
    /// Wrap `obj` (it must have `update`); callback errors go to `slot`.
    pub fn new(obj: &Bound<'_, PyAny>, slot: Slot) -> PyResult<Self> {
        if !obj.hasattr("update")? {
            return Err(pyo3::exceptions::PyTypeError::new_err(
                "controller: expected an object with update(measurement, reference) -> tau",
            ));
        }
        Ok(PyController {
            name: name_of(obj, "python"),
            obj: obj.clone().unbind(),
            slot,
        })
    }
}

impl Controller for PyController {
    fn name(&self) -> String {
        self.name.clone()
    }

    fn init_state(&mut self, _x: &mut [f64]) {
        Python::attach(|py| {
            let o = self.obj.bind(py);
            if o.hasattr("reset").unwrap_or(false) {
                if let Err(e) = o.call_method0("reset") {
                    keep(&self.slot, e, py, "controller.reset()");
                }
            }
        })
    }

    fn update(
        &mut self,
        m: &SimMeasurement,
        r: Option<&SimReference>,
        _x: &mut [f64],
        dt: f64,
        tau: &mut [f64],
    ) -> Result<(), SimError> {
        Python::attach(|py| {
            let call = || -> PyResult<Vec<f64>> {
                let meas = Measurement {
                    t: m.t,
                    dt,
                    q: m.q.to_vec(),
                    qd: m.qd.to_vec(),
                    xo: m.xo,
                    xod: m.xod,
                    wrench: m.wrench.to_vec(),
                };
                let reference = r.map(|r| Reference {
                    x: r.x,
                    v: r.v,
                    a: r.a,
                });
                let out = self
                    .obj
                    .bind(py)
                    .call_method1("update", (meas, reference))?;
                let v = floats(&out, "controller.update() return value")?;
                if v.len() != tau.len() {
                    return Err(pyo3::exceptions::PyValueError::new_err(format!(
                        "controller.update() returned {} torques, the system has {} joints",
                        v.len(),
                        tau.len()
                    )));
                }
                Ok(v)
            };
            match call() {
                Ok(v) => {
                    tau.copy_from_slice(&v);
                    Ok(())
                }
                Err(e) => Err(keep(&self.slot, e, py, "controller.update()")),
            }
        })
    }
}

/// The value `decide()` returned as a decision: a `bool` or a numpy boolean scalar
/// (`numpy.bool_`, e.g. `np.max(x) > 1`); anything else (`"yes"`, `1`, `None`, an array) is a
/// `TypeError` naming the method and the type, rather than read by its truth value.
fn decision(out: &Bound<'_, PyAny>) -> PyResult<bool> {
    if let Ok(b) = out.cast::<PyBool>() {
        return Ok(b.is_true());
    }
    let ty = out.get_type();
    let module = ty.module().map(|m| m.to_string()).unwrap_or_default();
    let name = ty.name().map(|n| n.to_string()).unwrap_or_default();
    if module == "numpy" && (name == "bool" || name == "bool_") {
        return out.is_truthy();
    }
    let shown = if module.is_empty() || module == "builtins" {
        name
    } else {
        format!("{module}.{name}")
    };
    let mut text = out.repr().map(|r| r.to_string()).unwrap_or_default();
    if text.chars().count() > 60 {
        text = text.chars().take(57).collect::<String>() + "...";
    }
    Err(pyo3::exceptions::PyTypeError::new_err(format!(
        "trigger.decide() must return a bool (True or False; numpy.bool_ is accepted), got {shown}: {text}"
    )))
}

/// An event-triggering rule written in Python.
pub struct PyTrigger {
    obj: Py<PyAny>,
    name: String,
    has_on_sent: bool,
    slot: Slot,
}

impl PyTrigger {
    /// Wrap `obj` (it must have `decide`); callback errors go to `slot`.
    pub fn new(obj: &Bound<'_, PyAny>, slot: Slot) -> PyResult<Self> {
        if !obj.hasattr("decide")? {
            return Err(pyo3::exceptions::PyTypeError::new_err(
                "trigger: expected an object with decide(ctx) -> bool",
            ));
        }
        Ok(PyTrigger {
            name: name_of(obj, "python"),
            has_on_sent: obj.hasattr("on_sent")?,
            obj: obj.clone().unbind(),
            slot,
        })
    }

    fn context(ctx: &SimContext) -> TriggerContext {
        TriggerContext {
            t: ctx.t,
            dt: ctx.dt,
            first: ctx.first,
            lyapunov: ctx.signals.map(|s| s.lyapunov),
            dissipation: ctx.signals.map(|s| s.dissipation),
            tau: ctx.tau.to_vec(),
            tau_sent: ctx.tau_sent.to_vec(),
        }
    }
}

impl TriggerRule for PyTrigger {
    fn name(&self) -> String {
        self.name.clone()
    }

    fn decide(&mut self, ctx: &SimContext, _x: &mut [f64]) -> Result<bool, SimError> {
        Python::attach(|py| {
            let call = || -> PyResult<bool> {
                let out = self
                    .obj
                    .bind(py)
                    .call_method1("decide", (Self::context(ctx),))?;
                decision(&out)
            };
            match call() {
                Ok(b) => Ok(b || ctx.first),
                Err(e) => Err(keep(&self.slot, e, py, "trigger.decide()")),
            }
        })
    }

    fn on_sent(&mut self, ctx: &SimContext, _x: &mut [f64]) {
        if !self.has_on_sent {
            return;
        }
        Python::attach(|py| {
            if let Err(e) = self
                .obj
                .bind(py)
                .call_method1("on_sent", (Self::context(ctx),))
            {
                keep(&self.slot, e, py, "trigger.on_sent()");
            }
        })
    }
}
