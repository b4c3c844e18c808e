//! Scheduling policies of a node's CPU (TrueTime's `ttInitKernel('prioFP')` and
//! `ttInitKernel('prioEDF')`), both preemptive.
//!
//! Each task offers its oldest pending job; the CPU runs the offer with the smallest key:
//! - **FP** (fixed priority): `(priority, release, task index)` — a smaller priority number is
//!   more urgent (TrueTime's convention), equal priorities run in release order;
//! - **EDF** (earliest deadline first): `(absolute deadline, priority, release, task index)`.
//!
//! A running job is preempted as soon as another offer has a strictly smaller key; the running
//! job's own key does not change while it runs, so equal keys never preempt.
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;

/// The scheduler of one node.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Policy {
    /// Fixed priority, preemptive.
    #[default]
    Fp,
    /// Earliest deadline first, preemptive.
    Edf,
}

/// What a task offers to the scheduler: its oldest pending job.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Offer {
    /// Task index on the node.
    pub task: usize,
    /// Task priority (smaller = more urgent).
    pub priority: u32,
    /// Release time of the job, s.
    pub release: f64,
    /// Absolute deadline of the job, s.
    pub deadline: f64,
}

impl Policy {
    /// Order of two offers: `Less` = `a` runs first.
    pub fn cmp(&self, a: &Offer, b: &Offer) -> Ordering {
        let fp = |a: &Offer, b: &Offer| {
            a.priority
                .cmp(&b.priority)
                .then(a.release.total_cmp(&b.release))
                .then(a.task.cmp(&b.task))
        };
        match self {
            Policy::Fp => fp(a, b),
            Policy::Edf => a.deadline.total_cmp(&b.deadline).then_with(|| fp(a, b)),
        }
    }

    /// Short name for reports.
    pub fn name(&self) -> &'static str {
        match self {
            Policy::Fp => "fp",
            Policy::Edf => "edf",
        }
    }
}
