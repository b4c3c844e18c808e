//! Band plots: for each curve, a mean line over a shaded band `lo..hi` (mean ± std, min–max
//! over seeds) against a swept parameter (threshold, delay, loss rate).
//!
//! `x` should be ascending. The band is broken wherever `x`, `lo` or `hi` is non-finite, the
//! line wherever `x` or `mean` is. Colours follow the palette; a legend names the curves when
//! there is more than one.

use std::path::Path;

use plotters::prelude::*;

use crate::axes::{finite_range, padded, union, Axis};
use crate::canvas::{check_size, invalid, render, Area, Failure, Theme};
use crate::decimate::{decimate_line, finite_runs, Pt};
use crate::error::ReportError;
use crate::figure::tick_targets;
use crate::frame::{self, Labels, PixelMap};
use crate::legend::{make_room, polyline_ink, Ink, Legend, Swatch};
use crate::palette::colour;

/// Opacity of the bands.
const BAND_ALPHA: f64 = 0.22;

/// One curve of a [`band_plot`]: all four slices have the same length.
#[derive(Debug, Clone)]
pub struct BandCurve<'a> {
    /// Legend text.
    pub label: String,
    /// The swept parameter, ascending.
    pub x: &'a [f64],
    /// The central line (mean, median).
    pub mean: &'a [f64],
    /// Lower edge of the band.
    pub lo: &'a [f64],
    /// Upper edge of the band.
    pub hi: &'a [f64],
}

/// Draws `curves` as mean lines over shaded bands and writes the figure to `path` as PNG.
pub fn band_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    curves: &[BandCurve<'_>],
    size: (u32, u32),
) -> Result<(), ReportError> {
    check_size(path, size)?;
    for c in curves {
        let n = c.x.len();
        if c.mean.len() != n || c.lo.len() != n || c.hi.len() != n {
            return Err(invalid(
                path,
                format!(
                    "curve \"{}\": x, mean, lo, hi have {}, {}, {}, {} points",
                    c.label,
                    n,
                    c.mean.len(),
                    c.lo.len(),
                    c.hi.len()
                ),
            ));
        }
    }
    render(path, size, |root, theme| {
        let area = frame::caption(root, title, theme.title)?;
        draw(&area, x_label, y_label, curves, theme)
    })
}

/// Runs of band polygons: `(x, lo, hi)` all finite.
fn band_runs(c: &BandCurve<'_>) -> Vec<Vec<(f64, f64, f64)>> {
    let mut runs = Vec::new();
    let mut cur = Vec::new();
    for ((&x, &lo), &hi) in c.x.iter().zip(c.lo).zip(c.hi) {
        if x.is_finite() && lo.is_finite() && hi.is_finite() {
            cur.push((x, lo, hi));
        } else if !cur.is_empty() {
            runs.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    runs
}

/// The outline of a band run as a polygon: lower edge forward, upper edge back.
fn polygon(run: &[(f64, f64, f64)]) -> Vec<Pt> {
    run.iter()
        .map(|&(x, lo, _)| (x, lo))
        .chain(run.iter().rev().map(|&(x, _, hi)| (x, hi)))
        .collect()
}

fn draw(
    area: &Area<'_>,
    x_label: &str,
    y_label: &str,
    curves: &[BandCurve<'_>],
    theme: &Theme,
) -> Result<(), Failure> {
    let labels = Labels {
        x: x_label,
        y: y_label,
        x_tick: theme.tick,
    };
    let lines: Vec<Vec<Vec<Pt>>> = curves.iter().map(|c| finite_runs(c.x, c.mean)).collect();
    let bands: Vec<Vec<Vec<(f64, f64, f64)>>> = curves.iter().map(band_runs).collect();
    let xr = union(
        finite_range(lines.iter().flatten().flatten().map(|p| p.0)),
        finite_range(bands.iter().flatten().flatten().map(|p| p.0)),
    );
    let yr = union(
        finite_range(lines.iter().flatten().flatten().map(|p| p.1)),
        finite_range(bands.iter().flatten().flatten().flat_map(|p| [p.1, p.2])),
    );
    let axes = |area: &Area<'_>, xr: (f64, f64), yr: (f64, f64)| -> Result<(Axis, Axis), Failure> {
        let (w, h) = area.dim_in_pixel();
        let (tx, ty) = tick_targets((w.saturating_sub(100), h.saturating_sub(80)), theme);
        let x = frame::fitted_x_axis(area, xr, tx, w.saturating_sub(100), theme)?;
        Ok((x, Axis::linear(yr.0, yr.1, ty)))
    };
    let (Some(xr), Some(yr)) = (xr, yr) else {
        let (x, y) = axes(area, (0.0, 1.0), (0.0, 1.0))?;
        let chart = frame::build(area, &x, &y, labels, theme)?;
        return frame::no_data(&chart, theme);
    };
    let (xr, yr) = (padded(xr, 0.02), padded(yr, 0.05));
    let (x, y) = axes(area, xr, yr)?;

    let mut legend = Legend::default();
    if curves.len() > 1 {
        for (i, c) in curves.iter().enumerate() {
            legend.push(Swatch::Band(colour(i), theme.line, BAND_ALPHA), &c.label);
        }
    }
    let plot = frame::layout(area, &x, &y, labels, theme)?.plot;
    let map = PixelMap::of_axes(&x, &y, plot);
    let mut ink = Vec::new();
    for (l, b) in lines.iter().zip(&bands) {
        let decimated: Vec<Vec<Pt>> = l.iter().map(|r| decimate_line(r, &map)).collect();
        polyline_ink(&decimated, &map, &mut ink);
        for &(bx, lo, hi) in b.iter().flatten() {
            let (p, q) = (map.px((bx, lo)), map.px((bx, hi)));
            ink.push(Ink::Seg(p.0, p.1, q.0, q.1));
        }
        polyline_ink(
            &b.iter().map(|r| polygon(r)).collect::<Vec<_>>(),
            &map,
            &mut ink,
        );
    }
    let (chart_area, inside) = make_room(area, &legend, plot, &ink, theme)?;
    let (x, y) = if inside.is_none() && curves.len() > 1 {
        axes(&chart_area, xr, yr)?
    } else {
        (x, y)
    };
    let mut chart = frame::build(&chart_area, &x, &y, labels, theme)?;
    let map = PixelMap::of(&chart, &x, &y);
    for (i, b) in bands.iter().enumerate() {
        let c = colour(i);
        chart.draw_series(
            b.iter()
                .map(|r| Polygon::new(polygon(r), c.mix(BAND_ALPHA).filled())),
        )?;
    }
    for (i, l) in lines.iter().enumerate() {
        let decimated: Vec<Vec<Pt>> = l.iter().map(|r| decimate_line(r, &map)).collect();
        frame::draw_lines(
            &mut chart,
            &decimated,
            colour(i),
            theme.line,
            false,
            theme.vector,
        )?;
    }
    if let Some(pos) = inside {
        legend.draw_inside(&chart.plotting_area().strip_coord_spec(), pos, theme)?;
    }
    Ok(())
}
