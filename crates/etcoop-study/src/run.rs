//! One run of a study: its definition (base scenario + the user's overrides + its own, applied
//! last), running it into a [`RunResult`], and running a list of them in parallel (rayon) with
//! the results in the list's order (so a study's outputs do not depend on the schedule).
use etcoop_sim::metrics::Metrics;
use etcoop_sim::summary::{Communication, Summary};
use etcoop_sim::trace::Trace;
use rayon::prelude::*;
use serde::Serialize;

/// One run of a study, as data.
#[derive(Clone, Debug, PartialEq)]
pub struct RunDef {
    /// Name (the directory under `runs/`, the key claims and tables refer to).
    pub name: String,
    /// Display label (tables, legends); sweep runs: their group.
    pub label: String,
    /// Built-in scenario that spells out the same run (empty: none).
    pub builtin: String,
    /// Overrides applied after the user's.
    pub sets: Vec<String>,
    /// What to keep of it.
    pub keep: Keep,
    /// Loaded in the validation pass before anything runs (one run per distinct kind of
    /// override is enough: seeds do not change validity).
    pub validate: bool,
}

impl RunDef {
    /// A run with a trace, validated.
    pub fn new(name: &str, label: &str, sets: &[&str]) -> Self {
        RunDef {
            name: name.into(),
            label: label.into(),
            builtin: String::new(),
            sets: sets.iter().map(|s| s.to_string()).collect(),
            keep: Keep::Trace,
            validate: true,
        }
    }
    /// The same with the built-in scenario that spells it out.
    pub fn builtin(mut self, b: &str) -> Self {
        self.builtin = b.into();
        self
    }
    /// The same keeping `keep`.
    pub fn keep(mut self, keep: Keep) -> Self {
        self.keep = keep;
        self
    }
}

/// Outcome of one run.
#[derive(Clone, Debug, Serialize)]
pub struct RunResult {
    /// Run name (directory `runs/<name>`).
    pub name: String,
    /// Display label.
    pub label: String,
    /// Built-in scenario that spells out the same run (empty: none).
    pub builtin: String,
    /// Overrides applied after the user's.
    pub sets: Vec<String>,
    /// `ok`, `diverged` or `unavailable` (the scenario did not load or start, see `message`).
    pub status: String,
    /// Divergence reason or load error.
    pub message: Option<String>,
    /// When it diverged, s.
    pub diverged_at_s: Option<f64>,
    /// Controller name.
    pub controller: String,
    /// Communication counters.
    pub communication: Option<Communication>,
    /// Comparison metrics.
    pub metrics: Option<Metrics>,
    /// Run summary (written to `runs/<name>/summary.json`).
    #[serde(skip)]
    pub summary: Option<Summary>,
    /// Trace (written to `runs/<name>/trace.csv`; figures).
    #[serde(skip)]
    pub trace: Option<Trace>,
    /// Λ̂ before each sample's update (the estimates the controller used), when recorded.
    #[serde(skip)]
    pub estimates: Option<Vec<Vec<f64>>>,
}

impl RunResult {
    /// Finished without diverging.
    pub fn ok(&self) -> bool {
        self.status == "ok"
    }
    /// Loaded and started.
    pub fn available(&self) -> bool {
        self.status != "unavailable"
    }
    /// Finished and within `pos` m / `ang` rad after the window.
    pub fn within(&self, pos: f64, ang: f64) -> bool {
        self.ok()
            && self.metrics.as_ref().is_some_and(|m| {
                m.max_error_after_window[0] <= pos
                    && m.max_error_after_window[1] <= pos
                    && m.max_error_after_window[2] <= ang
            })
    }
}

/// What to keep of a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Keep {
    /// Summary and metrics only (sweeps).
    Summary,
    /// And the trace.
    Trace,
    /// And the trace and Λ̂ at every sample.
    Estimates,
}

/// Run `def` on `base` with the user's overrides `user` (see [`do_run`]).
pub fn run_def(base: &str, user: &[String], def: &RunDef) -> RunResult {
    do_run(
        base,
        user,
        &def.name,
        &def.label,
        &def.builtin,
        &def.sets,
        def.keep,
    )
}

/// Run every definition in parallel (rayon's global pool); the results are in the order of
/// `defs`. `tick` is called once per finished run (progress).
pub fn run_all(
    base: &str,
    user: &[String],
    defs: &[RunDef],
    tick: &(dyn Fn() + Sync),
) -> Vec<RunResult> {
    defs.par_iter()
        .map(|d| {
            let r = run_def(base, user, d);
            tick();
            r
        })
        .collect()
}

/// Load `base` with the user's `user` overrides and the run's `sets`, run it, and collect the
/// outcome (a run that does not load or start is `unavailable`).
pub fn do_run(
    base: &str,
    user: &[String],
    name: &str,
    label: &str,
    builtin: &str,
    sets: &[String],
    keep: Keep,
) -> RunResult {
    let mut all = user.to_vec();
    all.extend_from_slice(sets);
    let mut r = RunResult {
        name: name.into(),
        label: label.into(),
        builtin: builtin.into(),
        sets: sets.to_vec(),
        status: "unavailable".into(),
        message: None,
        diverged_at_s: None,
        controller: String::new(),
        communication: None,
        metrics: None,
        summary: None,
        trace: None,
        estimates: None,
    };
    let c = match etcoop_scenario::load(base, &all) {
        Ok(c) => c,
        Err(e) => {
            r.message = Some(format!("scenario did not load: {e}"));
            return r;
        }
    };
    let mut sim = match c.simulation() {
        Ok(s) => s,
        Err(e) => {
            r.message = Some(format!("run did not start: {e}"));
            return r;
        }
    };
    if keep == Keep::Estimates {
        let mut est = Vec::new();
        loop {
            if let Some(th) = sim.controller_state_part("lambda_hat") {
                est.push(th.to_vec());
            }
            if sim.step() != etcoop_sim::Status::Running {
                break;
            }
        }
        r.estimates = Some(est);
    } else {
        sim.run();
    }
    let (mut out, comm) = sim.finish();
    c.add_metrics(&mut out, &comm);
    let sm = out.summary;
    r.status = if sm.diverged { "diverged" } else { "ok" }.into();
    r.message = sm.divergence_reason.clone();
    r.diverged_at_s = sm.diverged_at_s;
    r.controller = sm.controller.clone();
    r.communication = sm.communication.clone();
    r.metrics = sm.metrics.clone();
    r.summary = Some(sm);
    if keep != Keep::Summary {
        r.trace = Some(out.trace);
    }
    r
}

/// `IAV_Σ = IAV(e_px) + IAV(e_pz)` [mm·s] `+ IAV(e_φ)` [mrad·s] (the scalar accuracy of the
/// transmission comparison), over the whole run.
pub fn iav_sum(m: &Metrics) -> f64 {
    1e3 * (m.iav_error[0] + m.iav_error[1] + m.iav_error[2])
}

/// The same over the rows after the window (the steady state).
pub fn iav_sum_after(m: &Metrics) -> f64 {
    1e3 * (m.iav_error_after_window[0] + m.iav_error_after_window[1] + m.iav_error_after_window[2])
}
