//! Multi-panel line figures: time series, sample-and-hold signals, scatter points, x–z paths.
//!
//! A figure is a grid of `rows × cols` panels under one title. Each panel auto-ranges over the
//! finite points of all its series (2 % margin in x, 5 % in y; a panel may fix its x range),
//! breaks lines at non-finite points, decimates to the pixel grid (see [`crate::decimate`]), and
//! shows a legend when it has more than one series and [`Panel::legend`] is on (switch it off on
//! all but one panel of a figure whose panels share their series: one legend per figure).
//! Series are drawn last to first, so the first series (the subject of the figure) lies on top
//! of the others; colours follow the series order. An `equal_aspect` panel uses the same scale
//! on both axes (for paths in the x–z plane). A panel without any finite point is drawn empty
//! with "no data".

use std::path::Path;

use plotters::prelude::*;

use crate::axes::{finite_range, padded, Axis};
use crate::canvas::{check_size, invalid, render, Area, Failure, Theme};
use crate::decimate::{decimate_line, decimate_points, finite_runs, steps, Pt};
use crate::error::ReportError;
use crate::frame::{self, Labels, PixelMap};
use crate::legend::{polyline_ink, Legend, Placement, Swatch};
use crate::palette::colour;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Style {
    /// Straight segments between consecutive points.
    #[default]
    Line,
    /// Sample-and-hold: `y[i]` is held from `x[i]` to `x[i+1]` (actuator commands, ZOH signals).
    Step,
    /// A marker at each point, no line.
    Points,
    /// A dashed line (references, bounds).
    Dashed,
    /// A marker at each point with a vertical bar from `lo[i]` to `hi[i]` (confidence
    /// intervals), no line between points.
    ErrorBars,
    /// A vertical stem from 0 to each point, with a marker on top (inter-event times against
    /// time, impulses).
    Stems,
}

/// One data series of a panel. `x` and `y` must have the same length; non-finite points are
/// skipped (a line is broken there).
#[derive(Debug, Clone)]
pub struct Series<'a> {
    /// Legend text (the legend is shown when a panel has more than one series).
    pub label: String,
    /// Abscissae.
    pub x: &'a [f64],
    /// Ordinates, one per abscissa.
    pub y: &'a [f64],
    /// How to draw it.
    pub style: Style,
    /// Lower ends of the error bars ([`Style::ErrorBars`]; empty otherwise).
    pub lo: &'a [f64],
    /// Upper ends of the error bars.
    pub hi: &'a [f64],
    /// Palette index of the colour (default: the series' position in its panel), so that a
    /// quantity and its reference share a colour (an estimate solid, its truth dashed).
    pub colour: Option<usize>,
    /// Drawn with a thinner line (a reference run under the subject's curves).
    pub thin: bool,
}

impl<'a> Series<'a> {
    /// A series drawn in `style`.
    pub fn new(label: impl Into<String>, x: &'a [f64], y: &'a [f64], style: Style) -> Self {
        Series {
            label: label.into(),
            x,
            y,
            style,
            lo: &[],
            hi: &[],
            colour: None,
            thin: false,
        }
    }

    /// Sets [`Series::colour`] (a palette index).
    pub fn colour(mut self, index: usize) -> Self {
        self.colour = Some(index);
        self
    }

    /// Sets [`Series::thin`].
    pub fn thin(mut self) -> Self {
        self.thin = true;
        self
    }

    /// The palette index of the series at `position` in its panel.
    fn colour_at(&self, position: usize) -> usize {
        self.colour.unwrap_or(position)
    }

    /// Its line width under `theme`.
    fn width(&self, theme: &Theme) -> u32 {
        if self.thin {
            theme.line.saturating_sub(1).max(1)
        } else {
            theme.line
        }
    }

    /// Points `y` with error bars from `lo` to `hi` ([`Style::ErrorBars`]).
    pub fn error_bars(
        label: impl Into<String>,
        x: &'a [f64],
        y: &'a [f64],
        lo: &'a [f64],
        hi: &'a [f64],
    ) -> Self {
        Series {
            label: label.into(),
            x,
            y,
            style: Style::ErrorBars,
            lo,
            hi,
            colour: None,
            thin: false,
        }
    }

    /// A series drawn as a [`Style::Line`].
    pub fn line(label: impl Into<String>, x: &'a [f64], y: &'a [f64]) -> Self {
        Self::new(label, x, y, Style::Line)
    }
}

/// One panel (axes) of a figure.
#[derive(Debug, Clone, Default)]
pub struct Panel<'a> {
    /// Caption above the panel (may be empty).
    pub title: String,
    /// Description of the x axis, with unit (`"t [s]"`).
    pub x_label: String,
    /// Description of the y axis, with unit.
    pub y_label: String,
    /// The series, drawn in order with colours from [`crate::PALETTE`].
    pub series: Vec<Series<'a>>,
    /// Same scale on both axes (paths in the x–z plane).
    pub equal_aspect: bool,
    /// Show the legend (when there is more than one series). Default on.
    pub legend: bool,
    /// Fixed x range (default: auto from the data).
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range (default: auto from the data), e.g. to share an axis with a neighbour.
    pub y_range: Option<(f64, f64)>,
}

impl<'a> Panel<'a> {
    /// An empty panel with its captions.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            equal_aspect: false,
            legend: true,
            x_range: None,
            y_range: None,
        }
    }

    /// Adds a series.
    pub fn with(mut self, series: Series<'a>) -> Self {
        self.series.push(series);
        self
    }

    /// Sets [`Panel::equal_aspect`].
    pub fn equal_aspect(mut self, on: bool) -> Self {
        self.equal_aspect = on;
        self
    }

    /// Sets [`Panel::legend`].
    pub fn legend(mut self, on: bool) -> Self {
        self.legend = on;
        self
    }

    /// Sets [`Panel::y_range`] (points outside it are clipped).
    pub fn y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }

    /// Sets [`Panel::x_range`]: only points with `lo ≤ x ≤ hi` are drawn and ranged.
    pub fn x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }
}

/// Draws `panels` in a `rows × cols` grid (row-major) under `title` and writes a
/// `size = (width, height)` px PNG to `path`. Cells beyond `panels.len()` stay blank.
///
/// Errors: zero rows or columns, more panels than cells, no panels, a series whose `x` and `y`
/// lengths differ, an image side outside 64..=16384 px, or a failure to write `path`.
pub fn figure(
    path: &Path,
    title: &str,
    panels: &[Panel<'_>],
    rows: usize,
    cols: usize,
    size: (u32, u32),
) -> Result<(), ReportError> {
    figure_weighted(path, title, panels, rows, &vec![1; cols], size)
}

/// As [`figure`], with columns of unequal width: column `j` gets a share `widths[j] / Σ widths`
/// of the width (e.g. `[3, 1]`: a time series and a histogram beside it).
///
/// Errors: as [`figure`]; also an empty `widths` or one of zero width.
pub fn figure_weighted(
    path: &Path,
    title: &str,
    panels: &[Panel<'_>],
    rows: usize,
    widths: &[u32],
    size: (u32, u32),
) -> Result<(), ReportError> {
    check_size(path, size)?;
    let cols = widths.len();
    if widths.contains(&0) {
        return Err(invalid(
            path,
            format!("column widths {widths:?}: each must be > 0"),
        ));
    }
    if rows == 0 || cols == 0 {
        return Err(invalid(
            path,
            format!("grid {rows}×{cols}: needs at least one cell"),
        ));
    }
    if panels.is_empty() {
        return Err(invalid(path, "no panels to draw"));
    }
    if panels.len() > rows * cols {
        return Err(invalid(
            path,
            format!("{} panels do not fit a {rows}×{cols} grid", panels.len()),
        ));
    }
    for (p, panel) in panels.iter().enumerate() {
        for s in &panel.series {
            let bars = s.style == Style::ErrorBars;
            if bars && (s.lo.len() != s.x.len() || s.hi.len() != s.x.len()) {
                return Err(invalid(
                    path,
                    format!(
                        "panel {} (\"{}\"), series \"{}\": {} points but {} lower and {} upper bar ends",
                        p + 1,
                        panel.title,
                        s.label,
                        s.x.len(),
                        s.lo.len(),
                        s.hi.len()
                    ),
                ));
            }
            if s.x.len() != s.y.len() {
                return Err(invalid(
                    path,
                    format!(
                        "panel {} (\"{}\"), series \"{}\": x has {} points, y has {}",
                        p + 1,
                        panel.title,
                        s.label,
                        s.x.len(),
                        s.y.len()
                    ),
                ));
            }
        }
    }
    render(path, size, |root, theme| {
        let body = frame::caption(root, title, theme.title)?;
        let total: u32 = widths.iter().sum();
        let mut cells = Vec::with_capacity(rows * cols);
        for row in body.split_evenly((rows, 1)) {
            let w = f64::from(row.dim_in_pixel().0);
            let mut acc = 0;
            let breaks: Vec<i32> = widths[..cols - 1]
                .iter()
                .map(|&k| {
                    acc += k;
                    (w * f64::from(acc) / f64::from(total)).round() as i32
                })
                .collect();
            cells.extend(row.split_by_breakpoints(breaks, Vec::<i32>::new()));
        }
        for (cell, panel) in cells.iter().zip(panels) {
            draw_panel(cell, panel, theme)?;
        }
        Ok(())
    })
}

/// Tick counts suited to a plotting rectangle of `(w, h)` px: about one x tick per six
/// tick-font heights, one y tick per two and a half (at least three).
pub(crate) fn tick_targets((w, h): (u32, u32), theme: &Theme) -> (usize, usize) {
    let tx = (f64::from(w) / (6.0 * theme.tick)).clamp(2.0, 10.0) as usize;
    let ty = (f64::from(h) / (2.5 * theme.tick)).clamp(3.0, 8.0) as usize;
    (tx, ty)
}

/// Widens `x` or `y` so that one data unit has the same length in px on both axes.
fn equalize(x: (f64, f64), y: (f64, f64), (w, h): (u32, u32)) -> ((f64, f64), (f64, f64)) {
    let (w, h) = (f64::from(w.max(1)), f64::from(h.max(1)));
    let upp = ((x.1 - x.0) / w).max((y.1 - y.0) / h);
    let (cx, cy) = (0.5 * (x.0 + x.1), 0.5 * (y.0 + y.1));
    (
        (cx - 0.5 * upp * w, cx + 0.5 * upp * w),
        (cy - 0.5 * upp * h, cy + 0.5 * upp * h),
    )
}

/// Axes of a panel drawn into `area`: auto-ranged, equal-aspect if asked.
fn panel_axes(
    area: &Area<'_>,
    xr: (f64, f64),
    yr: (f64, f64),
    equal_aspect: bool,
    labels: Labels<'_>,
    theme: &Theme,
) -> Result<(Axis, Axis), Failure> {
    let (w, h) = area.dim_in_pixel();
    let (tx, ty) = tick_targets((w.saturating_sub(100), h.saturating_sub(60)), theme);
    let mut x = Axis::linear(xr.0, xr.1, tx);
    let mut y = Axis::linear(yr.0, yr.1, ty);
    for _ in 0..2 {
        let plot = frame::layout(area, &x, &y, labels, theme)?.plot;
        let (ex, ey) = if equal_aspect {
            equalize(xr, yr, plot)
        } else {
            (xr, yr)
        };
        let (tx, ty) = tick_targets(plot, theme);
        x = frame::fitted_x_axis(area, ex, tx, plot.0, theme)?;
        y = Axis::linear(ey.0, ey.1, ty);
    }
    Ok((x, y))
}

/// A series prepared for drawing at a given pixel map.
fn prepare(style: Style, runs: &[Vec<Pt>], map: &PixelMap) -> Vec<Vec<Pt>> {
    match style {
        Style::Line | Style::Dashed => runs.iter().map(|r| decimate_line(r, map)).collect(),
        Style::Step => runs.iter().map(|r| decimate_line(&steps(r), map)).collect(),
        Style::Points | Style::ErrorBars | Style::Stems => {
            vec![decimate_points(&runs.concat(), map)]
        }
    }
}

/// The finite points of a series inside the panel's x range, as runs (error bars: the point
/// and both bar ends, so that they are ranged too).
fn series_runs(s: &Series<'_>, xr: Option<(f64, f64)>) -> Vec<Vec<Pt>> {
    let inside = |x: f64| xr.is_none_or(|(a, b)| x >= a && x <= b);
    let keep = |run: Vec<Pt>| -> Vec<Pt> { run.into_iter().filter(|p| inside(p.0)).collect() };
    let mut runs: Vec<Vec<Pt>> = finite_runs(s.x, s.y)
        .into_iter()
        .map(keep)
        .filter(|r| !r.is_empty())
        .collect();
    if s.style == Style::ErrorBars {
        for ends in [s.lo, s.hi] {
            runs.extend(
                finite_runs(s.x, ends)
                    .into_iter()
                    .map(keep)
                    .filter(|r| !r.is_empty()),
            );
        }
    }
    runs
}

/// Draws one panel into `cell`.
fn draw_panel(cell: &Area<'_>, panel: &Panel<'_>, theme: &Theme) -> Result<(), Failure> {
    let area = frame::caption(cell, &panel.title, theme.caption)?;
    let runs: Vec<Vec<Vec<Pt>>> = panel
        .series
        .iter()
        .map(|s| series_runs(s, panel.x_range))
        .collect();
    let all = || runs.iter().flatten().flatten();
    // Stems stand on y = 0: keep it in range.
    let stem_base = panel
        .series
        .iter()
        .any(|s| s.style == Style::Stems)
        .then_some(0.0);
    let ranges =
        finite_range(all().map(|p| p.0)).zip(finite_range(all().map(|p| p.1).chain(stem_base)));
    let labels = Labels {
        x: &panel.x_label,
        y: &panel.y_label,
        x_tick: theme.tick,
    };
    let Some((xr, yr)) = ranges else {
        let (x, y) = panel_axes(&area, (0.0, 1.0), (0.0, 1.0), false, labels, theme)?;
        let chart = frame::build(&area, &x, &y, labels, theme)?;
        return frame::no_data(&chart, theme);
    };
    let xr = panel.x_range.unwrap_or(padded(xr, 0.02));
    let yr = panel.y_range.unwrap_or(padded(yr, 0.05));
    let (mut x, mut y) = panel_axes(&area, xr, yr, panel.equal_aspect, labels, theme)?;

    // Legend: inside if a corner is free, else in a strip above the chart.
    let mut legend = Legend::default();
    let mut chart_area = area.clone();
    let labelled = panel.series.iter().filter(|s| !s.label.is_empty()).count();
    if labelled > 1 && panel.legend {
        for (i, s) in panel.series.iter().enumerate() {
            if s.label.is_empty() {
                continue;
            }
            let c = colour(s.colour_at(i));
            let swatch = match s.style {
                Style::Line | Style::Step => Swatch::Line(c, s.width(theme)),
                Style::Dashed => Swatch::Dashed(c, s.width(theme)),
                Style::Points | Style::ErrorBars | Style::Stems => Swatch::Marker(c),
            };
            legend.push(swatch, &s.label);
        }
        let plot = frame::layout(&area, &x, &y, labels, theme)?.plot;
        let map = PixelMap::of_axes(&x, &y, plot);
        let mut ink = Vec::new();
        for (s, r) in panel.series.iter().zip(&runs) {
            polyline_ink(&prepare(s.style, r, &map), &map, &mut ink);
        }
        match legend.place(&area, plot, &ink, theme)? {
            Placement::Inside(px, py) => {
                let mut chart = frame::build(&area, &x, &y, labels, theme)?;
                draw_series(&mut chart, panel, &runs, &x, &y, theme)?;
                let plot_area = chart.plotting_area().strip_coord_spec();
                return legend.draw_inside(&plot_area, (px, py), theme);
            }
            Placement::Strip(h) => {
                let (strip, rest) = area.split_vertically(h);
                legend.draw_strip(&strip, theme)?;
                chart_area = rest;
                (x, y) = panel_axes(&chart_area, xr, yr, panel.equal_aspect, labels, theme)?;
            }
        }
    }
    let mut chart = frame::build(&chart_area, &x, &y, labels, theme)?;
    draw_series(&mut chart, panel, &runs, &x, &y, theme)
}

/// Draws the series of `panel` on `chart`.
fn draw_series(
    chart: &mut frame::Chart<'_, '_>,
    panel: &Panel<'_>,
    runs: &[Vec<Vec<Pt>>],
    x: &Axis,
    y: &Axis,
    theme: &Theme,
) -> Result<(), Failure> {
    let map = PixelMap::of(chart, x, y);
    // Last to first: the first series ends on top.
    for (i, (s, r)) in panel.series.iter().zip(runs).enumerate().rev() {
        let c = colour(s.colour_at(i));
        let width = s.width(theme);
        let inside = |v: f64| panel.x_range.is_none_or(|(a, b)| v >= a && v <= b);
        let drawn = if s.style == Style::ErrorBars {
            let pts: Vec<Pt> = (0..s.x.len())
                .filter(|&k| s.x[k].is_finite() && s.y[k].is_finite() && inside(s.x[k]))
                .map(|k| (s.x[k], s.y[k]))
                .collect();
            vec![decimate_points(&pts, &map)]
        } else {
            prepare(s.style, r, &map)
        };
        match s.style {
            Style::Line | Style::Step => {
                frame::draw_lines(chart, &drawn, c, width, false, theme.vector)?
            }
            Style::Dashed => frame::draw_lines(chart, &drawn, c, width, true, theme.vector)?,
            Style::Stems => {
                let stems: Vec<Vec<Pt>> = drawn
                    .iter()
                    .flatten()
                    .map(|&(px, py)| vec![(px, 0.0), (px, py)])
                    .collect();
                frame::draw_lines(chart, &stems, c, width.min(2), false, theme.vector)?;
                let radius = (theme.line + 1) as i32;
                chart.draw_series(
                    drawn
                        .into_iter()
                        .flatten()
                        .map(|p| Circle::new(p, radius, c.filled())),
                )?;
            }
            Style::ErrorBars => {
                let bars: Vec<Vec<Pt>> = (0..s.x.len())
                    .filter(|&k| {
                        inside(s.x[k])
                            && s.x[k].is_finite()
                            && s.lo[k].is_finite()
                            && s.hi[k].is_finite()
                    })
                    .map(|k| vec![(s.x[k], s.lo[k]), (s.x[k], s.hi[k])])
                    .collect();
                frame::draw_lines(chart, &bars, c, theme.line, false, theme.vector)?;
                let radius = (theme.line + 2) as i32;
                chart.draw_series(
                    drawn
                        .into_iter()
                        .flatten()
                        .map(|p| Circle::new(p, radius, c.filled())),
                )?;
            }
            Style::Points => {
                let radius = (theme.line + 1) as i32;
                chart.draw_series(
                    drawn
                        .into_iter()
                        .flatten()
                        .map(|p| Circle::new(p, radius, c.filled())),
                )?;
            }
        }
    }
    Ok(())
}
