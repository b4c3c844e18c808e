//! The schedule log: what every task did over time (TrueTime's schedule plot) and the frames on
//! the two links, written as `schedule.csv` (format in docs/outputs.md).
//!
//! - Task intervals: `(node, task, state, start, end)` for the `running` and `preempted`
//!   states (`idle` is what is not logged). A job that computes in zero time gives a running
//!   interval of zero length; a job that gets the CPU the instant it is released has no
//!   `preempted` interval.
//! - Frames: for each link (`sensor`: sensor → controller; `control`: controller → actuator)
//!   the send time of every frame, by sequence number, and its delivery time (`None`: never
//!   delivered by the end of the run: lost, or still in flight).
//!
//! The log grows by amortised doubling (a few reallocations per doubling of the run length).
use super::task::TaskState;
use std::io::Write;

/// One task interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    /// Node index (0 sensor, 1 controller, 2 actuator).
    pub node: usize,
    /// Task index on the node (0 = the node's own task).
    pub task: usize,
    /// `Running` or `Preempted`.
    pub state: TaskState,
    /// Start, s.
    pub start: f64,
    /// End, s.
    pub end: f64,
}

/// One frame on a link.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameRecord {
    /// Submit time, s.
    pub sent: f64,
    /// First delivery time, s.
    pub delivered: Option<f64>,
}

/// The two links of the loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NetLink {
    /// Sensor node → controller node.
    Sensor = 0,
    /// Controller node → actuator node.
    Control = 1,
}

impl NetLink {
    /// Name in `schedule.csv` (`net:sensor`, `net:control`).
    pub fn name(&self) -> &'static str {
        match self {
            NetLink::Sensor => "net:sensor",
            NetLink::Control => "net:control",
        }
    }
}

/// Task intervals and frames of a run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ScheduleLog {
    /// Node names and their task names, by index.
    pub nodes: Vec<(String, Vec<String>)>,
    /// Task intervals in the order they ended.
    pub intervals: Vec<Interval>,
    /// Frames per link (`frames[link][seq − 1]`).
    pub frames: [Vec<FrameRecord>; 2],
}

impl ScheduleLog {
    /// A frame `seq` (1, 2, … per link) left at `t`.
    pub fn frame_sent(&mut self, link: NetLink, seq: u64, t: f64) {
        let f = &mut self.frames[link as usize];
        if seq as usize == f.len() + 1 {
            f.push(FrameRecord {
                sent: t,
                delivered: None,
            });
        }
    }

    /// Frame `seq` arrived at `t` (the first arrival counts).
    pub fn frame_delivered(&mut self, link: NetLink, seq: u64, t: f64) {
        if let Some(r) = self.frames[link as usize].get_mut((seq as usize).wrapping_sub(1)) {
            r.delivered.get_or_insert(t);
        }
    }

    /// Intervals of one task.
    pub fn task_intervals(&self, node: usize, task: usize) -> impl Iterator<Item = &Interval> {
        self.intervals
            .iter()
            .filter(move |i| i.node == node && i.task == task)
    }

    /// `schedule.csv`: `resource,task,state,start,end`, task intervals (sorted by start, then
    /// node, task) followed by the frames of each link (`transit` from send to delivery, or
    /// `lost` with `end = start` for a frame never delivered).
    pub fn write_csv<W: Write>(&self, mut w: W) -> std::io::Result<()> {
        writeln!(w, "resource,task,state,start,end")?;
        let mut iv: Vec<&Interval> = self.intervals.iter().collect();
        iv.sort_by(|a, b| {
            a.start
                .total_cmp(&b.start)
                .then(a.node.cmp(&b.node))
                .then(a.task.cmp(&b.task))
                .then(a.end.total_cmp(&b.end))
        });
        for i in iv {
            let (node, tasks) = &self.nodes[i.node];
            writeln!(
                w,
                "{node},{},{},{},{}",
                tasks[i.task],
                i.state.name(),
                i.start,
                i.end
            )?;
        }
        for link in [NetLink::Sensor, NetLink::Control] {
            for (k, f) in self.frames[link as usize].iter().enumerate() {
                match f.delivered {
                    Some(d) => {
                        writeln!(w, "{},frame {},transit,{},{d}", link.name(), k + 1, f.sent)?
                    }
                    None => writeln!(
                        w,
                        "{},frame {},lost,{},{}",
                        link.name(),
                        k + 1,
                        f.sent,
                        f.sent
                    )?,
                }
            }
        }
        Ok(())
    }
}
