//! `etcoop sweep`: a Cartesian grid of parameter values × seeds, run in parallel, written as
//! `sweep.csv` (one row per run), `sweep.json` (aggregates per grid point) and `sweep.png`
//! (a metric vs the first swept parameter, mean ± std band). Format and rules: docs/network.md.
//!
//! The plan, the run order, one run and the flattening of its summary are `etcoop_sweep`'s
//! (shared with the Python package); this file writes the files.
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
use serde_json::{json, Map, Value};
use std::collections::BTreeMap;
use std::fmt::Write as _;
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

/// The result of one run: `diverged`, `diverged_at_s`, flattened numeric metrics, error text.
#[derive(Clone, Debug)]
struct RunResult {
    diverged: bool,
    diverged_at: Option<f64>,
    metrics: Vec<(String, f64)>,
    error: Option<String>,
}

impl From<&etcoop_sweep::Record> for RunResult {
    fn from(r: &etcoop_sweep::Record) -> Self {
        RunResult {
            diverged: r.diverged(),
            diverged_at: r.diverged_at(),
            metrics: r
                .summary
                .as_ref()
                .map(etcoop_sweep::flatten)
                .unwrap_or_default(),
            error: r.error.clone(),
        }
    }
}

fn cell(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:?}"),
        _ => String::new(),
    }
}

fn csv_text(t: &str) -> String {
    if t.contains([',', '"', '\n']) {
        format!("\"{}\"", t.replace('"', "\"\"").replace('\n', " "))
    } else {
        t.to_string()
    }
}

fn mean_std(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let m = xs.iter().sum::<f64>() / n;
    let var = if xs.len() > 1 {
        xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (m, var.sqrt())
}

fn num(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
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
    let results: Vec<(usize, RunResult)> = records
        .iter()
        .map(|r| (r.index, RunResult::from(r)))
        .collect();
    bar.finish_and_clear();
    let interrupted = stop.load(Ordering::SeqCst) && results.len() < n_runs;

    // Columns: union of metric names in run order (first appearance).
    let mut cols: Vec<String> = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for (_, r) in &results {
        for (k, _) in &r.metrics {
            if seen.insert(k.clone()) {
                cols.push(k.clone());
            }
        }
    }
    let any_error = results.iter().any(|(_, r)| r.error.is_some());
    let mut csv = String::from("run");
    for p in &o.params {
        write!(csv, ",{}", csv_text(&p.path))?;
    }
    csv.push_str(",seed,diverged,diverged_at_s");
    for c in &cols {
        write!(csv, ",{}", csv_text(c))?;
    }
    if any_error {
        csv.push_str(",error");
    }
    csv.push('\n');
    let value_of = |r: &RunResult, c: &str| r.metrics.iter().find(|(k, _)| k == c).map(|(_, v)| *v);
    for (i, r) in &results {
        let g = &grid[i / o.seeds as usize];
        write!(csv, "{i}")?;
        for (p, &gi) in o.params.iter().zip(g) {
            write!(csv, ",{}", p.values[gi])?;
        }
        write!(
            csv,
            ",{},{},{}",
            i % o.seeds as usize + 1,
            r.diverged,
            cell(r.diverged_at)
        )?;
        for c in &cols {
            write!(csv, ",{}", cell(value_of(r, c)))?;
        }
        if any_error {
            write!(csv, ",{}", csv_text(r.error.as_deref().unwrap_or("")))?;
        }
        csv.push('\n');
    }
    out::write(&o.out.join("sweep.csv"), csv)?;

    // Aggregates per grid point: metrics over the finished runs that did not diverge.
    let mut points = Vec::new();
    let mut fig: Vec<(f64, f64, f64)> = Vec::new();
    for (gi, g) in grid.iter().enumerate() {
        let runs: Vec<&RunResult> = results
            .iter()
            .filter(|(i, _)| i / o.seeds as usize == gi)
            .map(|(_, r)| r)
            .collect();
        let n_div = runs.iter().filter(|r| r.diverged).count();
        let frac = if runs.is_empty() {
            f64::NAN
        } else {
            n_div as f64 / runs.len() as f64
        };
        let mut stats = BTreeMap::new();
        for c in &cols {
            let xs: Vec<f64> = runs
                .iter()
                .filter(|r| !r.diverged)
                .filter_map(|r| value_of(r, c))
                .filter(|x| x.is_finite())
                .collect();
            if xs.is_empty() {
                stats.insert(c.clone(), json!({"mean": null, "std": null, "n": 0}));
            } else {
                let (m, s) = mean_std(&xs);
                stats.insert(
                    c.clone(),
                    json!({"mean": num(m), "std": num(s), "n": xs.len()}),
                );
            }
        }
        let mut params = Map::new();
        for (p, &i) in o.params.iter().zip(g) {
            params.insert(
                p.path.clone(),
                json!(p.values[i].parse::<f64>().unwrap_or(f64::NAN)),
            );
        }
        let (fm, fs) = if o.metric == "fraction_diverged" {
            let ind: Vec<f64> = runs
                .iter()
                .map(|r| if r.diverged { 1.0 } else { 0.0 })
                .collect();
            if ind.is_empty() {
                (f64::NAN, f64::NAN)
            } else {
                mean_std(&ind)
            }
        } else {
            let m = stats.get(&o.metric);
            let get = |k: &str| {
                m.and_then(|v| v.get(k))
                    .and_then(Value::as_f64)
                    .unwrap_or(f64::NAN)
            };
            (get("mean"), get("std"))
        };
        let x = o.params[0].values[g[0]].parse::<f64>().unwrap_or(f64::NAN);
        // The figure shows the first parameter; with several params, only the first value of the others.
        if g[1..].iter().all(|&i| i == 0) {
            fig.push((x, fm, fs));
        }
        points.push(json!({
            "params": params,
            "runs": runs.len(),
            "diverged": n_div,
            "fraction_diverged": num(frac),
            "metrics": stats,
        }));
    }
    if !o.metric.is_empty()
        && o.metric != "fraction_diverged"
        && !cols.contains(&o.metric)
        && !results.is_empty()
    {
        note!(
            "warning: --metric {}: no such column in sweep.csv (see its header)",
            o.metric
        );
    }
    let doc = json!({
        "scenario": o.scenario,
        "sets": o.sets,
        "params": o.params.iter().map(|p| json!({"path": p.path, "values": p.values})).collect::<Vec<_>>(),
        "seeds": o.seeds,
        "runs_total": n_runs,
        "runs_finished": results.len(),
        "interrupted": interrupted,
        "metric": o.metric,
        "aggregates": "mean and sample std (n-1) over the finished, non-diverged runs of each grid point",
        "points": points,
    });
    if o.plot && !fig.is_empty() {
        out::atomic(&o.out.join("sweep.png"), |p| plot(p, o, &fig))?;
    } else {
        out::remove_stale(&o.out, &["sweep.png"])?;
    }
    out::write(
        &o.out.join("sweep.json"),
        serde_json::to_string_pretty(&doc)? + "\n",
    )?;
    let n_div = results.iter().filter(|(_, r)| r.diverged).count();
    note!(
        "sweep {}: {} of {} runs ({} grid points x {} seeds), {} diverged -> {}",
        o.scenario,
        results.len(),
        n_runs,
        grid.len(),
        o.seeds,
        n_div,
        o.out.display()
    );
    if interrupted {
        note!("interrupted: wrote the {} finished runs", results.len());
        return Ok(ExitCode::from(130));
    }
    Ok(ExitCode::SUCCESS)
}

fn plot(path: &Path, o: &Options, fig: &[(f64, f64, f64)]) -> Result<()> {
    let x: Vec<f64> = fig.iter().map(|f| f.0).collect();
    let mean: Vec<f64> = fig.iter().map(|f| f.1).collect();
    let lo: Vec<f64> = fig.iter().map(|f| f.1 - f.2).collect();
    let hi: Vec<f64> = fig.iter().map(|f| f.1 + f.2).collect();
    let curve = etcoop_report::BandCurve {
        label: format!("mean ± std over {} seeds", o.seeds),
        x: &x,
        mean: &mean,
        lo: &lo,
        hi: &hi,
    };
    etcoop_report::band_plot(
        path,
        &format!("{}: {}", o.scenario, o.metric),
        &o.params[0].path,
        &o.metric,
        &[curve],
        (900, 600),
    )
    .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}
