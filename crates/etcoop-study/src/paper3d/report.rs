//! The 3-D study's report (comparison.md): the paper's figures beside ours, the run and IAV
//! tables, the adaptation on/off ratios and the claims.
use super::claims::{TARGET_MEAN_IET_S, TARGET_SAVING};
use super::runs::{sp, Spatial};
use super::{Study3d, PAPER};
use crate::run::RunResult;
use crate::table::{claims_section, finished, heading, run_table, status, Column};
use crate::StudyOutput;
use etcoop_report::{fmt_num, markdown_table};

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
        "target (exact / rapier)",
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
    let intro = format!(
        "Two SCORBOT-ER VPlus arms carry the bar along the lemniscate (the paper's Figs 18–20, V-REP), on the exact spatial plant \
         and on rapier. Errors: (p_x, p_z, φ) are the controlled coordinates, ϱ is the roll about the bar's axis (the fourth, \
         regulated to 0; docs/theory.md §12); max errors, |p_y| and the internal-wrench RMS over t ≥ {} s; IAV over the whole run. \
         N_TT = duration / dt; saving = 1 − N/N_TT; IET = inter-event times. F_I / M_I: internal force (x, y, z) and moment of both \
         arms. Figures: `*.png` (and `*.svg`) next to this file; per-run trace.csv and summary.json under `runs/`.",
        fmt_num(o.window_s, 2)
    );
    let mut md = heading("The 3-D validation", &o.base, &o.sets, &intro);
    md.push_str("## The paper's figures beside ours\n\n");
    md.push_str(&paper_table(o));
    md.push_str("\n## Runs\n\n");
    let runs: Vec<&RunResult> = o.runs.iter().collect();
    md.push_str(&run_table(&runs, &COLUMNS));
    md.push_str("\n## IAV of the errors (whole run)\n\n");
    md.push_str(&run_table(&runs, &IAV_COLUMNS));
    md.push('\n');
    md.push_str(&adaptation_lines(o));
    md.push_str(&claims_section(&o.claims));
    md
}
