//! `etcoop compare paper-3d`: the paper's 3-D validation (its Figs 18–20, V-REP) re-done on two
//! engines — the exact spatial plant and rapier — with the proposed 3-D ET law (issue 9).
//!
//! Runs (base `paper-3d` + the user's `--set`s + the run's own, as in the planar study): the
//! default (full mode, 0.05 s sampling, payload unknown and adapted), its time-triggered
//! counterpart, adaptation off, the payload known, wrist-servo mode and 0.01 s sampling on the
//! exact plant; the default and adaptation off on rapier. Per run, beside the planar metrics
//! (`summary.json`), the 3-D quantities of [`Spatial`]: the error in the fourth coordinate (the
//! roll ϱ about the bar's axis, regulated to 0), the out-of-plane drift, and the RMS of the whole
//! internal wrench after the window. The claims are [`Check`]s (data) evaluated on the runs: the
//! issue's targets, the paper's figures (on rapier, the V-REP analogue), both engines' internal
//! wrenches and whether adaptation helps. Nothing in a verdict is fixed but its bound.
use crate::claim::{evaluate_all, Check, Claim, Cond, Quantity};
use crate::figure::{
    both, cols_of, difference, draw_all, err_panels, events, gaps, get, inter_event_figure,
    is_reference, run_line, sample_time, t_end, Cols,
};
use crate::run::{Keep, RunDef, RunResult};
use crate::table::{claims_table, finished, run_table, status, Column};
use crate::{Result, Study};
use etcoop_report::{bar_chart, event_raster, figure, fmt_num, markdown_table, Panel, Series};
use etcoop_sim::trace::Trace;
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

/// Issue 9's targets on the exact plant: max error after 2 s (m, rad).
pub const TARGET_ERROR: f64 = 1e-3;
/// … on rapier.
pub const TARGET_ERROR_RAPIER: f64 = 2e-3;
/// … saving against TT (both engines).
pub const TARGET_SAVING: f64 = 0.8;
/// … mean inter-event time, s (both engines).
pub const TARGET_MEAN_IET_S: f64 = 0.25;
/// … internal-force RMS after 2 s, N (both engines).
pub const TARGET_FI_N: f64 = 1.0;
/// "Adaptation helps": with the payload estimate frozen, the max error after 2 s in each
/// controlled coordinate is at least this multiple of the adaptive run's (the factor of the
/// planar study's `adaptation-matters`).
pub const ADAPTATION_FACTOR: f64 = 2.0;

/// A run of the study, as data: the run itself and what it is (table columns).
#[derive(Clone, Debug)]
struct Def {
    name: &'static str,
    label: &'static str,
    sets: &'static [&'static str],
    engine: &'static str,
}

const RAPIER: &str = r#"plant.engine="rapier""#;
const TT: &str = r#"trigger={kind="tt"}"#;
const NO_ADAPT: &str = "controller.adaptation.payload=0";

/// The runs, in table order (exact plant first, then rapier).
const DEFS: [Def; 8] = [
    Def {
        name: "proposed",
        label: "proposed (ET), exact",
        sets: &[],
        engine: "exact",
    },
    Def {
        name: "tt",
        label: "TT, exact",
        sets: &[TT],
        engine: "exact",
    },
    Def {
        name: "adaptation-off",
        label: "adaptation off, exact",
        sets: &[NO_ADAPT],
        engine: "exact",
    },
    Def {
        name: "payload-known",
        label: "payload known, exact",
        sets: &["belief.object_mass=1", "belief.object_inertia=1"],
        engine: "exact",
    },
    Def {
        name: "wrist-servo",
        label: "wrist-servo mode, exact",
        sets: &[r#"controller.mode="wrist-servo""#],
        engine: "exact",
    },
    Def {
        name: "dt0.01",
        label: "0.01 s sampling, exact",
        sets: &["sample_time=0.01"],
        engine: "exact",
    },
    Def {
        name: "rapier",
        label: "proposed (ET), rapier",
        sets: &[RAPIER],
        engine: "rapier",
    },
    Def {
        name: "rapier-adaptation-off",
        label: "adaptation off, rapier",
        sets: &[RAPIER, NO_ADAPT],
        engine: "rapier",
    },
];

/// The 3-D quantities of one run, from its trace (after the window unless named otherwise).
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct Spatial {
    /// Run name.
    pub name: String,
    /// Engine (`exact`, `rapier`).
    pub engine: String,
    /// Controller sampling period, s.
    pub sample_time_s: f64,
    /// Max |e| of p_x, p_z (m), pitch φ and roll ϱ (rad) after the window.
    pub max_error_after_window: [f64; 4],
    /// IAV of the same over the whole run (m·s, rad·s).
    pub iav_error: [f64; 4],
    /// Max |p_y| after the window (out of the x–z plane), m.
    pub max_py_after_window_m: f64,
    /// RMS over both arms and samples after the window of the internal force (x, y, z), N.
    pub internal_force_rms_after_window: f64,
    /// The same of the internal moment (x, y, z), N·m.
    pub internal_moment_rms_after_window: f64,
}

/// The roll ϱ about the object's own x axis, from `R_o = R_y(−φ) R_x(ϱ)` (docs/theory.md §12):
/// `ϱ = atan2(R_zy, R_zz)`.
pub fn roll_of_quaternion(q: [f64; 4]) -> f64 {
    let r = etcoop_model::spatial::se3::quat_to_rotation(q);
    r[(2, 1)].atan2(r[(2, 2)])
}

/// The roll column of a spatial trace (`None`: not a spatial trace).
fn roll_column(tr: &Trace) -> Option<Vec<f64>> {
    let c = ["quat_w", "quat_x", "quat_y", "quat_z"].map(|n| tr.col_index(n));
    let c = [c[0]?, c[1]?, c[2]?, c[3]?];
    Some(
        (0..tr.nrows())
            .map(|r| {
                let row = tr.row(r);
                roll_of_quaternion(c.map(|i| row[i]))
            })
            .collect(),
    )
}

/// The 3-D quantities of a run with a spatial trace.
pub fn spatial(r: &RunResult, engine: &str) -> Option<Spatial> {
    let tr = r.trace.as_ref()?;
    let m = r.metrics.as_ref()?;
    let dt = r.summary.as_ref().map(|s| s.sample_time_s)?;
    let window = m.window_s;
    let t = tr.column("t")?;
    let roll = roll_column(tr)?;
    let err: Vec<Vec<f64>> = ["epx", "epz", "ephi"]
        .iter()
        .map(|c| tr.column(c))
        .collect::<Option<Vec<_>>>()?
        .into_iter()
        .chain([roll.iter().map(|v| -v).collect()])
        .collect();
    let py = tr.column("py")?;
    let fi = |s: &[&str]| -> Vec<usize> {
        (1..=2)
            .flat_map(|a| s.iter().map(move |c| format!("FI{a}_{c}")))
            .filter_map(|n| tr.col_index(&n))
            .collect()
    };
    let (force, moment) = (fi(&["x", "y", "z"]), fi(&["mx", "my", "mz"]));
    let mut s = Spatial {
        name: r.name.clone(),
        engine: engine.into(),
        sample_time_s: dt,
        ..Default::default()
    };
    let (mut f2, mut m2, mut nf, mut nm) = (0.0, 0.0, 0usize, 0usize);
    for (i, &ti) in t.iter().enumerate() {
        let after = ti >= window - 1e-12;
        for k in 0..4 {
            let e = err[k][i].abs();
            s.iav_error[k] += e * dt;
            if after {
                s.max_error_after_window[k] = s.max_error_after_window[k].max(e);
            }
        }
        if after {
            s.max_py_after_window_m = s.max_py_after_window_m.max(py[i].abs());
            let row = tr.row(i);
            f2 += force.iter().map(|&c| row[c] * row[c]).sum::<f64>();
            m2 += moment.iter().map(|&c| row[c] * row[c]).sum::<f64>();
            nf += force.len();
            nm += moment.len();
        }
    }
    s.internal_force_rms_after_window = if nf > 0 { (f2 / nf as f64).sqrt() } else { 0.0 };
    s.internal_moment_rms_after_window = if nm > 0 { (m2 / nm as f64).sqrt() } else { 0.0 };
    Some(s)
}

fn engine_of(name: &str) -> &'static str {
    DEFS.iter()
        .find(|d| d.name == name)
        .map(|d| d.engine)
        .unwrap_or("exact")
}

fn sp(r: &RunResult) -> Option<Spatial> {
    spatial(r, engine_of(&r.name))
}

fn err_k(r: &RunResult, k: usize) -> Option<f64> {
    sp(r).map(|s| s.max_error_after_window[k])
}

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
    /// A run by name.
    pub fn run(&self, name: &str) -> Option<&RunResult> {
        self.runs.iter().find(|r| r.name == name)
    }
    fn spatial_of(&self, name: &str) -> Option<&Spatial> {
        self.spatial.iter().flatten().find(|s| s.name == name)
    }
}

const E_PX: Quantity = Quantity {
    name: "max |e_px| after 2 s",
    unit: "mm",
    scale: 1e3,
    digits: 3,
    get: |r| err_k(r, 0),
};
const E_PZ: Quantity = Quantity {
    name: "max |e_pz| after 2 s",
    unit: "mm",
    scale: 1e3,
    digits: 3,
    get: |r| err_k(r, 1),
};
const E_PITCH: Quantity = Quantity {
    name: "max |e_φ| after 2 s",
    unit: "mrad",
    scale: 1e3,
    digits: 3,
    get: |r| err_k(r, 2),
};
const E_ROLL: Quantity = Quantity {
    name: "max |e_ϱ| after 2 s",
    unit: "mrad",
    scale: 1e3,
    digits: 3,
    get: |r| err_k(r, 3),
};
const SAVING: Quantity = Quantity {
    name: "saving vs TT",
    unit: "%",
    scale: 100.0,
    digits: 3,
    get: |r| r.metrics.as_ref().map(|m| m.bandwidth_saving),
};
const MEAN_IET: Quantity = Quantity {
    name: "mean inter-event time",
    unit: "s",
    scale: 1.0,
    digits: 3,
    get: |r| r.metrics.as_ref().map(|m| m.inter_event.mean_s),
};
const FI_RMS: Quantity = Quantity {
    name: "internal-force RMS after 2 s",
    unit: "N",
    scale: 1.0,
    digits: 3,
    get: |r| sp(r).map(|s| s.internal_force_rms_after_window),
};

fn errors_within(run: &str, pos: f64, ang: f64, roll: bool) -> Vec<Cond> {
    let mut c = vec![
        Cond::at_most(run, E_PX, pos),
        Cond::at_most(run, E_PZ, pos),
        Cond::at_most(run, E_PITCH, ang),
    ];
    if roll {
        c.push(Cond::at_most(run, E_ROLL, ang));
    }
    c
}

/// The claims as data (evaluated by [`Check::evaluate`] on the runs).
pub fn checks() -> Vec<Check> {
    let i9 = "issue 9";
    let mut v = vec![
        Check::new(
            "errors",
            i9,
            "exact plant, default run: max |e_px|, |e_pz| ≤ 1 mm, |e_φ|, |e_ϱ| ≤ 1 mrad after 2 s",
            errors_within("proposed", TARGET_ERROR, TARGET_ERROR, true),
        ),
        Check::new(
            "saving",
            i9,
            "exact plant, default run: bandwidth saving vs TT ≥ 80 %",
            vec![Cond::at_least("proposed", SAVING, TARGET_SAVING)],
        ),
        Check::new(
            "inter-event",
            i9,
            "exact plant, default run: mean inter-event time ≥ 0.25 s",
            vec![Cond::at_least("proposed", MEAN_IET, TARGET_MEAN_IET_S)],
        ),
        Check::new(
            "rapier-errors",
            i9,
            "rapier, default run: max |e_px|, |e_pz| ≤ 2 mm, |e_φ|, |e_ϱ| ≤ 2 mrad after 2 s",
            errors_within("rapier", TARGET_ERROR_RAPIER, TARGET_ERROR_RAPIER, true),
        ),
        Check::new(
            "rapier-saving",
            i9,
            "rapier, default run: bandwidth saving vs TT ≥ 80 %",
            vec![Cond::at_least("rapier", SAVING, TARGET_SAVING)],
        ),
        Check::new(
            "rapier-inter-event",
            i9,
            "rapier, default run: mean inter-event time ≥ 0.25 s",
            vec![Cond::at_least("rapier", MEAN_IET, TARGET_MEAN_IET_S)],
        ),
        Check::new(
            "internal-wrench",
            i9,
            "internal-force RMS (x, y, z, both arms) after 2 s ≤ 1 N on both engines",
            vec![
                Cond::at_most("proposed", FI_RMS, TARGET_FI_N),
                Cond::at_most("rapier", FI_RMS, TARGET_FI_N),
            ],
        ),
    ];
    for (id, on, off, engine) in [
        (
            "adaptation-helps",
            "proposed",
            "adaptation-off",
            "exact plant",
        ),
        (
            "rapier-adaptation-helps",
            "rapier",
            "rapier-adaptation-off",
            "rapier",
        ),
    ] {
        v.push(Check::new(
            id,
            i9,
            &format!(
                "{engine}, payload unknown: with its adaptation off (controller.adaptation.payload = 0) the max error after 2 s in each of p_x, p_z, φ is ≥ 2× the adaptive run's"
            ),
            [E_PX, E_PZ, E_PITCH]
                .into_iter()
                .map(|q| Cond::ratio_at_least(off, on, q, ADAPTATION_FACTOR))
                .collect(),
        ));
    }
    // The paper's figures, on rapier (the analogue of its V-REP run).
    v.extend([
        Check::new(
            "paper-errors",
            "paper",
            "errors in x, z and orientation within 1 mm (orientation: 1 mrad), on rapier",
            errors_within("rapier", PAPER.max_error_m, PAPER.max_error_m, false),
        ),
        Check::new(
            "paper-inter-event",
            "paper",
            "mean inter-event time 0.21 s (ours ≥ 0.21 s), on rapier",
            vec![Cond::at_least("rapier", MEAN_IET, PAPER.mean_inter_event_s)],
        ),
        Check::new(
            "paper-saving",
            "paper",
            "about 75 % bandwidth saving against TT (ours ≥ 75 %), on rapier",
            vec![Cond::at_least("rapier", SAVING, PAPER.saving)],
        ),
    ]);
    v
}

/// The 3-D validation study (`etcoop compare paper-3d`).
#[derive(Clone, Copy, Debug, Default)]
pub struct Paper3dStudy;

/// Figure jobs (progress).
const FIGURES: u64 = 8;

impl Study for Paper3dStudy {
    type Output = Study3d;

    fn name(&self) -> &'static str {
        "paper-3d"
    }

    fn runs(&self) -> Vec<RunDef> {
        DEFS.iter()
            .map(|d| RunDef::new(d.name, d.label, d.sets).keep(Keep::Trace))
            .collect()
    }

    fn assemble(&self, base: &str, sets: &[String], runs: Vec<RunResult>) -> Study3d {
        let spatial = runs.iter().map(sp).collect();
        let claims = evaluate_all(&checks(), &runs);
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

    fn main_runs<'a>(&self, o: &'a Study3d) -> Vec<&'a RunResult> {
        o.runs.iter().collect()
    }

    fn claims<'a>(&self, o: &'a Study3d) -> &'a [Claim] {
        &o.claims
    }

    fn markdown(&self, o: &Study3d) -> String {
        markdown(o)
    }

    fn figure_count(&self) -> u64 {
        FIGURES
    }

    fn figures(&self, o: &Study3d, dir: &Path, tick: &(dyn Fn() + Sync)) -> Result<()> {
        figures(o, dir, tick)
    }
}

fn spatial_cell(r: &RunResult, f: fn(&Spatial) -> f64, scale: f64) -> String {
    finished(r, sp(r).map(|s| f(&s)), scale, 3)
}

/// The run table's columns.
const COLUMNS: [Column; 15] = [
    Column {
        header: "run",
        cell: |r| r.label.clone(),
    },
    Column {
        header: "dt [s]",
        cell: |r| {
            r.summary
                .as_ref()
                .map(|s| fmt_num(s.sample_time_s, 3))
                .unwrap_or_default()
        },
    },
    Column {
        header: "trigger",
        cell: |r| {
            r.communication
                .as_ref()
                .map(|c| c.trigger.clone())
                .unwrap_or_default()
        },
    },
    Column {
        header: "max e_px [mm]",
        cell: |r| spatial_cell(r, |s| s.max_error_after_window[0], 1e3),
    },
    Column {
        header: "max e_pz [mm]",
        cell: |r| spatial_cell(r, |s| s.max_error_after_window[1], 1e3),
    },
    Column {
        header: "max e_φ [mrad]",
        cell: |r| spatial_cell(r, |s| s.max_error_after_window[2], 1e3),
    },
    Column {
        header: "max e_ϱ [mrad]",
        cell: |r| spatial_cell(r, |s| s.max_error_after_window[3], 1e3),
    },
    Column {
        header: "max abs p_y [mm]",
        cell: |r| spatial_cell(r, |s| s.max_py_after_window_m, 1e3),
    },
    Column {
        header: "N / N_TT",
        cell: |r| {
            r.metrics
                .as_ref()
                .map(|m| format!("{}/{}", m.transmissions, m.transmissions_tt))
                .unwrap_or_default()
        },
    },
    Column {
        header: "saving [%]",
        cell: |r| finished(r, r.metrics.as_ref().map(|m| m.bandwidth_saving), 100.0, 3),
    },
    Column {
        header: "IET min/mean/max [s]",
        cell: |r| {
            r.metrics
                .as_ref()
                .map(|m| {
                    let ie = &m.inter_event;
                    format!(
                        "{}/{}/{}",
                        fmt_num(ie.min_s, 2),
                        fmt_num(ie.mean_s, 3),
                        fmt_num(ie.max_s, 2)
                    )
                })
                .unwrap_or_default()
        },
    },
    Column {
        header: "F_I RMS [N]",
        cell: |r| spatial_cell(r, |s| s.internal_force_rms_after_window, 1.0),
    },
    Column {
        header: "M_I RMS [N·m]",
        cell: |r| spatial_cell(r, |s| s.internal_moment_rms_after_window, 1.0),
    },
    Column {
        header: "residual [m]",
        cell: |r| {
            r.summary
                .as_ref()
                .map(|s| fmt_num(s.max_constraint_residual_m, 3))
                .unwrap_or_default()
        },
    },
    Column {
        header: "status",
        cell: status,
    },
];

/// The IAV table's columns (whole run).
const IAV_COLUMNS: [Column; 6] = [
    Column {
        header: "run",
        cell: |r| r.label.clone(),
    },
    Column {
        header: "IAV e_px [mm·s]",
        cell: |r| spatial_cell(r, |s| s.iav_error[0], 1e3),
    },
    Column {
        header: "IAV e_pz [mm·s]",
        cell: |r| spatial_cell(r, |s| s.iav_error[1], 1e3),
    },
    Column {
        header: "IAV e_φ [mrad·s]",
        cell: |r| spatial_cell(r, |s| s.iav_error[2], 1e3),
    },
    Column {
        header: "IAV e_ϱ [mrad·s]",
        cell: |r| spatial_cell(r, |s| s.iav_error[3], 1e3),
    },
    Column {
        header: "IAV_Σ (p_x, p_z, φ)",
        cell: |r| spatial_cell(r, |s| s.iav_error[..3].iter().sum(), 1e3),
    },
];

fn err_text(_: &RunResult, s: &Spatial) -> String {
    let e = s.max_error_after_window;
    format!(
        "{} mm, {} mm, {} mrad (ϱ {} mrad)",
        fmt_num(e[0] * 1e3, 3),
        fmt_num(e[1] * 1e3, 3),
        fmt_num(e[2] * 1e3, 3),
        fmt_num(e[3] * 1e3, 3)
    )
}

fn saving_text(r: &RunResult, _: &Spatial) -> String {
    r.metrics
        .as_ref()
        .map(|m| {
            format!(
                "{} % (N = {} of {})",
                fmt_num(m.bandwidth_saving * 100.0, 3),
                m.transmissions,
                m.transmissions_tt
            )
        })
        .unwrap_or_default()
}

fn iet_text(r: &RunResult, _: &Spatial) -> String {
    r.metrics
        .as_ref()
        .map(|m| format!("{} s", fmt_num(m.inter_event.mean_s, 3)))
        .unwrap_or_default()
}

fn paper_table(o: &Study3d) -> String {
    let h: Vec<String> = [
        "quantity",
        "paper (V-REP, Figs 18–20)",
        "exact plant",
        "rapier",
        "issue 9 target (exact / rapier)",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let of = |run: &str, f: fn(&RunResult, &Spatial) -> String| -> String {
        match (o.run(run), o.spatial_of(run)) {
            (Some(r), Some(s)) if r.ok() => f(r, s),
            (Some(r), _) => status(r),
            _ => "not run".into(),
        }
    };
    let rows = vec![
        vec![
            "max error after 2 s (p_x, p_z, φ)".into(),
            "within 1 mm".into(),
            of("proposed", err_text),
            of("rapier", err_text),
            "1 mm, 1 mrad / 2 mm, 2 mrad".into(),
        ],
        vec![
            "mean inter-event time".into(),
            format!("{} s", fmt_num(PAPER.mean_inter_event_s, 3)),
            of("proposed", iet_text),
            of("rapier", iet_text),
            format!("≥ {} s", fmt_num(TARGET_MEAN_IET_S, 3)),
        ],
        vec![
            "bandwidth saving vs TT".into(),
            format!("about {} %", fmt_num(PAPER.saving * 100.0, 3)),
            of("proposed", saving_text),
            of("rapier", saving_text),
            format!("≥ {} %", fmt_num(TARGET_SAVING * 100.0, 3)),
        ],
    ];
    markdown_table(&h, &rows)
}

fn adaptation_lines(o: &Study3d) -> String {
    let mut md = String::new();
    for (on, off) in [
        ("proposed", "adaptation-off"),
        ("rapier", "rapier-adaptation-off"),
    ] {
        if let (Some(a), Some(b)) = (o.spatial_of(on), o.spatial_of(off)) {
            let sum = |s: &Spatial| s.iav_error[..3].iter().sum::<f64>();
            md.push_str(&format!(
                "- {} engine: IAV_Σ with the adaptation off / on = {} / {} = {} (p_x {}, p_z {}, φ {}); max error after 2 s off / on: p_x {}, p_z {}, φ {}.\n",
                a.engine,
                fmt_num(sum(b) * 1e3, 4),
                fmt_num(sum(a) * 1e3, 4),
                fmt_num(sum(b) / sum(a), 3),
                fmt_num(b.iav_error[0] / a.iav_error[0], 3),
                fmt_num(b.iav_error[1] / a.iav_error[1], 3),
                fmt_num(b.iav_error[2] / a.iav_error[2], 3),
                fmt_num(b.max_error_after_window[0] / a.max_error_after_window[0], 3),
                fmt_num(b.max_error_after_window[1] / a.max_error_after_window[1], 3),
                fmt_num(b.max_error_after_window[2] / a.max_error_after_window[2], 3),
            ));
        }
    }
    md
}

/// The report (comparison.md).
pub fn markdown(o: &Study3d) -> String {
    let mut md = format!(
        "# The 3-D validation (`etcoop compare {}`{})\n\n",
        o.base,
        o.sets
            .iter()
            .map(|s| format!(" --set {s}"))
            .collect::<String>()
    );
    md.push_str(&format!(
        "Two SCORBOT-ER VPlus arms carry the bar along the lemniscate (the paper's Figs 18–20, V-REP), on the exact spatial plant \
         and on rapier. Errors: (p_x, p_z, φ) are the controlled coordinates, ϱ is the roll about the bar's axis (the fourth, \
         regulated to 0; docs/theory.md §12); max errors, |p_y| and the internal-wrench RMS over t ≥ {} s; IAV over the whole run. \
         N_TT = duration / dt; saving = 1 − N/N_TT; IET = inter-event times. F_I / M_I: internal force (x, y, z) and moment of both \
         arms. Figures: `*.png` (and `*.svg`) next to this file; per-run trace.csv and summary.json under `runs/`.\n\n",
        fmt_num(o.window_s, 2)
    ));
    md.push_str("## The paper's figures beside ours\n\n");
    md.push_str(&paper_table(o));
    md.push_str("\n## Runs\n\n");
    let runs: Vec<&RunResult> = o.runs.iter().collect();
    md.push_str(&run_table(&runs, &COLUMNS));
    md.push_str("\n## IAV of the errors (whole run)\n\n");
    md.push_str(&run_table(&runs, &IAV_COLUMNS));
    md.push('\n');
    md.push_str(&adaptation_lines(o));
    md.push_str(
        "\n## Claims\n\nMeasured on the runs above; the bounds are fixed in docs/compare.md, nothing is tuned to make a claim hold.\n\n",
    );
    md.push_str(&claims_table(&o.claims));
    md
}

/// The traces of the figures: the named runs that have one, with the roll error `eroll` [mrad].
fn traces(o: &Study3d, names: &[&str]) -> Vec<Cols> {
    names
        .iter()
        .filter_map(|n| o.run(n))
        .filter_map(|r| {
            let mut c = cols_of(r)?;
            let roll = r.trace.as_ref().and_then(roll_column)?;
            c.c.insert("eroll".into(), roll.iter().map(|v| -v * 1e3).collect());
            Some(c)
        })
        .collect()
}

const ERRORS: [(&str, &str); 4] = [
    ("epx", "e_{p_x} [mm]"),
    ("epz", "e_{p_z} [mm]"),
    ("ephi", "e_φ [mrad]"),
    ("eroll", "e_ϱ [mrad]"),
];

/// The panels of `rapier − exact` for each component of `comps` (the two engines' curves lie on
/// top of each other at the scale of the errors; their difference shows how far apart they
/// are). `set[0]` is the exact run, `set[1]` the rapier one; `diffs` holds the differences.
fn engine_difference_panels<'a>(
    set: &'a [Cols],
    diffs: &'a [Vec<f64>],
    comps: &[(&str, &str)],
) -> Vec<Panel<'a>> {
    let (Some(a), Some(_)) = (set.first(), set.get(1)) else {
        return Vec::new();
    };
    comps
        .iter()
        .zip(diffs)
        .map(|((_, y), d)| {
            let name = &y[..y.find(' ').unwrap_or(y.len())];
            let unit = &y[y.find(' ').unwrap_or(y.len())..];
            Panel::new(
                format!("rapier − exact: {name}"),
                "t [s]",
                format!("Δ{name}{unit}"),
            )
            .with(Series::line("rapier − exact", &a.t, d).colour(1))
            .legend(false)
        })
        .collect()
}

fn figures(o: &Study3d, dir: &Path, tick: &(dyn Fn() + Sync)) -> Result<()> {
    let main = traces(o, &["proposed", "rapier", "tt"]);
    let et = traces(
        o,
        &[
            "proposed",
            "rapier",
            "wrist-servo",
            "adaptation-off",
            "dt0.01",
        ],
    );
    let adapt = traces(
        o,
        &[
            "proposed",
            "adaptation-off",
            "payload-known",
            "rapier",
            "rapier-adaptation-off",
        ],
    );
    let window = o.window_s;
    let (main, et, adapt) = (&main, &et, &adapt);
    let mut jobs: Vec<crate::figure::Job> = Vec::new();
    // Fig. 18: the scene, on each engine.
    for (name, stem) in [("proposed", "scene"), ("rapier", "scene_rapier")] {
        jobs.push(Box::new(move || {
            let Some(r) = o.run(name).filter(|r| r.trace.is_some()) else {
                return Ok(());
            };
            let mut sets = o.sets.clone();
            sets.extend(r.sets.iter().cloned());
            let Ok(c) = etcoop_scenario::load(&o.base, &sets) else {
                return Ok(());
            };
            let (Some(s), Some(tr)) = (&c.spatial, &r.trace) else {
                return Ok(());
            };
            crate::scene::plot_scene(
                tr,
                &s.model,
                &format!("{}: arms at t = 0, T/3, 2T/3, T", r.label),
                &dir.join(format!("{stem}.png")),
            )
        }));
    }
    // Fig. 19: the path in the x–z plane, and how far the engines' paths are apart.
    jobs.push(Box::new(move || {
        let mut ps = vec![crate::figure::path_panel(
            main,
            "x–z plane",
            ("px", "pz"),
            ("pxd", "pzd"),
        )];
        let apart: Vec<Vec<f64>> = match (main.first(), main.get(1)) {
            (Some(a), Some(b)) => ["px", "pz"]
                .iter()
                .map(|c| difference(a, b, c).iter().map(|d| d * 1e3).collect())
                .collect(),
            _ => Vec::new(),
        };
        if let (Some(a), [dx, dz]) = (main.first(), apart.as_slice()) {
            ps.push(
                Panel::new(
                    "rapier − exact (the paths coincide at the left's scale)",
                    "t [s]",
                    "Δp [mm]",
                )
                .with(Series::line("Δp_x", &a.t, dx).colour(0))
                .with(Series::line("Δp_z", &a.t, dz).colour(2)),
            );
        }
        let cols = ps.len();
        both(dir, "path", |f| {
            figure(
                f,
                "Object path vs desired, exact plant, rapier and TT",
                &ps,
                1,
                cols,
                (1100 * cols as u32, 1000),
            )
        })
    }));
    // Fig. 20: the errors, whole run and after the transient, and rapier − exact.
    jobs.push(Box::new(move || {
        let diffs: Vec<Vec<f64>> = match (main.first(), main.get(1)) {
            (Some(a), Some(b)) => ERRORS.iter().map(|(c, _)| difference(a, b, c)).collect(),
            _ => Vec::new(),
        };
        let errs = err_panels(main, window, &ERRORS);
        let d = engine_difference_panels(main, &diffs, &ERRORS);
        let cols = if d.is_empty() { 2 } else { 3 };
        let mut ps = Vec::new();
        for (k, pair) in errs.chunks(2).enumerate() {
            ps.extend(pair.iter().cloned());
            if let Some(p) = d.get(k) {
                ps.push(p.clone());
            }
        }
        both(dir, "errors", |f| {
            figure(
                f,
                "Tracking errors e_{p_x}, e_{p_z}, e_φ and the roll e_ϱ (middle: after the transient; right: rapier − exact)",
                &ps,
                4,
                cols,
                (800 * cols as u32, 1800),
            )
        })
    }));
    jobs.push(Box::new(move || {
        both(dir, "adaptation", |f| {
            figure(
                f,
                "Payload unknown: the adaptive law vs its adaptation off, and the payload known",
                &err_panels(adapt, window, &ERRORS[..3]),
                3,
                2,
                (1600, 1200),
            )
        })
    }));
    // Inter-event times (stems against time, histogram beside) and triggering instants.
    jobs.push(Box::new(move || {
        let rows: Vec<_> = et
            .iter()
            .enumerate()
            .filter(|(_, c)| !is_reference(c))
            .map(|(i, c)| gaps(c, i, sample_time(c)))
            .collect();
        inter_event_figure(
            dir,
            "inter_event",
            "Inter-event times τ_k of the event-triggered runs",
            &rows,
        )?;
        let ev: Vec<(String, Vec<f64>)> = et.iter().map(|c| (c.label.clone(), events(c))).collect();
        let rows: Vec<(String, &[f64])> = ev
            .iter()
            .map(|(l, v)| (format!("{l} (N = {})", v.len()), v.as_slice()))
            .collect();
        both(dir, "events", |f| {
            event_raster(f, "Triggering instants", &rows, t_end(et), (1400, 700))
        })
    }));
    // Bandwidth: N against N_TT, and the payload rate.
    jobs.push(Box::new(move || {
        let bars: Vec<&RunResult> = o.runs.iter().filter(|r| r.metrics.is_some()).collect();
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
        let m = |f: &dyn Fn(&etcoop_sim::metrics::Metrics) -> f64| -> Vec<f64> {
            bars.iter()
                .map(|r| r.metrics.as_ref().map(f).unwrap_or(0.0))
                .collect()
        };
        let n = vec![
            ("N".to_string(), m(&|m| m.transmissions as f64)),
            ("N_{TT}".to_string(), m(&|m| m.transmissions_tt as f64)),
        ];
        let bw = vec![("kbit/s".to_string(), m(&|m| m.bits_per_second / 1e3))];
        both(dir, "transmissions", |f| {
            bar_chart(
                f,
                "Transmissions N against time-triggered N_{TT}",
                "N [transmissions]",
                &cats,
                &n,
                false,
                (1700, 800),
            )
        })?;
        both(dir, "bandwidth", |f| {
            bar_chart(
                f,
                "Control-channel bandwidth",
                "payload [kbit/s]",
                &cats,
                &bw,
                false,
                (1700, 800),
            )
        })
    }));
    // Internal wrenches of arm 1 on both engines.
    jobs.push(Box::new(move || {
        let mut ps: Vec<Panel> = Vec::new();
        for (c, y) in [
            ("FI1_x", "F_{I,x} [N]"),
            ("FI1_y", "F_{I,y} [N]"),
            ("FI1_z", "F_{I,z} [N]"),
            ("FI1_mx", "M_{I,x} [N m]"),
            ("FI1_my", "M_{I,y} [N m]"),
            ("FI1_mz", "M_{I,z} [N m]"),
        ] {
            let first = ps.is_empty();
            ps.push(
                main.iter()
                    .enumerate()
                    .fold(
                        Panel::new(format!("arm 1: {y}"), "t [s]", y),
                        |p, (i, cl)| p.with(run_line(cl, i, &cl.t, get(cl, c))),
                    )
                    .legend(first),
            );
        }
        both(dir, "internal_wrench", |f| {
            figure(f, "Internal wrench of arm 1", &ps, 2, 3, (1500, 1000))
        })
    }));
    debug_assert_eq!(jobs.len() as u64, FIGURES);
    draw_all(&jobs, tick)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roll_of_a_known_rotation() {
        // R = R_y(−φ) R_x(ϱ) with φ = 0.3, ϱ = −0.2, as a quaternion q_y(−φ) ⊗ q_x(ϱ).
        let (phi, rho) = (0.3f64, -0.2f64);
        let qy = [(-phi / 2.0).cos(), 0.0, (-phi / 2.0).sin(), 0.0];
        let qx = [(rho / 2.0).cos(), (rho / 2.0).sin(), 0.0, 0.0];
        let m = |a: [f64; 4], b: [f64; 4]| {
            [
                a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
                a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
                a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
                a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
            ]
        };
        let q = m(qy, qx);
        assert!((roll_of_quaternion(q) - rho).abs() < 1e-14);
        // The trace's φ column of the same pose: atan2(R_zx, R_xx).
        let r = etcoop_model::spatial::se3::quat_to_rotation(q);
        assert!((r[(2, 0)].atan2(r[(0, 0)]) - phi).abs() < 1e-14);
    }

    #[test]
    fn every_claim_names_runs_of_the_study() {
        let names: Vec<&str> = DEFS.iter().map(|d| d.name).collect();
        for c in checks() {
            assert!(!c.conds.is_empty(), "{}", c.id);
            for k in &c.conds {
                let runs = match k {
                    Cond::Value { run, .. } => vec![run],
                    Cond::Ratio { run, over, .. } => vec![run, over],
                };
                for r in runs {
                    assert!(names.contains(&r.as_str()), "{}: {r}", c.id);
                }
            }
        }
    }
}
