//! The frame shared by every chart: caption, layout of the label areas, axes with ticks and
//! grid, the legend box, the "no data" note, and the data → pixel map used for decimation.
//!
//! Layout is measured, not guessed: the y label area is as wide as the widest tick label plus
//! the rotated axis description; the right margin leaves room for half of the last x tick label.

use std::ops::Range;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::axes::Axis;
use crate::canvas::{Area, Failure, Theme};

/// The chart type every figure draws on: both axes `f64` with explicit ticks.
pub(crate) type Chart<'a, 'b> =
    ChartContext<'a, crate::canvas::Backend<'b>, Cartesian2d<Ticked, Ticked>>;

/// A linear `f64` coordinate whose key points (ticks, grid lines) are given, not computed.
#[derive(Debug, Clone)]
pub(crate) struct Ticked {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
}

impl Ticked {
    fn of(axis: &Axis) -> Self {
        Ticked {
            lo: axis.lo,
            hi: axis.hi,
            ticks: axis.ticks.clone(),
        }
    }
}

impl Ranged for Ticked {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, (p0, p1): (i32, i32)) -> i32 {
        let t = (v - self.lo) / (self.hi - self.lo);
        let p = f64::from(p0) + t * f64::from(p1 - p0);
        // Clamp far-away values so that the integer conversion stays meaningful.
        p.clamp(-1e6, 1e6).round() as i32
    }

    fn key_points<H: KeyPointHint>(&self, _hint: H) -> Vec<f64> {
        self.ticks.clone()
    }

    fn range(&self) -> Range<f64> {
        self.lo..self.hi
    }
}

/// Length of the tick marks, px.
const TICK_MARK: i32 = 5;

/// Draws `text` as a caption at the top of `area` (if not empty); returns the area below it.
pub(crate) fn caption<'b>(area: &Area<'b>, text: &str, size: f64) -> Result<Area<'b>, Failure> {
    if text.trim().is_empty() {
        Ok(area.clone())
    } else {
        Ok(area.titled(text, Theme::font(size))?)
    }
}

/// Width and height of `text` at `size` px in the embedded font.
pub(crate) fn text_size(area: &Area<'_>, text: &str, size: f64) -> Result<(u32, u32), Failure> {
    if text.is_empty() {
        return Ok((0, 0));
    }
    Ok(area.estimate_text_size(text, &Theme::font(size).into())?)
}

/// A linear x axis over `r` with about `target` ticks, fewer if their labels would collide on
/// a `plot_w` px wide axis.
pub(crate) fn fitted_x_axis(
    area: &Area<'_>,
    r: (f64, f64),
    target: usize,
    plot_w: u32,
    theme: &Theme,
) -> Result<Axis, Failure> {
    let mut target = target.max(2);
    loop {
        let axis = Axis::linear(r.0, r.1, target);
        let mut widest = 0;
        for l in &axis.labels {
            widest = widest.max(text_size(area, l, theme.tick)?.0 as i32);
        }
        let n = axis.ticks.len().max(1) as i32;
        if target <= 2 || (widest + 3 * theme.gap) * n <= plot_w as i32 {
            return Ok(axis);
        }
        target -= 1;
    }
}

/// Pixel layout of one chart inside its area.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Layout {
    margin_left: i32,
    margin_right: i32,
    margin_top: i32,
    margin_bottom: i32,
    x_area: i32,
    y_area: i32,
    /// Size of the plotting rectangle, px.
    pub plot: (u32, u32),
}

/// Axis descriptions and tick label font size of a chart.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Labels<'s> {
    /// Description under the x axis.
    pub x: &'s str,
    /// Description left of the y axis (rotated).
    pub y: &'s str,
    /// Font size of the x tick labels (categorical axes may shrink it).
    pub x_tick: f64,
}

/// Measures the layout for the given axes and descriptions.
pub(crate) fn layout(
    area: &Area<'_>,
    x: &Axis,
    y: &Axis,
    labels: Labels<'_>,
    theme: &Theme,
) -> Result<Layout, Failure> {
    let gap = theme.gap;
    let mut y_tick_w = 0;
    let mut y_tick_h = 0;
    for l in &y.labels {
        let (w, h) = text_size(area, l, theme.tick)?;
        y_tick_w = y_tick_w.max(w as i32);
        y_tick_h = y_tick_h.max(h as i32);
    }
    let x_tick_h = text_size(area, "0.9", labels.x_tick)?.1 as i32;
    let last_x_w = x
        .labels
        .last()
        .map(|l| text_size(area, l, labels.x_tick))
        .transpose()?
        .map_or(0, |(w, _)| w as i32);
    let axis_h = text_size(area, "Ag", theme.axis)?.1 as i32;
    let x_desc = if labels.x.is_empty() { 0 } else { axis_h + gap };
    let y_desc = if labels.y.is_empty() { 0 } else { axis_h + gap };
    let x_area = TICK_MARK + gap + x_tick_h + x_desc + gap;
    let y_area = TICK_MARK + gap + y_tick_w + y_desc + gap;
    let margin_left = gap;
    let margin_right = (3 * gap).max(last_x_w / 2 + gap);
    let margin_top = (2 * gap).max(y_tick_h / 2 + gap);
    let margin_bottom = gap;
    let (w, h) = area.dim_in_pixel();
    let plot_w = (w as i32 - margin_left - margin_right - y_area).max(1) as u32;
    let plot_h = (h as i32 - margin_top - margin_bottom - x_area).max(1) as u32;
    Ok(Layout {
        margin_left,
        margin_right,
        margin_top,
        margin_bottom,
        x_area,
        y_area,
        plot: (plot_w, plot_h),
    })
}

/// Builds the chart and draws its axes, ticks and grid.
pub(crate) fn build<'a, 'b>(
    area: &'a Area<'b>,
    x: &Axis,
    y: &Axis,
    labels: Labels<'_>,
    theme: &Theme,
) -> Result<Chart<'a, 'b>, Failure> {
    let lay = layout(area, x, y, labels, theme)?;
    let mut chart = ChartBuilder::on(area)
        .margin_left(lay.margin_left)
        .margin_right(lay.margin_right)
        .margin_top(lay.margin_top)
        .margin_bottom(lay.margin_bottom)
        .x_label_area_size(lay.x_area)
        .y_label_area_size(lay.y_area)
        .build_cartesian_2d(Ticked::of(x), Ticked::of(y))?;
    let xf = |v: &f64| x.label_of(*v);
    let yf = |v: &f64| y.label_of(*v);
    let mut mesh = chart.configure_mesh();
    mesh.x_label_formatter(&xf)
        .y_label_formatter(&yf)
        .x_label_style(Theme::font(labels.x_tick))
        .y_label_style(Theme::font(theme.tick))
        .axis_desc_style(Theme::font(theme.axis))
        .bold_line_style(BLACK.mix(0.13))
        .light_line_style(TRANSPARENT)
        .axis_style(BLACK.mix(0.7))
        .set_all_tick_mark_size(TICK_MARK);
    if !labels.x.is_empty() {
        mesh.x_desc(labels.x);
    }
    if !labels.y.is_empty() {
        mesh.y_desc(labels.y);
    }
    if !x.grid {
        mesh.disable_x_mesh();
    }
    if !y.grid {
        mesh.disable_y_mesh();
    }
    mesh.draw()?;
    Ok(chart)
}

/// Writes "no data" in the middle of the plotting area.
pub(crate) fn no_data(chart: &Chart<'_, '_>, theme: &Theme) -> Result<(), Failure> {
    let area = chart.plotting_area().strip_coord_spec();
    let (w, h) = area.dim_in_pixel();
    let grey = BLACK.mix(0.5);
    let style = TextStyle::from(Theme::font(theme.caption))
        .color(&grey)
        .pos(Pos::new(HPos::Center, VPos::Center));
    area.draw_text("no data", &style, (w as i32 / 2, h as i32 / 2))?;
    Ok(())
}

/// Maps data coordinates to pixel columns / rows of the plotting area (for decimation).
#[derive(Debug, Clone, Copy)]
pub(crate) struct PixelMap {
    x0: f64,
    sx: f64,
    y0: f64,
    sy: f64,
    h: f64,
}

impl PixelMap {
    /// The map of a chart over axes `x`, `y`.
    pub fn of(chart: &Chart<'_, '_>, x: &Axis, y: &Axis) -> Self {
        Self::new(
            (x.lo, x.hi),
            (y.lo, y.hi),
            chart.plotting_area().dim_in_pixel(),
        )
    }

    /// The map of ranges `x`, `y` onto a `w × h` px rectangle.
    pub fn new(x: (f64, f64), y: (f64, f64), (w, h): (u32, u32)) -> Self {
        PixelMap {
            x0: x.0,
            sx: f64::from(w) / (x.1 - x.0),
            y0: y.0,
            sy: f64::from(h) / (y.1 - y.0),
            h: f64::from(h),
        }
    }

    /// The map of axes `x`, `y` onto a `plot` px rectangle.
    pub fn of_axes(x: &Axis, y: &Axis, plot: (u32, u32)) -> Self {
        Self::new((x.lo, x.hi), (y.lo, y.hi), plot)
    }

    /// Position of `(x, y)` in px from the top-left corner of the plotting area.
    pub fn px(&self, (x, y): (f64, f64)) -> (f64, f64) {
        ((x - self.x0) * self.sx, self.h - (y - self.y0) * self.sy)
    }

    /// Pixel column of `x`.
    pub fn col(&self, x: f64) -> i64 {
        ((x - self.x0) * self.sx).floor() as i64
    }

    /// Pixel row of `y` (counted upwards).
    pub fn row(&self, y: f64) -> i64 {
        ((y - self.y0) * self.sy).floor() as i64
    }
}

/// Draws polylines (data coordinates) in `colour`, `width` px wide, solid or dashed.
///
/// Wide solid lines are drawn segment by segment: plotters fills a wide path as one polygon,
/// which leaves holes and miter spikes where a dense signal folds back on itself.
pub(crate) fn draw_lines(
    chart: &mut Chart<'_, '_>,
    runs: &[Vec<(f64, f64)>],
    colour: RGBColor,
    width: u32,
    dashed: bool,
    vector: bool,
) -> Result<(), Failure> {
    let style = colour.stroke_width(width);
    if dashed {
        let d = 3 * width + 3;
        chart.draw_series(
            runs.iter()
                .map(|r| DashedPathElement::new(r.clone(), d, d, style)),
        )?;
    } else if width <= 1 || vector {
        chart.draw_series(runs.iter().map(|r| PathElement::new(r.clone(), style)))?;
    } else {
        chart.draw_series(runs.iter().flat_map(|r| {
            r.windows(2)
                .filter(|w| w[0] != w[1])
                .map(move |w| PathElement::new(vec![w[0], w[1]], style))
        }))?;
    }
    // Runs that collapse to a single point (one sample, or a constant path) would be invisible.
    chart.draw_series(
        runs.iter()
            .filter(|r| r.first().is_some_and(|p0| r.iter().all(|p| p == p0)))
            .map(|r| Circle::new(r[0], width.max(2), style.filled())),
    )?;
    Ok(())
}
