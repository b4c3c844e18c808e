//! The task-space laws that run on the 3-D chain as on the planar arms (ET-SMC, ET-AC, gravity
//! compensation), through the built-in `paper-3d` with its own kind names:
//! - ET-AC (time-triggered, payload known, adaptation off, dt = 0.01 s): the Slotine–Li
//!   inequality `V̇ ≤ −D` (`V = ½sᵀM̄s`, `D = sᵀ√K M̄ √K s`) holds per sample,
//!   `V_{k+1} − V_k ≤ −0.01·dt·min(D_k, D_{k+1})` wherever `V_k ≥ 1e-5 V_0`, and it tracks;
//! - ET-AC with the payload unknown and its adaptation on tracks at the scenario's dt = 0.05 s;
//! - ET-SMC tracks (its sliding surface has no Lyapunov function in the trace) and runs with the
//!   state-error trigger it was designed for;
//! - gravity compensation on the 3-D chain holds the object near its start;
//! - the renamed `-3d` kinds are refused with the kind that replaces them.
use etcoop_sim::trace::Trace;

fn run(sets: &[&str]) -> etcoop_sim::RunOutput {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let c = etcoop_scenario::load("paper-3d", &sets).expect("paper-3d loads");
    let (out, _) = c.run().expect("runs");
    assert!(
        !out.summary.diverged,
        "{sets:?}: {:?}",
        out.summary.divergence_reason
    );
    out
}

fn col(t: &Trace, n: &str) -> Vec<f64> {
    t.column(n).unwrap_or_else(|| panic!("column {n}")).to_vec()
}

/// Max |e| after 2 s per task coordinate (p_x, p_z, φ) from the summary's metrics.
fn max_error(out: &etcoop_sim::RunOutput) -> [f64; 3] {
    let m = out.summary.metrics.as_ref().expect("metrics");
    let e = m.max_error_after_window;
    [e[0], e[1], e[2]]
}

#[test]
fn et_ac_3d_satisfies_its_inequality_and_tracks() {
    let out = run(&[
        "controller={kind=\"et-ac\", adaptation={payload=0}}",
        "trigger={kind=\"tt\"}",
        "belief.object_mass=1",
        "belief.object_inertia=1",
        "sample_time=0.01",
    ]);
    assert_eq!(out.summary.controller, "et-ac");
    let v = col(&out.trace, "V");
    let d = col(&out.trace, "D");
    let dt = 0.01;
    let (mut checked, mut worst) = (0, f64::NEG_INFINITY);
    for k in 0..v.len() - 1 {
        assert!(d[k] >= 0.0, "k = {k}: D = {}", d[k]);
        if v[k] < 1e-5 * v[0] {
            continue;
        }
        checked += 1;
        let ratio = (v[k + 1] - v[k]) / (dt * d[k].min(d[k + 1]));
        worst = worst.max(ratio);
        assert!(
            ratio <= -0.01,
            "k = {k}: ΔV = {:.3e}, dt·min D = {:.3e} (V = {:.3e})",
            v[k + 1] - v[k],
            dt * d[k].min(d[k + 1]),
            v[k]
        );
    }
    let e = max_error(&out);
    println!(
        "3-D ET-AC TT: {checked} samples checked, worst ΔV/(dt·min D) = {worst:.3}, V {:.3e} -> {:.3e}, max|e| after 2 s = {e:?}",
        v[0],
        v[v.len() - 1]
    );
    assert!(checked >= 10, "only {checked} samples above the floor");
    for (k, x) in e.iter().enumerate() {
        assert!(*x < 2e-3, "coordinate {k}: {x}");
    }
}

#[test]
fn et_ac_3d_adapts_to_the_unknown_payload() {
    let on = run(&["controller={kind=\"et-ac\"}", "trigger={kind=\"tt\"}"]);
    let off = run(&[
        "controller={kind=\"et-ac\", adaptation={payload=0}}",
        "trigger={kind=\"tt\"}",
    ]);
    let (eon, eoff) = (max_error(&on), max_error(&off));
    println!("3-D ET-AC, payload unknown: adaptation on {eon:?}, off {eoff:?}");
    for k in 0..3 {
        assert!(eon[k] < 5e-3, "coordinate {k}: {}", eon[k]);
    }
    // The payload's weight: without adaptation the bar sags in p_z.
    assert!(eon[1] < 0.5 * eoff[1], "{eon:?} vs {eoff:?}");
    let m_o = col(&on.trace, "lambda_hat_m_o");
    let last = m_o[m_o.len() - 1];
    assert!((last - 5.0).abs() < 1.0, "payload estimate {last}");
}

#[test]
fn et_smc_3d_tracks() {
    for trigger in [
        "trigger={kind=\"tt\"}",
        "trigger={kind=\"state-error\", rho=0.1, beta=0.5, lipschitz=0.5}",
    ] {
        let out = run(&[
            "controller={kind=\"et-smc\"}",
            trigger,
            "belief.object_mass=1",
            "belief.object_inertia=1",
        ]);
        assert_eq!(out.summary.controller, "et-smc");
        let e = max_error(&out);
        println!("3-D ET-SMC, {trigger}: max|e| after 2 s = {e:?}");
        for (k, x) in e.iter().enumerate() {
            assert!(*x < 5e-3, "{trigger}: coordinate {k}: {x}");
        }
    }
}

#[test]
fn gravity_compensation_3d_holds_the_object() {
    let out = run(&[
        "controller={kind=\"gravity-compensation\"}",
        "trigger={kind=\"tt\"}",
        "belief.object_mass=1",
        "belief.object_inertia=1",
        "duration=1",
    ]);
    let x = col(&out.trace, "px");
    let z = col(&out.trace, "pz");
    let drift = x
        .iter()
        .zip(&z)
        .map(|(a, b)| ((a - x[0]).powi(2) + (b - z[0]).powi(2)).sqrt())
        .fold(0.0, f64::max);
    println!("3-D gravity compensation: drift over 1 s = {drift:.2e} m");
    assert!(drift < 1e-3, "drift {drift}");
}

#[test]
fn the_renamed_kinds_name_their_replacement() {
    for (old, new) in [
        ("proposed-3d", "proposed"),
        ("auab-3d", "auab"),
        ("ab-3d", "ab"),
    ] {
        for base in ["paper-3d", "paper"] {
            let e = etcoop_scenario::load(base, &[format!("controller={{kind=\"{old}\"}}")])
                .expect_err("a renamed kind");
            let m = e.to_string();
            assert!(
                m.contains("controller.kind") && m.contains(&format!("`{new}`")),
                "{base}, {old}: {m}"
            );
        }
    }
}

#[test]
fn every_law_has_one_kind_on_both_systems() {
    for kind in [
        "gravity-compensation",
        "ab",
        "auab",
        "proposed",
        "et-smc",
        "et-ac",
    ] {
        for base in ["paper", "paper-3d"] {
            let c = etcoop_scenario::load(
                base,
                &[
                    format!("controller={{kind=\"{kind}\"}}"),
                    "trigger={kind=\"tt\"}".into(),
                    "duration=0.2".into(),
                ],
            )
            .unwrap_or_else(|e| panic!("{base}, {kind}: {e}"));
            let (out, _) = c.run().expect("runs");
            assert_eq!(out.summary.controller, kind, "{base}");
        }
    }
}

/// `--set controller.kind=…` on a spatial scenario keeps the fields the new law shares with the
/// old one (checked against the spatial parameters): paper-3d's `roll_reference`, `adaptation`
/// and `force` stay, the backstepping-only gains are dropped.
#[test]
fn a_kind_change_on_a_spatial_scenario_keeps_the_shared_fields() {
    use etcoop_scenario::spec::{ControllerSpec, SpatialControllerSpec};
    let c = etcoop_scenario::load(
        "paper-3d",
        &[
            "controller.roll_reference=0.01".into(),
            "controller.adaptation.payload=2.5".into(),
            "controller.kind=et-ac".into(),
        ],
    )
    .expect("loads");
    let ControllerSpec::Spatial(SpatialControllerSpec::EtAc(p)) = &c.spec.controller else {
        panic!("{:?}", c.spec.controller);
    };
    assert_eq!(p.roll_reference, 0.01);
    assert_eq!(p.adaptation.payload, 2.5);
    assert_eq!(p.force.kfi, 2.0);
}
