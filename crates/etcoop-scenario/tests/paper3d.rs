//! The built-in `paper-3d` (proposed 3-D ET law, payload unknown, dt = 0.05 s) end to end through
//! the scenario layer: it runs, transmits less than TT, tracks, the payload adaptation measurably
//! helps (IAV of the errors with the adaptation off vs on), the wrist-servo mode runs, and the
//! 3-D laws are refused by name where they do not apply. Figures printed with `--nocapture`;
//! the measured ones are in docs/theory.md §13 and docs/tour.md.
use etcoop_sim::metrics::Metrics;

fn metrics(sets: &[&str]) -> Metrics {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let c = etcoop_scenario::load("paper-3d", &sets).expect("paper-3d loads");
    let (out, _) = c.run().expect("runs");
    assert!(
        !out.summary.diverged,
        "{sets:?}: {:?}",
        out.summary.divergence_reason
    );
    out.summary.metrics.expect("metrics")
}

fn show(label: &str, m: &Metrics) {
    let e = m.max_error_after_window;
    println!(
        "{label}: max|e| after 2 s = ({:.3} mm, {:.3} mm, {:.3} mrad), IAV ({:.2}, {:.2}, {:.2}) mm·s, N = {} / {} ({:.1} %), mean inter-event {:.3} s, FI RMS {:.3} N",
        1e3 * e[0],
        1e3 * e[1],
        1e3 * e[2],
        1e3 * m.iav_error[0],
        1e3 * m.iav_error[1],
        1e3 * m.iav_error[2],
        m.transmissions,
        m.transmissions_tt,
        100.0 * m.bandwidth_saving,
        m.inter_event.mean_s,
        m.internal_force_rms_after_window
    );
}

#[test]
fn paper_3d_tracks_and_adaptation_helps() {
    let on = metrics(&[]);
    let off = metrics(&["controller.adaptation.payload=0"]);
    show("adaptation on ", &on);
    show("adaptation off", &off);
    assert_eq!(on.transmissions_tt, 126);
    assert!(on.bandwidth_saving > 0.3, "saving {}", on.bandwidth_saving);
    for k in 0..3 {
        assert!(on.max_error_after_window[k] < 2e-3, "coordinate {k}");
    }
    assert!(on.internal_force_rms_after_window < 1.0);
    // Adaptation on: smaller IAV in p_z and φ (the payload's weight and its pitch moment).
    assert!(on.iav_error[1] < 0.8 * off.iav_error[1]);
    assert!(on.iav_error[2] < 0.5 * off.iav_error[2]);
}

#[test]
fn paper_3d_wrist_servo_mode_runs() {
    let m = metrics(&["controller.mode=\"wrist-servo\""]);
    show("wrist-servo", &m);
    for k in 0..3 {
        assert!(m.max_error_after_window[k] < 2e-3, "coordinate {k}");
    }
}

#[test]
fn the_3d_laws_are_refused_where_they_do_not_apply() {
    let err = |name: &str, set: &str| match etcoop_scenario::load(name, &[set.to_string()]) {
        Ok(_) => panic!("{name} with {set} loads"),
        Err(e) => e,
    };
    let e = err("paper", "controller={ kind = \"proposed-3d\" }");
    assert!(e.to_string().contains("controller.kind"), "{e}");
    let e = err("paper-3d", "controller.c3=-1");
    assert!(e.to_string().contains("controller.c3"), "{e}");
    let e = err("paper-3d", "controller.adaptation.bound=2");
    assert!(e.to_string().contains("controller.adaptation.bound"), "{e}");
    // The model comes from [belief]; the removed per-law field names its replacement.
    let e = err("paper-3d", "controller.payload_belief=1");
    let msg = e.to_string();
    assert!(
        msg.contains("controller.payload_belief") && msg.contains("belief.object_mass"),
        "{e}"
    );
    let e = err("paper-3d", "belief.object_mass=-1");
    assert!(e.to_string().contains("belief.object_mass"), "{e}");
}

/// paper-3d takes its model from `[belief]` (as the planar scenarios): the payload unknown by
/// default; `belief.object_mass = object_inertia = 1` (known payload) changes the run, and with
/// the adaptation off the known payload tracks where the unknown one does not.
#[test]
fn paper_3d_takes_its_model_from_belief() {
    let unknown = metrics(&["controller.adaptation.payload=0"]);
    let known = metrics(&[
        "controller.adaptation.payload=0",
        "belief.object_mass=1",
        "belief.object_inertia=1",
    ]);
    show("belief payload 0, no adaptation", &unknown);
    show("belief payload 1, no adaptation", &known);
    // Without the payload's weight in its model the law sags in p_z and pitches.
    assert!(known.iav_error[1] < 0.5 * unknown.iav_error[1]);
    assert!(known.max_error_after_window[2] < 0.5 * unknown.max_error_after_window[2]);
}

/// The wrist servos act on both engines: started with a roll rate of 0.2 rad/s, joints 5 are
/// back at their setpoints within 1e-6 rad after 1 s on the exact plant and on rapier (rapier
/// once handed the held command without the servos' torques, and joint 5 rolled on to 0.4 rad
/// in 2 s).
#[test]
fn paper_3d_wrist_servos_act_on_both_engines() {
    for engine in ["exact", "rapier"] {
        let sets: Vec<String> = [
            "controller.mode=\"wrist-servo\"".to_string(),
            format!("plant.engine=\"{engine}\""),
            "object.initial_twist=[0, 0, 0, 0.2, 0, 0]".to_string(),
            "duration=2".to_string(),
        ]
        .to_vec();
        let c = etcoop_scenario::load("paper-3d", &sets).expect("loads");
        let (out, _) = c.run().expect("runs");
        assert!(!out.summary.diverged, "{engine}");
        let t = out.trace.column("t").unwrap();
        let mut worst: f64 = 0.0;
        for arm in 1..=2 {
            for j in [1, 5] {
                let q = out.trace.column(&format!("q{arm}_{j}")).unwrap();
                for (k, v) in q.iter().enumerate() {
                    if t[k] >= 1.0 {
                        worst = worst.max((v - q[0]).abs());
                    }
                }
            }
        }
        println!("{engine}: joints 1, 5 within {worst:.2e} rad of their setpoints after 1 s");
        assert!(worst < 1e-6, "{engine}: servo joints off by {worst} rad");
    }
}
