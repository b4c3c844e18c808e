//! Reproduces the rapier tables of docs/benchmarks.md: exact plant vs rapier on the paper's
//! passive 3-D chain over 1 s for several steps, solver iterations and weld kinds.
//! `cargo run --release -p etcoop-rapier --example rapier_table`
#[path = "../tests/common/mod.rs"]
mod common;
use common::*;
use etcoop_model::spatial::se3::so3_log;
use etcoop_rapier::*;

/// CPU seconds of this process (user + system) from /proc/self/stat (Linux, 100 ticks/s): the
/// machine is shared, so wall time would count other jobs.
fn cpu_seconds() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let rest = s.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (tick(11) + tick(12)) / 100.0
}

fn main() {
    let (sys, q0) = paper_3d_passive();
    let nj = sys.n_joints();
    let z = vec![0.0; nj];
    let t_end: f64 = 1.0;
    // Exact reference: RK4 at 0.25 ms, sampled every 0.25 ms.
    let he: f64 = 2.5e-4;
    let mut ex = Exact::new(&sys, &q0, &start_pose());
    let n_ref = (t_end / he).round() as usize;
    let mut reference = Vec::with_capacity(n_ref + 1);
    reference.push((ex.object_pose(), ex.ws.wrench.clone()));
    for _ in 0..n_ref {
        ex.step(&z, he);
        let x = ex.object_pose();
        ex.step(&z, 0.0);
        reference.push((x, ex.ws.wrench.clone()));
    }
    // Reference step check: RK4 at 1 ms against 0.25 ms.
    let mut coarse = Exact::new(&sys, &q0, &start_pose());
    for _ in 0..(t_end / 1e-3).round() as usize {
        coarse.step(&z, 1e-3);
    }
    let dref = (coarse.object_pose().translation - reference[n_ref].0.translation).norm();
    println!("exact reference: RK4 1 ms vs 0.25 ms at t = 1 s: {dref:.2e} m\n");
    println!("| weld | dt (ms) | iterations | substep (µs) | max \\|Δp_o\\| (mm) | max \\|ΔR_o\\| (mrad) | max weld (µm) | max weld (µrad) | wrench vs exact, first 0.1 s | CPU s per simulated s |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let mut cases = Vec::new();
    for weld in [Weld::Multibody, Weld::Impulse] {
        for &(dt, it) in &[
            (1e-3, 4),
            (1e-3, 10),
            (1e-3, 20),
            (1e-3, 40),
            (1e-3, 80),
            (5e-4, 20),
            (5e-4, 40),
            (2e-3, 40),
            (1e-2, 40),
        ] {
            cases.push((weld, dt, it));
        }
    }
    for (weld, dt, it) in cases {
        let opts = RapierOptions {
            dt,
            solver_iterations: it,
            pgs_iterations: 1,
            weld,
        };
        let mut r = RapierPlant::new(&sys, &q0, &opts).unwrap();
        let steps = (t_end / dt).round() as usize;
        let stride = (dt / he).round() as usize;
        let (mut dp, mut dr, mut wp, mut wr, mut fd, mut fm) =
            (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
        let t0 = cpu_seconds();
        let mut ok = true;
        for k in 0..steps {
            if r.step(&z, &z).is_err() {
                ok = false;
                break;
            }
            let (xe, fe) = &reference[(k + 1) * stride];
            let xr = r.object_pose();
            dp = dp.max((xr.translation - xe.translation).norm());
            dr = dr.max(so3_log(&(xr.rotation * xe.rotation.transpose())).norm());
            let w = r.max_weld_error();
            wp = wp.max(w.0);
            wr = wr.max(w.1);
            if (k + 1) as f64 * dt <= 0.1 + 1e-12 {
                let fr = r.interaction_wrenches();
                for i in 0..2 {
                    for c in 0..3 {
                        fm = fm.max(fe[6 * i + c].abs());
                        fd = fd.max((fr[6 * i + c] - fe[6 * i + c]).abs());
                    }
                }
            }
        }
        let wall = (cpu_seconds() - t0) / t_end;
        let status = if ok { "" } else { " (diverged)" };
        println!(
            "| {} | {} | {} | {:.1} | {:.3} | {:.3} | {:.3} | {:.2} | {:.1e} | {:.3}{status} |",
            weld.name(),
            dt * 1e3,
            it,
            dt / it as f64 * 1e6,
            dp * 1e3,
            dr * 1e3,
            wp * 1e6,
            wr * 1e6,
            fd / fm,
            wall
        );
    }
}
