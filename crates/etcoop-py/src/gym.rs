//! The native core of `etcoop.gym.TransmissionEnv`: the scenario's loop with the transmit
//! decision handed to an agent at every sample.
//!
//! The loop runs on its own thread (it is the Rust `Simulation`, no Python block in it). At each
//! sample the controller side computes the command and its trigger signals as usual; the
//! agent's rule ([`AgentRule`]) then sends the observation (tracking errors from the measurement
//! and the reference, the signals, `‖e_m‖`, time since the last event) to the Python thread
//! and waits for the decision, which is the only thing the agent changes. The two threads
//! alternate strictly (rendezvous channels), so a run is exactly as deterministic as
//! `etcoop run`.
use crate::errors::sim_error;
use crate::scenario::compiled;
use etcoop_scenario::Compiled;
use etcoop_sim::simulation::{
    ControllerCounters, ControllerInput, ControllerPort, ControllerSide, Decision,
};
use etcoop_sim::triggers::{TriggerContext, TriggerRule};
use etcoop_sim::{SimError, Simulation, Status};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

/// What the agent sees at a sample.
#[derive(Clone, Copy, Debug, Default)]
struct Obs {
    t: f64,
    /// `x_d − x_o` (3) and `ẋ_d − ẋ_o` (3), measured (the trace's `epx` … convention).
    errors: [f64; 6],
    lyapunov: f64,
    dissipation: f64,
    em_norm: f64,
    eta_em: f64,
    since_event: f64,
    signals: bool,
}

enum FromSim {
    Obs(Obs),
    Done {
        /// The tracking errors at the last instant (true state), when there is a reference.
        errors: Option<[f64; 6]>,
        status: Status,
        error: Option<String>,
        t: f64,
        transmissions: u64,
    },
}

enum ToSim {
    Act(bool),
    Abort,
}

const ABORTED: &str = "the environment was reset or closed";

/// Shared between the port (which sees the measurement and the reference) and the rule.
#[derive(Default)]
struct Shared {
    errors: [f64; 6],
    last_event: Option<f64>,
    sent: bool,
}

struct AgentRule {
    shared: Arc<Mutex<Shared>>,
    to_py: SyncSender<FromSim>,
    from_py: Receiver<ToSim>,
}

impl TriggerRule for AgentRule {
    fn name(&self) -> String {
        "agent".into()
    }

    fn decide(&mut self, ctx: &TriggerContext, _x: &mut [f64]) -> Result<bool, SimError> {
        let (errors, last) = {
            let s = self
                .shared
                .lock()
                .map_err(|_| SimError::Config(ABORTED.into()))?;
            (s.errors, s.last_event)
        };
        let mut obs = Obs {
            t: ctx.t,
            errors,
            em_norm: ctx.em_norm(),
            since_event: last.map_or(ctx.t, |l| ctx.t - l),
            ..Obs::default()
        };
        if let Some(s) = ctx.signals {
            obs.signals = true;
            obs.lyapunov = s.lyapunov;
            obs.dissipation = s.dissipation;
            obs.eta_em = s
                .eta_e3
                .iter()
                .zip(0..ctx.tau.len())
                .map(|(e, j)| e * ctx.em(j))
                .sum();
        }
        if self.to_py.send(FromSim::Obs(obs)).is_err() {
            return Err(SimError::Config(ABORTED.into()));
        }
        match self.from_py.recv() {
            Ok(ToSim::Act(b)) => Ok(b || ctx.first),
            Ok(ToSim::Abort) | Err(_) => Err(SimError::Config(ABORTED.into())),
        }
    }

    fn on_sent(&mut self, ctx: &TriggerContext, _x: &mut [f64]) {
        if let Ok(mut s) = self.shared.lock() {
            s.last_event = Some(ctx.t);
            s.sent = true;
        }
    }
}

/// The scenario's controller side, noting the tracking errors of each sample for the rule.
struct AgentPort {
    inner: ControllerSide,
    shared: Arc<Mutex<Shared>>,
}

impl ControllerPort for AgentPort {
    fn evaluate(&mut self, input: &ControllerInput) -> Result<Decision, SimError> {
        if let Ok(mut s) = self.shared.lock() {
            let m = &input.measurement;
            let (x, v) = input.reference.map_or(([0.0; 3], [0.0; 3]), |r| (r.x, r.v));
            for i in 0..3 {
                s.errors[i] = x[i] - m.xo[i];
                s.errors[3 + i] = v[i] - m.xod[i];
            }
        }
        self.inner.evaluate(input)
    }
    fn command(&self) -> (u64, &[f64]) {
        self.inner.command()
    }
    fn signals(&self) -> Option<(f64, f64)> {
        self.inner.signals()
    }
    fn name(&self) -> String {
        self.inner.name()
    }
    fn trigger_name(&self) -> String {
        self.inner.trigger_name()
    }
    fn counters(&self) -> ControllerCounters {
        self.inner.counters()
    }
}

fn run_thread(
    c: Compiled,
    to_py: SyncSender<FromSim>,
    from_py: Receiver<ToSim>,
) -> Result<(), SimError> {
    let shared = Arc::new(Mutex::new(Shared::default()));
    let b = c.blocks();
    let plant = c.plant_kind();
    let nj = plant.nj();
    let rule = AgentRule {
        shared: shared.clone(),
        to_py: to_py.clone(),
        from_py,
    };
    let side = ControllerSide::new(b.controller, Box::new(rule), c.run.trigger_reference, nj);
    let port = AgentPort {
        inner: side,
        shared,
    };
    let mut sim = Simulation::with_port(c.run.clone(), plant, port, b.channel)?;
    sim.run();
    let aborted = sim.error().is_some_and(|e| e.to_string() == ABORTED);
    if !aborted {
        let errors = c.run.reference.as_ref().map(|r| {
            let (x, v) = (sim.object_pose(), sim.object_twist());
            let rf = r.eval(sim.t());
            std::array::from_fn(|i| {
                if i < 3 {
                    rf.x[i] - x[i]
                } else {
                    rf.v[i - 3] - v[i - 3]
                }
            })
        });
        let _ = to_py.send(FromSim::Done {
            errors,
            status: sim.status(),
            error: sim.error().map(|e| e.to_string()),
            t: sim.t(),
            transmissions: sim.comm().transmissions,
        });
    }
    Ok(())
}

struct Running {
    to_sim: SyncSender<ToSim>,
    from_sim: Receiver<FromSim>,
    handle: Option<JoinHandle<Result<(), SimError>>>,
}

impl Running {
    /// End the run: the loop thread stops at its next hand-over (an abort, or a closed channel).
    fn stop(&mut self) {
        let _ = self.to_sim.try_send(ToSim::Abort);
        // Dropping our end makes a pending or later observation fail to send.
        let (_, dummy) = sync_channel(0);
        drop(std::mem::replace(&mut self.from_sim, dummy));
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        self.stop();
    }
}

/// The loop of a scenario with the transmit decision handed to the caller at every sample.
///
/// `TransmissionCore(scenario, set=None)`; `reset()` starts a run and returns the first
/// observation, `step(transmit)` applies the decision and returns the next one (a dict; `done`
/// once the run is over). Used by `etcoop.gym.TransmissionEnv` (docs/python.md).
#[pyclass(module = "etcoop._etcoop")]
pub struct TransmissionCore {
    compiled: Compiled,
    running: Mutex<Option<Running>>,
    last: Mutex<Obs>,
}

fn obs_dict<'py>(py: Python<'py>, o: &Obs, done: bool) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("t", o.t)?;
    d.set_item("errors", o.errors.to_vec())?;
    d.set_item("lyapunov", o.lyapunov)?;
    d.set_item("dissipation", o.dissipation)?;
    d.set_item("em_norm", o.em_norm)?;
    d.set_item("eta_em", o.eta_em)?;
    d.set_item("since_event", o.since_event)?;
    d.set_item("signals", o.signals)?;
    d.set_item("done", done)?;
    Ok(d)
}

impl TransmissionCore {
    fn receive<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let mut g = self
            .running
            .try_lock()
            .map_err(|_| PyRuntimeError::new_err("the environment is busy"))?;
        let Some(r) = g.as_mut() else {
            return Err(PyRuntimeError::new_err(
                "the episode is over or not started: call reset()",
            ));
        };
        // `&mut` (a Receiver is Send, not Sync).
        let rx = &mut r.from_sim;
        let msg = py.detach(move || rx.recv());
        match msg {
            Ok(FromSim::Obs(o)) => {
                *self
                    .last
                    .lock()
                    .map_err(|_| PyRuntimeError::new_err("poisoned"))? = o;
                obs_dict(py, &o, false)
            }
            Ok(FromSim::Done {
                errors,
                status,
                error,
                t,
                transmissions,
            }) => {
                if let Some(mut r) = g.take() {
                    py.detach(|| r.stop());
                }
                let last = *self
                    .last
                    .lock()
                    .map_err(|_| PyRuntimeError::new_err("poisoned"))?;
                let mut o = last;
                o.since_event += t - last.t;
                o.t = t;
                if let Some(e) = errors {
                    o.errors = e;
                }
                let d = obs_dict(py, &o, true)?;
                d.set_item(
                    "status",
                    match status {
                        Status::Finished => "finished",
                        Status::Diverged => "diverged",
                        Status::Running => "running",
                    },
                )?;
                d.set_item("error", error)?;
                d.set_item("transmissions", transmissions)?;
                Ok(d)
            }
            Err(_) => {
                let e = g.take().and_then(|mut r| r.handle.take()).map(|h| h.join());
                let why = match e {
                    Some(Ok(Err(e))) => e,
                    _ => SimError::Config("the simulation thread ended unexpectedly".into()),
                };
                Err(sim_error(py, &why))
            }
        }
    }
}

#[pymethods]
impl TransmissionCore {
    #[new]
    #[pyo3(signature = (scenario, set=None))]
    fn new(scenario: &Bound<'_, PyAny>, set: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let c = compiled(scenario, set)?;
        if c.run.reference.is_none() {
            return Err(PyValueError::new_err(format!(
                "scenario {}: the environment needs a reference (the observation and the reward are tracking errors); set [reference]",
                c.spec.name
            )));
        }
        // A scenario that cannot start is refused now, not at the first reset.
        c.simulation().map_err(|e| sim_error(scenario.py(), &e))?;
        Ok(TransmissionCore {
            compiled: c,
            running: Mutex::new(None),
            last: Mutex::new(Obs::default()),
        })
    }

    /// Start a run (ending one under way); `seed` replaces the scenario's seed. Returns the
    /// observation at t = 0.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&self, py: Python<'py>, seed: Option<u64>) -> PyResult<Bound<'py, PyDict>> {
        {
            let mut g = self
                .running
                .try_lock()
                .map_err(|_| PyRuntimeError::new_err("the environment is busy"))?;
            if let Some(mut r) = g.take() {
                py.detach(|| r.stop());
            }
            let mut c = self.compiled.clone();
            if let Some(s) = seed {
                c.run.seed = s;
                c.spec.seed = s;
            }
            let (to_py, from_sim) = sync_channel(0);
            let (to_sim, from_py) = sync_channel(1);
            let handle = std::thread::Builder::new()
                .name("etcoop-gym".into())
                .spawn(move || run_thread(c, to_py, from_py))
                .map_err(|e| PyRuntimeError::new_err(format!("cannot start the loop: {e}")))?;
            *g = Some(Running {
                to_sim,
                from_sim,
                handle: Some(handle),
            });
        }
        self.receive(py)
    }

    /// Apply the decision for the current sample; returns the next observation (with
    /// `done`, and then `status`, `error`, `transmissions`).
    fn step<'py>(&self, py: Python<'py>, transmit: bool) -> PyResult<Bound<'py, PyDict>> {
        {
            let g = self
                .running
                .try_lock()
                .map_err(|_| PyRuntimeError::new_err("the environment is busy"))?;
            let Some(r) = g.as_ref() else {
                return Err(PyRuntimeError::new_err(
                    "the episode is over or not started: call reset()",
                ));
            };
            r.to_sim
                .send(ToSim::Act(transmit))
                .map_err(|_| PyRuntimeError::new_err("the simulation thread has ended"))?;
        }
        self.receive(py)
    }

    /// End the run under way, if any.
    fn close(&self, py: Python<'_>) -> PyResult<()> {
        let mut g = self
            .running
            .try_lock()
            .map_err(|_| PyRuntimeError::new_err("the environment is busy"))?;
        if let Some(mut r) = g.take() {
            py.detach(|| r.stop());
        }
        Ok(())
    }

    /// Control period, s.
    #[getter]
    fn sample_time(&self) -> f64 {
        self.compiled.run.sample_time
    }

    /// Run duration, s.
    #[getter]
    fn duration(&self) -> f64 {
        self.compiled.run.duration
    }

    /// Decisions in a complete run (N = duration / sample time).
    #[getter]
    fn decisions(&self) -> usize {
        self.compiled.run.schedule().2
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> String {
        self.compiled.spec.name.clone()
    }
}
