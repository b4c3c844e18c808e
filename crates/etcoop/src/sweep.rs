//! `etcoop sweep`: a Cartesian grid of parameter values × seeds, run in parallel, written as
//! `sweep.csv` (one row per run), `sweep.json` (aggregates per grid point) and `sweep.png`
//! (a metric vs the first swept parameter, mean ± std band). Format and rules: docs/network.md.
//!
//! The plan, the run order, one run, the flattening of its summary and the files' contents
//! (`etcoop_sweep::files`) are `etcoop_sweep`'s (shared with the Python package), the figure
//! is `etcoop_study::figure::sweep`'s; this file runs the plan and writes the files.
//!
//! Order: run `i = g · seeds + (s − 1)` for grid point `g` (row-major over the `--param`s, the
//! last one fastest) and seed `s = 1..=N`. Results are collected, sorted by `i` and only then
//! written, so the files are identical whatever `--jobs` is (no wall times in them).
//! Ctrl-C: no new run is launched; the runs already finished are written (all of them, in
//! order, with gaps where runs were never started; the `run` column gives the index), and the
//! command exits with code 130.
use crate::{note, out};
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Default metric of the figure: Euclidean norm of the max (e_px, e_pz, e_φ) after the window.
pub const DEFAULT_METRIC: &str = etcoop_sweep::DEFAULT_METRIC;

pub use etcoop_scenario::range::Param;

/// Parse `path=start:stop:step` (see [`etcoop_scenario::range::parse_param`]).
pub fn parse_param(spec: &str) -> Result<Param> {
    Ok(etcoop_scenario::range::parse_param(spec)?)
}

/// Options of one sweep.
#[derive(Clone, Debug)]
pub struct Options {
    /// Scenario name or file.
    pub scenario: String,
    /// Swept parameters.
    pub params: Vec<Param>,
    /// Seeds per grid point (seeds 1..=N).
    pub seeds: u64,
    /// Worker threads.
    pub jobs: usize,
    /// Output directory.
    pub out: PathBuf,
    /// Fixed `--set` overrides (applied before the grid values).
    pub sets: Vec<String>,
    /// Metric of the figure.
    pub metric: String,
    /// Draw sweep.png.
    pub plot: bool,
}

/// Run the sweep. Exit code: 0 done, 130 interrupted.
pub fn run(o: &Options) -> Result<ExitCode> {
    // Sizes first (no grid is built before they are known to be within the limits).
    let (_, n_runs) = etcoop_scenario::range::sweep_size(&o.params, o.seeds, o.jobs)?;
    // The plan (runs in order: grid point row-major, last --param fastest, then seed); every
    // grid point is validated before anything is launched.
    let axes = o
        .params
        .iter()
        .map(etcoop_sweep::Axis::from_param)
        .collect();
    let plan = etcoop_sweep::Plan::from_source(&o.scenario, &o.sets, axes, o.seeds)?;
    plan.validate()?;
    out::check_outputs(&o.out, &["sweep.csv", "sweep.png", "sweep.json"])?;
    let grid: Vec<Vec<usize>> = (0..plan.points()).map(|g| plan.coordinates(g)).collect();
    out::create_dir(&o.out)?;

    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        // Only one handler per process; a second sweep in the same process keeps the first.
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst));
    }
    let bar = ProgressBar::with_draw_target(Some(n_runs as u64), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} runs, ETA {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let records = plan
        .run_range(0..n_runs, o.jobs, &stop, &|_| bar.inc(1))
        .context("building the thread pool")?;
    bar.finish_and_clear();
    let interrupted = stop.load(Ordering::SeqCst) && records.len() < n_runs;
    let meta = etcoop_sweep::files::Meta {
        scenario: &o.scenario,
        sets: &o.sets,
        params: &o.params,
        seeds: o.seeds,
        runs_total: n_runs,
        interrupted,
        metric: &o.metric,
    };
    let files = etcoop_sweep::files::files(&meta, &grid, &records);
    out::write(&o.out.join("sweep.csv"), &files.csv)?;
    if !files.metric_known {
        note!(
            "warning: --metric {}: no such column in sweep.csv (see its header)",
            o.metric
        );
    }
    let (doc, fig) = (files.json, files.figure);
    if o.plot && !fig.is_empty() {
        out::atomic(&o.out.join("sweep.png"), |p| plot(p, o, &fig))?;
    } else {
        out::remove_stale(&o.out, &["sweep.png"])?;
    }
    out::write(
        &o.out.join("sweep.json"),
        serde_json::to_string_pretty(&doc)? + "\n",
    )?;
    let n_div = records.iter().filter(|r| r.diverged()).count();
    note!(
        "sweep {}: {} of {} runs ({} grid points x {} seeds), {} diverged -> {}",
        o.scenario,
        records.len(),
        n_runs,
        grid.len(),
        o.seeds,
        n_div,
        o.out.display()
    );
    if interrupted {
        note!("interrupted: wrote the {} finished runs", records.len());
        return Ok(ExitCode::from(130));
    }
    Ok(ExitCode::SUCCESS)
}

fn plot(path: &Path, o: &Options, fig: &[(f64, f64, f64)]) -> Result<()> {
    etcoop_study::figure::sweep::plot_sweep(
        path,
        &o.scenario,
        &o.params[0].path,
        &o.metric,
        o.seeds,
        fig,
    )
    .with_context(|| format!("writing {}", path.display()))
}
