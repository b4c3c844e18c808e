//! `etcoop compare paper`: the paper's three-case controller comparison (docs/compare.md).
//!
//! Every run is the base scenario (`paper` or a file) with the user's `--set` overrides applied
//! first and the run's own overrides (controller kind, trigger, network) after them, so a user
//! override of a shared gain reaches AB, AUAB and the proposed law alike (fairness rule) while a
//! run that replaces the whole `[controller]` table (ET-SMC, ET-AC) is not disturbed by it. The
//! built-in files `paper-tt-ab`, `paper-et-smc`, … spell out the same runs.
//!
//! The runs are independent and run in parallel (rayon), collected in a fixed order, so
//! `comparison.json` is byte-identical for identical inputs; the wall time goes to `timing.json`.
use crate::{note, out};
use anyhow::{Context, Result};
use etcoop_report::{
    bar_chart, event_raster, figure, fmt_num, histogram, markdown_table, Panel, Series, Style,
};
use etcoop_sim::metrics::Metrics;
use etcoop_sim::summary::{Communication, Summary};
use etcoop_sim::trace::Trace;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// Drop probabilities of the packet-loss sweep.
pub const SWEEP_PROBS: [f64; 8] = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7];
/// Seeds per drop probability.
pub const SWEEP_SEEDS: u64 = 5;
/// Transient window of the "after 2 s" metrics, s (the metrics' own window).
pub const WINDOW_S: f64 = 2.0;
/// "Chatters": ET-SMC's torque sign-change rate is at least this multiple of every other
/// controller's in Case 3.
pub const CHATTER_FACTOR: f64 = 2.0;
/// "Error does not vanish": max |e_px|, |e_pz| after the window above 1 mm or |e_φ| above 1 mrad
/// (the tolerance the proposed law is held to).
pub const NONVANISHING_POS_M: f64 = 1e-3;
/// See [`NONVANISHING_POS_M`].
pub const NONVANISHING_PHI_RAD: f64 = 1e-3;

/// One run of the comparison: name (directory under `runs/`), label (tables, legends), overrides.
struct RunDef {
    name: &'static str,
    label: &'static str,
    builtin: &'static str,
    sets: Vec<String>,
}

fn s(v: &str) -> String {
    v.to_string()
}

/// The runs of the three cases, in table order.
fn run_defs() -> Vec<RunDef> {
    let tt = s(r#"trigger={kind="tt"}"#);
    vec![
        RunDef {
            name: "proposed",
            label: "proposed (ET)",
            builtin: "paper",
            sets: vec![],
        },
        RunDef {
            name: "tt-ab",
            label: "TT-AB",
            builtin: "paper-tt-ab",
            sets: vec![s("controller.kind=ab"), tt.clone()],
        },
        RunDef {
            name: "tt-auab",
            label: "TT-AUAB",
            builtin: "paper-tt-auab",
            sets: vec![s("controller.kind=auab"), tt],
        },
        RunDef {
            name: "et-ab",
            label: "ET-AB",
            builtin: "paper-et-ab",
            sets: vec![s("controller.kind=ab")],
        },
        RunDef {
            name: "et-auab",
            label: "ET-AUAB",
            builtin: "paper-et-auab",
            sets: vec![s("controller.kind=auab")],
        },
        RunDef {
            name: "proposed-drop40",
            label: "proposed, drop 0.4",
            builtin: "paper-drop40",
            sets: vec![s(r#"network={kind="bernoulli",loss_prob=0.4}"#)],
        },
        RunDef {
            name: "proposed-wlan",
            label: "proposed, 802.11b WLAN",
            builtin: "paper-wlan",
            sets: vec![s(
                r#"network={kind="wlan",loss_prob=0.0,controller_pos=[0.0,0.0],actuator_pos=[5.0,0.0],interferers=[{position=[2.5,2.0],bw_share=0.2,period=1e-3,bits=80}]}"#,
            )],
        },
        RunDef {
            name: "et-smc",
            label: "ET-SMC",
            builtin: "paper-et-smc",
            sets: vec![
                s(r#"controller={kind="et-smc"}"#),
                s(r#"trigger={kind="state-error",rho=0.1,beta=0.5,lipschitz=0.5}"#),
            ],
        },
        RunDef {
            name: "et-ac",
            label: "ET-AC",
            builtin: "paper-et-ac",
            sets: vec![
                s(r#"controller={kind="et-ac"}"#),
                s(r#"trigger={kind="switching",delta=0.1,m1=0.5,m2=2.0,level=20.0}"#),
            ],
        },
    ]
}

/// The cases: (number, title, run names; the first is the proposed law).
const CASES: [(u8, &str, &[&str]); 4] = [
    (
        1,
        "Case 1: proposed ET law vs time-triggered AB and AUAB",
        &["proposed", "tt-ab", "tt-auab"],
    ),
    (
        2,
        "Case 2: the Lyapunov rule on AB and AUAB vs the proposed; packet drop 0.4",
        &["proposed", "et-ab", "et-auab", "proposed-drop40"],
    ),
    (
        3,
        "Case 3: proposed vs ET-SMC and ET-AC",
        &["proposed", "et-smc", "et-ac"],
    ),
    (
        4,
        "Network: the proposed law over TrueTime's 802.11b WLAN (interference BWshare 0.2)",
        &["proposed", "proposed-wlan"],
    ),
];

/// Outcome of one run.
#[derive(Clone, Debug, Serialize)]
pub struct RunResult {
    /// Run name (directory `runs/<name>`).
    pub name: String,
    /// Display label.
    pub label: String,
    /// Built-in scenario that spells out the same run.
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
}

impl RunResult {
    fn ok(&self) -> bool {
        self.status == "ok"
    }
    fn available(&self) -> bool {
        self.status != "unavailable"
    }
}

/// One drop probability of the sweep.
#[derive(Clone, Debug, Serialize)]
pub struct SweepPoint {
    /// Packet-drop probability.
    pub loss_prob: f64,
    /// Seeds run.
    pub seeds: Vec<u64>,
    /// Diverged per seed.
    pub diverged: Vec<bool>,
    /// Divergence time per seed (s; null when it did not diverge).
    pub diverged_at_s: Vec<Option<f64>>,
    /// Seeds that diverged.
    pub diverged_count: usize,
    /// Mean IAV of (e_px, e_pz, e_φ) over the seeds that did not diverge.
    pub iav_error_mean: Option<[f64; 3]>,
    /// Largest max |error| after the window over the seeds that did not diverge.
    pub max_error_after_window: Option<[f64; 3]>,
    /// Mean transmissions over all seeds.
    pub transmissions_mean: f64,
    /// Mean lost frames over all seeds.
    pub lost_mean: f64,
}

/// The drop-probability sweep of the proposed law.
#[derive(Clone, Debug, Serialize)]
pub struct Sweep {
    /// Points in ascending probability.
    pub points: Vec<SweepPoint>,
    /// Largest p such that no seed diverged at any p' ≤ p (null if p = 0 already diverges).
    pub stable_up_to: Option<f64>,
    /// Largest p with no diverged seed.
    pub largest_stable: Option<f64>,
}

/// One case.
#[derive(Clone, Debug, Serialize)]
pub struct Case {
    /// 1, 2, 3.
    pub id: u8,
    /// Title.
    pub title: String,
    /// Run names, the proposed law first.
    pub runs: Vec<String>,
}

/// One claim of the paper, checked.
#[derive(Clone, Debug, Serialize)]
pub struct Claim {
    /// Short id (tests refer to it).
    pub id: String,
    /// The claim as the paper states it.
    pub claim: String,
    /// What we measured.
    pub measured: String,
    /// `holds`, `does not hold` or `undecided` (a run is unavailable).
    pub verdict: String,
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
    pub sweep: Sweep,
    /// The paper's claims.
    pub claims: Vec<Claim>,
    /// The sweep's runs (summaries written under runs/sweep/).
    #[serde(skip)]
    pub sweep_runs: Vec<RunResult>,
}

impl Comparison {
    /// A main run by name.
    pub fn run(&self, name: &str) -> Option<&RunResult> {
        self.runs.iter().find(|r| r.name == name)
    }
}

fn do_run(
    base: &str,
    user: &[String],
    name: &str,
    label: &str,
    builtin: &str,
    sets: &[String],
    keep_trace: bool,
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
    };
    let c = match etcoop_scenario::load(base, &all) {
        Ok(c) => c,
        Err(e) => {
            r.message = Some(format!("scenario did not load: {e}"));
            return r;
        }
    };
    match c.run() {
        Ok((out, _)) => {
            let sm = out.summary;
            r.status = if sm.diverged {
                "diverged".into()
            } else {
                "ok".into()
            };
            r.message = sm.divergence_reason.clone();
            r.diverged_at_s = sm.diverged_at_s;
            r.controller = sm.controller.clone();
            r.communication = sm.communication.clone();
            r.metrics = sm.metrics.clone();
            r.summary = Some(sm);
            if keep_trace {
                r.trace = Some(out.trace);
            }
        }
        Err(e) => r.message = Some(format!("run did not start: {e}")),
    }
    r
}

/// Run every case and the sweep (no files written). `progress` ticks once per run.
pub fn run_comparison_with(base: &str, sets: &[String], progress: &ProgressBar) -> Comparison {
    let defs = run_defs();
    let runs: Vec<RunResult> = defs
        .par_iter()
        .map(|d| {
            let r = do_run(base, sets, d.name, d.label, d.builtin, &d.sets, true);
            progress.inc(1);
            r
        })
        .collect();
    let jobs: Vec<(f64, u64)> = SWEEP_PROBS
        .iter()
        .flat_map(|&p| (1..=SWEEP_SEEDS).map(move |s| (p, s)))
        .collect();
    let sweep_runs: Vec<RunResult> = jobs
        .par_iter()
        .map(|&(p, seed)| {
            let own = vec![
                format!(r#"network={{kind="bernoulli",loss_prob={p}}}"#),
                format!("seed={seed}"),
            ];
            let r = do_run(
                base,
                sets,
                &format!("p{p:.1}-s{seed}"),
                "proposed",
                "paper",
                &own,
                false,
            );
            progress.inc(1);
            r
        })
        .collect();
    let sweep = aggregate_sweep(&jobs, &sweep_runs);
    let cases = CASES
        .iter()
        .map(|(id, title, names)| Case {
            id: *id,
            title: title.to_string(),
            runs: names.iter().map(|n| n.to_string()).collect(),
        })
        .collect();
    let mut c = Comparison {
        base: base.into(),
        sets: sets.to_vec(),
        window_s: WINDOW_S,
        runs,
        cases,
        sweep,
        claims: vec![],
        sweep_runs: vec![],
    };
    c.claims = claims(&c);
    c.sweep_runs = sweep_runs;
    c
}

fn aggregate_sweep(jobs: &[(f64, u64)], runs: &[RunResult]) -> Sweep {
    let mut points = Vec::new();
    for &p in &SWEEP_PROBS {
        let rs: Vec<(&(f64, u64), &RunResult)> =
            jobs.iter().zip(runs).filter(|(j, _)| j.0 == p).collect();
        let ok: Vec<&Metrics> = rs
            .iter()
            .filter(|(_, r)| r.ok())
            .filter_map(|(_, r)| r.metrics.as_ref())
            .collect();
        let n = rs.len().max(1) as f64;
        let mean3 = |f: &dyn Fn(&Metrics) -> [f64; 3]| {
            (!ok.is_empty()).then(|| {
                let mut a = [0.0; 3];
                for m in &ok {
                    let v = f(m);
                    for c in 0..3 {
                        a[c] += v[c] / ok.len() as f64;
                    }
                }
                a
            })
        };
        let max3 = (!ok.is_empty()).then(|| {
            let mut a = [0.0f64; 3];
            for m in &ok {
                for (x, v) in a.iter_mut().zip(m.max_error_after_window) {
                    *x = x.max(v);
                }
            }
            a
        });
        points.push(SweepPoint {
            loss_prob: p,
            seeds: rs.iter().map(|(j, _)| j.1).collect(),
            diverged: rs.iter().map(|(_, r)| !r.ok()).collect(),
            diverged_at_s: rs.iter().map(|(_, r)| r.diverged_at_s).collect(),
            diverged_count: rs.iter().filter(|(_, r)| !r.ok()).count(),
            iav_error_mean: mean3(&|m| m.iav_error),
            max_error_after_window: max3,
            transmissions_mean: rs
                .iter()
                .filter_map(|(_, r)| r.metrics.as_ref())
                .map(|m| m.transmissions as f64)
                .sum::<f64>()
                / n,
            lost_mean: rs
                .iter()
                .filter_map(|(_, r)| r.communication.as_ref())
                .map(|c| c.lost as f64)
                .sum::<f64>()
                / n,
        });
    }
    let stable_up_to = points
        .iter()
        .take_while(|p| p.diverged_count == 0)
        .last()
        .map(|p| p.loss_prob);
    let largest_stable = points
        .iter()
        .rev()
        .find(|p| p.diverged_count == 0)
        .map(|p| p.loss_prob);
    Sweep {
        points,
        stable_up_to,
        largest_stable,
    }
}

/// Run every case and the sweep without a visible progress bar (library-style entry point;
/// the binary itself uses [`run_comparison_with`]).
#[allow(dead_code)]
pub fn run_comparison(base: &str, sets: &[String]) -> Comparison {
    run_comparison_with(base, sets, &ProgressBar::hidden())
}

fn verdict(b: bool) -> String {
    if b { "holds" } else { "does not hold" }.into()
}

fn iav_str(m: &Metrics) -> String {
    format!(
        "({}, {}, {})",
        fmt_num(m.iav_error[0] * 1e3, 3),
        fmt_num(m.iav_error[1] * 1e3, 3),
        fmt_num(m.iav_error[2] * 1e3, 3)
    )
}

fn status_note(r: &RunResult) -> String {
    match r.status.as_str() {
        "ok" => String::new(),
        "diverged" => format!(
            " ({} diverged at t = {} s)",
            r.label,
            r.diverged_at_s.map(|t| fmt_num(t, 3)).unwrap_or_default()
        ),
        _ => format!(
            " ({} unavailable: {})",
            r.label,
            r.message.clone().unwrap_or_default()
        ),
    }
}

/// Evaluate the paper's claims on the measured numbers (never tuned to hold).
fn claims(c: &Comparison) -> Vec<Claim> {
    let mut out = Vec::new();
    let prop = c.run("proposed");
    let pm = prop.filter(|r| r.ok()).and_then(|r| r.metrics.as_ref());
    // The paper's IAV claim is about its three cases; the network case has no competitor.
    for (id, _, names) in CASES.iter().filter(|c| c.0 <= 3) {
        let mut measured = vec![format!(
            "proposed IAV (e_px, e_pz, e_φ) = {} mm·s, mm·s, mrad·s",
            pm.map(iav_str).unwrap_or("n/a".into())
        )];
        let mut holds = pm.is_some();
        let mut undecided = pm.is_none();
        for n in names.iter().filter(|n| !n.starts_with("proposed")) {
            let Some(r) = c.run(n) else { continue };
            match (r.status.as_str(), r.metrics.as_ref(), pm) {
                ("ok", Some(m), Some(p)) => {
                    let le = (0..3).all(|k| p.iav_error[k] <= m.iav_error[k]);
                    holds &= le;
                    measured.push(format!(
                        "{} {}{}",
                        r.label,
                        iav_str(m),
                        if le { "" } else { " (smaller somewhere)" }
                    ));
                }
                ("diverged", _, _) => measured.push(format!(
                    "{} diverged at t = {} s (IAV counted as infinite)",
                    r.label,
                    r.diverged_at_s.map(|t| fmt_num(t, 3)).unwrap_or_default()
                )),
                _ => {
                    undecided = true;
                    measured.push(status_note(r));
                }
            }
        }
        out.push(Claim {
            id: format!("iav-case{id}"),
            claim: format!(
                "Case {id}: the proposed law has the smallest IAV of e_px, e_pz and e_φ"
            ),
            measured: measured.join("; "),
            verdict: if undecided {
                "undecided".into()
            } else {
                verdict(holds)
            },
        });
    }
    let pn = pm.map(|m| m.transmissions);
    for n in ["et-ab", "et-auab", "et-smc", "et-ac"] {
        let Some(r) = c.run(n) else { continue };
        let (measured, v) = match (r.status.as_str(), r.metrics.as_ref(), pn) {
            ("ok", Some(m), Some(p)) => (
                format!("N = {p} (proposed) vs {} ({})", m.transmissions, r.label),
                verdict(p < m.transmissions),
            ),
            (_, m, p) => (
                format!(
                    "N = {} (proposed) vs {} ({}){}",
                    p.map(|v| v.to_string()).unwrap_or("n/a".into()),
                    m.map(|m| m.transmissions.to_string())
                        .unwrap_or("n/a".into()),
                    r.label,
                    status_note(r)
                ),
                "undecided".into(),
            ),
        };
        out.push(Claim {
            id: format!("n-{n}"),
            claim: format!("the proposed law transmits fewer times than {}", r.label),
            measured,
            verdict: v,
        });
    }
    let smc = c.run("et-smc");
    let others: Vec<&RunResult> = ["proposed", "et-ac"]
        .iter()
        .filter_map(|n| c.run(n))
        .collect();
    let (measured, v) = match smc {
        Some(r) if r.ok() && others.iter().all(|o| o.ok()) => {
            let rs = r
                .metrics
                .as_ref()
                .map(|m| m.torque_sign_change_rate)
                .unwrap_or(0.0);
            let mo = others
                .iter()
                .filter_map(|o| o.metrics.as_ref())
                .map(|m| m.torque_sign_change_rate)
                .fold(0.0, f64::max);
            (
                format!("torque sign changes ET-SMC {} /s vs at most {} /s for the proposed and ET-AC (claim: ≥ {CHATTER_FACTOR}×)", fmt_num(rs, 3), fmt_num(mo, 3)),
                verdict(rs >= CHATTER_FACTOR * mo),
            )
        }
        Some(r) => (
            format!("not comparable:{}", status_note(r)),
            "undecided".into(),
        ),
        None => ("ET-SMC not run".into(), "undecided".into()),
    };
    out.push(Claim {
        id: "smc-chatter".into(),
        claim: "ET-SMC chatters (torque sign-change rate far above the others in Case 3)".into(),
        measured,
        verdict: v,
    });
    let (measured, v) = match smc {
        Some(r) if r.ok() => {
            let m = r
                .metrics
                .as_ref()
                .map(|m| m.max_error_after_window)
                .unwrap_or_default();
            let nv = m[0].max(m[1]) > NONVANISHING_POS_M || m[2] > NONVANISHING_PHI_RAD;
            (format!("ET-SMC max |e_px|, |e_pz|, |e_φ| after {WINDOW_S} s = {} mm, {} mm, {} mrad (vanishing: ≤ 1 mm, ≤ 1 mrad)", fmt_num(m[0] * 1e3, 3), fmt_num(m[1] * 1e3, 3), fmt_num(m[2] * 1e3, 3)), verdict(nv))
        }
        Some(r) => (
            format!("not measurable:{}", status_note(r)),
            "undecided".into(),
        ),
        None => ("ET-SMC not run".into(), "undecided".into()),
    };
    out.push(Claim {
        id: "smc-error".into(),
        claim: "ET-SMC's tracking error does not converge to zero".into(),
        measured,
        verdict: v,
    });
    let d = c.run("proposed-drop40");
    let p4 = c
        .sweep
        .points
        .iter()
        .find(|p| (p.loss_prob - 0.4).abs() < 1e-9);
    let (measured, v) = match (d, p4) {
        (Some(r), Some(p)) if r.available() => (
            format!(
                "seeded run: {}; sweep at p = 0.4: {}/{} seeds diverged; stable up to p = {}",
                if r.ok() {
                    "stable".to_string()
                } else {
                    format!(
                        "diverged at t = {} s",
                        r.diverged_at_s.map(|t| fmt_num(t, 3)).unwrap_or_default()
                    )
                },
                p.diverged_count,
                p.seeds.len(),
                c.sweep
                    .stable_up_to
                    .map(|v| format!("{v:.1}"))
                    .unwrap_or("none (diverges at 0)".into())
            ),
            verdict(r.ok() && p.diverged_count == 0),
        ),
        (Some(r), _) => (status_note(r), "undecided".into()),
        _ => ("not run".into(), "undecided".into()),
    };
    out.push(Claim {
        id: "drop40-stable".into(),
        claim: "the proposed law stays stable with packet-drop probability 0.4".into(),
        measured,
        verdict: v,
    });
    out
}

fn opt(v: Option<f64>, scale: f64) -> String {
    v.map(|v| fmt_num(v * scale, 3)).unwrap_or("–".into())
}

/// The main per-case table.
fn case_table(c: &Comparison, names: &[String]) -> String {
    let h: Vec<String> = [
        "controller",
        "trigger",
        "IAV e_px [mm·s]",
        "IAV e_pz [mm·s]",
        "IAV e_φ [mrad·s]",
        "IAV τ Σ [N·m·s]",
        "N",
        "saving [%]",
        "IET min/mean/max [s]",
        "max e_px [mm]",
        "max e_pz [mm]",
        "max e_φ [mrad]",
        "F_I RMS [N]",
        "sign changes [1/s]",
        "diverged",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let mut rows = Vec::new();
    for n in names {
        let Some(r) = c.run(n) else { continue };
        let trig = r
            .communication
            .as_ref()
            .map(|c| c.trigger.clone())
            .unwrap_or_default();
        let div = match r.status.as_str() {
            "ok" => "no".to_string(),
            "diverged" => format!("yes, t = {} s", opt(r.diverged_at_s, 1.0)),
            _ => "unavailable".to_string(),
        };
        match &r.metrics {
            Some(m) => {
                let ie = &m.inter_event;
                let w = |v: f64, scale: f64| {
                    if r.ok() {
                        fmt_num(v * scale, 3)
                    } else {
                        "–".into()
                    }
                };
                rows.push(vec![
                    r.label.clone(),
                    trig,
                    fmt_num(m.iav_error[0] * 1e3, 3),
                    fmt_num(m.iav_error[1] * 1e3, 3),
                    fmt_num(m.iav_error[2] * 1e3, 3),
                    fmt_num(m.iav_torque.iter().sum(), 4),
                    m.transmissions.to_string(),
                    w(m.bandwidth_saving, 100.0),
                    format!(
                        "{}/{}/{}",
                        fmt_num(ie.min_s, 2),
                        fmt_num(ie.mean_s, 3),
                        fmt_num(ie.max_s, 2)
                    ),
                    w(m.max_error_after_window[0], 1e3),
                    w(m.max_error_after_window[1], 1e3),
                    w(m.max_error_after_window[2], 1e3),
                    w(m.internal_force_rms_after_window, 1.0),
                    fmt_num(m.torque_sign_change_rate, 3),
                    div,
                ]);
            }
            None => rows.push(vec![
                r.label.clone(),
                trig,
                String::new(),
                String::new(),
                String::new(),
                String::new(),
                String::new(),
                String::new(),
                String::new(),
                String::new(),
                String::new(),
                String::new(),
                String::new(),
                String::new(),
                format!("{div}: {}", r.message.clone().unwrap_or_default()),
            ]),
        }
    }
    markdown_table(&h, &rows)
}

/// The comparison report in Markdown.
/// Channel statistics of each run (from `summary.network`): frames, losses, retries,
/// collisions, delays, utilisation and bits on the medium.
fn network_table(c: &Comparison) -> String {
    let h: Vec<String> = [
        "controller",
        "channel",
        "sent",
        "delivered",
        "lost",
        "retries",
        "collisions",
        "delay min/mean/p99/max [ms]",
        "utilisation",
        "bits on medium",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let num = |v: &serde_json::Value, k: &str| v.get(k).and_then(|x| x.as_f64()).unwrap_or(0.0);
    let rows: Vec<Vec<String>> = c
        .runs
        .iter()
        .filter_map(|r| {
            let s = r.summary.as_ref()?;
            let n = s.network.as_ref()?;
            let d = n.get("delay").cloned().unwrap_or_default();
            let chan = s
                .communication
                .as_ref()
                .map(|c| c.channel.clone())
                .unwrap_or_default();
            Some(vec![
                r.label.clone(),
                chan,
                format!("{}", num(n, "frames_sent")),
                format!("{}", num(n, "delivered")),
                format!("{}", num(n, "lost")),
                format!("{}", num(n, "retries")),
                format!("{}", num(n, "collisions")),
                format!(
                    "{}/{}/{}/{}",
                    fmt_num(1e3 * num(&d, "min"), 3),
                    fmt_num(1e3 * num(&d, "mean"), 3),
                    fmt_num(1e3 * num(&d, "p99"), 3),
                    fmt_num(1e3 * num(&d, "max"), 3)
                ),
                fmt_num(num(n, "utilisation"), 3),
                format!("{}", num(n, "bits_sent")),
            ])
        })
        .collect();
    format!(
        "\n## Network statistics (controller→actuator channel)\n\n{}",
        markdown_table(&h, &rows)
    )
}

pub fn markdown(c: &Comparison) -> String {
    let mut md = String::new();
    md.push_str(&format!(
        "# Controller comparison (`etcoop compare {}`{})\n\n",
        c.base,
        c.sets
            .iter()
            .map(|s| format!(" --set {s}"))
            .collect::<String>()
    ));
    md.push_str(&format!(
        "Metrics as in docs/outputs.md: IAV over the whole 6.28 s run (paper Eq. 38); max errors and the internal-force RMS over t ≥ {} s; \
         N = transmissions (TT: N = 628); saving = 1 − N/628; IET = inter-event times; sign changes = torque-increment sign changes per joint per second \
         (chattering). A diverged run's metrics cover the time before it diverged. Figures: `*.png` next to this file; per-run trace.csv and summary.json under `runs/`.\n\n",
        fmt_num(c.window_s, 2)
    ));
    for case in &c.cases {
        md.push_str(&format!("## {}\n\n", case.title));
        md.push_str(&case_table(c, &case.runs));
        md.push('\n');
    }
    md.push_str("## IAV of the joint torques [N·m·s]\n\n");
    let mut h = vec!["controller".to_string()];
    let nj = c
        .runs
        .iter()
        .filter_map(|r| r.metrics.as_ref())
        .map(|m| m.iav_torque.len())
        .max()
        .unwrap_or(0);
    h.extend((0..nj).map(|j| format!("τ{},{}", j / 3 + 1, j % 3 + 1)));
    let rows: Vec<Vec<String>> = c
        .runs
        .iter()
        .filter_map(|r| r.metrics.as_ref().map(|m| (r, m)))
        .map(|(r, m)| {
            std::iter::once(r.label.clone())
                .chain(m.iav_torque.iter().map(|v| fmt_num(*v, 3)))
                .collect()
        })
        .collect();
    md.push_str(&markdown_table(&h, &rows));
    md.push_str(&network_table(c));
    md.push_str(&format!(
        "\n## Packet-drop sweep (proposed law, Bernoulli loss, {} seeds per p)\n\n",
        SWEEP_SEEDS
    ));
    let h: Vec<String> = [
        "p",
        "diverged seeds",
        "first divergence [s]",
        "IAV e_px [mm·s]",
        "IAV e_pz [mm·s]",
        "IAV e_φ [mrad·s]",
        "max e_px [mm]",
        "max e_pz [mm]",
        "max e_φ [mrad]",
        "N (mean)",
        "lost (mean)",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let rows: Vec<Vec<String>> = c
        .sweep
        .points
        .iter()
        .map(|p| {
            let first = p
                .diverged_at_s
                .iter()
                .flatten()
                .cloned()
                .fold(f64::INFINITY, f64::min);
            let g = |a: Option<[f64; 3]>, k: usize| opt(a.map(|a| a[k]), 1e3);
            vec![
                format!("{:.1}", p.loss_prob),
                format!("{}/{}", p.diverged_count, p.seeds.len()),
                if first.is_finite() {
                    fmt_num(first, 3)
                } else {
                    "–".into()
                },
                g(p.iav_error_mean, 0),
                g(p.iav_error_mean, 1),
                g(p.iav_error_mean, 2),
                g(p.max_error_after_window, 0),
                g(p.max_error_after_window, 1),
                g(p.max_error_after_window, 2),
                fmt_num(p.transmissions_mean, 4),
                fmt_num(p.lost_mean, 4),
            ]
        })
        .collect();
    md.push_str(&markdown_table(&h, &rows));
    md.push_str(&format!(
        "\nStability boundary: no seed diverges for every p ≤ {} (largest p with no diverged seed: {}). IAV and max errors are over the seeds that did not diverge.\n",
        c.sweep.stable_up_to.map(|v| format!("{v:.1}")).unwrap_or("– (diverges at p = 0)".into()),
        c.sweep.largest_stable.map(|v| format!("{v:.1}")).unwrap_or("–".into())
    ));
    md.push_str("\n## The paper's claims\n\nMeasured on the runs above; the thresholds are fixed in docs/compare.md, nothing is tuned to make a claim hold.\n\n");
    let h: Vec<String> = ["claim", "measured", "verdict"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let rows: Vec<Vec<String>> = c
        .claims
        .iter()
        .map(|k| {
            vec![
                format!("{} (`{}`)", k.claim, k.id),
                k.measured.clone(),
                k.verdict.clone(),
            ]
        })
        .collect();
    md.push_str(&markdown_table(&h, &rows));
    md
}

/// Figure size, px.
const SIZE: (u32, u32) = (1500, 1000);

struct Cols {
    label: String,
    t: Vec<f64>,
    c: std::collections::BTreeMap<String, Vec<f64>>,
}

fn cols_of(r: &RunResult) -> Option<Cols> {
    let tr = r.trace.as_ref()?;
    let mut c = std::collections::BTreeMap::new();
    for n in &tr.names {
        let mut v = tr.column(n).unwrap_or_default();
        if n.starts_with("ep") {
            v.iter_mut().for_each(|x| *x *= 1e3);
        }
        c.insert(n.clone(), v);
    }
    Some(Cols {
        label: r.label.clone(),
        t: tr.column("t").unwrap_or_default(),
        c,
    })
}

fn events(cl: &Cols) -> Vec<f64> {
    let s = cl.c.get("sent").cloned().unwrap_or_default();
    cl.t.iter()
        .zip(&s)
        .filter(|(_, s)| **s > 0.5)
        .map(|(t, _)| *t)
        .collect()
}

fn applied(cl: &Cols) -> Vec<f64> {
    let s = cl.c.get("held_seq").cloned().unwrap_or_default();
    (1..s.len())
        .filter(|&i| s[i] != s[i - 1])
        .map(|i| cl.t[i])
        .chain(cl.t.first().copied())
        .collect()
}

/// End of the longest trace of a set, s.
fn t_end(set: &[Cols]) -> f64 {
    set.iter()
        .filter_map(|c| c.t.last().copied())
        .fold(0.0, f64::max)
        .max(0.01)
}

fn empty() -> &'static [f64] {
    &[]
}

fn get<'a>(cl: &'a Cols, n: &str) -> &'a [f64] {
    cl.c.get(n).map(|v| v.as_slice()).unwrap_or(empty())
}

fn path_panel<'a>(set: &'a [Cols], title: &str) -> Panel<'a> {
    let mut p = Panel::new(title, "p_x [m]", "p_z [m]").equal_aspect(true);
    // Controllers first, so each keeps the colour it has in the error, force and torque panels.
    for cl in set {
        p = p.with(Series::line(cl.label.clone(), get(cl, "px"), get(cl, "pz")));
    }
    if let Some(f) = set.first() {
        p = p.with(Series::new(
            "desired",
            get(f, "pxd"),
            get(f, "pzd"),
            Style::Dashed,
        ));
    }
    p
}

fn err_panels<'a>(set: &'a [Cols]) -> Vec<Panel<'a>> {
    [
        ("epx", "e_px [mm]"),
        ("epz", "e_pz [mm]"),
        ("ephi", "e_φ [mrad]"),
    ]
    .iter()
    .map(|(c, y)| {
        set.iter().fold(
            Panel::new(
                format!("{} vs time", &y[..y.find(' ').unwrap_or(y.len())]),
                "t [s]",
                *y,
            ),
            |p, cl| p.with(Series::line(cl.label.clone(), &cl.t, get(cl, c))),
        )
    })
    .collect()
}

type Job<'a> = Box<dyn Fn() -> Result<()> + Send + Sync + 'a>;

fn fig_jobs<'a>(
    c: &'a Comparison,
    cases: &'a [(u8, Vec<Cols>)],
    drop: &'a [Cols],
    out: &'a Path,
) -> Vec<Job<'a>> {
    let mut jobs: Vec<Job<'a>> = Vec::new();
    for (id, set) in cases {
        let id = *id;
        jobs.push(Box::new(move || {
            let f = out.join(format!("case{id}_path.png"));
            figure(
                &f,
                &format!("Case {id}: object path vs desired (x–z plane)"),
                &[path_panel(set, "")],
                1,
                1,
                (1200, 1000),
            )?;
            Ok(())
        }));
        jobs.push(Box::new(move || {
            figure(
                &out.join(format!("case{id}_errors.png")),
                &format!("Case {id}: object tracking errors"),
                &err_panels(set),
                3,
                1,
                (1400, 1200),
            )?;
            Ok(())
        }));
        jobs.push(Box::new(move || {
            let mut ps = Vec::new();
            for a in 1..=2 {
                for (s, y) in [("x", "F_I,x [N]"), ("z", "F_I,z [N]"), ("m", "F_I,μ [N m]")] {
                    let n = format!("FI{a}_{s}");
                    ps.push(
                        set.iter()
                            .fold(Panel::new(format!("arm {a}: {y}"), "t [s]", y), |p, cl| {
                                p.with(Series::line(cl.label.clone(), &cl.t, get(cl, &n)))
                            }),
                    );
                }
            }
            figure(
                &out.join(format!("case{id}_internal_forces.png")),
                &format!("Case {id}: internal forces of each arm"),
                &ps,
                2,
                3,
                SIZE,
            )?;
            Ok(())
        }));
        jobs.push(Box::new(move || {
            let mut ps = Vec::new();
            for a in 1..=2 {
                for j in 1..=3 {
                    let n = format!("tau{a}_{j}");
                    ps.push(set.iter().fold(
                        Panel::new(format!("arm {a}, joint {j}"), "t [s]", "τ [N m]"),
                        |p, cl| {
                            p.with(Series::new(
                                cl.label.clone(),
                                &cl.t,
                                get(cl, &n),
                                Style::Step,
                            ))
                        },
                    ));
                }
            }
            figure(
                &out.join(format!("case{id}_torques.png")),
                &format!("Case {id}: applied joint torques (held)"),
                &ps,
                2,
                3,
                SIZE,
            )?;
            Ok(())
        }));
        jobs.push(Box::new(move || {
            let iets: Vec<(String, Vec<f64>)> = set
                .iter()
                .filter(|cl| !cl.label.starts_with("TT"))
                .map(|cl| {
                    (
                        cl.label.clone(),
                        events(cl).windows(2).map(|w| w[1] - w[0]).collect(),
                    )
                })
                .collect();
            let sets: Vec<(String, &[f64])> = iets
                .iter()
                .map(|(l, v)| (l.clone(), v.as_slice()))
                .collect();
            histogram(
                &out.join(format!("case{id}_inter_event.png")),
                &format!("Case {id}: inter-event times (event-triggered runs)"),
                "inter-event time [s]",
                &sets,
                20,
                (1200, 800),
            )?;
            Ok(())
        }));
        jobs.push(Box::new(move || {
            let ev: Vec<(String, Vec<f64>)> = set
                .iter()
                .map(|cl| (cl.label.clone(), events(cl)))
                .collect();
            let rows: Vec<(String, &[f64])> = ev
                .iter()
                .map(|(l, v)| (format!("{l} (N = {})", v.len()), v.as_slice()))
                .collect();
            event_raster(
                &out.join(format!("case{id}_events.png")),
                &format!("Case {id}: triggering instants"),
                &rows,
                t_end(set),
                (1400, 600),
            )?;
            Ok(())
        }));
    }
    jobs.push(Box::new(move || {
        let mut ps = vec![path_panel(drop, "object path vs desired")];
        ps.extend(err_panels(drop));
        figure(
            &out.join("packet_loss.png"),
            "Case 2: proposed law, ideal channel vs Bernoulli packet drop 0.4",
            &ps,
            2,
            2,
            (1500, 1200),
        )?;
        let ev: Vec<(String, Vec<f64>)> = drop
            .iter()
            .flat_map(|cl| {
                [
                    (format!("{}: sent", cl.label), events(cl)),
                    (format!("{}: applied", cl.label), applied(cl)),
                ]
            })
            .collect();
        let rows: Vec<(String, &[f64])> = ev
            .iter()
            .map(|(l, v)| (format!("{l} ({})", v.len()), v.as_slice()))
            .collect();
        event_raster(
            &out.join("packet_loss_events.png"),
            "Case 2: transmissions and applied commands, ideal vs drop 0.4",
            &rows,
            t_end(drop),
            (1400, 600),
        )?;
        Ok(())
    }));
    let bars: Vec<&RunResult> = c.runs.iter().filter(|r| r.metrics.is_some()).collect();
    let cats: Vec<String> = bars
        .iter()
        .map(|r| {
            if r.ok() {
                r.label.clone()
            } else {
                format!("{} (div.)", r.label)
            }
        })
        .collect();
    let m = |f: &dyn Fn(&Metrics) -> f64| -> Vec<f64> {
        bars.iter()
            .map(|r| f(r.metrics.as_ref().unwrap()))
            .collect()
    };
    let iav_e: Vec<(String, Vec<f64>)> = vec![
        ("e_px [mm·s]".into(), m(&|m| m.iav_error[0] * 1e3)),
        ("e_pz [mm·s]".into(), m(&|m| m.iav_error[1] * 1e3)),
        ("e_φ [mrad·s]".into(), m(&|m| m.iav_error[2] * 1e3)),
    ];
    let nj = bars
        .iter()
        .map(|r| r.metrics.as_ref().unwrap().iav_torque.len())
        .max()
        .unwrap_or(0);
    let iav_t: Vec<(String, Vec<f64>)> = (0..nj)
        .map(|j| {
            (
                format!("τ{},{}", j / 3 + 1, j % 3 + 1),
                m(&|m| m.iav_torque.get(j).copied().unwrap_or(0.0)),
            )
        })
        .collect();
    let n = vec![("N".to_string(), m(&|m| m.transmissions as f64))];
    let bw = vec![("kbit/s".to_string(), m(&|m| m.bits_per_second / 1e3))];
    jobs.push(Box::new(move || {
        bar_chart(
            &out.join("iav_errors.png"),
            "IAV of the tracking errors (log scale)",
            "IAV [mm·s], [mrad·s]",
            &cats,
            &iav_e,
            true,
            (1500, 800),
        )?;
        bar_chart(
            &out.join("iav_torques.png"),
            "IAV of the joint torques",
            "IAV [N m s]",
            &cats,
            &iav_t,
            false,
            (1500, 800),
        )?;
        bar_chart(
            &out.join("transmissions.png"),
            "Transmissions N (TT: 628)",
            "N",
            &cats,
            &n,
            false,
            (1500, 800),
        )?;
        bar_chart(
            &out.join("bandwidth.png"),
            "Control-channel bandwidth",
            "payload [kbit/s]",
            &cats,
            &bw,
            false,
            (1500, 800),
        )?;
        Ok(())
    }));
    jobs.push(Box::new(move || {
        let pts = &c.sweep.points;
        let x: Vec<f64> = pts.iter().map(|p| p.loss_prob).collect();
        let frac: Vec<f64> = pts
            .iter()
            .map(|p| p.diverged_count as f64 / p.seeds.len().max(1) as f64)
            .collect();
        let iav: Vec<f64> = pts
            .iter()
            .map(|p| p.iav_error_mean.map(|a| a[0] * 1e3).unwrap_or(f64::NAN))
            .collect();
        let mx: Vec<f64> = pts
            .iter()
            .map(|p| {
                p.max_error_after_window
                    .map(|a| a[0].max(a[1]) * 1e3)
                    .unwrap_or(f64::NAN)
            })
            .collect();
        let ps = vec![
            Panel::new(
                "share of seeds that diverged",
                "packet-drop probability p",
                "diverged / seeds",
            )
            .with(Series::line("diverged", &x, &frac))
            .with(Series::new("", &x, &frac, Style::Points)),
            Panel::new(
                "non-diverged seeds: IAV e_px (mean), max |e_p| after 2 s (worst)",
                "packet-drop probability p",
                "[mm·s], [mm]",
            )
            .with(Series::line("IAV e_px [mm·s]", &x, &iav))
            .with(Series::line("max |e_p| [mm]", &x, &mx)),
        ];
        figure(
            &out.join("drop_sweep.png"),
            "Proposed law under Bernoulli packet drop",
            &ps,
            1,
            2,
            (1500, 650),
        )?;
        Ok(())
    }));
    jobs
}

/// Write comparison.md, comparison.json, the figures and runs/ into `out`. Every file is
/// renamed into place when complete; the `runs/<name>/` files of a run that produced nothing
/// this time are removed (no stale result of an earlier comparison is left beside new ones).
pub fn write_outputs(c: &Comparison, out: &Path, progress: &ProgressBar) -> Result<()> {
    out::create_dir(out)?;
    for r in c.runs.iter().chain(&c.sweep_runs) {
        let dir = if r.trace.is_some() || c.runs.iter().any(|m| m.name == r.name) {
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
    out::write(&out.join("comparison.md"), markdown(c))?;
    let cases: Vec<(u8, Vec<Cols>)> = c
        .cases
        .iter()
        .map(|k| {
            (
                k.id,
                k.runs
                    .iter()
                    .filter(|n| n.as_str() != "proposed-drop40")
                    .filter_map(|n| c.run(n))
                    .filter_map(cols_of)
                    .collect(),
            )
        })
        .collect();
    let drop: Vec<Cols> = ["proposed", "proposed-drop40"]
        .iter()
        .filter_map(|n| c.run(n))
        .filter_map(cols_of)
        .collect();
    // Figures are drawn into a staging directory, then each is renamed into place.
    let stage = out.join(format!(".figures.tmp-{}", std::process::id()));
    out::create_dir(&stage)?;
    let jobs = fig_jobs(c, &cases, &drop, &stage);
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

/// Load every run of the comparison (main runs and sweep) without running it: a bad base
/// scenario or `--set` is an input error (exit 2) before anything runs or is written.
pub fn validate(base: &str, sets: &[String]) -> Result<()> {
    let mut all: Vec<(String, Vec<String>)> = run_defs()
        .into_iter()
        .map(|d| (d.name.to_string(), d.sets))
        .collect();
    for &p in &SWEEP_PROBS {
        all.push((
            format!("sweep p = {p}"),
            vec![format!(r#"network={{kind="bernoulli",loss_prob={p}}}"#)],
        ));
    }
    for (name, own) in all {
        let mut s = sets.to_vec();
        s.extend(own);
        etcoop_scenario::load(base, &s).with_context(|| format!("compare run `{name}`"))?;
    }
    Ok(())
}

/// Number of figure jobs (progress bar length).
const FIG_JOBS: u64 = 3 * 6 + 3;

/// `etcoop compare`.
pub fn command(base: &str, out: &Path, sets: &[String]) -> Result<std::process::ExitCode> {
    let t0 = Instant::now();
    validate(base, sets)?;
    let total = run_defs().len() as u64 + SWEEP_PROBS.len() as u64 * SWEEP_SEEDS + FIG_JOBS;
    let pb = ProgressBar::new(total);
    pb.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    pb.set_message("runs");
    let c = run_comparison_with(base, sets, &pb);
    pb.set_message("figures");
    write_outputs(&c, out, &pb)?;
    pb.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    out::write(
        &out.join("timing.json"),
        serde_json::to_string_pretty(&serde_json::json!({ "wall_time_s": wall }))? + "\n",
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
        note!("claim {:<14} {}", k.id, k.verdict);
    }
    note!(
        "compare {base}: {} runs + {} sweep runs -> {} in {wall:.2} s",
        c.runs.len(),
        c.sweep_runs.len(),
        out.display()
    );
    Ok(std::process::ExitCode::SUCCESS)
}
