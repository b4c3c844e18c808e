//! `summary.json`: what a run was and how it ended (fields documented in `docs/outputs.md`).
use crate::config::RunConfig;
use crate::error::SimError;
use serde::Serialize;

/// Run summary.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Controller name.
    pub controller: String,
    /// Requested duration, s.
    pub duration_s: f64,
    /// Controller sample period, s.
    pub sample_time_s: f64,
    /// Maximum plant (RK4) step, s.
    pub plant_step_s: f64,
    /// Trace rows written.
    pub samples: usize,
    /// RK4 steps taken.
    pub plant_steps: u64,
    /// Wall-clock time of the run, s (set by the caller; `None` when omitted for reproducibility).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wall_time_s: Option<f64>,
    /// Whether the run diverged.
    pub diverged: bool,
    /// When it diverged, s.
    pub diverged_at_s: Option<f64>,
    /// Why it stopped early.
    pub divergence_reason: Option<String>,
    /// Largest grasp position error seen, m.
    pub max_constraint_residual_m: f64,
    /// Communication counters of the loop.
    pub communication: Option<Communication>,
    /// Comparison metrics (computed from the trace).
    pub metrics: Option<crate::metrics::Metrics>,
    /// Channel statistics.
    pub network: Option<serde_json::Value>,
    /// Node kernels: per node and task, jobs, response times, deadline misses, CPU use (runs
    /// with `[kernels]` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kernels: Option<crate::kernels::KernelSummary>,
    /// A deployment's own figures (`etcoop serve-plant`; docs/deploy.md); absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub deployment: Option<serde_json::Value>,
}

/// Communication counters in the summary.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Communication {
    /// Channel model name.
    pub channel: String,
    /// Trigger rule name.
    pub trigger: String,
    /// Frames transmitted.
    pub transmissions: u64,
    /// Frames the actuator applied.
    pub applied: u64,
    /// Frames dropped at the actuator as stale or duplicate.
    pub stale: u64,
    /// Frames lost in the channel.
    pub lost: u64,
    /// Controller evaluations.
    pub evaluations: u64,
    /// Smallest inter-event time measured by the loop (s; with continuous evaluation this is
    /// the minimum over plant steps).
    pub min_inter_event_s: f64,
    /// Payload bits per control frame.
    pub payload_bits: u32,
    /// Sensor frames sent over the network (0 with the ideal sensor link).
    pub sensor_frames: u64,
    /// Sensor frames the controller used.
    pub sensor_applied: u64,
    /// Payload bits per sensor frame.
    pub sensor_payload_bits: u32,
    /// More counters a deployment adds (`rejected`, `rejected_*`: docs/deploy.md); empty, and
    /// absent from the JSON, in a simulation.
    #[serde(flatten)]
    pub extra: std::collections::BTreeMap<String, serde_json::Value>,
}

impl Summary {
    /// `summary.json` as written by `etcoop run`: pretty-printed JSON and a final newline.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a summary serialises") + "\n"
    }

    /// Build from the run's configuration and outcome.
    pub fn new(
        cfg: &RunConfig,
        controller: &str,
        samples: usize,
        steps: u64,
        residual: f64,
        error: Option<&SimError>,
    ) -> Self {
        let (diverged_at_s, divergence_reason) = match error {
            None => (None, None),
            Some(SimError::Diverged { t, .. }) | Some(SimError::Singular { t, .. }) => {
                (Some(*t), Some(error.unwrap().to_string()))
            }
            Some(e) => (None, Some(e.to_string())),
        };
        Summary {
            scenario: cfg.scenario.clone(),
            controller: controller.to_string(),
            duration_s: cfg.duration,
            sample_time_s: cfg.sample_time,
            plant_step_s: cfg.plant_step,
            samples,
            plant_steps: steps,
            wall_time_s: None,
            diverged: error.is_some(),
            diverged_at_s,
            divergence_reason,
            max_constraint_residual_m: residual,
            communication: None,
            metrics: None,
            network: None,
            kernels: None,
            deployment: None,
        }
    }
}
