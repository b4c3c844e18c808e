//! Legends that never hide data.
//!
//! A legend is first tried inside the plotting area, in the corner (upper right, upper left,
//! lower right, lower left, in this order of preference) whose box touches no drawn ink: line
//! segments, bars, bands. When every corner is taken, the legend goes into a strip between the
//! caption and the chart, its entries flowing into as many rows as the width needs.

use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::canvas::{Area, Failure, Theme};
use crate::frame::text_size;

/// How an entry is pictured.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Swatch {
    /// A solid line of the given colour and width.
    Line(RGBColor, u32),
    /// A dashed line.
    Dashed(RGBColor, u32),
    /// A filled marker.
    Marker(RGBColor),
    /// A filled box with an outline (bars, bands, histograms); the alpha of the fill.
    Patch(RGBColor, f64),
    /// A patch with a line through it (mean ± band).
    Band(RGBColor, u32, f64),
}

/// Something drawn in the plotting area, in px from its top-left corner.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Ink {
    /// A line segment from `(x0, y0)` to `(x1, y1)`.
    Seg(f64, f64, f64, f64),
    /// A filled rectangle with corners `(x0, y0)`, `(x1, y1)`.
    Rect(f64, f64, f64, f64),
}

/// Where the legend was put.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Placement {
    /// Inside the plotting area, box top-left corner at this px position.
    Inside(i32, i32),
    /// In a strip above the chart, this many px high.
    Strip(u32),
}

/// A legend: entries in drawing order.
#[derive(Debug, Clone, Default)]
pub(crate) struct Legend {
    entries: Vec<(Swatch, String)>,
}

impl Legend {
    /// Adds an entry.
    pub fn push(&mut self, swatch: Swatch, label: &str) {
        self.entries.push((swatch, label.to_string()));
    }

    /// Whether there is nothing to show.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    fn swatch_len(theme: &Theme) -> i32 {
        (2.2 * theme.legend).round() as i32
    }

    fn line_h(theme: &Theme) -> i32 {
        (1.45 * theme.legend).round() as i32
    }

    fn entry_w(&self, area: &Area<'_>, i: usize, theme: &Theme) -> Result<i32, Failure> {
        let tw = text_size(area, &self.entries[i].1, theme.legend)?.0 as i32;
        Ok(Self::swatch_len(theme) + theme.gap + tw)
    }

    /// Size of the legend box drawn inside a plot, px.
    fn box_size(&self, area: &Area<'_>, theme: &Theme) -> Result<(i32, i32), Failure> {
        let mut w = 0;
        for i in 0..self.entries.len() {
            w = w.max(self.entry_w(area, i, theme)?);
        }
        Ok((
            w + 2 * theme.gap,
            self.entries.len() as i32 * Self::line_h(theme) + theme.gap,
        ))
    }

    /// Entries grouped into rows that fit `width` px, for the strip.
    fn strip_rows(
        &self,
        area: &Area<'_>,
        width: i32,
        theme: &Theme,
    ) -> Result<Vec<Vec<(usize, i32)>>, Failure> {
        let spacing = 3 * theme.gap;
        let mut rows: Vec<Vec<(usize, i32)>> = vec![Vec::new()];
        let mut used = 0;
        for i in 0..self.entries.len() {
            let w = self.entry_w(area, i, theme)?;
            let row = rows.last_mut().expect("rows is never empty");
            if !row.is_empty() && used + spacing + w > width {
                rows.push(vec![(i, w)]);
                used = w;
            } else {
                used += if row.is_empty() { w } else { spacing + w };
                row.push((i, w));
            }
        }
        Ok(rows)
    }

    /// Chooses where the legend goes, given the plotting area size and what will be drawn.
    pub fn place(
        &self,
        area: &Area<'_>,
        plot: (u32, u32),
        ink: &[Ink],
        theme: &Theme,
    ) -> Result<Placement, Failure> {
        let (bw, bh) = self.box_size(area, theme)?;
        let (pw, ph) = (plot.0 as i32, plot.1 as i32);
        let inset = theme.gap;
        if bw <= pw * 6 / 10 && bh <= ph * 6 / 10 {
            let corners = [
                (pw - bw - inset, inset),
                (inset, inset),
                (pw - bw - inset, ph - bh - inset),
                (inset, ph - bh - inset),
            ];
            let pad = 3.0;
            for (cx, cy) in corners {
                let b = (
                    f64::from(cx) - pad,
                    f64::from(cy) - pad,
                    f64::from(cx + bw) + pad,
                    f64::from(cy + bh) + pad,
                );
                if !ink.iter().any(|k| hits(k, b)) {
                    return Ok(Placement::Inside(cx, cy));
                }
            }
        }
        let (w, _) = area.dim_in_pixel();
        let rows = self.strip_rows(area, w as i32 - 4 * theme.gap, theme)?;
        Ok(Placement::Strip(
            (rows.len() as i32 * Self::line_h(theme) + theme.gap) as u32,
        ))
    }

    /// Draws one entry with its swatch starting at `x`, centred on row `yc`.
    fn draw_entry(
        &self,
        area: &Area<'_>,
        i: usize,
        (x, yc): (i32, i32),
        theme: &Theme,
    ) -> Result<(), Failure> {
        let (swatch, label) = &self.entries[i];
        let len = Self::swatch_len(theme);
        let half = (0.35 * theme.legend).round() as i32;
        match *swatch {
            Swatch::Line(c, w) => {
                area.draw(&PathElement::new(
                    vec![(x, yc), (x + len, yc)],
                    c.stroke_width(w + 1),
                ))?;
            }
            Swatch::Dashed(c, w) => {
                let d = (3 * w + 3) as i32;
                area.draw(&DashedPathElement::new(
                    vec![(x, yc), (x + len, yc)],
                    d,
                    d,
                    c.stroke_width(w + 1),
                ))?;
            }
            Swatch::Marker(c) => {
                area.draw(&Circle::new((x + len / 2, yc), half.max(3), c.filled()))?;
            }
            Swatch::Patch(c, alpha) => {
                let r = [(x, yc - half), (x + len, yc + half)];
                area.draw(&Rectangle::new(r, c.mix(alpha).filled()))?;
                area.draw(&Rectangle::new(r, c.stroke_width(1)))?;
            }
            Swatch::Band(c, w, alpha) => {
                let r = [(x, yc - half), (x + len, yc + half)];
                area.draw(&Rectangle::new(r, c.mix(alpha).filled()))?;
                area.draw(&PathElement::new(
                    vec![(x, yc), (x + len, yc)],
                    c.stroke_width(w + 1),
                ))?;
            }
        }
        let style =
            TextStyle::from(Theme::font(theme.legend)).pos(Pos::new(HPos::Left, VPos::Center));
        area.draw_text(label, &style, (x + len + theme.gap, yc))?;
        Ok(())
    }

    /// Draws the legend box inside the plotting area `plot` at `(x, y)`.
    pub fn draw_inside(
        &self,
        plot: &Area<'_>,
        (x, y): (i32, i32),
        theme: &Theme,
    ) -> Result<(), Failure> {
        let (bw, bh) = self.box_size(plot, theme)?;
        let r = [(x, y), (x + bw, y + bh)];
        plot.draw(&Rectangle::new(r, WHITE.mix(0.9).filled()))?;
        plot.draw(&Rectangle::new(r, BLACK.mix(0.3).stroke_width(1)))?;
        let lh = Self::line_h(theme);
        for i in 0..self.entries.len() {
            let yc = y + theme.gap / 2 + lh * i as i32 + lh / 2;
            self.draw_entry(plot, i, (x + theme.gap, yc), theme)?;
        }
        Ok(())
    }

    /// Draws the legend as centred rows in `strip`.
    pub fn draw_strip(&self, strip: &Area<'_>, theme: &Theme) -> Result<(), Failure> {
        let (w, _) = strip.dim_in_pixel();
        let spacing = 3 * theme.gap;
        let lh = Self::line_h(theme);
        for (r, row) in self
            .strip_rows(strip, w as i32 - 4 * theme.gap, theme)?
            .iter()
            .enumerate()
        {
            let total: i32 =
                row.iter().map(|e| e.1).sum::<i32>() + spacing * (row.len() as i32 - 1);
            let mut x = (w as i32 - total) / 2;
            let yc = lh * r as i32 + lh / 2;
            for &(i, ew) in row {
                self.draw_entry(strip, i, (x, yc), theme)?;
                x += ew + spacing;
            }
        }
        Ok(())
    }
}

/// Whether ink `k` touches the box `(x0, y0, x1, y1)`.
fn hits(k: &Ink, (bx0, by0, bx1, by1): (f64, f64, f64, f64)) -> bool {
    match *k {
        Ink::Rect(x0, y0, x1, y1) => {
            x0.min(x1) <= bx1 && x0.max(x1) >= bx0 && y0.min(y1) <= by1 && y0.max(y1) >= by0
        }
        Ink::Seg(x0, y0, x1, y1) => {
            // Liang–Barsky clipping of the segment against the box.
            let (dx, dy) = (x1 - x0, y1 - y0);
            let mut t0 = 0.0f64;
            let mut t1 = 1.0f64;
            for (p, q) in [
                (-dx, x0 - bx0),
                (dx, bx1 - x0),
                (-dy, y0 - by0),
                (dy, by1 - y0),
            ] {
                if p == 0.0 {
                    if q < 0.0 {
                        return false;
                    }
                } else {
                    let r = q / p;
                    if p < 0.0 {
                        t0 = t0.max(r);
                    } else {
                        t1 = t1.min(r);
                    }
                    if t0 > t1 {
                        return false;
                    }
                }
            }
            true
        }
    }
}

/// The ink of polylines, for legend placement.
pub(crate) fn polyline_ink(
    runs: &[Vec<(f64, f64)>],
    map: &crate::frame::PixelMap,
    out: &mut Vec<Ink>,
) {
    for run in runs {
        let mut prev: Option<(f64, f64)> = None;
        for &p in run {
            let q = map.px(p);
            let a = prev.unwrap_or(q);
            out.push(Ink::Seg(a.0, a.1, q.0, q.1));
            prev = Some(q);
        }
    }
}

/// Places `legend` for a chart in `area` whose plotting area would be `plot` px with `ink`
/// drawn. Draws the strip when needed and returns the area left for the chart and, for an
/// inside legend, the box position to pass to [`Legend::draw_inside`] after the chart is drawn.
pub(crate) fn make_room<'b>(
    area: &Area<'b>,
    legend: &Legend,
    plot: (u32, u32),
    ink: &[Ink],
    theme: &Theme,
) -> Result<(Area<'b>, Option<(i32, i32)>), Failure> {
    if legend.is_empty() {
        return Ok((area.clone(), None));
    }
    match legend.place(area, plot, ink, theme)? {
        Placement::Inside(x, y) => Ok((area.clone(), Some((x, y)))),
        Placement::Strip(h) => {
            let (strip, rest) = area.split_vertically(h);
            legend.draw_strip(&strip, theme)?;
            Ok((rest, None))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_box_intersection() {
        let b = (10.0, 10.0, 20.0, 20.0);
        assert!(hits(&Ink::Seg(0.0, 0.0, 30.0, 30.0), b)); // crosses, no vertex inside
        assert!(hits(&Ink::Seg(15.0, 15.0, 15.0, 15.0), b)); // a point inside
        assert!(!hits(&Ink::Seg(0.0, 25.0, 30.0, 25.0), b)); // passes below
        assert!(!hits(&Ink::Seg(0.0, 0.0, 5.0, 30.0), b)); // left of it
        assert!(hits(&Ink::Rect(0.0, 0.0, 11.0, 11.0), b));
        assert!(!hits(&Ink::Rect(21.0, 0.0, 30.0, 30.0), b));
    }
}
