//! Schedule plots as TrueTime draws them: one row per task (or per network link), a trace at
//! three heights over a time window — low = idle, middle = waiting (preempted, or a frame in
//! transit), high = running.
//!
//! Each row is given as intervals `(start, end, level)` with level [`Level::Mid`] or
//! [`Level::High`]; the row is low elsewhere. Intervals are clipped to the window; a
//! zero-length interval (a job that computes in zero time) draws as a spike. Rows are drawn
//! top to bottom in the given order, each in its palette colour.

use std::path::Path;

use crate::axes::Axis;
use crate::canvas::{check_size, invalid, render, Area, Failure, Theme};
use crate::error::ReportError;
use crate::figure::tick_targets;
use crate::frame::{self, Labels};
use crate::palette::colour;

/// Height of a schedule trace within its row.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    /// Waiting: released and preempted (or not started), or a frame in transit.
    Mid,
    /// Running on the CPU (or a frame on the medium).
    High,
}

/// One row of a schedule plot.
#[derive(Clone, Debug, PartialEq)]
pub struct ScheduleRow {
    /// Label at the left (e.g. `controller/controller`, `net:control`).
    pub label: String,
    /// Intervals `(start, end, level)`, s; the row is idle elsewhere.
    pub intervals: Vec<(f64, f64, Level)>,
}

/// Row offsets of the three levels (row units).
const LOW: f64 = -0.32;
const MID: f64 = 0.0;
const HIGH: f64 = 0.32;

/// Draws the schedule `rows` over `window = (t0, t1)` seconds and writes it to `path` as PNG.
/// The window must be finite with `t0 < t1`.
pub fn schedule_plot(
    path: &Path,
    title: &str,
    rows: &[ScheduleRow],
    window: (f64, f64),
    size: (u32, u32),
) -> Result<(), ReportError> {
    check_size(path, size)?;
    let (t0, t1) = window;
    if !(t0.is_finite() && t1.is_finite() && t0 < t1) {
        return Err(invalid(
            path,
            format!("window = ({t0}, {t1}): must be finite with start < end"),
        ));
    }
    render(path, size, |root, theme| {
        let area = frame::caption(root, title, theme.title)?;
        draw(&area, rows, window, theme)
    })
}

/// The polyline of one row at height `row`: low, up to the interval's level, back down.
fn trace(row: f64, intervals: &[(f64, f64, Level)], (t0, t1): (f64, f64)) -> Vec<(f64, f64)> {
    let mut iv: Vec<(f64, f64, f64)> = intervals
        .iter()
        .filter(|(s, e, _)| s.is_finite() && e.is_finite() && *e >= t0 && *s <= t1 && e >= s)
        .map(|&(s, e, l)| {
            let y = match l {
                Level::Mid => MID,
                Level::High => HIGH,
            };
            (s.max(t0), e.min(t1), y)
        })
        .collect();
    iv.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut pts = vec![(t0, row + LOW)];
    for (s, e, y) in iv {
        pts.push((s, row + LOW));
        pts.push((s, row + y));
        pts.push((e, row + y));
        pts.push((e, row + LOW));
    }
    pts.push((t1, row + LOW));
    pts
}

fn draw(
    area: &Area<'_>,
    rows: &[ScheduleRow],
    window: (f64, f64),
    theme: &Theme,
) -> Result<(), Failure> {
    let labels = Labels {
        x: "t [s]",
        y: "",
        x_tick: theme.tick,
    };
    let n = rows.len();
    // Row i sits at y = n - 1 - i, so the first row is on top.
    let names: Vec<String> = rows.iter().rev().map(|r| r.label.clone()).collect();
    let y = Axis::categorical(&names);
    let (w, h) = area.dim_in_pixel();
    let (tx, _) = tick_targets((w.saturating_sub(200), h), theme);
    let mut x = frame::fitted_x_axis(area, window, tx, w.saturating_sub(200), theme)?;
    let plot = frame::layout(area, &x, &y, labels, theme)?.plot;
    x = frame::fitted_x_axis(area, window, tick_targets(plot, theme).0, plot.0, theme)?;
    let mut chart = frame::build(area, &x, &y, labels, theme)?;
    if n == 0 {
        return frame::no_data(&chart, theme);
    }
    for (i, r) in rows.iter().enumerate() {
        let line = trace((n - 1 - i) as f64, &r.intervals, window);
        frame::draw_lines(
            &mut chart,
            &[line],
            colour(i),
            theme.line.min(2),
            false,
            theme.vector,
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn traces_go_up_and_back_down() {
        let t = trace(
            2.0,
            &[
                (1.0, 2.0, Level::High),
                (3.0, 3.0, Level::High),
                (5.0, 9.0, Level::Mid),
            ],
            (0.0, 6.0),
        );
        assert_eq!(t[0], (0.0, 2.0 + LOW));
        assert_eq!(
            &t[1..5],
            &[
                (1.0, 2.0 + LOW),
                (1.0, 2.0 + HIGH),
                (2.0, 2.0 + HIGH),
                (2.0, 2.0 + LOW)
            ]
        );
        // zero length: a spike
        assert_eq!(t[6], (3.0, 2.0 + HIGH));
        // clipped at the window end
        assert_eq!(t[11], (6.0, 2.0 + MID));
        assert_eq!(*t.last().unwrap(), (6.0, 2.0 + LOW));
    }
}
