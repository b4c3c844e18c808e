//! The 3-D study's figures (PNG and SVG): the scene on each engine (Fig. 18), the path (Fig. 19),
//! the errors (Fig. 20), adaptation, inter-event times and instants, transmissions and bandwidth,
//! the internal wrench.
use super::runs::roll_column;
use super::Study3d;
use crate::figure::{
    both, cols_of, column_panel, difference, draw_all, err_panels, event_gaps, events,
    inter_event_figure, t_end, Bars, Cols,
};
use crate::Result;
use crate::StudyOutput;
use etcoop_report::{event_raster, figure, Panel, Series};
use std::path::Path;

/// Figure jobs (progress).
pub const COUNT: u64 = 8;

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

/// Draw every figure of the study into `dir`, `tick` once per figure job.
pub fn draw(o: &Study3d, dir: &Path, tick: &(dyn Fn() + Sync)) -> Result<()> {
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
        let rows = event_gaps(et);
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
        let bars = Bars::new(&o.runs);
        let n = vec![
            ("N".to_string(), bars.metric(|m| m.transmissions as f64)),
            (
                "N_{TT}".to_string(),
                bars.metric(|m| m.transmissions_tt as f64),
            ),
        ];
        let title = "Transmissions N against time-triggered N_{TT}";
        bars.chart(dir, "transmissions", title, "N [transmissions]", &n, false)?;
        bars.bandwidth(dir)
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
            ps.push(column_panel(main, format!("arm 1: {y}"), y, c).legend(first));
        }
        both(dir, "internal_wrench", |f| {
            figure(f, "Internal wrench of arm 1", &ps, 2, 3, (1500, 1000))
        })
    }));
    debug_assert_eq!(jobs.len() as u64, COUNT);
    draw_all(&jobs, tick)
}
