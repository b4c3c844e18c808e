//! Grouped bar charts: categories along x (controllers), one bar per group member
//! (`e_px`, `e_pz`, `e_phi`) within each category, linear or logarithmic y.
//!
//! Linear charts always include zero; log charts span whole decades around the positive
//! values. A value that cannot be drawn (non-finite, or not positive on a log axis) leaves a gap.
//! Category labels shrink (down to 70 %) and are then shortened with "…" when they do not fit.

use std::path::Path;

use plotters::prelude::*;

use crate::axes::{finite_range, Axis};
use crate::canvas::{check_size, invalid, render, Area, Failure, Theme};
use crate::error::ReportError;
use crate::figure::tick_targets;
use crate::frame::{self, text_size, Labels, PixelMap};
use crate::legend::{make_room, Ink, Legend, Swatch};
use crate::palette::colour;

/// Share of a category's width taken by its bars.
const GROUP_WIDTH: f64 = 0.8;

/// Draws a grouped bar chart and writes it to `path` as PNG.
///
/// `groups[j] = (name, values)` gives one value per category (`values.len() ==
/// categories.len()`); bar `j` of category `i` shows `groups[j].1[i]`. With `log_y` the y axis
/// is logarithmic. A legend names the groups when there is more than one.
pub fn bar_chart(
    path: &Path,
    title: &str,
    y_label: &str,
    categories: &[String],
    groups: &[(String, Vec<f64>)],
    log_y: bool,
    size: (u32, u32),
) -> Result<(), ReportError> {
    check_size(path, size)?;
    for (name, values) in groups {
        if values.len() != categories.len() {
            return Err(invalid(
                path,
                format!(
                    "group \"{name}\" has {} values for {} categories",
                    values.len(),
                    categories.len()
                ),
            ));
        }
    }
    render(path, size, |root, theme| {
        let area = frame::caption(root, title, theme.title)?;
        draw(&area, y_label, categories, groups, log_y, theme)
    })
}

/// Whether `v` can be drawn as a bar.
fn drawable(v: f64, log_y: bool) -> bool {
    v.is_finite() && (!log_y || v > 0.0)
}

fn draw(
    area: &Area<'_>,
    y_label: &str,
    categories: &[String],
    groups: &[(String, Vec<f64>)],
    log_y: bool,
    theme: &Theme,
) -> Result<(), Failure> {
    let values = groups
        .iter()
        .flat_map(|g| g.1.iter().copied())
        .filter(|&v| drawable(v, log_y));
    let range = if log_y {
        finite_range(values.map(f64::log10))
    } else {
        finite_range(values)
    };
    let (_, h) = area.dim_in_pixel();
    let (_, ty) = tick_targets((100, h.saturating_sub(80)), theme);
    let y_axis = |ty: usize| match range {
        None => Axis::linear(0.0, 1.0, ty),
        Some((lo, hi)) if log_y => {
            let (lo, mut hi) = (lo.floor(), hi.ceil());
            if hi <= lo {
                hi = lo + 1.0;
            }
            Axis::log10(lo, hi, ty)
        }
        Some((lo, hi)) => {
            let (lo, hi) = (lo.min(0.0), hi.max(0.0));
            let span = if hi > lo { hi - lo } else { 1.0 };
            let lo = if lo < 0.0 { lo - 0.05 * span } else { 0.0 };
            let hi = if hi > 0.0 || lo == 0.0 {
                hi + 0.08 * span
            } else {
                0.0
            };
            Axis::linear(lo, hi, ty)
        }
    };
    let mut y = y_axis(ty);
    let mut x = Axis::categorical(categories);
    let mut labels = Labels {
        x: "",
        y: y_label,
        x_tick: theme.tick,
    };
    // Fit the category labels to their slots.
    let plot = frame::layout(area, &x, &y, labels, theme)?.plot;
    let slot = f64::from(plot.0) / categories.len().max(1) as f64 - 2.0 * f64::from(theme.gap);
    let mut widest = 0.0f64;
    for c in categories {
        widest = widest.max(f64::from(text_size(area, c, theme.tick)?.0));
    }
    if widest > slot {
        labels.x_tick = (theme.tick * slot / widest).max(0.7 * theme.tick).floor();
        x.labels = Vec::with_capacity(categories.len());
        for c in categories {
            x.labels.push(shorten(area, c, labels.x_tick, slot)?);
        }
    }

    let base = y.lo.max(if log_y { y.lo } else { 0.0 }).min(y.hi);
    let bars = |x: &Axis, y: &Axis, plot: (u32, u32)| {
        let map = PixelMap::of_axes(x, y, plot);
        let n = groups.len().max(1) as f64;
        let w = GROUP_WIDTH / n;
        let mut out = Vec::new();
        for (j, (_, vals)) in groups.iter().enumerate() {
            for (i, &v) in vals.iter().enumerate() {
                if !drawable(v, log_y) {
                    continue;
                }
                let top = if log_y { v.log10() } else { v };
                let x0 = i as f64 - GROUP_WIDTH / 2.0 + j as f64 * w + 0.06 * w;
                let x1 = x0 + 0.88 * w;
                out.push((j, (x0, base.min(top)), (x1, base.max(top))));
            }
        }
        (out, map)
    };

    let mut legend = Legend::default();
    if groups.len() > 1 {
        for (j, (name, _)) in groups.iter().enumerate() {
            legend.push(Swatch::Patch(colour(j), 0.9), name);
        }
    }
    let plot = frame::layout(area, &x, &y, labels, theme)?.plot;
    let (rects, map) = bars(&x, &y, plot);
    let ink: Vec<Ink> = rects
        .iter()
        .map(|&(_, a, b)| {
            let (p, q) = (map.px(a), map.px(b));
            Ink::Rect(p.0, p.1, q.0, q.1)
        })
        .collect();
    let (chart_area, inside) = make_room(area, &legend, plot, &ink, theme)?;
    if inside.is_none() && !legend.is_empty() {
        let (_, h) = chart_area.dim_in_pixel();
        y = y_axis(tick_targets((100, h.saturating_sub(80)), theme).1);
    }
    let mut chart = frame::build(&chart_area, &x, &y, labels, theme)?;
    if range.is_none() {
        return frame::no_data(&chart, theme);
    }
    let plot = chart.plotting_area().dim_in_pixel();
    let (rects, _) = bars(&x, &y, plot);
    chart.draw_series(
        rects
            .iter()
            .map(|&(j, a, b)| Rectangle::new([a, b], colour(j).mix(0.9).filled())),
    )?;
    if !log_y && y.lo < 0.0 {
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(x.lo, 0.0), (x.hi, 0.0)],
            BLACK.mix(0.6).stroke_width(1),
        )))?;
    }
    if let Some(pos) = inside {
        legend.draw_inside(&chart.plotting_area().strip_coord_spec(), pos, theme)?;
    }
    Ok(())
}

/// `text` shortened with "…" to fit `max_w` px at `size`.
fn shorten(area: &Area<'_>, text: &str, size: f64, max_w: f64) -> Result<String, Failure> {
    if f64::from(text_size(area, text, size)?.0) <= max_w {
        return Ok(text.to_string());
    }
    let chars: Vec<char> = text.chars().collect();
    for keep in (1..chars.len()).rev() {
        let s: String = chars[..keep].iter().collect::<String>() + "…";
        if f64::from(text_size(area, &s, size)?.0) <= max_w {
            return Ok(s);
        }
    }
    Ok("…".to_string())
}
