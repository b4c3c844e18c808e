//! The `[kernels]` section: TrueTime-class node kernels (theory §13; format in
//! docs/scenarios.md). Without it the loop is the sampled one (every block computes in zero
//! time at the sample instants).
//!
//! ```toml
//! [kernels]
//! wire_delay = 0.0                 # s, dedicated sensor -> controller link (sensors.link = "ideal")
//! plant_breaks = "touch"           # or "every-event"
//!
//! [kernels.sensor]                 # periodic (period = sample_time by default)
//! exec = { kind = "constant", value = 1e-4 }
//!
//! [kernels.controller]             # event-driven on sensor frames by default
//! scheduler = "fp"                 # fp | edf
//! priority = 2
//! exec = { kind = "constant", value = 1e-3 }   # | uniform {min,max} | normal {mean,std} | measured {scale}
//!
//! [[kernels.controller.load]]      # an interfering task (CPU load only)
//! name = "load"
//! period = 5e-3
//! priority = 1
//! exec = { kind = "constant", value = 2e-3 }
//!
//! [kernels.actuator]               # event-driven on control frames by default
//! exec = { kind = "constant", value = 1e-4 }
//! ```
use crate::decode::{self, Kinds};
use etcoop_sim::kernels::{
    Activation, ExecTime, KernelConfig, NodeConfig, NodeId, PlantBreaks, Policy, TaskConfig,
};
use serde::Deserialize;

/// Most interfering tasks per node.
pub const MAX_LOAD_TASKS: usize = 32;
/// Most periodic releases in a run, over all tasks (`Σ duration / period`): bounded work and a
/// bounded schedule log (each release logs a few intervals).
pub const MAX_RELEASES: f64 = 2e6;

fn releases(path: String, period: f64, duration: f64) -> Result<(), FieldError> {
    if duration / period > MAX_RELEASES {
        return Err(err(
            path,
            format!("{period} s gives more than {MAX_RELEASES:e} releases in the {duration} s run"),
        ));
    }
    Ok(())
}

impl NodeSpec {
    /// `Σ duration / period` of its periodic tasks.
    fn releases(&self, id: NodeId, sample_time: f64, duration: f64) -> f64 {
        let own = match self.activation(id) {
            ActivationKind::Periodic => duration / self.period.unwrap_or(sample_time),
            ActivationKind::Event => 0.0,
        };
        own + self.load.iter().map(|l| duration / l.period).sum::<f64>()
    }
}

/// `[kernels]`.
#[derive(Clone, Debug, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields, default)]
pub struct KernelsSpec {
    /// Delay of the dedicated sensor → controller link, s (used with `sensors.link = "ideal"`).
    pub wire_delay: f64,
    /// Where the plant integration stops.
    pub plant_breaks: PlantBreaks,
    /// The sensor node.
    pub sensor: NodeSpec,
    /// The controller node.
    pub controller: NodeSpec,
    /// The actuator node.
    pub actuator: NodeSpec,
}

/// When a node's own task is released.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum ActivationKind {
    /// Every `period` from `offset`.
    Periodic,
    /// By each frame arriving at the node.
    Event,
}

/// One node: its scheduler, its own task, interfering tasks.
#[derive(Clone, Debug, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields, default)]
pub struct NodeSpec {
    /// Scheduler (`fp` or `edf`).
    pub scheduler: Policy,
    /// Release of the node's own task (default: periodic for the sensor, event for the others).
    pub activation: Option<ActivationKind>,
    /// Period of a periodic own task, s (default: `sample_time`).
    pub period: Option<f64>,
    /// First release of a periodic own task, s.
    pub offset: f64,
    /// Priority of the own task (smaller = more urgent; default 1).
    pub priority: Option<u32>,
    /// Relative deadline of the own task, s (default: its period, or `sample_time`).
    pub deadline: Option<f64>,
    /// Execution time of the own task (default: 0).
    pub exec: ExecSpec,
    /// Interfering periodic tasks (CPU load only).
    pub load: Vec<LoadSpec>,
}

/// An interfering periodic task.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LoadSpec {
    /// Name (unique on its node).
    pub name: String,
    /// Period, s.
    pub period: f64,
    /// First release, s.
    #[serde(default)]
    pub offset: f64,
    /// Priority (smaller = more urgent).
    pub priority: u32,
    /// Relative deadline, s (default: the period).
    #[serde(default)]
    pub deadline: Option<f64>,
    /// Execution time.
    pub exec: ExecSpec,
}

/// An execution time.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ExecSpec {
    /// Always `value` s.
    Constant {
        /// s.
        value: f64,
    },
    /// Uniform on `[min, max)`, s.
    Uniform {
        /// s.
        min: f64,
        /// s.
        max: f64,
    },
    /// Normal, clamped at 0, s.
    Normal {
        /// s.
        mean: f64,
        /// s.
        std: f64,
    },
    /// `scale ×` the measured wall-clock cost of the controller's update (not reproducible).
    Measured {
        /// Factor.
        #[serde(default = "one")]
        scale: f64,
    },
}

fn one() -> f64 {
    1.0
}

// Parameter tables of the `exec` kinds, for the full-path phase of the decode
// (`crate::decode`): a bad key or type inside `exec` names `kernels.<node>.exec.<key>`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct ConstantParams {
    value: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct UniformParams {
    min: f64,
    max: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct NormalParams {
    mean: f64,
    std: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct MeasuredParams {
    #[serde(default = "one")]
    scale: f64,
}

/// `exec` kinds (one line per [`ExecSpec`] variant).
pub const EXEC_KINDS: Kinds = &[
    ("constant", decode::params::<ConstantParams>),
    ("uniform", decode::params::<UniformParams>),
    ("normal", decode::params::<NormalParams>),
    ("measured", decode::params::<MeasuredParams>),
];

/// Phase 1 of the decode for `[kernels]`: every `exec` table (own tasks and load tasks) is
/// checked against [`EXEC_KINDS`] with its full path.
pub fn check_tagged(kernels: &toml::Value) -> Result<(), FieldError> {
    for node in ["sensor", "controller", "actuator"] {
        let Some(n) = kernels.get(node) else { continue };
        if let Some(e) = n.get("exec") {
            decode::tagged(e, &format!("kernels.{node}.exec"), EXEC_KINDS)?;
        }
        if let Some(toml::Value::Array(load)) = n.get("load") {
            for (i, l) in load.iter().enumerate() {
                if let Some(e) = l.get("exec") {
                    decode::tagged(e, &format!("kernels.{node}.load[{i}].exec"), EXEC_KINDS)?;
                }
            }
        }
    }
    Ok(())
}

impl Default for ExecSpec {
    fn default() -> Self {
        ExecSpec::Constant { value: 0.0 }
    }
}

use crate::check::{non_negative, positive};
use crate::decode::FieldError;

fn err(path: String, msg: String) -> FieldError {
    (path, msg)
}

impl ExecSpec {
    fn check(&self, path: &str, measured_allowed: bool) -> Result<(), FieldError> {
        let f = |n: &str| format!("{path}.{n}");
        match *self {
            ExecSpec::Constant { value } => non_negative(f("value"), value),
            ExecSpec::Uniform { min, max } => {
                non_negative(f("min"), min)?;
                non_negative(f("max"), max)?;
                if max < min {
                    return Err(err(f("max"), format!("must be >= min ({min}), got {max}")));
                }
                Ok(())
            }
            ExecSpec::Normal { mean, std } => {
                non_negative(f("mean"), mean)?;
                non_negative(f("std"), std)
            }
            ExecSpec::Measured { scale } => {
                if !measured_allowed {
                    return Err(err(
                        f("kind"),
                        "\"measured\" is only for the controller node's own task (the measured cost of the control law)".into(),
                    ));
                }
                positive(f("scale"), scale)
            }
        }
    }

    fn resolve(&self) -> ExecTime {
        match *self {
            ExecSpec::Constant { value } => ExecTime::Constant(value),
            ExecSpec::Uniform { min, max } => ExecTime::Uniform { min, max },
            ExecSpec::Normal { mean, std } => ExecTime::Normal { mean, std },
            ExecSpec::Measured { scale } => ExecTime::Measured { scale },
        }
    }
}

impl NodeSpec {
    fn activation(&self, id: NodeId) -> ActivationKind {
        self.activation.unwrap_or(match id {
            NodeId::Sensor => ActivationKind::Periodic,
            _ => ActivationKind::Event,
        })
    }

    fn check(&self, id: NodeId, duration: f64) -> Result<(), FieldError> {
        let p = |n: &str| format!("kernels.{}.{n}", id.name());
        let act = self.activation(id);
        if id == NodeId::Sensor && act != ActivationKind::Periodic {
            return Err(err(
                p("activation"),
                "the sensor node samples the plant periodically: must be \"periodic\"".into(),
            ));
        }
        match act {
            ActivationKind::Periodic => {
                // The default period, `sample_time`, is checked with the run's timing.
                if let Some(period) = self.period {
                    positive(p("period"), period)?;
                    releases(p("period"), period, duration)?;
                }
                non_negative(p("offset"), self.offset)?;
            }
            ActivationKind::Event => {
                if self.period.is_some() {
                    return Err(err(
                        p("period"),
                        "only for activation = \"periodic\" (this task is released by frame arrivals)".into(),
                    ));
                }
                if self.offset != 0.0 {
                    return Err(err(
                        p("offset"),
                        "only for activation = \"periodic\" (this task is released by frame arrivals)".into(),
                    ));
                }
            }
        }
        if let Some(d) = self.deadline {
            positive(p("deadline"), d)?;
        }
        self.exec.check(&p("exec"), id == NodeId::Controller)?;
        if self.load.len() > MAX_LOAD_TASKS {
            return Err(err(
                p("load"),
                format!(
                    "at most {MAX_LOAD_TASKS} tasks per node, got {}",
                    self.load.len()
                ),
            ));
        }
        for (i, l) in self.load.iter().enumerate() {
            let q = |n: &str| format!("kernels.{}.load[{i}].{n}", id.name());
            if l.name.trim().is_empty()
                || l.name.len() > 64
                || l.name.chars().any(|c| c == ',' || c.is_control())
            {
                return Err(err(
                    q("name"),
                    format!(
                        "must be a name of 1 to 64 bytes without commas or control characters, got {:?}",
                        decode::clip(&l.name)
                    ),
                ));
            }
            if l.name == id.name() || self.load[..i].iter().any(|o| o.name == l.name) {
                return Err(err(
                    q("name"),
                    format!("task names on a node must be unique, `{}` is taken", l.name),
                ));
            }
            positive(q("period"), l.period)?;
            releases(q("period"), l.period, duration)?;
            non_negative(q("offset"), l.offset)?;
            if let Some(d) = l.deadline {
                positive(q("deadline"), d)?;
            }
            l.exec.check(&q("exec"), false)?;
        }
        Ok(())
    }

    fn resolve(&self, id: NodeId, sample_time: f64) -> NodeConfig {
        let (activation, default_deadline) = match self.activation(id) {
            ActivationKind::Periodic => {
                let period = self.period.unwrap_or(sample_time);
                (
                    Activation::Periodic {
                        period,
                        offset: self.offset,
                    },
                    period,
                )
            }
            ActivationKind::Event => (Activation::Event, sample_time),
        };
        let mut tasks = vec![TaskConfig {
            name: id.name().to_string(),
            activation,
            priority: self.priority.unwrap_or(1),
            deadline: self.deadline.unwrap_or(default_deadline),
            exec: self.exec.resolve(),
        }];
        tasks.extend(self.load.iter().map(|l| TaskConfig {
            name: l.name.clone(),
            activation: Activation::Periodic {
                period: l.period,
                offset: l.offset,
            },
            priority: l.priority,
            deadline: l.deadline.unwrap_or(l.period),
            exec: l.exec.resolve(),
        }));
        NodeConfig {
            policy: self.scheduler,
            tasks,
        }
    }
}

impl KernelsSpec {
    /// Check every field; `(field path, message)` on error, e.g.
    /// `("kernels.controller.exec.value", "must be non-negative and finite, got -1")`.
    pub fn validate(
        &self,
        sample_time: f64,
        duration: f64,
        networked_sensors: bool,
    ) -> Result<(), FieldError> {
        non_negative("kernels.wire_delay", self.wire_delay)?;
        if networked_sensors && self.wire_delay != 0.0 {
            return Err(err(
                "kernels.wire_delay".into(),
                "the sensor frames go over [network] (sensors.link = \"network\"); wire_delay is the delay of the dedicated link used with sensors.link = \"ideal\"".into(),
            ));
        }
        self.sensor.check(NodeId::Sensor, duration)?;
        self.controller.check(NodeId::Controller, duration)?;
        self.actuator.check(NodeId::Actuator, duration)?;
        let total = self.sensor.releases(NodeId::Sensor, sample_time, duration)
            + self
                .controller
                .releases(NodeId::Controller, sample_time, duration)
            + self
                .actuator
                .releases(NodeId::Actuator, sample_time, duration);
        if total > MAX_RELEASES {
            return Err(err(
                "kernels".into(),
                format!("the periodic tasks make {total:.3e} releases in the run (sum of duration / period), more than {MAX_RELEASES:e}"),
            ));
        }
        Ok(())
    }

    /// The kernel configuration of the run (defaults filled in). Call after
    /// [`KernelsSpec::validate`].
    pub fn resolve(&self, sample_time: f64) -> KernelConfig {
        KernelConfig {
            sensor: self.sensor.resolve(NodeId::Sensor, sample_time),
            controller: self.controller.resolve(NodeId::Controller, sample_time),
            actuator: self.actuator.resolve(NodeId::Actuator, sample_time),
            wire_delay: self.wire_delay,
            breaks: self.plant_breaks,
        }
    }
}
