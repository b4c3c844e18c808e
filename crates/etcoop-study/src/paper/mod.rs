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
//! [`identify`] (what the default run identifies), [`claims`] (the paper's claims and the targets,
//! one table of checks), [`report`] (comparison.md), [`figures`] (PNG and SVG).
pub mod claims;
pub mod figures;
pub mod identify;
pub mod report;
pub mod runs;
pub mod sweeps;

use crate::run::{Keep, RunDef, RunResult};
use crate::{Study, StudyOutput};
use claims::Claim;
use identify::Identifiability;
use runs::{run_defs, CASES};
use serde::Serialize;
use std::path::{Path, PathBuf};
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

/// Every sweep job: drop, delay, Pareto.
fn all_jobs() -> Vec<Job> {
    let mut jobs = sweeps::network_jobs();
    jobs.extend(sweeps::front_jobs(&sweeps::front_defs()));
    jobs
}

/// The paper's planar comparison (`etcoop compare paper`).
#[derive(Clone, Copy, Debug, Default)]
pub struct PaperStudy;

impl Study for PaperStudy {
    type Output = Comparison;

    fn name(&self) -> &'static str {
        "paper"
    }

    /// The main runs (the proposed one with its estimates, the rest with traces), then the sweep
    /// runs (summaries; one per distinct override set is validated, seeds do not change validity).
    fn runs(&self) -> Vec<RunDef> {
        let main = run_defs().into_iter().map(|d| RunDef {
            name: d.name.into(),
            label: d.label.into(),
            builtin: d.builtin.into(),
            sets: d.sets,
            keep: if d.name == "proposed" {
                Keep::Estimates
            } else {
                Keep::Trace
            },
            validate: true,
        });
        let sweep = all_jobs().into_iter().map(|j| RunDef {
            validate: j.seed == 1,
            name: j.name,
            label: j.group,
            builtin: String::new(),
            sets: j.sets,
            keep: Keep::Summary,
        });
        main.chain(sweep).collect()
    }

    fn assemble(&self, base: &str, sets: &[String], results: Vec<RunResult>) -> Comparison {
        let n_main = run_defs().len();
        let jobs = all_jobs();
        let (runs, sweep_runs) = {
            let mut it = results.into_iter();
            let runs: Vec<RunResult> = it.by_ref().take(n_main).collect();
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
        let (identifiability, identifiability_error) =
            match runs.iter().find(|r| r.name == "proposed") {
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

    fn written<'a>(&self, c: &'a Comparison) -> Vec<(&'a RunResult, PathBuf)> {
        let main = c.runs.iter().map(|r| (r, Path::new("runs").join(&r.name)));
        let sweep = c
            .sweep_runs
            .iter()
            .map(|r| (r, Path::new("runs").join("sweep").join(&r.name)));
        main.chain(sweep).collect()
    }

    fn markdown(&self, c: &Comparison) -> String {
        report::markdown(c)
    }

    fn figure_count(&self) -> u64 {
        figures::COUNT
    }

    fn figures(&self, c: &Comparison, dir: &Path, tick: &(dyn Fn() + Sync)) -> crate::Result<()> {
        let data = figures::Data::new(c);
        let jobs = figures::jobs(c, &data, dir);
        crate::figure::draw_all(&jobs, tick)
    }
}

impl StudyOutput for Comparison {
    fn main_runs(&self) -> &[RunResult] {
        &self.runs
    }
    fn claims(&self) -> &[Claim] {
        &self.claims
    }
}
