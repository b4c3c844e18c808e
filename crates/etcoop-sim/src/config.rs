//! What a run is: its timing, initial state, reference and sensor configuration ([`RunConfig`]),
//! and the reference of the trigger's measurement error ([`TriggerReference`]). The loop
//! ([`crate::simulation`]) and the summary ([`crate::summary`]) both read it; it depends on
//! neither.
use crate::kernels::KernelConfig;
use crate::reference::Trajectory;
use crate::sensors::SensorConfig;

/// Timing and initial conditions of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunConfig {
    /// Scenario name (for the summary).
    pub scenario: String,
    /// Duration `T`, s.
    pub duration: f64,
    /// Controller sample period `dt`, s.
    pub sample_time: f64,
    /// Maximum plant integration step, s.
    pub plant_step: f64,
    /// How the plant is integrated (RK4 by default).
    pub integrator: crate::integrator::Method,
    /// Initial object pose.
    pub x0: [f64; 3],
    /// Initial object twist.
    pub v0: [f64; 3],
    /// Desired object trajectory, if any.
    pub reference: Option<Trajectory>,
    /// Evaluate controller and trigger at every plant step instead of every sample.
    pub continuous: bool,
    /// What the trigger's measurement error `e_m = τ_a − τ̄` compares against.
    pub trigger_reference: TriggerReference,
    /// Sensor noise and the sensor→controller link.
    pub sensors: SensorConfig,
    /// Seed of the sensor-noise stream (and of the kernels' execution-time streams).
    pub seed: u64,
    /// TrueTime-class node kernels; `None`: the sampled loop (every block computes in zero time
    /// at the sample instants).
    pub kernels: Option<KernelConfig>,
}

/// The `τ̄` of the event-triggering error `e_m = τ_a − τ̄`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum TriggerReference {
    /// The command the actuator applies (paper, Remark 1: τ̄_a drives the arms). The actuator
    /// reports its held command with the sensor data (the sensor→controller link is ideal), so a
    /// lost frame leaves `e_m` large and the rule fires again.
    #[default]
    Applied,
    /// The last command the controller transmitted (the controller knows nothing of losses).
    Sent,
}

impl RunConfig {
    /// `(control period, samples between recorded rows, control steps N·r)`: with periodic
    /// evaluation `(dt, 1, N)`; with continuous evaluation the period is
    /// `dt / r`, `r = round(dt / plant_step)`, and a row is recorded every `r` steps.
    /// `N = round(T / dt)`.
    pub fn schedule(&self) -> (f64, usize, usize) {
        let (period, record_every) = if self.continuous {
            let r = (self.sample_time / self.plant_step).round().max(1.0) as usize;
            (self.sample_time / r as f64, r)
        } else {
            (self.sample_time, 1)
        };
        let n_samples = (self.duration / self.sample_time).round() as usize;
        (period, record_every, n_samples * record_every)
    }

    /// Number of trace rows of a complete run, `N + 1`.
    pub fn rows(&self) -> usize {
        (self.duration / self.sample_time).round() as usize + 1
    }
}
