//! Exact plant vs rapier on the paper's passive 3-D chain (zero torque from rest at the start
//! pose: the bar falls and the arms swing) for 1 s: the object pose agrees to ≤ 1 mm at the
//! default options, the welds stay at the µm level, and the interaction wrenches agree with the
//! exact KKT wrenches. The exact reference is RK4 at 0.5 ms on the closed-chain dynamics
//! (`tests/common`).
mod common;

use common::{paper_3d_passive, start_pose, Exact};
use etcoop_model::spatial::se3::so3_log;
use etcoop_rapier::{RapierOptions, RapierPlant, Weld};

struct Agreement {
    /// max |p_rapier − p_exact| over the run, m.
    pos: f64,
    /// max |log(R_rapier R_exactᵀ)|, rad.
    rot: f64,
    /// max weld error (position m, rotation rad).
    weld: (f64, f64),
    /// max |F_rapier − F_exact| / max |F_exact| over the first 0.1 s (forces only).
    wrench_early: f64,
}

fn run(opts: &RapierOptions, t_end: f64) -> Agreement {
    let (sys, q0) = paper_3d_passive();
    let nj = sys.n_joints();
    let z = vec![0.0; nj];
    let mut r = RapierPlant::new(&sys, &q0, opts).unwrap();
    let mut ex = Exact::new(&sys, &q0, &start_pose());
    let sub = (opts.dt / 5e-4).round().max(1.0) as usize;
    let steps = (t_end / opts.dt).round() as usize;
    let mut a = Agreement {
        pos: 0.0,
        rot: 0.0,
        weld: (0.0, 0.0),
        wrench_early: 0.0,
    };
    let mut fmax: f64 = 0.0;
    let mut fdiff: f64 = 0.0;
    for k in 0..steps {
        r.step(&z, &z).unwrap();
        for _ in 0..sub {
            ex.step(&z, opts.dt / sub as f64);
        }
        let (xr, xe) = (r.object_pose(), ex.object_pose());
        a.pos = a.pos.max((xr.translation - xe.translation).norm());
        a.rot = a
            .rot
            .max(so3_log(&(xr.rotation * xe.rotation.transpose())).norm());
        let w = r.max_weld_error();
        a.weld = (a.weld.0.max(w.0), a.weld.1.max(w.1));
        if (k + 1) as f64 * opts.dt <= 0.1 + 1e-12 {
            // The exact wrenches at the same instant (zero-length step re-evaluates the state).
            ex.step(&z, 0.0);
            let fr = r.interaction_wrenches();
            for i in 0..2 {
                for c in 0..3 {
                    let (x, y) = (fr[6 * i + c], ex.ws.wrench[6 * i + c]);
                    fmax = fmax.max(y.abs());
                    fdiff = fdiff.max((x - y).abs());
                }
            }
        }
    }
    a.wrench_early = fdiff / fmax;
    a
}

#[test]
fn rapier_agrees_with_the_exact_plant_for_one_second() {
    let a = run(&RapierOptions::default(), 1.0);
    println!(
        "default (dt 1 ms, 40 iterations, multibody weld): |Δp| {:.3e} m, |ΔR| {:.3e} rad, weld {:.3e} m / {:.3e} rad, early wrench {:.2e}",
        a.pos, a.rot, a.weld.0, a.weld.1, a.wrench_early
    );
    assert!(a.pos <= 1e-3, "object position differs by {:.3e} m", a.pos);
    assert!(
        a.rot <= 5e-3,
        "object orientation differs by {:.3e} rad",
        a.rot
    );
    assert!(a.weld.0 <= 1e-6 && a.weld.1 <= 1e-5, "weld {:?}", a.weld);
    assert!(
        a.wrench_early <= 0.01,
        "wrenches differ by {:.2e}",
        a.wrench_early
    );
}

#[test]
fn welds_tighten_with_solver_iterations() {
    // The loop-closing impulse weld is soft: fewer substeps, larger error (docs/benchmarks.md).
    let coarse = RapierOptions {
        solver_iterations: 4,
        ..RapierOptions::default()
    };
    let a4 = run(&coarse, 0.5);
    let fine = RapierOptions {
        solver_iterations: 20,
        ..RapierOptions::default()
    };
    let a20 = run(&fine, 0.5);
    println!(
        "0.5 s: 4 iterations weld {:.3e} m, |Δp| {:.3e} m; 20 iterations weld {:.3e} m, |Δp| {:.3e} m",
        a4.weld.0, a4.pos, a20.weld.0, a20.pos
    );
    assert!(
        a4.weld.0 > 5.0 * a20.weld.0,
        "{:e} vs {:e}",
        a4.weld.0,
        a20.weld.0
    );
    assert!(a4.pos > a20.pos);
    // Both welds through impulse joints: looser, but still µm-level at the default step.
    let imp = RapierOptions {
        weld: Weld::Impulse,
        ..RapierOptions::default()
    };
    let ai = run(&imp, 0.5);
    println!(
        "0.5 s, impulse welds: weld {:.3e} m / {:.3e} rad, |Δp| {:.3e} m, early wrench {:.2e}",
        ai.weld.0, ai.weld.1, ai.pos, ai.wrench_early
    );
    assert!(ai.weld.0 <= 1e-5, "impulse weld {:e}", ai.weld.0);
}

#[test]
fn runs_are_deterministic() {
    // Same system, same options → bit-identical states (rapier runs single-threaded here).
    let (sys, q0) = paper_3d_passive();
    let z = vec![0.0; sys.n_joints()];
    let tau: Vec<f64> = (0..sys.n_joints())
        .map(|k| 0.3 * (k as f64).sin())
        .collect();
    let run = || {
        let mut r = RapierPlant::new(&sys, &q0, &RapierOptions::default()).unwrap();
        r.advance(&tau, &z, 100).unwrap();
        let mut bits: Vec<u64> = r.q().iter().chain(r.qd()).map(|v| v.to_bits()).collect();
        bits.extend(r.object_twist().iter().map(|v| v.to_bits()));
        bits.extend(r.interaction_wrenches().iter().map(|v| v.to_bits()));
        bits
    };
    assert_eq!(run(), run());
}
