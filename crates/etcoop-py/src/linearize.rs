//! `etcoop.linearize`: the closed chain linearised on its minimal coordinates about the
//! simulated state at a time `t` (or a given state) under the held torque
//! (`etcoop_sim::linearize`; the Python layer wraps the dict in `etcoop.LinearModel`).
use crate::convert::{array1, array2, floats};
use crate::errors::sim_error;
use crate::scenario::compiled;
use etcoop_sim::linearize::{MinimalChain, DEFAULT_STEP};
use etcoop_sim::{Simulation, Status};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// `(A, B, C, D)` and the operating point as a dict (see `etcoop.linearize`).
#[pyfunction]
#[pyo3(signature = (scenario, t=0.0, state=None, torque=None, set=None, step=DEFAULT_STEP))]
pub fn linearize<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    t: f64,
    state: Option<&Bound<'py, PyAny>>,
    torque: Option<&Bound<'py, PyAny>>,
    set: Option<&Bound<'py, PyAny>>,
    step: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let c = compiled(scenario, set)?;
    let duration = c.run.duration;
    if !(t.is_finite() && (0.0..=duration).contains(&t)) {
        return Err(PyValueError::new_err(format!(
            "t = {t}: expected a time in [0, {duration}] s (the scenario's duration)"
        )));
    }
    if !(step.is_finite() && step > 0.0 && step < 0.1) {
        return Err(PyValueError::new_err(format!(
            "step = {step}: expected a positive step below 0.1"
        )));
    }
    let state = match state.filter(|o| !o.is_none()) {
        Some(o) => Some(floats(o, "state")?),
        None => None,
    };
    let torque = match torque.filter(|o| !o.is_none()) {
        Some(o) => Some(floats(o, "torque")?),
        None => None,
    };
    let mut sim: Simulation = c.simulation().map_err(|e| sim_error(py, &e))?;
    let (plant, y, t_op, held) = py.detach(|| {
        sim.run_until(t);
        let y = sim.state().to_vec();
        let t_op = sim.t();
        let plant = sim.plant_side().plant().clone();
        let status = sim.status();
        // The torque the actuator holds from t on: the sample at t latches it.
        if status == Status::Running {
            sim.step();
        }
        (plant, y, t_op, sim.held_torque().to_vec())
    });
    if sim.status() == Status::Diverged && sim.t() <= t_op {
        let why = sim.error().map(|e| e.to_string()).unwrap_or_default();
        return Err(crate::errors::sim_error(
            py,
            &etcoop_sim::SimError::Config(format!(
                "linearize: the run stopped before t = {t} s: {why}"
            )),
        ));
    }
    let mut chain = MinimalChain::new(&plant, &y).map_err(|e| sim_error(py, &e))?;
    let m = chain.dof();
    let x0 = match state {
        Some(x) => {
            if x.len() != 2 * m {
                return Err(PyValueError::new_err(format!(
                    "state: expected {} values (the coordinates {:?} and their rates), got {}",
                    2 * m,
                    chain.coordinate_names(),
                    x.len()
                )));
            }
            x
        }
        None => chain.minimal_state(&y).map_err(|e| sim_error(py, &e))?,
    };
    let u0 = match torque {
        Some(u) => {
            if u.len() != chain.inputs() {
                return Err(PyValueError::new_err(format!(
                    "torque: expected {} joint torques, got {}",
                    chain.inputs(),
                    u.len()
                )));
            }
            u
        }
        None => held,
    };
    let lin = py
        .detach(|| chain.linearize(t_op, &x0, &u0, step))
        .map_err(|e| sim_error(py, &e))?;
    let d = PyDict::new(py);
    d.set_item("A", array2(py, &lin.a))?;
    d.set_item("B", array2(py, &lin.b))?;
    d.set_item("C", array2(py, &lin.c))?;
    d.set_item("D", array2(py, &lin.d))?;
    d.set_item("coordinates", lin.coordinates.clone())?;
    d.set_item("states", lin.states.clone())?;
    d.set_item("inputs", lin.inputs.clone())?;
    d.set_item("outputs", lin.coordinates)?;
    d.set_item("t", lin.t)?;
    d.set_item("x0", array1(py, &lin.x0))?;
    d.set_item("u0", array1(py, &lin.u0))?;
    d.set_item("xdot0", array1(py, &lin.xdot0))?;
    d.set_item("step", lin.step)?;
    d.set_item("accuracy", lin.accuracy)?;
    Ok(d)
}
