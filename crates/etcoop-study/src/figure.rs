//! Figure pieces shared by the studies: a run's trace columns prepared once ([`Cols`]), the
//! triggering instants, the path and error panels, and figure jobs drawn in parallel, each
//! written as PNG and SVG.
use crate::run::RunResult;
use crate::Result;
use etcoop_report::{Panel, ReportError, Series, Style};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Columns of one run's trace (the `ep*` error columns in mm / mrad).
pub struct Cols {
    /// The run's label (legends).
    pub label: String,
    /// Sample times, s.
    pub t: Vec<f64>,
    /// Columns by name; a study may add derived ones.
    pub c: BTreeMap<String, Vec<f64>>,
}

/// The columns of a run with a trace (errors `ep*` scaled to mm / mrad).
pub fn cols_of(r: &RunResult) -> Option<Cols> {
    let tr = r.trace.as_ref()?;
    let mut c = BTreeMap::new();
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

/// The sample times with a transmission.
pub fn events(cl: &Cols) -> Vec<f64> {
    let s = cl.c.get("sent").cloned().unwrap_or_default();
    cl.t.iter()
        .zip(&s)
        .filter(|(_, s)| **s > 0.5)
        .map(|(t, _)| *t)
        .collect()
}

/// The inter-event times, s.
pub fn inter_event(cl: &Cols) -> Vec<f64> {
    events(cl).windows(2).map(|w| w[1] - w[0]).collect()
}

/// The sample times at which the actuator applied a new command (`held_seq` changed), and t = 0.
pub fn applied(cl: &Cols) -> Vec<f64> {
    let s = cl.c.get("held_seq").cloned().unwrap_or_default();
    (1..s.len())
        .filter(|&i| s[i] != s[i - 1])
        .map(|i| cl.t[i])
        .chain(cl.t.first().copied())
        .collect()
}

/// End of the longest trace of a set, s.
pub fn t_end(set: &[Cols]) -> f64 {
    set.iter()
        .filter_map(|c| c.t.last().copied())
        .fold(0.0, f64::max)
        .max(0.01)
}

/// A column (empty if absent).
pub fn get<'a>(cl: &'a Cols, n: &str) -> &'a [f64] {
    cl.c.get(n).map(|v| v.as_slice()).unwrap_or(&[])
}

/// The object's path in the plane of columns `xy` (equal aspect), each run of `set`, and the
/// desired path (columns `desired`) of the first, dashed.
pub fn path_panel<'a>(
    set: &'a [Cols],
    title: &str,
    xy: (&str, &str),
    desired: (&str, &str),
) -> Panel<'a> {
    let label = |c: &str| format!("{}_{} [m]", &c[..1], &c[1..]);
    let mut p = Panel::new(title, label(xy.0), label(xy.1)).equal_aspect(true);
    // Controllers first, so each keeps the colour it has in the error, force and torque panels.
    for cl in set {
        p = p.with(Series::line(cl.label.clone(), get(cl, xy.0), get(cl, xy.1)));
    }
    if let Some(f) = set.first() {
        p = p.with(Series::new(
            "desired",
            get(f, desired.0),
            get(f, desired.1),
            Style::Dashed,
        ));
    }
    p
}

/// Errors: one row per `(column, axis label)` of `comps`, the whole run on the left, t ≥ window
/// on the right; one legend (the first panel's).
pub fn err_panels<'a>(set: &'a [Cols], window: f64, comps: &[(&str, &str)]) -> Vec<Panel<'a>> {
    let mut ps = Vec::new();
    for (k, (c, y)) in comps.iter().enumerate() {
        let name = &y[..y.find(' ').unwrap_or(y.len())];
        for zoom in [false, true] {
            let title = if zoom {
                format!("{name}, t ≥ {window} s")
            } else {
                format!("{name} vs time")
            };
            let mut p = set.iter().fold(Panel::new(title, "t [s]", *y), |p, cl| {
                p.with(Series::line(cl.label.clone(), &cl.t, get(cl, c)))
            });
            if zoom {
                p = p.x_range(window, t_end(set));
            }
            ps.push(p.legend(k == 0 && !zoom));
        }
    }
    ps
}

/// One figure to draw (into a directory fixed when the job was made).
pub type Job<'a> = Box<dyn Fn() -> Result<()> + Send + Sync + 'a>;

/// Draw `draw` into `<dir>/<stem>.png` and `<dir>/<stem>.svg`.
pub fn both(
    dir: &Path,
    stem: &str,
    draw: impl Fn(&Path) -> std::result::Result<(), ReportError>,
) -> Result<()> {
    for ext in ["png", "svg"] {
        let p: PathBuf = dir.join(format!("{stem}.{ext}"));
        draw(&p)?;
    }
    Ok(())
}

/// Draw every job in parallel; `tick` once per job. The first error is returned.
pub fn draw_all(jobs: &[Job<'_>], tick: &(dyn Fn() + Sync)) -> Result<()> {
    jobs.par_iter()
        .map(|j| {
            let r = j();
            tick();
            r
        })
        .collect::<Result<Vec<()>>>()
        .map(|_| ())
}
