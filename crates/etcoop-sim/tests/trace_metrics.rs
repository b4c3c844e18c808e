//! The trace's inter-event metrics and its parameter-estimate columns:
//! - `metrics.inter_event` counts gaps as whole numbers of samples, whatever the float noise
//!   in the rows' times, with one bin per gap length (or groups of lengths) and edges at half
//!   samples;
//! - the `lambda_hat_*` columns hold Λ̂ as the controller held it at each sample (before its
//!   update), the `lambda_true_*` columns the plant's true parameters, for the planar and the
//!   3-D adaptive laws; laws that do not adapt have none.
use etcoop_scenario::load;
use etcoop_sim::metrics::{compute, InterEvent};
use etcoop_sim::simulation::Status;
use etcoop_sim::trace::Trace;

fn sets(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// A trace of `t, sent` rows with transmissions at the sample indices `ks`, its times made
/// noisy the way a loop's sums can make them (`t_k` a few ulps off `k·dt`).
fn event_trace(dt: f64, n: usize, ks: &[usize]) -> Trace {
    let mut tr = Trace::new(vec!["t".into(), "sent".into()], n);
    let mut t = 0.0;
    for k in 0..n {
        let sent = if ks.contains(&k) { 1.0 } else { 0.0 };
        tr.push_row(&[t, sent]);
        t += dt; // accumulates rounding error: t ≠ k·dt exactly
    }
    tr
}

#[test]
fn gaps_are_whole_samples_despite_time_noise() {
    let dt = 0.01;
    // Gaps 1, 2, 2, 3, 5, 1 samples.
    let ks = [0, 1, 3, 5, 8, 13, 14];
    let tr = event_trace(dt, 40, &ks);
    let t = tr.column("t").unwrap();
    assert_ne!(t[14] - t[13], 0.01, "the trace's times carry float noise");
    let m = compute(&tr, dt, 0.1, 128, 20);
    let ie = &m.inter_event;
    assert_eq!(ie.min_s, 0.01);
    assert_eq!(ie.max_s, 5.0 * 0.01);
    assert!((ie.mean_s - 14.0 / 6.0 * 0.01).abs() < 1e-15);
    // One bin per length 1 … 5.
    assert_eq!(ie.hist_counts, vec![2, 2, 1, 0, 1]);
    let want_edges: Vec<f64> = (0..=5).map(|b| (1.0 + b as f64 - 0.5) * dt).collect();
    assert_eq!(ie.hist_edges_s, want_edges);
    assert_eq!(m.transmissions, 7);
}

#[test]
fn many_gap_lengths_share_bins_of_whole_samples() {
    // Gaps 1 … 45 samples (45 lengths) into at most 20 bins: 3 lengths per bin, 15 bins.
    let gaps: Vec<u64> = (1..=45).collect();
    let ie = InterEvent::from_gaps(&gaps, 0.05, 20);
    assert_eq!(ie.hist_counts, vec![3; 15]);
    assert_eq!(ie.hist_edges_s.len(), 16);
    assert!((ie.hist_edges_s[1] - 3.5 * 0.05).abs() < 1e-15);
    assert_eq!(ie.min_s, 0.05);
    assert_eq!(ie.max_s, 45.0 * 0.05);
    // A single length: one bin around it.
    let one = InterEvent::from_gaps(&[4, 4, 4], 0.01, 20);
    assert_eq!(one.hist_counts, vec![3]);
    assert_eq!(one.hist_edges_s, vec![3.5 * 0.01, 4.5 * 0.01]);
    // No gaps: empty.
    assert_eq!(InterEvent::from_gaps(&[], 0.01, 20), InterEvent::default());
}

#[test]
fn the_loops_minimum_inter_event_time_is_a_whole_number_of_samples() {
    let c = load("paper", &sets(&["duration=1.0"])).expect("scenario loads");
    let (out, comm) = c.run().expect("run starts");
    let m = out.summary.metrics.expect("metrics");
    let k = comm.min_inter_event / 0.01;
    assert_eq!(k, k.round(), "{}", comm.min_inter_event);
    assert_eq!(comm.min_inter_event, m.inter_event.min_s);
    assert_eq!(comm.min_inter_event, k * 0.01);
}

fn col(t: &Trace, n: &str) -> Vec<f64> {
    t.column(n).unwrap_or_else(|| panic!("column {n}"))
}

#[test]
fn planar_estimates_and_their_truth_are_trace_columns() {
    use etcoop_sim::controllers::regressor::{Regressor, RegressorKind};
    let c = load("paper", &sets(&["duration=0.5"])).expect("scenario loads");
    let etcoop_scenario::spec::ControllerSpec::Proposed(p) = &c.spec.controller else {
        panic!("paper uses the proposed law");
    };
    let reg = Regressor::new(
        RegressorKind::Cooperative,
        &c.terms(&p.regressor_terms),
        &c.belief_model(),
    );
    let truth = reg.parameters(&c.model, Some(&c.spec.disturbance));
    let mut sim = c.simulation().expect("starts");
    let mut held = Vec::new();
    loop {
        held.push(sim.controller_state_part("lambda_hat").unwrap().to_vec());
        if sim.step() != Status::Running {
            break;
        }
    }
    let (out, _) = sim.finish();
    let tr = &out.trace;
    assert_eq!(held.len(), tr.nrows());
    let names = reg.names();
    assert!(names.len() > 40, "{} parameters", names.len());
    let first = tr.col_index(&format!("lambda_hat_{}", names[0])).unwrap();
    assert_eq!(
        first,
        tr.col_index("D").unwrap() + 1,
        "after the plant's columns"
    );
    for (i, n) in names.iter().enumerate() {
        let hat = col(tr, &format!("lambda_hat_{n}"));
        for (k, v) in hat.iter().enumerate() {
            let want = if held[k][i] == 0.0 { 0.0 } else { held[k][i] };
            assert_eq!(v.to_bits(), want.to_bits(), "{n} at row {k}");
        }
        let tru = col(tr, &format!("lambda_true_{n}"));
        assert!(tru.iter().all(|v| *v == tru[0]), "{n}: constant truth");
        assert_eq!(tru[0], truth[i], "{n}");
    }
    assert_eq!(
        tr.ncols(),
        first + 2 * names.len(),
        "nothing after the truth"
    );
    // The payload's truth is the plant's 5 kg; the law starts from the belief (0: unknown)
    // and moves.
    assert_eq!(col(tr, "lambda_true_m_o")[0], c.model.object.mass);
    let m_o = col(tr, "lambda_hat_m_o");
    assert_eq!(m_o[0], 0.0);
    assert!(m_o[m_o.len() - 1] > 0.1, "{}", m_o[m_o.len() - 1]);
}

#[test]
fn the_lumped_regressor_has_estimates_without_truth() {
    let c = load(
        "paper",
        &sets(&["duration=0.2", "controller.regressor=\"lumped\""]),
    )
    .expect("scenario loads");
    let (out, _) = c.run().expect("run starts");
    let names = &out.trace.names;
    assert!(names.iter().any(|n| n == "lambda_hat_tau1_1"), "{names:?}");
    assert!(!names.iter().any(|n| n.starts_with("lambda_true_")));
}

#[test]
fn laws_that_do_not_adapt_have_no_estimate_columns() {
    for name in ["paper-passive", "paper-et-smc", "paper-3d-passive"] {
        let c = load(name, &sets(&["duration=0.1"])).expect("scenario loads");
        let (out, _) = c.run().expect("run starts");
        assert!(
            !out.trace.names.iter().any(|n| n.starts_with("lambda_")),
            "{name}"
        );
    }
}

#[test]
fn spatial_estimates_and_their_truth_are_trace_columns() {
    let c = load("paper-3d", &sets(&["duration=0.3"])).expect("scenario loads");
    let (out, _) = c.run().expect("run starts");
    let tr = &out.trace;
    let hat: Vec<&String> = tr
        .names
        .iter()
        .filter(|n| n.starts_with("lambda_hat_"))
        .collect();
    let tru: Vec<&String> = tr
        .names
        .iter()
        .filter(|n| n.starts_with("lambda_true_"))
        .collect();
    // Two 5-joint arms × 8 body parameters + the object's 7.
    assert_eq!((hat.len(), tru.len()), (2 * 5 * 8 + 7, 2 * 5 * 8 + 7));
    assert_eq!(hat[0], "lambda_hat_m1_1");
    assert_eq!(hat[7], "lambda_hat_armature1_1");
    let sys = &c.spatial.as_ref().expect("a spatial scenario").model;
    assert_eq!(col(tr, "lambda_true_m_o")[0], sys.object.mass);
    assert_eq!(col(tr, "lambda_true_m1_2")[0], sys.arms[0].bodies[1].mass);
    assert_eq!(col(tr, "lambda_true_Izz_o")[0], sys.object.inertia[(2, 2)]);
    // The payload is unknown to the controller and adapted.
    let m_o = col(tr, "lambda_hat_m_o");
    assert_eq!(m_o[0], 0.0);
    assert!(m_o[m_o.len() - 1] > 0.0);
}
