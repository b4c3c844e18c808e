//! Studies for `etcoop compare`: a [`Study`] is a list of runs ([`run::RunDef`], data), what is
//! computed from their results (sweeps; its claims as one table of [`claim::Check`]s, evaluated
//! by [`claim::evaluate_all`]), its tables ([`table`]) and its figures ([`figure`], where every
//! figure of etcoop is made: the studies', a run's and a sweep's). The same driver ([`validate`], [`run_study`]) runs
//! every study: all runs are loaded first (a bad base or `--set` is an input error before
//! anything runs), then run in parallel (rayon) and collected in definition order, so a study's
//! outputs are byte-identical for identical inputs.
//!
//! Two studies: [`paper::PaperStudy`] (`etcoop compare paper`, the paper's planar three-case
//! comparison with its sweeps, docs/compare.md) and [`paper3d::Paper3dStudy`] (`etcoop compare
//! paper-3d`, the 3-D validation on the exact plant and on rapier), each a module of the same
//! files: `mod.rs` (its output and [`Study`] impl), `runs.rs`, `claims.rs`, `report.rs`,
//! `figures.rs` (and, for the planar study, `sweeps.rs` and `identify.rs`).
pub mod claim;
pub mod figure;
pub mod html;
pub mod paper;
pub mod paper3d;
pub mod run;
pub mod scene;
pub mod table;
#[cfg(test)]
pub(crate) mod testing;

use run::{RunDef, RunResult};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Errors of a study.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A run of the study does not load (bad base scenario or `--set`): an input error.
    #[error("compare run `{run}`")]
    Input {
        /// The run's name.
        run: String,
        /// The scenario error.
        #[source]
        source: etcoop_scenario::ScenarioError,
    },
    /// A figure could not be drawn or written.
    #[error(transparent)]
    Figure(#[from] etcoop_report::ReportError),
    /// A figure needs data the run does not have.
    #[error("{what}: {message}")]
    Data {
        /// The figure.
        what: String,
        /// What is missing.
        message: String,
    },
}

/// Result of a study operation.
pub type Result<T> = std::result::Result<T, StudyError>;

/// What every study's output holds besides its own numbers: its main runs and its claims.
pub trait StudyOutput {
    /// The main runs (the others are sweep runs).
    fn main_runs(&self) -> &[RunResult];
    /// The claims, checked.
    fn claims(&self) -> &[claim::Claim];
    /// A main run by name.
    fn run(&self, name: &str) -> Option<&RunResult> {
        self.main_runs().iter().find(|r| r.name == name)
    }
}

/// A study: its runs as data, and what is made of their results.
pub trait Study: Sync {
    /// Everything the study computes (written to `comparison.json`).
    type Output: Serialize + Sync + StudyOutput;
    /// Its name (`paper`, `paper-3d`).
    fn name(&self) -> &'static str;
    /// Every run, in a fixed order (main runs and sweep runs).
    fn runs(&self) -> Vec<RunDef>;
    /// The study's result from the runs' results (in the order of [`Study::runs`]).
    fn assemble(&self, base: &str, sets: &[String], results: Vec<RunResult>) -> Self::Output;
    /// The runs whose files are written, each with its directory relative to the output
    /// directory (`runs/<name>`).
    fn written<'a>(&self, out: &'a Self::Output) -> Vec<(&'a RunResult, PathBuf)>;
    /// The report (comparison.md).
    fn markdown(&self, out: &Self::Output) -> String;
    /// How many figure jobs [`Study::figures`] makes (progress).
    fn figure_count(&self) -> u64;
    /// Draw every figure into `dir`, `tick` once per figure job.
    fn figures(&self, out: &Self::Output, dir: &Path, tick: &(dyn Fn() + Sync)) -> Result<()>;
}

/// Load every run marked `validate` without running it: the first that does not load is an
/// [`StudyError::Input`] (nothing has run or been written).
pub fn validate<S: Study + ?Sized>(study: &S, base: &str, sets: &[String]) -> Result<()> {
    for d in study.runs().into_iter().filter(|d| d.validate) {
        let mut s = sets.to_vec();
        s.extend(d.sets);
        etcoop_scenario::load(base, &s).map_err(|source| StudyError::Input {
            run: d.name,
            source,
        })?;
    }
    Ok(())
}

/// Run every run of the study in parallel and assemble its output; `tick` once per run.
pub fn run_study<S: Study + ?Sized>(
    study: &S,
    base: &str,
    sets: &[String],
    tick: &(dyn Fn() + Sync),
) -> S::Output {
    let defs = study.runs();
    let results = run::run_all(base, sets, &defs, tick);
    study.assemble(base, sets, results)
}
