//! The figures of etcoop's outputs, drawn with crate `etcoop-report`'s charts: [`run`] (a run's
//! `trace.png` and `schedule.png`), [`sweep`] (`sweep.png` of `etcoop sweep`), the 3-D scene
//! ([`crate::scene`]) and the studies' figures (`paper/figures.rs`, `paper3d/figures.rs`), which
//! share the pieces here: a run's trace columns prepared once ([`Cols`]), the triggering
//! instants, the path and error panels, the bar charts of a study's runs ([`Bars`]), and figure
//! jobs drawn in parallel, each written as PNG and SVG.
pub mod run;
pub mod sweep;

use crate::run::RunResult;
use crate::Result;
use etcoop_report::{bar_chart, figure_weighted, Panel, ReportError, Series, Style};
use etcoop_sim::metrics::Metrics;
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
    for (i, cl) in set.iter().enumerate() {
        p = p.with(run_line(cl, i, get(cl, xy.0), get(cl, xy.1)));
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

/// Column `c` of every run of `set` against time, in a panel titled `title` with value axis `y`.
pub fn column_panel<'a>(set: &'a [Cols], title: String, y: &str, c: &str) -> Panel<'a> {
    set.iter()
        .enumerate()
        .fold(Panel::new(title, "t [s]", y), |p, (i, cl)| {
            p.with(run_line(cl, i, &cl.t, get(cl, c)))
        })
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
            let mut p = column_panel(set, title, y, c);
            if zoom {
                p = p.x_range(window, t_end(set));
            }
            ps.push(p.legend(k == 0 && !zoom));
        }
    }
    ps
}

/// Whether a run is a time-triggered reference (drawn thin and dashed under the
/// event-triggered curves, which would otherwise hide it).
pub fn is_reference(cl: &Cols) -> bool {
    cl.label.starts_with("TT")
}

/// The line of run `cl` (the `i`-th of its set, which fixes its colour): solid, or thin and
/// dashed for a time-triggered reference.
pub fn run_line<'a>(cl: &Cols, i: usize, x: &'a [f64], y: &'a [f64]) -> Series<'a> {
    if is_reference(cl) {
        Series::new(cl.label.clone(), x, y, Style::Dashed)
            .colour(i)
            .thin()
    } else {
        Series::line(cl.label.clone(), x, y).colour(i)
    }
}

/// Held signal (torques) of run `cl`: a step line, thin for a time-triggered reference.
pub fn run_step<'a>(cl: &Cols, i: usize, x: &'a [f64], y: &'a [f64]) -> Series<'a> {
    let s = Series::new(cl.label.clone(), x, y, Style::Step).colour(i);
    if is_reference(cl) {
        s.thin()
    } else {
        s
    }
}

/// `b − a` of column `c` of two runs on the same time grid (the shorter length), NaN where
/// either is missing.
pub fn difference(a: &Cols, b: &Cols, c: &str) -> Vec<f64> {
    let (x, y) = (get(a, c), get(b, c));
    x.iter().zip(y).map(|(p, q)| q - p).collect()
}

/// Inter-event times of one run prepared for [`inter_event_figure`]: the gaps (s) against the
/// instant that ends each, and their histogram in whole samples.
pub struct Gaps {
    /// Legend label and colour index of the run.
    pub label: String,
    /// Palette index.
    pub colour: usize,
    /// Number of transmissions.
    pub events: usize,
    /// Instant of each event after the first, s.
    pub t: Vec<f64>,
    /// The gap that ends there, s.
    pub gap: Vec<f64>,
    /// Horizontal histogram outline: counts (x) against gap (y), bins one sample wide
    /// centred on each whole number of samples.
    pub hist_n: Vec<f64>,
    /// Ordinates of the outline, s.
    pub hist_s: Vec<f64>,
}

/// The gaps of a run with sample time `dt` (counted as whole samples: a gap of k samples is
/// `round(gap / dt)`, immune to float noise in the time column).
pub fn gaps(cl: &Cols, colour: usize, dt: f64) -> Gaps {
    let ev = events(cl);
    let t: Vec<f64> = ev.iter().skip(1).copied().collect();
    let gap: Vec<f64> = ev.windows(2).map(|w| w[1] - w[0]).collect();
    let mut counts: Vec<u32> = Vec::new();
    if dt > 0.0 {
        for g in &gap {
            let k = (g / dt).round();
            if k.is_finite() && k >= 1.0 {
                let k = k as usize;
                if counts.len() < k {
                    counts.resize(k, 0);
                }
                counts[k - 1] += 1;
            }
        }
    }
    let (mut hist_n, mut hist_s) = (Vec::new(), Vec::new());
    if !counts.is_empty() {
        hist_n.push(0.0);
        hist_s.push(0.5 * dt);
        for (i, &c) in counts.iter().enumerate() {
            let k = (i + 1) as f64;
            hist_n.extend([f64::from(c), f64::from(c)]);
            hist_s.extend([(k - 0.5) * dt, (k + 0.5) * dt]);
        }
        hist_n.push(0.0);
        hist_s.push((counts.len() as f64 + 0.5) * dt);
    }
    Gaps {
        label: cl.label.clone(),
        colour,
        events: ev.len(),
        t,
        gap,
        hist_n,
        hist_s,
    }
}

/// The gaps of the event-triggered runs of `set` (each coloured by its place in the set), for
/// [`inter_event_figure`].
pub fn event_gaps(set: &[Cols]) -> Vec<Gaps> {
    set.iter()
        .enumerate()
        .filter(|(_, cl)| !is_reference(cl))
        .map(|(i, cl)| gaps(cl, i, sample_time(cl)))
        .collect()
}

/// The sample time of a trace (its first time step; 0 when it has fewer than two rows).
pub fn sample_time(cl: &Cols) -> f64 {
    match cl.t.as_slice() {
        [a, b, ..] => b - a,
        _ => 0.0,
    }
}

/// The inter-event figure the paper draws: one row per run, the inter-event time of every
/// event as a stem at its instant (left, wide) and the histogram of the gaps in whole samples
/// beside it on the same axis (right). Written as `<dir>/<stem>.{png,svg}`.
pub fn inter_event_figure(dir: &Path, stem: &str, title: &str, rows: &[Gaps]) -> Result<()> {
    if rows.is_empty() {
        return Ok(());
    }
    let top = rows
        .iter()
        .flat_map(|g| g.gap.iter().chain(&g.hist_s))
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max)
        .max(1e-3)
        * 1.05;
    let mut ps = Vec::new();
    for g in rows {
        let n = g.events;
        let mean = if g.gap.is_empty() {
            f64::NAN
        } else {
            g.gap.iter().sum::<f64>() / g.gap.len() as f64
        };
        let caption = if mean.is_finite() {
            format!("{}: N = {n}, mean {:.3} s", g.label, mean)
        } else {
            format!("{}: N = {n}", g.label)
        };
        ps.push(
            Panel::new(caption, "t [s]", "τ_k [s]")
                .with(Series::new(g.label.clone(), &g.t, &g.gap, Style::Stems).colour(g.colour))
                .y_range(0.0, top)
                .legend(false),
        );
        ps.push(
            Panel::new("histogram", "count", "τ_k [s]")
                .with(Series::line(g.label.clone(), &g.hist_n, &g.hist_s).colour(g.colour))
                .y_range(0.0, top)
                .legend(false),
        );
    }
    let height = (260 * rows.len() as u32 + 120).clamp(480, 1600);
    both(dir, stem, |f| {
        figure_weighted(f, title, &ps, rows.len(), &[3, 1], (1500, height))
    })
}

/// The bar charts of a study's runs: one category per run with metrics (a diverged run's label
/// marked `(div.)`), one bar group per series.
pub struct Bars<'a> {
    runs: Vec<&'a RunResult>,
    /// The categories, in run order.
    pub cats: Vec<String>,
}

impl<'a> Bars<'a> {
    /// The runs of `runs` that have metrics.
    pub fn new(runs: &'a [RunResult]) -> Self {
        let runs: Vec<&RunResult> = runs.iter().filter(|r| r.metrics.is_some()).collect();
        let cats = runs
            .iter()
            .map(|r| {
                if r.ok() {
                    r.label.clone()
                } else {
                    format!("{} (div.)", r.label)
                }
            })
            .collect();
        Bars { runs, cats }
    }

    /// `f` of each run's metrics, in category order.
    pub fn metric(&self, f: impl Fn(&Metrics) -> f64) -> Vec<f64> {
        self.runs
            .iter()
            .map(|r| r.metrics.as_ref().map(&f).unwrap_or(0.0))
            .collect()
    }

    /// The most entries of a per-joint metric over the runs.
    pub fn max_len(&self, f: impl Fn(&Metrics) -> usize) -> usize {
        self.runs
            .iter()
            .filter_map(|r| r.metrics.as_ref())
            .map(f)
            .max()
            .unwrap_or(0)
    }

    /// A bar chart of `series` (name, one value per category), 1700 × 800 px, as
    /// `<dir>/<stem>.{png,svg}`; `log` for a logarithmic value axis.
    pub fn chart(
        &self,
        dir: &Path,
        stem: &str,
        title: &str,
        value_label: &str,
        series: &[(String, Vec<f64>)],
        log: bool,
    ) -> Result<()> {
        both(dir, stem, |f| {
            bar_chart(f, title, value_label, &self.cats, series, log, (1700, 800))
        })
    }

    /// The control channel's payload rate, kbit/s (`bandwidth.{png,svg}`).
    pub fn bandwidth(&self, dir: &Path) -> Result<()> {
        let bw = vec![(
            "kbit/s".to_string(),
            self.metric(|m| m.bits_per_second / 1e3),
        )];
        self.chart(
            dir,
            "bandwidth",
            "Control-channel bandwidth",
            "payload [kbit/s]",
            &bw,
            false,
        )
    }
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
