//! Hand-computed schedules of the kernel model alone (no plant): response times under fixed
//! priority and EDF, preemption, and an event-driven release chain sensor → controller →
//! actuator with known execution times and link delays. Times are binary fractions, so every
//! instant is exact.
use etcoop_sim::kernels::{
    Activation, ExecTime, Hooks, Job, KernelConfig, Kernels, NetLink, NodeConfig, NodeId,
    PlantBreaks, Policy, TaskConfig, TaskState,
};
use etcoop_sim::SimError;

fn periodic(name: &str, c: f64, period: f64, priority: u32) -> TaskConfig {
    TaskConfig {
        name: name.into(),
        activation: Activation::Periodic {
            period,
            offset: 0.0,
        },
        priority,
        deadline: period,
        exec: ExecTime::Constant(c),
    }
}

fn event(name: &str, c: f64, priority: u32, deadline: f64) -> TaskConfig {
    TaskConfig {
        name: name.into(),
        activation: Activation::Event,
        priority,
        deadline,
        exec: ExecTime::Constant(c),
    }
}

fn idle_node() -> NodeConfig {
    NodeConfig {
        policy: Policy::Fp,
        tasks: vec![event("own", 0.0, 1, 1.0)],
    }
}

/// A kernel set with these tasks on the controller node (the others idle).
fn one_node(policy: Policy, tasks: Vec<TaskConfig>) -> KernelConfig {
    KernelConfig {
        sensor: idle_node(),
        controller: NodeConfig { policy, tasks },
        actuator: idle_node(),
        wire_delay: 0.0,
        breaks: PlantBreaks::Touch,
    }
}

/// Records starts and completions; frames between nodes follow fixed delays.
#[derive(Default)]
struct Chain {
    events: Vec<(f64, &'static str, usize, &'static str)>,
    /// (arrival time, destination, payload)
    in_flight: Vec<(f64, NodeId, u64)>,
    wire_delay: f64,
    net_delay: f64,
    applied: Vec<(f64, u64)>,
}

impl Hooks for Chain {
    fn on_start(
        &mut self,
        node: NodeId,
        task: usize,
        _job: &Job,
        now: f64,
        _measure: bool,
    ) -> Result<Option<f64>, SimError> {
        self.events.push((now, node.name(), task, "start"));
        Ok(None)
    }
    fn on_complete(
        &mut self,
        node: NodeId,
        task: usize,
        job: &Job,
        now: f64,
    ) -> Result<(), SimError> {
        self.events.push((now, node.name(), task, "end"));
        if task == 0 {
            match node {
                NodeId::Sensor => {
                    self.in_flight
                        .push((now + self.wire_delay, NodeId::Controller, job.payload))
                }
                NodeId::Controller => {
                    self.in_flight
                        .push((now + self.net_delay, NodeId::Actuator, job.payload))
                }
                NodeId::Actuator => self.applied.push((now, job.payload)),
            }
        }
        Ok(())
    }
}

/// Run the kernels to `end`: at every event instant, deliver due frames, release, dispatch
/// (actuator, controller, sensor) until nothing changes.
fn run(k: &mut Kernels, h: &mut Chain, end: f64) {
    let mut now = 0.0;
    while now <= end {
        loop {
            let mut progressed = false;
            let due: Vec<_> = h.in_flight.iter().copied().filter(|f| f.0 <= now).collect();
            h.in_flight.retain(|f| f.0 > now);
            for (_, dst, payload) in due {
                k.release(dst, now, payload);
                progressed = true;
            }
            progressed |= k.release_periodic(now);
            for id in [NodeId::Actuator, NodeId::Controller, NodeId::Sensor] {
                progressed |= k.dispatch(id, now, h).unwrap();
            }
            if !progressed {
                break;
            }
        }
        let next_frame = h
            .in_flight
            .iter()
            .map(|f| f.0)
            .fold(f64::INFINITY, f64::min);
        now = k.next_event().min(next_frame);
    }
    k.close(end);
}

fn stats(k: &Kernels, task: usize) -> etcoop_sim::kernels::TaskStats {
    k.node(NodeId::Controller).tasks[task].stats().clone()
}

/// Rate-monotonic set τ1 = (C 1, T 4), τ2 = (2, 6), τ3 = (3, 12), priorities 1, 2, 3, all
/// released at 0 (the critical instant). Response-time analysis: R1 = 1, R2 = 2 + ⌈R2/4⌉·1 = 3,
/// R3 = 3 + ⌈R3/4⌉·1 + ⌈R3/6⌉·2 → 6, 7, 9, 10, 10: R3 = 10. Timeline of [0, 12):
/// τ1 0–1, τ2 1–3, τ3 3–4, τ1 4–5, τ3 5–6, τ2 6–8, τ1 8–9, τ3 9–10, idle 10–12.
#[test]
fn fixed_priority_response_times_and_preemption() {
    let cfg = one_node(
        Policy::Fp,
        vec![
            periodic("t1", 1.0, 4.0, 1),
            periodic("t2", 2.0, 6.0, 2),
            periodic("t3", 3.0, 12.0, 3),
        ],
    );
    let mut k = Kernels::new(&cfg, 1, 12.0);
    let mut h = Chain::default();
    run(&mut k, &mut h, 12.0);
    let (s1, s2, s3) = (stats(&k, 0), stats(&k, 1), stats(&k, 2));
    assert_eq!((s1.completed, s2.completed, s3.completed), (3, 2, 1));
    assert_eq!(s1.response_max_s, 1.0);
    assert_eq!(s2.response_max_s, 3.0);
    assert_eq!(s3.response_max_s, 10.0);
    assert_eq!(
        s2.response_min_s, 2.0,
        "τ2's second job (6–8) is not interfered with"
    );
    assert_eq!(
        (s1.deadline_misses, s2.deadline_misses, s3.deadline_misses),
        (0, 0, 0)
    );
    assert_eq!(s3.preempted_jobs, 1);
    let t3: Vec<(TaskState, f64, f64)> = k
        .log()
        .task_intervals(NodeId::Controller as usize, 2)
        .map(|i| (i.state, i.start, i.end))
        .collect();
    use TaskState::{Preempted as P, Running as R};
    assert_eq!(
        t3,
        vec![
            (P, 0.0, 3.0),
            (R, 3.0, 4.0),
            (P, 4.0, 5.0),
            (R, 5.0, 6.0),
            (P, 6.0, 9.0),
            (R, 9.0, 10.0)
        ]
    );
    assert_eq!(k.node(NodeId::Controller).busy(), 10.0);
    let sum = k.summary(12.0);
    assert_eq!(sum.controller.utilisation, 10.0 / 12.0);
}

/// A = (C 2, T 5), B = (C 4, T 7), deadlines = periods, U = 0.971, B given the higher fixed
/// priority. FP: B 0–4, A 4–6 (misses its deadline 5), A's 2nd job (released 5) runs 6–7, is
/// preempted by B's 2nd job (7–11) and ends at 12 (R = 7, misses 10). EDF: A 0–2 (d 5), B 2–6
/// (d 7), A 6–8 (d 10), B 8–12 (d 14), A 12–14 (d 15), … : responses A 2, 3, 4 and B 6, 5, no
/// miss.
#[test]
fn edf_meets_deadlines_that_fixed_priority_misses() {
    let tasks = || vec![periodic("a", 2.0, 5.0, 2), periodic("b", 4.0, 7.0, 1)];
    let mut fp = Kernels::new(&one_node(Policy::Fp, tasks()), 1, 14.0);
    run(&mut fp, &mut Chain::default(), 14.0);
    let a = stats(&fp, 0);
    assert_eq!(a.response_max_s, 7.0);
    assert!(a.deadline_misses >= 2, "{a:?}");

    let mut edf = Kernels::new(&one_node(Policy::Edf, tasks()), 1, 14.0);
    let mut h = Chain::default();
    run(&mut edf, &mut h, 14.0);
    let (a, b) = (stats(&edf, 0), stats(&edf, 1));
    assert_eq!((a.completed, b.completed), (3, 2));
    assert_eq!((a.response_min_s, a.response_max_s), (2.0, 4.0));
    assert_eq!(a.response_mean_s, 3.0);
    assert_eq!((b.response_min_s, b.response_max_s), (5.0, 6.0));
    assert_eq!((a.deadline_misses, b.deadline_misses), (0, 0));
    // B's first job is never preempted under EDF (A's job released at 5 has deadline 10 > 7).
    let ends: Vec<f64> = h
        .events
        .iter()
        .filter(|e| e.1 == "controller" && e.3 == "end")
        .map(|e| e.0)
        .collect();
    assert_eq!(ends, vec![2.0, 6.0, 8.0, 12.0, 14.0]);
}

/// Sensor periodic (T 8, C 1), wire 0.5, controller event-driven (C 2), network 0.25, actuator
/// event-driven (C 0.5): sample at 0, frame leaves at 1, controller released at 1.5, computes
/// 1.5–3.5, frame arrives at 3.75, actuator computes 3.75–4.25 and applies at 4.25, that is
/// C_s + d_w + C_c + d_n + C_a. A periodic load on the controller (T 8, C 1, higher priority,
/// first release at 10) preempts the second controller job (9.5–11.5) at 10 and delays
/// everything by 1: applied at 8 + 5.25 = 13.25.
#[test]
fn event_driven_chain_sensor_controller_actuator() {
    let mut load = periodic("load", 1.0, 8.0, 0);
    let mut cfg = KernelConfig {
        sensor: NodeConfig {
            policy: Policy::Fp,
            tasks: vec![periodic("sensor", 1.0, 8.0, 1)],
        },
        controller: NodeConfig {
            policy: Policy::Fp,
            tasks: vec![event("controller", 2.0, 1, 8.0)],
        },
        actuator: NodeConfig {
            policy: Policy::Fp,
            tasks: vec![event("actuator", 0.5, 1, 8.0)],
        },
        wire_delay: 0.5,
        breaks: PlantBreaks::Touch,
    };
    let mut k = Kernels::new(&cfg, 1, 8.0);
    let mut h = Chain {
        wire_delay: 0.5,
        net_delay: 0.25,
        ..Default::default()
    };
    run(&mut k, &mut h, 8.0);
    assert_eq!(h.applied, vec![(4.25, 0)]);
    let starts: Vec<(f64, &str)> = h
        .events
        .iter()
        .filter(|e| e.3 == "start")
        .map(|e| (e.0, e.1))
        .collect();
    assert_eq!(
        starts,
        vec![(0.0, "sensor"), (1.5, "controller"), (3.75, "actuator")]
    );
    let c = k.node(NodeId::Controller).tasks[0].stats().clone();
    assert_eq!(c.response_max_s, 2.0);

    // With the interfering load (only from the second period on: offset 10 = 8 + 2).
    load.activation = Activation::Periodic {
        period: 8.0,
        offset: 10.0,
    };
    cfg.controller.tasks.push(load);
    let mut k = Kernels::new(&cfg, 1, 16.0);
    let mut h = Chain {
        wire_delay: 0.5,
        net_delay: 0.25,
        ..Default::default()
    };
    run(&mut k, &mut h, 16.0);
    assert_eq!(h.applied, vec![(4.25, 0), (13.25, 1)]);
    let c = k.node(NodeId::Controller).tasks[0].stats().clone();
    assert_eq!((c.response_min_s, c.response_max_s), (2.0, 3.0));
    assert_eq!(c.preempted_jobs, 1);
    // The log has the frames a real run records: none here (the harness does not log them).
    assert!(k.log().frames[NetLink::Control as usize].is_empty());
}

/// A task whose jobs take longer than its period queues them (TrueTime's behaviour) and drops
/// releases once `QUEUE_CAP` are pending.
#[test]
fn overload_queues_jobs_then_drops_releases() {
    let cfg = one_node(Policy::Fp, vec![periodic("slow", 2.0, 1.0, 1)]);
    let mut k = Kernels::new(&cfg, 1, 40.0);
    run(&mut k, &mut Chain::default(), 40.0);
    let s = stats(&k, 0);
    // Releases at 0, 1, …, 39; 20 jobs complete by t = 40 (each takes 2).
    assert_eq!(s.completed, 20);
    assert_eq!(s.released + s.dropped, 40);
    assert!(s.dropped > 0);
    let pending = k.node(NodeId::Controller).tasks[0].pending().count() as u64;
    assert_eq!(pending, s.released - s.completed);
    assert!((15..=16).contains(&pending), "{pending} pending");
    assert!(s.deadline_misses > 0);
}
