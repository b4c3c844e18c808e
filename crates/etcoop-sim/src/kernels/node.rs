//! One kernel block: a CPU with a scheduler and its tasks (TrueTime's `ttInitKernel`).
//!
//! [`Node::dispatch`] brings the CPU up to date at an instant: it completes the running job if
//! its computation ends now (output actions through [`Hooks::on_complete`]), then gives the CPU
//! to the best pending job under the node's [`Policy`], preempting the running one if the
//! best is another; a job that gets the CPU for the first time runs its input actions
//! ([`Hooks::on_start`]) and draws its execution time. A zero execution time completes at once,
//! so a chain of zero-time jobs runs within the instant.
//!
//! Tie rule: a computation that ends within [`TIME_EPS`] after an instant ends at that instant
//! (floating-point sums such as `0.001 + 0.004` and `0.005` then meet), and a completion comes
//! before any release at the same instant: a job that ends exactly when a more urgent one is
//! released is not preempted.
use super::policy::{Offer, Policy};
use super::schedule_log::{Interval, ScheduleLog};
use super::task::{Activation, Job, Task, TaskState};
use super::NodeId;
use crate::error::SimError;

/// Completion tolerance, s (1 ps).
pub const TIME_EPS: f64 = 1e-12;

/// The actions of jobs: what the loop does when a job starts and when it completes.
pub trait Hooks {
    /// Job `job` of task `task` on `node` gets the CPU for the first time at `now`: its input
    /// actions. With `measure`, return its wall-clock cost (s) for a measured execution time.
    fn on_start(
        &mut self,
        node: NodeId,
        task: usize,
        job: &Job,
        now: f64,
        measure: bool,
    ) -> Result<Option<f64>, SimError>;
    /// The job's computation ended at `now`: its output actions.
    fn on_complete(
        &mut self,
        node: NodeId,
        task: usize,
        job: &Job,
        now: f64,
    ) -> Result<(), SimError>;
}

/// A CPU, its scheduler and its tasks.
pub struct Node {
    /// Which node.
    pub id: NodeId,
    /// Scheduler.
    pub policy: Policy,
    /// Tasks; index 0 is the node's own task (sensor, controller or actuator).
    pub tasks: Vec<Task>,
    running: Option<usize>,
    finish_at: f64,
    run_since: f64,
    busy: f64,
}

impl Node {
    /// An idle CPU with these tasks.
    pub fn new(id: NodeId, policy: Policy, tasks: Vec<Task>) -> Self {
        Node {
            id,
            policy,
            tasks,
            running: None,
            finish_at: f64::INFINITY,
            run_since: 0.0,
            busy: 0.0,
        }
    }

    /// The task on the CPU, if any.
    pub fn running(&self) -> Option<usize> {
        self.running
    }

    /// CPU time used so far, s.
    pub fn busy(&self) -> f64 {
        self.busy
    }

    /// Earliest future event of the node: the running job's completion or a periodic release.
    pub fn next_event(&self, horizon: f64) -> f64 {
        let mut t = if self.running.is_some() {
            self.finish_at
        } else {
            f64::INFINITY
        };
        for task in &self.tasks {
            let r = task.next_release();
            if r < horizon {
                t = t.min(r);
            }
        }
        t
    }

    fn set_state(&mut self, i: usize, state: TaskState, now: f64, log: &mut ScheduleLog) {
        let task = &mut self.tasks[i];
        if task.state == state {
            return;
        }
        // A job that gets the CPU the instant it is released never waited: no interval.
        let waited = !(task.state == TaskState::Preempted && task.since == now);
        if task.state != TaskState::Idle && waited {
            log.intervals.push(Interval {
                node: self.id as usize,
                task: i,
                state: task.state,
                start: task.since,
                end: now,
            });
        }
        task.state = state;
        task.since = now;
    }

    /// Release every periodic job due at or before `now` (and before `horizon`).
    pub fn release_periodic(&mut self, now: f64, horizon: f64, log: &mut ScheduleLog) -> bool {
        let mut any = false;
        for i in 0..self.tasks.len() {
            while let Activation::Periodic { .. } = self.tasks[i].cfg.activation {
                let r = self.tasks[i].next_release();
                if !(r <= now && r < horizon) {
                    break;
                }
                let n = self.tasks[i].periodic_count;
                self.tasks[i].periodic_count += 1;
                if self.tasks[i].push(r, n) && self.tasks[i].state == TaskState::Idle {
                    self.set_state(i, TaskState::Preempted, now, log);
                }
                any = true;
            }
        }
        any
    }

    /// Release a job of event-driven task `i` at `now` with `payload` (the frame's sequence
    /// number). `false` when the task's queue was full (the release is dropped).
    pub fn release(&mut self, i: usize, now: f64, payload: u64, log: &mut ScheduleLog) -> bool {
        let queued = self.tasks[i].push(now, payload);
        if queued && self.tasks[i].state == TaskState::Idle {
            self.set_state(i, TaskState::Preempted, now, log);
        }
        queued
    }

    fn best(&self) -> Option<usize> {
        let mut best: Option<Offer> = None;
        for (i, t) in self.tasks.iter().enumerate() {
            if let Some(j) = t.queue.front() {
                let o = Offer {
                    task: i,
                    priority: t.cfg.priority,
                    release: j.release,
                    deadline: j.deadline,
                };
                if best.is_none_or(|b| self.policy.cmp(&o, &b).is_lt()) {
                    best = Some(o);
                }
            }
        }
        best.map(|o| o.task)
    }

    /// Bring the CPU up to date at `now` (see the module doc). Returns whether anything
    /// happened.
    pub fn dispatch<H: Hooks>(
        &mut self,
        now: f64,
        hooks: &mut H,
        log: &mut ScheduleLog,
    ) -> Result<bool, SimError> {
        let mut progressed = false;
        loop {
            if let Some(r) = self.running {
                if self.finish_at <= now + TIME_EPS {
                    let used = now - self.run_since;
                    self.busy += used;
                    self.tasks[r].stats.busy_s += used;
                    let job = self.tasks[r].pop(now);
                    self.running = None;
                    self.finish_at = f64::INFINITY;
                    let next = if self.tasks[r].queue.is_empty() {
                        TaskState::Idle
                    } else {
                        TaskState::Preempted
                    };
                    self.set_state(r, next, now, log);
                    hooks.on_complete(self.id, r, &job, now)?;
                    progressed = true;
                    continue;
                }
            }
            let Some(b) = self.best() else { break };
            if self.running == Some(b) {
                break;
            }
            if let Some(r) = self.running {
                let used = now - self.run_since;
                self.busy += used;
                self.tasks[r].stats.busy_s += used;
                self.tasks[r].head_remaining = self.finish_at - now;
                self.tasks[r].head_preempted = true;
                self.set_state(r, TaskState::Preempted, now, log);
            }
            if !self.tasks[b].head_started {
                let job = self.tasks[b].queue[0];
                let measure = self.tasks[b].cfg.exec.is_measured();
                let cost = hooks.on_start(self.id, b, &job, now, measure)?;
                let t = &mut self.tasks[b];
                t.head_remaining = t.cfg.exec.draw(&mut t.rng, cost);
                t.head_started = true;
            }
            self.running = Some(b);
            self.run_since = now;
            self.finish_at = now + self.tasks[b].head_remaining;
            self.set_state(b, TaskState::Running, now, log);
            progressed = true;
        }
        Ok(progressed)
    }

    /// Close the open intervals at `t` (end of the run).
    pub fn close(&mut self, t: f64, log: &mut ScheduleLog) {
        if let Some(r) = self.running {
            let used = t - self.run_since;
            self.busy += used;
            self.tasks[r].stats.busy_s += used;
            self.run_since = t;
        }
        for i in 0..self.tasks.len() {
            self.set_state(i, TaskState::Idle, t, log);
        }
    }
}
