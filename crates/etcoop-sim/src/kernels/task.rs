//! Tasks (TrueTime's `ttCreatePeriodicTask`, and `ttCreateHandler` + `ttAttachNetworkHandler`
//! for event-driven ones) and their jobs.
//!
//! A task is released periodically (`offset + n·period`, n = 0, 1, …) or by an event (a frame
//! arriving at its node). Every release queues one job; jobs of one task run one after the
//! other in release order (TrueTime queues the invocations of a busy task), at most
//! [`QUEUE_CAP`] pending: a release that finds the queue full is dropped and counted.
//! A job's execution time is drawn when it first gets the CPU; its input actions (reading the
//! plant, computing) happen then, its output actions (sending a frame, writing the actuator)
//! when its computation ends.
use super::exec_time::ExecTime;
use etcoop_net::Rng;
use serde::Serialize;
use std::collections::VecDeque;

/// Pending jobs a task can hold.
pub const QUEUE_CAP: usize = 16;

/// When a task is released.
#[derive(Clone, Debug, PartialEq)]
pub enum Activation {
    /// At `offset + n·period`.
    Periodic {
        /// Period, s.
        period: f64,
        /// First release, s.
        offset: f64,
    },
    /// By a frame's arrival at the node.
    Event,
}

/// A task's parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct TaskConfig {
    /// Name (reports, schedule log).
    pub name: String,
    /// Release rule.
    pub activation: Activation,
    /// Priority (smaller = more urgent).
    pub priority: u32,
    /// Relative deadline, s (EDF key; deadline misses are counted for every policy).
    pub deadline: f64,
    /// Execution time of one job.
    pub exec: ExecTime,
}

/// One job: a release of a task.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Job {
    /// Release time, s.
    pub release: f64,
    /// Absolute deadline, s.
    pub deadline: f64,
    /// What released it: the sequence number of the frame for an event-driven task, the release
    /// count for a periodic one.
    pub payload: u64,
}

/// What a task is doing, as TrueTime's schedule plot draws it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum TaskState {
    /// No pending job.
    Idle,
    /// A pending job waits for the CPU (not started yet, or preempted).
    Preempted,
    /// A job runs on the CPU.
    Running,
}

impl TaskState {
    /// Name in `schedule.csv`.
    pub fn name(&self) -> &'static str {
        match self {
            TaskState::Idle => "idle",
            TaskState::Preempted => "preempted",
            TaskState::Running => "running",
        }
    }
}

/// Counters of one task.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct TaskStats {
    /// Jobs released (queued).
    pub released: u64,
    /// Jobs completed.
    pub completed: u64,
    /// Releases dropped because [`QUEUE_CAP`] jobs were pending.
    pub dropped: u64,
    /// Jobs completed after their absolute deadline.
    pub deadline_misses: u64,
    /// Jobs preempted at least once.
    pub preempted_jobs: u64,
    /// Smallest response time (completion − release), s (0 with no job).
    pub response_min_s: f64,
    /// Mean response time, s.
    pub response_mean_s: f64,
    /// Largest response time, s.
    pub response_max_s: f64,
    /// CPU time used, s.
    pub busy_s: f64,
}

/// A task's run-time state.
pub struct Task {
    /// Parameters.
    pub cfg: TaskConfig,
    pub(crate) queue: VecDeque<Job>,
    /// Periodic releases made so far (the next is at `offset + released·period`).
    pub(crate) periodic_count: u64,
    /// The head job has started (its execution time is drawn).
    pub(crate) head_started: bool,
    /// The head job was preempted.
    pub(crate) head_preempted: bool,
    /// CPU time the head job still needs, s.
    pub(crate) head_remaining: f64,
    pub(crate) rng: Rng,
    pub(crate) stats: TaskStats,
    response_sum: f64,
    pub(crate) state: TaskState,
    pub(crate) since: f64,
}

impl Task {
    /// A task with no job yet; execution times drawn from `rng`.
    pub fn new(cfg: TaskConfig, rng: Rng) -> Self {
        Task {
            cfg,
            queue: VecDeque::with_capacity(QUEUE_CAP),
            periodic_count: 0,
            head_started: false,
            head_preempted: false,
            head_remaining: 0.0,
            rng,
            stats: TaskStats::default(),
            response_sum: 0.0,
            state: TaskState::Idle,
            since: 0.0,
        }
    }

    /// Next periodic release time (`+inf` for an event-driven task).
    pub fn next_release(&self) -> f64 {
        match self.cfg.activation {
            Activation::Periodic { period, offset } => offset + self.periodic_count as f64 * period,
            Activation::Event => f64::INFINITY,
        }
    }

    /// Queue a job released at `t`; `false` when the queue is full (dropped).
    pub(crate) fn push(&mut self, t: f64, payload: u64) -> bool {
        if self.queue.len() == QUEUE_CAP {
            self.stats.dropped += 1;
            return false;
        }
        self.queue.push_back(Job {
            release: t,
            deadline: t + self.cfg.deadline,
            payload,
        });
        self.stats.released += 1;
        true
    }

    /// The head job is done at `t`: counters, and the next job (if any) becomes the head.
    pub(crate) fn pop(&mut self, t: f64) -> Job {
        let job = self.queue.pop_front().expect("a running task has a job");
        let r = t - job.release;
        let s = &mut self.stats;
        s.response_min_s = if s.completed == 0 {
            r
        } else {
            s.response_min_s.min(r)
        };
        s.response_max_s = s.response_max_s.max(r);
        s.completed += 1;
        self.response_sum += r;
        s.response_mean_s = self.response_sum / s.completed as f64;
        if t > job.deadline + 1e-12 {
            s.deadline_misses += 1;
        }
        if self.head_preempted {
            s.preempted_jobs += 1;
        }
        self.head_started = false;
        self.head_preempted = false;
        self.head_remaining = 0.0;
        job
    }

    /// Counters so far.
    pub fn stats(&self) -> &TaskStats {
        &self.stats
    }

    /// The pending jobs, oldest first.
    pub fn pending(&self) -> impl Iterator<Item = &Job> {
        self.queue.iter()
    }

    /// What the task is doing now.
    pub fn state(&self) -> TaskState {
        self.state
    }
}
