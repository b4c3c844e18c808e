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
    /// Maximum plant integration step, s: the scenario's, or the default step policy's
    /// ([`RunConfig::default_plant_step`]).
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

/// The reference plant step: RK4 at 1 ms.
pub const PLANT_STEP_REFERENCE: f64 = 0.001;
/// The default plant step of planar, time-triggered runs of a smooth law (or none).
pub const PLANT_STEP_SMOOTH: f64 = 0.0025;

/// What the default step policy reads of a run ([`RunConfig::default_plant_step`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StepInputs {
    /// The law is smooth in the state: none, gravity compensation or a backstepping law
    /// (proposed, AB, AUAB); not the switching laws ET-SMC and ET-AC.
    pub smooth_law: bool,
    /// The trigger is time-triggered (a transmission every sample).
    pub time_triggered: bool,
    /// Controller and trigger are evaluated once per sample (not at every plant step).
    pub per_sample: bool,
    /// The plant is the spatial one.
    pub spatial: bool,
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
    /// The default step policy: the largest plant step of a run that names none (measured
    /// deviations from the 1 ms RK4 reference in docs/theory.md §11, "Integration"):
    /// - [`PLANT_STEP_SMOOTH`] (2.5 ms) for a planar plant with a smooth law, time-triggered
    ///   and evaluated once per sample: nothing in the loop depends discontinuously on the
    ///   state, and the measured deviations are small (the passive run ≤ 3.7e-7 m in its first
    ///   second, the TT built-ins' metrics ≤ 1.1e-4 relative);
    /// - [`PLANT_STEP_REFERENCE`] (1 ms) otherwise: event-triggered runs (a µm-level
    ///   integration error can flip one transmission near the loop's margin and move the
    ///   metrics by percent: docs/benchmarks.md, "The default step policy"), the switching laws,
    ///   continuous evaluation (the step is the controller's rate there) and spatial plants;
    ///
    /// in both cases at most `sample_time`.
    pub fn default_plant_step(sample_time: f64, run: StepInputs) -> f64 {
        let smooth = run.smooth_law && run.time_triggered && run.per_sample && !run.spatial;
        let h = if smooth {
            PLANT_STEP_SMOOTH
        } else {
            PLANT_STEP_REFERENCE
        };
        h.min(sample_time)
    }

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_step_policy_takes_2_5_ms_only_for_smooth_planar_time_triggered_runs() {
        let smooth = StepInputs {
            smooth_law: true,
            time_triggered: true,
            per_sample: true,
            spatial: false,
        };
        assert_eq!(
            RunConfig::default_plant_step(0.01, smooth),
            PLANT_STEP_SMOOTH
        );
        // Never above the sample time.
        assert_eq!(RunConfig::default_plant_step(0.002, smooth), 0.002);
        for other in [
            StepInputs {
                smooth_law: false,
                ..smooth
            },
            StepInputs {
                time_triggered: false,
                ..smooth
            },
            StepInputs {
                per_sample: false,
                ..smooth
            },
            StepInputs {
                spatial: true,
                ..smooth
            },
        ] {
            assert_eq!(
                RunConfig::default_plant_step(0.01, other),
                PLANT_STEP_REFERENCE
            );
        }
        assert_eq!(
            RunConfig::default_plant_step(
                5e-4,
                StepInputs {
                    spatial: true,
                    ..smooth
                }
            ),
            5e-4
        );
    }
}
