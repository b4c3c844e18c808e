//! `etcoop compare paper-3d`: the paper's 3-D validation (its Figs 18–20, V-REP) re-done on two
//! engines — the exact spatial plant and rapier — with the proposed 3-D ET law.
//!
//! Runs (base `paper-3d` + the user's `--set`s + the run's own, as in the planar study): the
//! default (full mode, 0.05 s sampling, payload unknown and adapted), its time-triggered
//! counterpart, adaptation off, the payload known, wrist-servo mode and 0.01 s sampling on the
//! exact plant; the default and adaptation off on rapier. Per run, beside the planar metrics
//! (`summary.json`), the 3-D quantities of [`runs::Spatial`]: the error in the fourth coordinate
//! (the roll ϱ about the bar's axis, regulated to 0), the out-of-plane drift, and the RMS of the
//! whole internal wrench after the window.
//!
//! The pieces, one file each as in [`crate::paper`]: [`runs`] (the runs and their 3-D
//! quantities), [`claims`] (the targets, the paper's figures, both engines' internal wrenches
//! and whether adaptation helps, as [`crate::claim::Check`]s), [`report`] (comparison.md),
//! [`figures`] (PNG and SVG).
pub mod claims;
pub mod figures;
pub mod report;
pub mod runs;

use crate::claim::{evaluate_all, Claim};
use crate::run::{Keep, RunDef, RunResult};
use crate::{Result, Study, StudyOutput};
use runs::{sp, Spatial, DEFS};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Transient window of the "after 2 s" quantities, s (the metrics' own window).
pub const WINDOW_S: f64 = 2.0;

/// The paper's reported figures for its V-REP validation (Figs 18–20 and the text).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct PaperFigures {
    /// Errors in x, z and orientation "within 1 mm" (orientation read as 1 mrad), m.
    pub max_error_m: f64,
    /// Mean inter-event time, s.
    pub mean_inter_event_s: f64,
    /// Bandwidth saving against TT ("about 75 %").
    pub saving: f64,
}

/// The paper's figures.
pub const PAPER: PaperFigures = PaperFigures {
    max_error_m: 1e-3,
    mean_inter_event_s: 0.21,
    saving: 0.75,
};

/// The whole 3-D study.
#[derive(Clone, Debug, Serialize)]
pub struct Study3d {
    /// Which study (`paper-3d`).
    pub study: String,
    /// Base scenario.
    pub base: String,
    /// User overrides.
    pub sets: Vec<String>,
    /// Transient window, s.
    pub window_s: f64,
    /// The paper's figures.
    pub paper: PaperFigures,
    /// The runs.
    pub runs: Vec<RunResult>,
    /// Their 3-D quantities (same order; `None` where a run has no trace).
    pub spatial: Vec<Option<Spatial>>,
    /// The claims.
    pub claims: Vec<Claim>,
}

impl Study3d {
    /// The 3-D quantities of a run by name.
    pub fn spatial_of(&self, name: &str) -> Option<&Spatial> {
        self.spatial.iter().flatten().find(|s| s.name == name)
    }
}

/// The 3-D validation study (`etcoop compare paper-3d`).
#[derive(Clone, Copy, Debug, Default)]
pub struct Paper3dStudy;

impl Study for Paper3dStudy {
    type Output = Study3d;

    fn runs(&self) -> Vec<RunDef> {
        DEFS.iter()
            .map(|d| RunDef::new(d.name, d.label, d.sets).keep(Keep::Trace))
            .collect()
    }

    fn name(&self) -> &'static str {
        "paper-3d"
    }

    fn assemble(&self, base: &str, sets: &[String], runs: Vec<RunResult>) -> Study3d {
        let spatial = runs.iter().map(sp).collect();
        let claims = evaluate_all(&claims::checks(), &(), &runs);
        Study3d {
            study: self.name().into(),
            base: base.into(),
            sets: sets.to_vec(),
            window_s: WINDOW_S,
            paper: PAPER,
            runs,
            spatial,
            claims,
        }
    }

    fn written<'a>(&self, o: &'a Study3d) -> Vec<(&'a RunResult, PathBuf)> {
        o.runs
            .iter()
            .map(|r| (r, Path::new("runs").join(&r.name)))
            .collect()
    }

    fn markdown(&self, o: &Study3d) -> String {
        report::markdown(o)
    }

    fn figure_count(&self) -> u64 {
        figures::COUNT
    }

    fn figures(&self, o: &Study3d, dir: &Path, tick: &(dyn Fn() + Sync)) -> Result<()> {
        figures::draw(o, dir, tick)
    }
}

impl StudyOutput for Study3d {
    fn main_runs(&self) -> &[RunResult] {
        &self.runs
    }
    fn claims(&self) -> &[Claim] {
        &self.claims
    }
}
