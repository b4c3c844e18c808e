//! Histograms: `bins` equal-width bins over the finite values of all data sets together, so
//! overlaid sets share their bin edges (inter-event times of several controllers).
//!
//! Bin `k` holds `lo + k·w <= v < lo + (k+1)·w`, the last bin also holds `v = hi`. One set is
//! drawn as solid bars; several as translucent bars with an outline, in palette order. Constant
//! data gets a range of ±10 % around its value.

use std::path::Path;

use plotters::prelude::*;

use crate::axes::{finite_range, padded, Axis};
use crate::canvas::{check_size, invalid, render, Area, Failure, Theme};
use crate::error::ReportError;
use crate::figure::tick_targets;
use crate::frame::{self, Labels, PixelMap};
use crate::legend::{make_room, Ink, Legend, Swatch};
use crate::palette::colour;

/// The largest number of bins accepted.
const MAX_BINS: usize = 10_000;

/// Draws a histogram of `sets[j] = (name, values)` with `bins` equal bins and writes it to
/// `path` as PNG. Non-finite values are ignored. The y axis is the count per bin.
pub fn histogram(
    path: &Path,
    title: &str,
    x_label: &str,
    sets: &[(String, &[f64])],
    bins: usize,
    size: (u32, u32),
) -> Result<(), ReportError> {
    check_size(path, size)?;
    if bins == 0 || bins > MAX_BINS {
        return Err(invalid(
            path,
            format!("bins = {bins}: must be in 1..={MAX_BINS}"),
        ));
    }
    render(path, size, |root, theme| {
        let area = frame::caption(root, title, theme.title)?;
        draw(&area, x_label, sets, bins, theme)
    })
}

/// Counts of `values` in `bins` equal bins over `lo..=hi`.
pub(crate) fn bin_counts(values: &[f64], (lo, hi): (f64, f64), bins: usize) -> Vec<u64> {
    let mut counts = vec![0u64; bins];
    let w = (hi - lo) / bins as f64;
    for &v in values.iter().filter(|v| v.is_finite()) {
        let k = ((v - lo) / w).floor();
        if k >= 0.0 && v <= hi {
            counts[(k as usize).min(bins - 1)] += 1;
        }
    }
    counts
}

fn draw(
    area: &Area<'_>,
    x_label: &str,
    sets: &[(String, &[f64])],
    bins: usize,
    theme: &Theme,
) -> Result<(), Failure> {
    let labels = Labels {
        x: x_label,
        y: "count",
        x_tick: theme.tick,
    };
    let range = finite_range(sets.iter().flat_map(|s| s.1.iter().copied()));
    let Some((lo, hi)) = range else {
        let x = Axis::linear(0.0, 1.0, 5);
        let y = Axis::linear(0.0, 1.0, 5);
        let chart = frame::build(area, &x, &y, labels, theme)?;
        return frame::no_data(&chart, theme);
    };
    let edges = if hi > lo {
        (lo, hi)
    } else {
        padded((lo, hi), 0.0)
    };
    let counts: Vec<Vec<u64>> = sets.iter().map(|s| bin_counts(s.1, edges, bins)).collect();
    let max = counts.iter().flatten().copied().max().unwrap_or(0).max(1);
    let xr = padded(edges, 0.02);
    let axes = |area: &Area<'_>| -> Result<(Axis, Axis), Failure> {
        let (w, h) = area.dim_in_pixel();
        let (tx, ty) = tick_targets((w.saturating_sub(100), h.saturating_sub(80)), theme);
        let x = frame::fitted_x_axis(area, xr, tx, w.saturating_sub(100), theme)?;
        let y = Axis::linear(0.0, max as f64 * 1.08, ty.min(max as usize).max(1));
        Ok((x, y))
    };
    let (x, y) = axes(area)?;
    let bw = (edges.1 - edges.0) / bins as f64;
    let rects = |j: usize| {
        counts[j]
            .iter()
            .enumerate()
            .filter(|(_, &c)| c > 0)
            .map(move |(k, &c)| {
                let x0 = edges.0 + k as f64 * bw;
                ((x0, 0.0), (x0 + bw, c as f64))
            })
    };
    let several = sets.len() > 1;
    let alpha = if several { 0.3 } else { 0.85 };
    let mut legend = Legend::default();
    if several {
        for (j, (name, _)) in sets.iter().enumerate() {
            legend.push(Swatch::Patch(colour(j), alpha), name);
        }
    }
    let plot = frame::layout(area, &x, &y, labels, theme)?.plot;
    let map = PixelMap::of_axes(&x, &y, plot);
    let ink: Vec<Ink> = (0..sets.len())
        .flat_map(rects)
        .map(|(a, b)| {
            let (p, q) = (map.px(a), map.px(b));
            Ink::Rect(p.0, p.1, q.0, q.1)
        })
        .collect();
    let (chart_area, inside) = make_room(area, &legend, plot, &ink, theme)?;
    let (x, y) = if inside.is_none() && several {
        axes(&chart_area)?
    } else {
        (x, y)
    };
    let mut chart = frame::build(&chart_area, &x, &y, labels, theme)?;
    for (j, set_counts) in counts.iter().enumerate() {
        let c = colour(j);
        chart.draw_series(rects(j).map(|(a, b)| Rectangle::new([a, b], c.mix(alpha).filled())))?;
        if several {
            // Outline of the histogram as a step line.
            let mut outline = vec![(edges.0, 0.0)];
            for (k, &n) in set_counts.iter().enumerate() {
                let x0 = edges.0 + k as f64 * bw;
                outline.push((x0, n as f64));
                outline.push((x0 + bw, n as f64));
            }
            outline.push((edges.1, 0.0));
            frame::draw_lines(&mut chart, &[outline], c, theme.line, false, theme.vector)?;
        } else {
            // Thin white gaps between adjacent bars.
            chart.draw_series(
                rects(j).map(|(a, b)| Rectangle::new([a, b], WHITE.stroke_width(1))),
            )?;
        }
    }
    if let Some(pos) = inside {
        legend.draw_inside(&chart.plotting_area().strip_coord_spec(), pos, theme)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_cover_the_closed_range() {
        let v = [0.0, 0.5, 1.0, 1.5, 2.0, f64::NAN, 2.0];
        assert_eq!(bin_counts(&v, (0.0, 2.0), 2), vec![2, 4]);
        assert_eq!(bin_counts(&v, (0.0, 2.0), 4), vec![1, 1, 1, 3]);
    }
}
