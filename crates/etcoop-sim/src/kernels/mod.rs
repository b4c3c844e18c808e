//! TrueTime-class kernels (theory §13): the sensor, controller and actuator nodes of the loop,
//! each a CPU with a scheduler and tasks, after TrueTime 2.0's kernel block.
//!
//! - **Nodes** ([`node`]): a CPU, a preemptive scheduler ([`policy`]: fixed priority or EDF,
//!   `ttInitKernel('prioFP' | 'prioEDF')`) and tasks. Task 0 of each node is the node's own
//!   task; more tasks can be added as CPU load (interfering tasks that only compute).
//! - **Tasks** ([`task`]): periodic (`ttCreatePeriodicTask`) or event-driven (a handler
//!   attached to the node's network interface, `ttCreateHandler` + `ttAttachNetworkHandler`:
//!   each arriving frame releases one job). Execution times ([`exec_time`]): constant, a seeded
//!   distribution, or the controller's measured cost.
//! - **Segments**: a job has one segment. Its input actions run when it first gets the CPU (the
//!   sensor task reads the plant; the controller task computes the control law and the trigger
//!   on the newest sensor frame it was released by); its output actions run when its
//!   computation ends (the sensor task sends its frame; the controller task sends the torque
//!   frame if the trigger fired; the actuator task writes the torque it was released by to the
//!   plant, the zero-order hold). So "the output leaves the node when its modelled computation
//!   ends", and preemption delays it.
//! - **Log** ([`schedule_log`]): every task's running / preempted intervals and every frame on
//!   the two links, for `schedule.csv` and `schedule.png`.
//!
//! The wiring to the plant, the controller side and the network is the kernel step of
//! [`crate::simulation`] (`simulation/kernel_step.rs`), with its event order and tie rules.
//! This module is the kernel model alone (no plant), so schedules can be checked by hand
//! (`tests` below).
pub mod exec_time;
pub mod node;
pub mod policy;
pub mod schedule_log;
pub mod task;

pub use exec_time::ExecTime;
pub use node::{Hooks, Node};
pub use policy::Policy;
pub use schedule_log::{NetLink, ScheduleLog};
pub use task::{Activation, Job, TaskConfig, TaskState, TaskStats};

use etcoop_net::Rng;
use serde::Serialize;

/// The three nodes of the loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NodeId {
    /// Samples the plant and sends sensor frames (co-located with the actuator).
    Sensor = 0,
    /// Runs the control law and the trigger rule.
    Controller = 1,
    /// Applies torque frames to the plant.
    Actuator = 2,
}

impl NodeId {
    /// All nodes, by index.
    pub const ALL: [NodeId; 3] = [NodeId::Sensor, NodeId::Controller, NodeId::Actuator];

    /// Name in reports (`sensor`, `controller`, `actuator`).
    pub fn name(&self) -> &'static str {
        match self {
            NodeId::Sensor => "sensor",
            NodeId::Controller => "controller",
            NodeId::Actuator => "actuator",
        }
    }
}

/// One node's configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeConfig {
    /// Scheduler.
    pub policy: Policy,
    /// Tasks; index 0 is the node's own task.
    pub tasks: Vec<TaskConfig>,
}

/// Where the plant integration stops.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PlantBreaks {
    /// At the events that touch the plant (sensor reads, actuator writes, trace rows); the
    /// torque is constant between them, so other events would only cut RK4 steps.
    #[default]
    Touch,
    /// At every kernel and network event.
    EveryEvent,
}

/// The `[kernels]` of a run (validated and with defaults filled in by the scenario crate).
#[derive(Clone, Debug, PartialEq)]
pub struct KernelConfig {
    /// Sensor node (task 0 periodic).
    pub sensor: NodeConfig,
    /// Controller node.
    pub controller: NodeConfig,
    /// Actuator node.
    pub actuator: NodeConfig,
    /// Delay of the dedicated sensor → controller link when the sensors are not on the shared
    /// network (`sensors.link = "ideal"`), s.
    pub wire_delay: f64,
    /// Where the plant integration stops.
    pub breaks: PlantBreaks,
}

impl KernelConfig {
    /// The configuration of `id`.
    pub fn node(&self, id: NodeId) -> &NodeConfig {
        match id {
            NodeId::Sensor => &self.sensor,
            NodeId::Controller => &self.controller,
            NodeId::Actuator => &self.actuator,
        }
    }
}

/// The three nodes and their schedule log.
pub struct Kernels {
    nodes: [Node; 3],
    log: ScheduleLog,
    horizon: f64,
}

/// Stream of task `i` on node `n`: `KERNEL_STREAM + 64 n + i` (forked from the scenario seed).
pub const KERNEL_STREAM: u64 = 0x7e00;

impl Kernels {
    /// Idle nodes; no periodic release at or after `horizon` (the run's end).
    pub fn new(cfg: &KernelConfig, seed: u64, horizon: f64) -> Self {
        let root = Rng::new(seed);
        let mut log = ScheduleLog::default();
        let nodes = NodeId::ALL.map(|id| {
            let nc = cfg.node(id);
            log.nodes.push((
                id.name().to_string(),
                nc.tasks.iter().map(|t| t.name.clone()).collect(),
            ));
            let tasks = nc
                .tasks
                .iter()
                .enumerate()
                .map(|(i, t)| {
                    task::Task::new(
                        t.clone(),
                        root.fork(KERNEL_STREAM + 64 * id as u64 + i as u64),
                    )
                })
                .collect();
            Node::new(id, nc.policy, tasks)
        });
        Kernels {
            nodes,
            log,
            horizon,
        }
    }

    /// A node.
    pub fn node(&self, id: NodeId) -> &Node {
        &self.nodes[id as usize]
    }

    /// Whether the node's own task is event-driven.
    pub fn is_event_driven(&self, id: NodeId) -> bool {
        self.nodes[id as usize].tasks[0].cfg.activation == Activation::Event
    }

    /// Earliest future kernel event (a completion or a periodic release), `+inf` if none.
    pub fn next_event(&self) -> f64 {
        self.nodes
            .iter()
            .map(|n| n.next_event(self.horizon))
            .fold(f64::INFINITY, f64::min)
    }

    /// Release every periodic job due at `now`.
    pub fn release_periodic(&mut self, now: f64) -> bool {
        let mut any = false;
        for n in &mut self.nodes {
            any |= n.release_periodic(now, self.horizon, &mut self.log);
        }
        any
    }

    /// A frame with sequence number `payload` arrived at `id` at `now`: release a job of its
    /// own (event-driven) task. `false` if dropped (queue full).
    pub fn release(&mut self, id: NodeId, now: f64, payload: u64) -> bool {
        self.nodes[id as usize].release(0, now, payload, &mut self.log)
    }

    /// Bring node `id` up to date at `now` ([`Node::dispatch`]).
    pub fn dispatch<H: Hooks>(
        &mut self,
        id: NodeId,
        now: f64,
        hooks: &mut H,
    ) -> Result<bool, crate::SimError> {
        self.nodes[id as usize].dispatch(now, hooks, &mut self.log)
    }

    /// The schedule log.
    pub fn log(&self) -> &ScheduleLog {
        &self.log
    }

    /// The schedule log, to record frames.
    pub fn log_mut(&mut self) -> &mut ScheduleLog {
        &mut self.log
    }

    /// End of the run at `t`: close the open intervals.
    pub fn close(&mut self, t: f64) {
        for n in &mut self.nodes {
            n.close(t, &mut self.log);
        }
    }

    /// Counters per node and task, utilisation over `duration`.
    pub fn summary(&self, duration: f64) -> KernelSummary {
        let node = |id: NodeId| {
            let n = &self.nodes[id as usize];
            NodeSummary {
                scheduler: n.policy.name().to_string(),
                utilisation: if duration > 0.0 {
                    n.busy() / duration
                } else {
                    0.0
                },
                tasks: n
                    .tasks
                    .iter()
                    .map(|t| {
                        (
                            t.cfg.name.clone(),
                            TaskSummary {
                                activation: match t.cfg.activation {
                                    Activation::Periodic { .. } => "periodic".into(),
                                    Activation::Event => "event".into(),
                                },
                                priority: t.cfg.priority,
                                stats: t.stats().clone(),
                            },
                        )
                    })
                    .collect(),
            }
        };
        KernelSummary {
            sensor: node(NodeId::Sensor),
            controller: node(NodeId::Controller),
            actuator: node(NodeId::Actuator),
        }
    }
}

/// `summary.kernels`: per node, keyed by name (so `etcoop sweep` flattens it to columns such
/// as `kernels.controller.tasks.controller.response_max_s`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct KernelSummary {
    /// The sensor node.
    pub sensor: NodeSummary,
    /// The controller node.
    pub controller: NodeSummary,
    /// The actuator node.
    pub actuator: NodeSummary,
}

/// One node in `summary.kernels`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NodeSummary {
    /// `fp` or `edf`.
    pub scheduler: String,
    /// CPU busy time / run duration.
    pub utilisation: f64,
    /// Its tasks by name.
    pub tasks: std::collections::BTreeMap<String, TaskSummary>,
}

/// One task in `summary.kernels`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TaskSummary {
    /// `periodic` or `event`.
    pub activation: String,
    /// Priority.
    pub priority: u32,
    /// Counters.
    #[serde(flatten)]
    pub stats: TaskStats,
}
