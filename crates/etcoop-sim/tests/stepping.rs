//! The steppable loop: `run()`, `step()` one sample at a time and `run_until` in odd chunks give
//! the same run bit for bit, and the state accessors between steps agree with the trace.
use etcoop_sim::{Simulation, Status};

fn sim(name: &str, extra: &[&str]) -> Simulation {
    let sets: Vec<String> = extra.iter().map(|s| s.to_string()).collect();
    etcoop_scenario::load(name, &sets)
        .expect("scenario loads")
        .simulation()
        .expect("run starts")
}

fn bits(t: &etcoop_sim::trace::Trace) -> Vec<u64> {
    t.data.iter().map(|v| v.to_bits()).collect()
}

/// The cases: ideal channel (paper), WLAN deliveries between samples, Bernoulli loss with a
/// delay, continuous evaluation, a networked sensor link with delay, a run that diverges.
const CASES: &[(&str, &[&str])] = &[
    ("paper", &["duration=1.5"]),
    ("paper-wlan", &["duration=1.5"]),
    ("paper-drop40", &["duration=1.5"]),
    ("paper", &["duration=0.5", "trigger_evaluation=continuous"]),
    (
        "paper",
        &[
            "duration=0.5",
            "sensors.link=network",
            "network={kind=\"delay\",delay=0.003}",
        ],
    ),
    ("paper-gains", &[]),
];

#[test]
fn run_step_and_run_until_give_the_same_run() {
    for (name, extra) in CASES {
        let mut a = sim(name, extra);
        let end = a.run();
        let mut b = sim(name, extra);
        let mut steps = 0;
        while b.step() == Status::Running {
            steps += 1;
        }
        assert_eq!(b.step(), end, "{name}: step after the end is a no-op");
        let mut c = sim(name, extra);
        let mut t = 0.0;
        while c.status() == Status::Running {
            t += 0.0137;
            c.run_until(t);
        }
        assert_eq!((b.status(), c.status()), (end, end), "{name} {extra:?}");
        if end == Status::Finished {
            assert_eq!(steps + 1, a.total_steps(), "{name}: N + 1 steps");
        }
        let (ra, ca) = a.finish();
        for (o, label) in [(b, "step"), (c, "run_until")] {
            let (r, cm) = o.finish();
            assert_eq!(r.trace.names, ra.trace.names);
            assert!(
                bits(&r.trace) == bits(&ra.trace),
                "{name} {extra:?}: {label} trace differs from run()"
            );
            assert_eq!(r.summary, ra.summary, "{name} {extra:?}: {label} summary");
            assert_eq!(cm, ca, "{name} {extra:?}: {label} counters");
        }
    }
}

/// Between steps the accessors show the state the next row records: after step k the plant is
/// at t_{k+1}, and row k+1 holds that q, q̇, object pose and twist.
#[test]
fn accessors_between_steps_match_the_next_row() {
    let mut s = sim("paper-wlan", &["duration=1.0"]);
    let names = s.trace().names.clone();
    let col = |n: &str| names.iter().position(|c| c == n).unwrap();
    let (q1, qd1, px, vx, held) = (
        col("q1_1"),
        col("qd1_1"),
        col("px"),
        col("vx"),
        col("held_seq"),
    );
    let mut k = 0;
    let mut lambda_moved = false;
    let lambda0 = s.controller_state_part("lambda_hat").unwrap().to_vec();
    assert!(!lambda0.is_empty());
    while s.status() == Status::Running {
        let (t, q, qd, pose, twist) = (
            s.t(),
            s.q()[0],
            s.qd()[0],
            s.object_pose(),
            s.object_twist(),
        );
        let f = s.wrenches().to_vec();
        let held_before = s.plant_side().actuator().seq();
        s.step();
        let row = s.trace().row(k);
        assert_eq!(row[0], t, "row {k} time");
        assert_eq!((row[q1], row[qd1]), (q, qd), "row {k}: q, q̇");
        assert_eq!(
            (row[px], row[vx]),
            (pose[0], twist[0]),
            "row {k}: pose, twist"
        );
        // F(t_k⁻) = F(t_k⁺) when no frame was latched at t_k.
        if row[held] == held_before.map_or(0.0, |s| s as f64) {
            let fc = col("F1_x");
            assert_eq!(row[fc], f[0], "row {k}: F");
        }
        if s.controller_state_part("lambda_hat").unwrap() != lambda0.as_slice() {
            lambda_moved = true;
        }
        k += 1;
    }
    assert_eq!(s.status(), Status::Finished);
    assert_eq!(k, 101);
    assert!(lambda_moved, "Λ̂ is read live (it adapts in `paper`)");
    assert_eq!(
        s.controller_state().len(),
        s.controller_side()
            .state_parts()
            .iter()
            .map(|p| p.range.len())
            .sum::<usize>()
    );
}
