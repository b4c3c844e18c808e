//! The controller's execution time on `paper-truetime` (docs/truetime.md): a sweep of the
//! controller task's execution time C_c = 0 … 10 ms (step 0.25 ms) × seeds 1..=10, alone on its
//! CPU and with an interfering higher-priority task (period 5 ms, 1 ms, priority 1), written as
//! a figure (`docs/img/truetime_exec.png`, or the path given as the first argument) and printed
//! as Markdown tables (integer C_c).
//!
//! `cargo run --release -p etcoop --example truetime_sweep [-- PATH]`
use etcoop_report::{figure, Panel, Series, Style};
use rayon::prelude::*;

const SEEDS: u64 = 10;
const LOAD: &str = "kernels.controller.load=[{name=\"load\",period=0.005,priority=1,exec={kind=\"constant\",value=0.001}}]";

/// One grid point's aggregates.
#[derive(Clone, Debug)]
struct Point {
    cc: f64,
    diverged: usize,
    earliest_divergence: Option<f64>,
    /// Means over the runs that did not diverge (NaN if none).
    n: f64,
    iav_px: f64,
    iav_pz: f64,
    max_err: f64,
    /// Largest controller response time over all runs.
    response: f64,
}

fn run_point(cc: f64, load: bool) -> Point {
    let runs: Vec<_> = (1..=SEEDS)
        .map(|seed| {
            let mut sets = vec![
                format!("kernels.controller.exec.value={cc}"),
                format!("seed={seed}"),
            ];
            if load {
                sets.push(LOAD.into());
            }
            let c = etcoop_scenario::load("paper-truetime", &sets).expect("scenario");
            c.run().expect("run starts").0.summary
        })
        .collect();
    let ok: Vec<_> = runs.iter().filter(|s| !s.diverged).collect();
    let mean = |f: &dyn Fn(&etcoop_sim::summary::Summary) -> f64| {
        if ok.is_empty() {
            f64::NAN
        } else {
            ok.iter().map(|s| f(s)).sum::<f64>() / ok.len() as f64
        }
    };
    let m = |s: &etcoop_sim::summary::Summary| s.metrics.clone().expect("metrics");
    Point {
        cc,
        diverged: runs.len() - ok.len(),
        earliest_divergence: runs
            .iter()
            .filter_map(|s| s.diverged_at_s)
            .min_by(f64::total_cmp),
        n: mean(&|s| m(s).transmissions as f64),
        iav_px: mean(&|s| m(s).iav_error[0]),
        iav_pz: mean(&|s| m(s).iav_error[1]),
        max_err: mean(&|s| {
            let e = m(s).max_error_after_window;
            (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt()
        }),
        response: runs
            .iter()
            .map(|s| {
                s.kernels.as_ref().expect("kernels").controller.tasks["controller"]
                    .stats
                    .response_max_s
            })
            .fold(0.0, f64::max),
    }
}

/// Rows at every integer C_c and at every grid point inside `fine` (ms), the stability edge.
fn table(title: &str, pts: &[Point], fine: (f64, f64)) {
    println!("{title}\n");
    println!("| C_c [ms] | diverged (of {SEEDS} seeds) | earliest divergence [s] | N | IAV e_px [mm·s] | IAV e_pz [mm·s] | max ‖e‖ after 2 s [mm] | max controller response [ms] |");
    println!("|---|---|---|---|---|---|---|---|");
    for p in pts.iter().filter(|p| {
        let q = (p.cc * 4e3).round() as i64;
        q % 4 == 0 || (fine.0..fine.1).contains(&(p.cc * 1e3))
    }) {
        let f = |v: f64, s: f64| {
            if v.is_nan() {
                "–".to_string()
            } else {
                format!("{:.2}", v * s)
            }
        };
        println!(
            "| {} | {} | {} | {} | {} | {} | {} | {:.2} |",
            p.cc * 1e3,
            p.diverged,
            p.earliest_divergence
                .map_or("–".into(), |t| format!("{t:.2}")),
            if p.n.is_nan() {
                "–".into()
            } else {
                format!("{:.0}", p.n)
            },
            f(p.iav_px, 1e3),
            f(p.iav_pz, 1e3),
            f(p.max_err, 1e3),
            p.response * 1e3
        );
    }
    println!();
}

fn main() {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "docs/img/truetime_exec.png".into());
    let grid: Vec<f64> = (0..=40).map(|i| i as f64 / 4000.0).collect();
    let t0 = std::time::Instant::now();
    let curves: Vec<Vec<Point>> = [false, true]
        .iter()
        .map(|&load| grid.par_iter().map(|&cc| run_point(cc, load)).collect())
        .collect();
    eprintln!(
        "{} runs in {:.1} s",
        2 * grid.len() as u64 * SEEDS,
        t0.elapsed().as_secs_f64()
    );
    table("Controller alone on its CPU:", &curves[0], (7.0, 8.0));
    table(
        "With a higher-priority load task on the controller node (period 5 ms, 1 ms):",
        &curves[1],
        (5.0, 6.0),
    );
    let x: Vec<f64> = grid.iter().map(|c| c * 1e3).collect();
    let col = |c: &[Point], f: &dyn Fn(&Point) -> f64| c.iter().map(f).collect::<Vec<f64>>();
    let labels = [
        "controller alone",
        "with a 5 ms / 1 ms higher-priority load",
    ];
    let series =
        |f: &dyn Fn(&Point) -> f64| -> Vec<Vec<f64>> { curves.iter().map(|c| col(c, f)).collect() };
    let frac = series(&|p| p.diverged as f64 / SEEDS as f64);
    let n = series(&|p| p.n);
    let err = series(&|p| p.max_err * 1e3);
    let resp = series(&|p| p.response * 1e3);
    fn panel<'a>(
        title: &str,
        y: &str,
        x: &'a [f64],
        data: &'a [Vec<f64>],
        labels: &[&str],
    ) -> Panel<'a> {
        let mut p = Panel::new(title, "controller execution time C_c [ms]", y);
        for (i, d) in data.iter().enumerate() {
            p = p.with(Series::new(labels[i], x, d, Style::Line));
        }
        p
    }
    let panels = [
        panel("fraction of seeds diverged", "fraction", &x, &frac, &labels),
        panel("transmissions N (stable runs)", "N", &x, &n, &labels),
        panel("max ‖e‖ after 2 s (stable runs)", "mm", &x, &err, &labels),
        panel("largest controller response time", "ms", &x, &resp, &labels),
    ];
    figure(
        path.as_ref(),
        &format!("paper-truetime: controller execution time, {SEEDS} seeds per point"),
        &panels,
        2,
        2,
        (1500, 1100),
    )
    .expect("figure");
    eprintln!("-> {path}");
}
