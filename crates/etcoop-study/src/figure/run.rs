//! The standard figure of one run, drawn from its trace only (style.md §10: reports read the
//! trace, they never simulate). Layout, 3 × 2 panels, 1500 × 1350 px:
//!
//! | | left | right |
//! |---|---|---|
//! | 1 | object path in the x–z plane (equal aspect), desired path dashed if the trace has `pxd, pzd` | object pose `px, pz` (m) and `phi` (rad) vs t (desired dashed) |
//! | 2 | joint angles `q{arm}_{joint}` vs t | applied torques `tau{arm}_{joint}` vs t (sample-and-hold) |
//! | 3 | wrenches `F{arm}_x, F{arm}_z, F{arm}_m` each end-effector applies on the object | internal wrenches `FI{arm}_*` = (I − W†W)F |
//!
//! Columns are found by name (docs/outputs.md), so any number of arms and joints works; a panel
//! whose columns are absent is drawn with "no data". A spatial trace (it has `py`) gets a fourth
//! row, 1500 × 1800 px: the object path in the x–y plane (top view) and the object's
//! orientation (`quat_*`) and angular velocity (`w*`) vs t; its wrench panels show every
//! component (`_x, _y, _z, _mx, _my, _mz`).
use crate::Result;
use etcoop_report::{figure, Panel, Series, Style};
use etcoop_sim::trace::Trace;
use std::path::Path;

/// Figure size, px.
const SIZE: (u32, u32) = (1500, 1350);

/// Whether `name` is `{prefix}{arm}_{rest}` with a numeric arm, and `rest` satisfies `tail`.
fn matches(name: &str, prefix: &str, tail: impl Fn(&str) -> bool) -> bool {
    let Some(r) = name.strip_prefix(prefix) else {
        return false;
    };
    let Some((arm, rest)) = r.split_once('_') else {
        return false;
    };
    !arm.is_empty() && arm.bytes().all(|b| b.is_ascii_digit()) && tail(rest)
}

fn is_index(s: &str) -> bool {
    !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit())
}

/// Columns whose names satisfy `pred`, in trace order, with their data.
fn columns(trace: &Trace, pred: impl Fn(&str) -> bool) -> Vec<(String, Vec<f64>)> {
    trace
        .names
        .iter()
        .filter(|n| pred(n))
        .map(|n| (n.clone(), trace.column(n).unwrap_or_default()))
        .collect()
}

/// A column name as math (etcoop-report's markup: `_{…}` is a subscript): `q1_2` → `q_{1,2}`,
/// `tau1_2` → `τ_{1,2}`, `F2_x` → `F_{2,x}`, `FI1_m` → `F_{I1,μ}`, `quat_w` → `q_w`,
/// `wx` → `ω_x`.
fn label(name: &str) -> String {
    if let Some(c) = name.strip_prefix("quat_") {
        return format!("q_{c}");
    }
    if let Some(c) = name
        .strip_prefix('w')
        .filter(|c| matches!(*c, "x" | "y" | "z"))
    {
        return format!("ω_{c}");
    }
    let Some((head, tail)) = name.split_once('_') else {
        return name.to_string();
    };
    let tail = if tail == "m" { "μ" } else { tail };
    let (letter, arm) = if let Some(arm) = head.strip_prefix("tau") {
        ("τ", arm.to_string())
    } else if let Some(arm) = head.strip_prefix("FI") {
        ("F", format!("I{arm}"))
    } else {
        let split = head
            .find(|c: char| c.is_ascii_digit())
            .unwrap_or(head.len());
        return if split == head.len() {
            format!("{head}_{{{tail}}}")
        } else {
            format!("{}_{{{},{tail}}}", &head[..split], &head[split..])
        };
    };
    format!("{letter}_{{{arm},{tail}}}")
}

/// A panel of time series, one per column.
fn panel_of<'a>(
    t: &'a [f64],
    title: &str,
    y: &str,
    cols: &'a [(String, Vec<f64>)],
    style: Style,
) -> Panel<'a> {
    cols.iter()
        .fold(Panel::new(title, "t [s]", y), |p, (n, v)| {
            p.with(Series::new(label(n), t, v, style))
        })
}

/// Draw the standard trace figure of a run to `path` (PNG; its folder is created).
pub fn plot_trace(trace: &Trace, title: &str, path: &Path) -> Result<()> {
    let col = |n: &str| trace.column(n).unwrap_or_default();
    let t = col("t");
    let (px, pz, phi) = (col("px"), col("pz"), col("phi"));
    let (pxd, pzd, phid) = (col("pxd"), col("pzd"), col("phid"));
    let has_ref = !pxd.is_empty() && !pzd.is_empty();

    let mut path_panel =
        Panel::new("object path (x–z plane)", "p_x [m]", "p_z [m]").equal_aspect(true);
    path_panel = path_panel.with(Series::line("object", &px, &pz));
    if has_ref {
        path_panel = path_panel.with(Series::new("desired", &pxd, &pzd, Style::Dashed));
    }
    if let (Some(x0), Some(z0)) = (px.first(), pz.first()) {
        // Start marker (a one-point series is drawn as a dot).
        path_panel = path_panel.with(Series::new(
            "start",
            std::slice::from_ref(x0),
            std::slice::from_ref(z0),
            Style::Points,
        ));
    }

    let mut pose = Panel::new("object pose", "t [s]", "p_x, p_z [m];  φ [rad]")
        .with(Series::line("p_x", &t, &px))
        .with(Series::line("p_z", &t, &pz))
        .with(Series::line("φ", &t, &phi));
    if has_ref {
        pose = pose
            .with(Series::new("p_x desired", &t, &pxd, Style::Dashed))
            .with(Series::new("p_z desired", &t, &pzd, Style::Dashed));
        if !phid.is_empty() {
            pose = pose.with(Series::new("φ desired", &t, &phid, Style::Dashed));
        }
    }

    let q = columns(trace, |n| matches(n, "q", is_index));
    let tau = columns(trace, |n| matches(n, "tau", is_index));
    let spatial = trace.col_index("py").is_some();
    let comp = |r: &str| {
        if spatial {
            matches!(r, "x" | "y" | "z" | "mx" | "my" | "mz")
        } else {
            matches!(r, "x" | "z" | "m")
        }
    };
    let wrench = columns(trace, |n| matches(n, "F", comp));
    let internal = columns(trace, |n| matches(n, "FI", comp));
    let py = col("py");
    let orientation = columns(trace, |n| n.starts_with("quat_"));
    let rates = columns(trace, |n| matches!(n, "wx" | "wy" | "wz"));

    let mut panels = vec![
        path_panel,
        pose,
        panel_of(&t, "joint angles", "q [rad]", &q, Style::Line),
        panel_of(
            &t,
            "applied joint torques (held)",
            "τ [N m]",
            &tau,
            Style::Step,
        ),
        panel_of(
            &t,
            "wrench of each end-effector on the object",
            "f [N];  μ [N m]",
            &wrench,
            Style::Line,
        ),
        panel_of(
            &t,
            "internal wrenches (I − W†W) F",
            "f [N];  μ [N m]",
            &internal,
            Style::Line,
        ),
    ];
    let mut size = SIZE;
    let mut rows = 3;
    if spatial {
        let mut top = Panel::new("object path (x–y plane, top view)", "p_x [m]", "p_y [m]")
            .equal_aspect(true)
            .with(Series::line("object", &px, &py));
        if let (Some(x0), Some(y0)) = (px.first(), py.first()) {
            top = top.with(Series::new(
                "start",
                std::slice::from_ref(x0),
                std::slice::from_ref(y0),
                Style::Points,
            ));
        }
        panels.push(top);
        let mut orient = panel_of(
            &t,
            "object orientation and angular velocity",
            "quaternion;  ω [rad/s]",
            &orientation,
            Style::Line,
        );
        for (n, v) in &rates {
            orient = orient.with(Series::new(n.clone(), &t, v, Style::Dashed));
        }
        panels.push(orient);
        rows = 4;
        size = (SIZE.0, SIZE.1 * 4 / 3);
    }
    figure(path, title, &panels, rows, 2, size)?;
    Ok(())
}

/// Samples shown in `schedule.png` (from t = 0).
pub const SCHEDULE_SAMPLES: f64 = 5.0;

/// `schedule.png`: the kernels' schedule as TrueTime draws it, one row per task
/// (`node/task`: high = running, middle = preempted or waiting, low = idle) and one per link
/// (`net:sensor`, `net:control`: high = a frame in transit, a middle spike = a frame never
/// delivered), over the first [`SCHEDULE_SAMPLES`] sample periods.
pub fn plot_schedule(
    log: &etcoop_sim::kernels::ScheduleLog,
    title: &str,
    sample_time: f64,
    duration: f64,
    path: &Path,
) -> Result<()> {
    use etcoop_report::{schedule_plot, Level, ScheduleRow};
    use etcoop_sim::kernels::{NetLink, TaskState};
    let mut rows = Vec::new();
    for (n, (node, tasks)) in log.nodes.iter().enumerate() {
        for (k, task) in tasks.iter().enumerate() {
            rows.push(ScheduleRow {
                label: format!("{node}/{task}"),
                intervals: log
                    .task_intervals(n, k)
                    .map(|i| {
                        let level = if i.state == TaskState::Running {
                            Level::High
                        } else {
                            Level::Mid
                        };
                        (i.start, i.end, level)
                    })
                    .collect(),
            });
        }
    }
    for link in [NetLink::Sensor, NetLink::Control] {
        rows.push(ScheduleRow {
            label: link.name().to_string(),
            intervals: log.frames[link as usize]
                .iter()
                .map(|f| match f.delivered {
                    Some(d) => (f.sent, d, Level::High),
                    None => (f.sent, f.sent, Level::Mid),
                })
                .collect(),
        });
    }
    let window = (0.0, (SCHEDULE_SAMPLES * sample_time).min(duration));
    let title =
        format!("{title}: schedule (high running / in transit, middle preempted, low idle)");
    schedule_plot(
        path,
        &title,
        &rows,
        window,
        (1400, 120 + 70 * rows.len() as u32),
    )?;
    Ok(())
}
