//! `etcoop compare paper`: the paper's three-case controller comparison, re-checked under the
//! uncertain default scenario (docs/compare.md).
//!
//! Every run is the base scenario (`paper` or a file) with the user's `--set` overrides applied
//! first and the run's own overrides (controller kind, trigger, network) after them, so a user
//! override of a shared gain reaches AB, AUAB and the proposed law alike (fairness rule) while a
//! run that replaces the whole `[controller]` table (ET-SMC, ET-AC) is not disturbed by it. The
//! built-in files `paper-tt-ab`, `paper-et-smc`, … spell out the same runs.
//!
//! The pieces, one file each: [`runs`] (the main runs and the case table), [`sweeps`] (packet
//! drop with 20 seeds and Wilson intervals, constant delay, the transmission–accuracy fronts),
//! [`identify`] (what the default run identifies), [`claims`] (the paper's claims and issue 7's
//! checks), [`report`] (comparison.md), [`figures`] (PNG and SVG).
//!
//! All runs are independent and run in parallel (rayon), collected in a fixed order, so
//! `comparison.json` is byte-identical for identical inputs; the wall time goes to `timing.json`.
pub mod claims;
pub mod figures;
pub mod identify;
pub mod report;
pub mod runs;
pub mod sweeps;

use crate::{note, out};
use anyhow::{Context, Result};
use claims::Claim;
use identify::Identifiability;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use runs::{do_run, run_defs, Keep, RunResult, CASES};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;
use sweeps::{DelaySweep, DropSweep, Front, Job};

/// Transient window of the "after 2 s" metrics, s (the metrics' own window).
pub const WINDOW_S: f64 = 2.0;

/// One case.
#[derive(Clone, Debug, Serialize)]
pub struct Case {
    /// 1 … 4.
    pub id: u8,
    /// Title.
    pub title: String,
    /// Run names, the proposed law first.
    pub runs: Vec<String>,
}

/// The whole comparison.
#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    /// Base scenario.
    pub base: String,
    /// User overrides.
    pub sets: Vec<String>,
    /// Transient window, s.
    pub window_s: f64,
    /// The main runs.
    pub runs: Vec<RunResult>,
    /// The cases.
    pub cases: Vec<Case>,
    /// Packet-drop sweep.
    pub drop: DropSweep,
    /// Delay sweep.
    pub delay: DelaySweep,
    /// Transmission–accuracy fronts.
    pub fronts: Vec<Front>,
    /// What the default run identifies (None if the analysis could not run).
    pub identifiability: Option<Identifiability>,
    /// Why the identifiability analysis did not run.
    pub identifiability_error: Option<String>,
    /// The claims.
    pub claims: Vec<Claim>,
    /// The sweep runs (summaries written under runs/sweep/).
    #[serde(skip)]
    pub sweep_runs: Vec<RunResult>,
}

impl Comparison {
    /// A main run by name.
    pub fn run(&self, name: &str) -> Option<&RunResult> {
        self.runs.iter().find(|r| r.name == name)
    }
}

/// Every sweep job: drop, delay, Pareto.
fn all_jobs() -> Vec<Job> {
    let mut jobs = sweeps::network_jobs();
    jobs.extend(sweeps::front_jobs(&sweeps::front_defs()));
    jobs
}

/// Run every case and sweep (no files written). `progress` ticks once per run.
pub fn run_comparison_with(base: &str, sets: &[String], progress: &ProgressBar) -> Comparison {
    let defs = run_defs();
    let jobs = all_jobs();
    // One parallel pool over the main runs and the sweep runs.
    enum Task<'a> {
        Main(&'a runs::RunDef),
        Sweep(&'a Job),
    }
    let tasks: Vec<Task> = defs
        .iter()
        .map(Task::Main)
        .chain(jobs.iter().map(Task::Sweep))
        .collect();
    let results: Vec<RunResult> = tasks
        .par_iter()
        .map(|t| {
            let r = match t {
                Task::Main(d) => {
                    let keep = if d.name == "proposed" {
                        Keep::Estimates
                    } else {
                        Keep::Trace
                    };
                    do_run(base, sets, d.name, d.label, d.builtin, &d.sets, keep)
                }
                Task::Sweep(j) => do_run(base, sets, &j.name, &j.group, "", &j.sets, Keep::Summary),
            };
            progress.inc(1);
            r
        })
        .collect();
    let (runs, sweep_runs) = {
        let mut it = results.into_iter();
        let runs: Vec<RunResult> = it.by_ref().take(defs.len()).collect();
        (runs, it.collect::<Vec<_>>())
    };
    let cases = CASES
        .iter()
        .map(|(id, title, names)| Case {
            id: *id,
            title: title.to_string(),
            runs: names.iter().map(|n| n.to_string()).collect(),
        })
        .collect();
    let find = |n: &str| runs.iter().find(|r| r.name == n).cloned();
    let drop = sweeps::drop_sweep(&jobs, &sweep_runs);
    let delay = sweeps::delay_sweep(&jobs, &sweep_runs, find("proposed-delay10").as_ref());
    let fronts = sweeps::fronts(&sweeps::front_defs(), &|n| find(n), &jobs, &sweep_runs);
    let (identifiability, identifiability_error) = match runs.iter().find(|r| r.name == "proposed")
    {
        Some(r) if r.ok() => match identify::analyse(base, sets, r) {
            Ok(i) => (Some(i), None),
            Err(e) => (None, Some(e)),
        },
        _ => (None, Some("the proposed run did not finish".into())),
    };
    let mut c = Comparison {
        base: base.into(),
        sets: sets.to_vec(),
        window_s: WINDOW_S,
        runs,
        cases,
        drop,
        delay,
        fronts,
        identifiability,
        identifiability_error,
        claims: vec![],
        sweep_runs,
    };
    c.claims = claims::claims(&c);
    c
}

/// Run every case and sweep without a visible progress bar (library-style entry point; the
/// binary itself uses [`run_comparison_with`]).
#[allow(dead_code)]
pub fn run_comparison(base: &str, sets: &[String]) -> Comparison {
    run_comparison_with(base, sets, &ProgressBar::hidden())
}

/// Write comparison.md, comparison.json, the figures and runs/ into `out`. Every file is
/// renamed into place when complete; the `runs/<name>/` files of a run that produced nothing
/// this time are removed (no stale result of an earlier comparison is left beside new ones).
pub fn write_outputs(c: &Comparison, out: &Path, progress: &ProgressBar) -> Result<()> {
    out::create_dir(out)?;
    for r in c.runs.iter().chain(&c.sweep_runs) {
        let main = c.runs.iter().any(|m| m.name == r.name);
        let dir = if main {
            out.join("runs").join(&r.name)
        } else {
            out.join("runs").join("sweep").join(&r.name)
        };
        let Some(sm) = &r.summary else {
            out::remove_stale(&dir, &["trace.csv", "summary.json"])?;
            continue;
        };
        out::create_dir(&dir)?;
        if let Some(tr) = &r.trace {
            out::write_with(&dir.join("trace.csv"), |w| tr.write_csv(w))?;
        }
        out::write(
            &dir.join("summary.json"),
            serde_json::to_string_pretty(sm)? + "\n",
        )?;
    }
    out::write(
        &out.join("comparison.json"),
        serde_json::to_string_pretty(c)? + "\n",
    )?;
    out::write(&out.join("comparison.md"), report::markdown(c))?;
    // Figures are drawn into a staging directory, then each is renamed into place.
    let stage = out.join(format!(".figures.tmp-{}", std::process::id()));
    out::create_dir(&stage)?;
    let data = figures::Data::new(c);
    let jobs = figures::jobs(c, &data, &stage);
    let drawn = jobs
        .par_iter()
        .map(|j| {
            let r = j();
            progress.inc(1);
            r
        })
        .collect::<Result<Vec<()>>>();
    let moved = drawn.and_then(|_| {
        for e in std::fs::read_dir(&stage).map_err(|e| output_error(&stage, e))? {
            let e = e.map_err(|e| output_error(&stage, e))?;
            let to = out.join(e.file_name());
            std::fs::rename(e.path(), &to).map_err(|e| output_error(&to, e))?;
        }
        Ok(())
    });
    let _ = std::fs::remove_dir_all(&stage);
    moved
}

fn output_error(p: &Path, e: std::io::Error) -> anyhow::Error {
    out::OutputError {
        what: p.display().to_string(),
        source: e,
    }
    .into()
}

/// Load every run of the comparison (main runs and sweeps) without running it: a bad base
/// scenario or `--set` is an input error (exit 2) before anything runs or is written.
pub fn validate(base: &str, sets: &[String]) -> Result<()> {
    let mut all: Vec<(String, Vec<String>)> = run_defs()
        .into_iter()
        .map(|d| (d.name.to_string(), d.sets))
        .collect();
    // One job per distinct override set is enough (seeds do not change validity).
    for j in all_jobs().into_iter().filter(|j| j.seed == 1) {
        all.push((j.name, j.sets));
    }
    for (name, own) in all {
        let mut s = sets.to_vec();
        s.extend(own);
        etcoop_scenario::load(base, &s).with_context(|| format!("compare run `{name}`"))?;
    }
    Ok(())
}

/// `etcoop compare`.
pub fn command(base: &str, out: &Path, sets: &[String]) -> Result<std::process::ExitCode> {
    let t0 = Instant::now();
    validate(base, sets)?;
    let total = (run_defs().len() + all_jobs().len()) as u64 + figures::COUNT;
    let pb = ProgressBar::new(total);
    pb.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    pb.set_message("runs");
    let c = run_comparison_with(base, sets, &pb);
    let t_runs = t0.elapsed().as_secs_f64();
    pb.set_message("figures");
    write_outputs(&c, out, &pb)?;
    pb.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    out::write(
        &out.join("timing.json"),
        serde_json::to_string_pretty(
            &serde_json::json!({ "wall_time_s": wall, "runs_s": t_runs, "outputs_s": wall - t_runs }),
        )? + "\n",
    )?;
    for r in &c.runs {
        if !r.ok() {
            note!(
                "{}: {} {}",
                r.label,
                r.status,
                r.message.clone().unwrap_or_default()
            );
        }
    }
    for k in &c.claims {
        note!("claim {:<24} {}", k.id, k.verdict);
    }
    note!(
        "compare {base}: {} runs + {} sweep runs -> {} in {wall:.2} s",
        c.runs.len(),
        c.sweep_runs.len(),
        out.display()
    );
    Ok(std::process::ExitCode::SUCCESS)
}
