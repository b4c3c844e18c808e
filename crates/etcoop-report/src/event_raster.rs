//! Event rasters: one row per label (controller, agent, channel), a vertical tick at each
//! instant (triggering, transmission), over `0..=t_end`.
//!
//! Rows are drawn top to bottom in the given order, each in its palette colour. Instants that
//! are non-finite or outside `0..=t_end` are skipped; ticks are merged per pixel column so that
//! a million events draw as fast as a thousand.

use std::path::Path;

use crate::axes::Axis;
use crate::canvas::{check_size, invalid, render, Area, Failure, Theme};
use crate::error::ReportError;
use crate::figure::tick_targets;
use crate::frame::{self, Labels, PixelMap};
use crate::palette::colour;

/// Half the height of a tick, in row units.
const TICK_HALF: f64 = 0.36;

/// Draws an event raster of `rows[i] = (label, instants)` over `0..=t_end` seconds and writes it
/// to `path` as PNG. `t_end` must be finite and positive.
pub fn event_raster(
    path: &Path,
    title: &str,
    rows: &[(String, &[f64])],
    t_end: f64,
    size: (u32, u32),
) -> Result<(), ReportError> {
    check_size(path, size)?;
    if !(t_end.is_finite() && t_end > 0.0) {
        return Err(invalid(
            path,
            format!("t_end = {t_end}: must be finite and positive"),
        ));
    }
    render(path, size, |root, theme| {
        let area = frame::caption(root, title, theme.title)?;
        draw(&area, rows, t_end, theme)
    })
}

fn draw(
    area: &Area<'_>,
    rows: &[(String, &[f64])],
    t_end: f64,
    theme: &Theme,
) -> Result<(), Failure> {
    let labels = Labels {
        x: "t [s]",
        y: "",
        x_tick: theme.tick,
    };
    let n = rows.len();
    // Row i sits at y = n - 1 - i, so the first row is on top.
    let names: Vec<String> = rows.iter().rev().map(|r| r.0.clone()).collect();
    let y = Axis::categorical(&names);
    let (w, h) = area.dim_in_pixel();
    let (tx, _) = tick_targets((w.saturating_sub(160), h), theme);
    let mut x = frame::fitted_x_axis(area, (0.0, t_end), tx, w.saturating_sub(160), theme)?;
    let plot = frame::layout(area, &x, &y, labels, theme)?.plot;
    x = frame::fitted_x_axis(
        area,
        (0.0, t_end),
        tick_targets(plot, theme).0,
        plot.0,
        theme,
    )?;
    let mut chart = frame::build(area, &x, &y, labels, theme)?;
    if n == 0 {
        return frame::no_data(&chart, theme);
    }
    let map = PixelMap::of(&chart, &x, &y);
    for (i, (_, times)) in rows.iter().enumerate() {
        let row = (n - 1 - i) as f64;
        let mut last_col = i64::MIN;
        let mut ticks = Vec::new();
        for &t in times.iter() {
            if !(t.is_finite() && (0.0..=t_end).contains(&t)) {
                continue;
            }
            let col = map.col(t);
            if col != last_col {
                ticks.push(vec![(t, row - TICK_HALF), (t, row + TICK_HALF)]);
                last_col = col;
            }
        }
        frame::draw_lines(
            &mut chart,
            &ticks,
            colour(i),
            theme.line.min(2),
            false,
            theme.vector,
        )?;
    }
    Ok(())
}
