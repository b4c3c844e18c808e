//! The loop with TrueTime-class kernels on the paper's system (`paper-truetime`): the sampled
//! loop as the zero-execution-time limit, an event-driven release chain through the real loop
//! with known execution times and delays, preemption by a load task, determinism.
use etcoop_scenario::load;
use etcoop_sim::kernels::{NetLink, NodeId, TaskState};
use etcoop_sim::RunOutput;

fn sets(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

fn run(name: &str, extra: &[&str]) -> RunOutput {
    load(name, &sets(extra))
        .expect("loads")
        .run()
        .expect("starts")
        .0
}

fn bits(t: &etcoop_sim::trace::Trace) -> Vec<u64> {
    t.data.iter().map(|v| v.to_bits()).collect()
}

const ZERO: &[&str] = &[
    "kernels.sensor.exec.value=0",
    "kernels.controller.exec.value=0",
    "kernels.actuator.exec.value=0",
];

/// With every execution time 0, `paper-truetime` (sensor frames over its zero-delay dedicated
/// link, controller and actuator released by frame arrivals) is `paper-wlan` bit for bit.
#[test]
fn paper_truetime_with_zero_execution_times_is_paper_wlan() {
    let a = run("paper-wlan", &[]);
    let b = run("paper-truetime", ZERO);
    assert!(!a.summary.diverged);
    assert_eq!(a.trace.names, b.trace.names);
    let (x, y) = (bits(&a.trace), bits(&b.trace));
    if let Some(k) = x.iter().zip(&y).position(|(p, q)| p != q) {
        let n = a.trace.ncols();
        panic!(
            "first difference at row {} column {}: {} vs {}",
            k / n,
            a.trace.names[k % n],
            a.trace.data[k],
            b.trace.data[k]
        );
    }
    assert_eq!(x.len(), y.len());
    assert_eq!(a.summary.plant_steps, b.summary.plant_steps);
    assert_eq!(a.summary.network, b.summary.network);
    let (ca, cb) = (
        a.summary.communication.unwrap(),
        b.summary.communication.unwrap(),
    );
    assert_eq!(
        (ca.transmissions, ca.applied, ca.lost, ca.evaluations),
        (cb.transmissions, cb.applied, cb.lost, cb.evaluations)
    );
    // The kernels ran: 628 sensor jobs (none at T), one controller job per sensor frame.
    let k = b.summary.kernels.expect("kernel summary");
    assert_eq!(k.sensor.tasks["sensor"].stats.completed, 628);
    assert_eq!(k.controller.tasks["controller"].stats.completed, 628);
    assert_eq!(
        k.actuator.tasks["actuator"].stats.completed,
        cb.applied + cb.stale
    );
    // `every-event` breaks change nothing here: every event touches the plant or is a row.
    let mut with = ZERO.to_vec();
    with.push("kernels.plant_breaks=\"every-event\"");
    let c = run("paper-truetime", &with);
    assert!(bits(&c.trace) == y);
}

/// Time-triggered over a 0.25 ms constant-delay channel, dedicated sensor link of 0.5 ms;
/// execution times sensor 0.1 ms, controller 1 ms, actuator 0.2 ms. Every sample k:
/// sensor runs [t_k, t_k + 0.1 ms], its frame reaches the controller at t_k + 0.6 ms, the
/// controller runs to t_k + 1.6 ms and sends, the frame arrives at t_k + 1.85 ms, the actuator
/// runs to t_k + 2.05 ms and applies: row k+1 holds frame k+1, applied 2.05 ms after t_k.
#[test]
fn release_chain_through_the_loop_has_the_hand_computed_timing() {
    let out = run(
        "paper-truetime",
        &[
            "duration=0.5",
            "trigger={kind=\"tt\"}",
            "network={kind=\"delay\",delay=0.00025}",
            "kernels.wire_delay=0.0005",
            "kernels.controller.exec.value=0.001",
            "kernels.actuator.exec.value=0.0002",
        ],
    );
    assert!(!out.summary.diverged);
    let log = out.schedule.expect("schedule log");
    let tol = 1e-12;
    let run_of = |node: NodeId| -> Vec<(f64, f64)> {
        log.task_intervals(node as usize, 0)
            .filter(|i| i.state == TaskState::Running)
            .map(|i| (i.start, i.end))
            .collect()
    };
    let (s, c, a) = (
        run_of(NodeId::Sensor),
        run_of(NodeId::Controller),
        run_of(NodeId::Actuator),
    );
    assert_eq!((s.len(), c.len(), a.len()), (50, 50, 50));
    for k in 0..50 {
        let t = k as f64 * 0.01;
        let near = |x: f64, y: f64| (x - y).abs() < tol;
        assert!(
            near(s[k].0, t) && near(s[k].1, t + 1e-4),
            "sensor {k}: {:?}",
            s[k]
        );
        assert!(
            near(c[k].0, t + 6e-4) && near(c[k].1, t + 1.6e-3),
            "controller {k}: {:?}",
            c[k]
        );
        assert!(
            near(a[k].0, t + 1.85e-3) && near(a[k].1, t + 2.05e-3),
            "actuator {k}: {:?}",
            a[k]
        );
        let f = log.frames[NetLink::Control as usize][k];
        assert!(near(f.sent, t + 1.6e-3) && near(f.delivered.unwrap(), t + 1.85e-3));
        let w = log.frames[NetLink::Sensor as usize][k];
        assert!(near(w.sent, t + 1e-4) && near(w.delivered.unwrap(), t + 6e-4));
    }
    // Trace: row k+1 holds frame k+1 (applied within the sample); row 0 holds nothing yet.
    let held = out.trace.column("held_seq").unwrap();
    assert_eq!(held[0], 0.0);
    for k in 1..=50 {
        assert_eq!(held[k], k as f64, "row {k}");
    }
    let kern = out.summary.kernels.unwrap();
    let ctl = &kern.controller.tasks["controller"].stats;
    assert!((ctl.response_max_s - 1e-3).abs() < tol && ctl.deadline_misses == 0);
    // The controller computed on the sample taken at t_k (measurement time = sampling time).
    assert_eq!(out.summary.communication.unwrap().transmissions, 50);
}

/// A higher-priority load task on the controller node (period 5 ms, 2 ms, released at
/// 0.5 ms, 5.5 ms, …) preempts the controller job (released at 0.1 ms, 1 ms of work): on
/// [t_k, t_k + 10 ms) the controller runs 0.1–0.5 ms, is preempted 0.5–2.5 ms, and ends at
/// 3.1 ms; response 3 ms instead of 1 ms. Under EDF the controller's deadline (10 ms) is later
/// than the load's (5 ms): the same schedule.
#[test]
fn a_higher_priority_load_task_preempts_the_controller() {
    for sched in ["fp", "edf"] {
        let out = run(
            "paper-truetime",
            &[
                "duration=0.3",
                "trigger={kind=\"tt\"}",
                "network={kind=\"ideal\"}",
                &format!("kernels.controller.scheduler=\"{sched}\""),
                "kernels.controller.load=[{name=\"load\",period=0.005,offset=0.0005,priority=1,exec={kind=\"constant\",value=0.002}}]",
            ],
        );
        let kern = out.summary.kernels.unwrap();
        let ctl = &kern.controller.tasks["controller"].stats;
        assert_eq!(ctl.completed, 30, "{sched}");
        assert!(
            (ctl.response_max_s - 3e-3).abs() < 1e-12,
            "{sched}: {ctl:?}"
        );
        assert!(
            (ctl.response_min_s - 3e-3).abs() < 1e-12,
            "{sched}: {ctl:?}"
        );
        assert_eq!(ctl.preempted_jobs, 30, "{sched}");
        let load = &kern.controller.tasks["load"].stats;
        assert!((load.response_max_s - 2e-3).abs() < 1e-12);
        // Utilisation of the controller node: 30 × 1 ms + 60 × 2 ms over 0.3 s.
        assert!((kern.controller.utilisation - 0.15 / 0.3).abs() < 1e-9);
        let log = out.schedule.unwrap();
        let pre: Vec<(f64, f64)> = log
            .task_intervals(NodeId::Controller as usize, 0)
            .filter(|i| i.state == TaskState::Preempted && i.end > i.start)
            .map(|i| (i.start, i.end))
            .take(1)
            .collect();
        assert!(
            (pre[0].0 - 5e-4).abs() < 1e-12 && (pre[0].1 - 2.5e-3).abs() < 1e-12,
            "{pre:?}"
        );
    }
}

#[test]
fn kernel_runs_are_deterministic_and_seeded() {
    let noisy = [
        "duration=1.0",
        "kernels.controller.exec={kind=\"uniform\",min=0.0,max=0.004}",
    ];
    let a = run("paper-truetime", &noisy);
    let b = run("paper-truetime", &noisy);
    assert!(bits(&a.trace) == bits(&b.trace));
    assert_eq!(a.summary, b.summary);
    let mut other = noisy.to_vec();
    other.push("seed=2");
    let c = run("paper-truetime", &other);
    assert!(bits(&a.trace) != bits(&c.trace));
    let s = &a.summary.kernels.unwrap().controller.tasks["controller"].stats;
    assert!(s.response_min_s < s.response_max_s && s.response_max_s < 4e-3 + 1e-12);
}

/// The kernel step drives any plant the plant side holds: the spatial `paper-3d` (the proposed
/// 3-D law, ideal channel; sampled at 0.01 s here) with zero-time kernels is the sampled
/// `paper-3d`.
#[test]
fn the_spatial_plant_runs_in_the_kernel_loop() {
    let a = run("paper-3d", &["duration=0.3", "sample_time=0.01"]);
    let b = run(
        "paper-3d",
        &["duration=0.3", "sample_time=0.01", "kernels={}"],
    );
    assert!(!a.summary.diverged && b.summary.kernels.is_some());
    assert!(bits(&a.trace) == bits(&b.trace));
    let c = run(
        "paper-3d",
        &[
            "duration=0.3",
            "sample_time=0.01",
            "kernels.controller.exec={kind=\"constant\",value=0.002}",
        ],
    );
    assert!(bits(&a.trace) != bits(&c.trace));
    assert_eq!(c.summary.samples, 31);
}
