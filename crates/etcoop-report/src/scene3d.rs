//! A 3-D scene as an orthographic projection: polylines and markers in world coordinates (z up)
//! seen from a camera at azimuth `a` and elevation `e`.
//!
//! Screen axes: right `r = (−sin a, cos a, 0)`, up `u = (−sin e cos a, −sin e sin a, cos e)`;
//! a world point `p` is drawn at `(p·r, p·u)`, both axes at the same scale, the whole scene fitted
//! with a 5 % margin. Items are drawn in the given order (later ones on top); a ground grid in
//! the plane `z = ground` is drawn first when asked for. A legend lists the labelled items.
//! Non-finite points break a polyline.
use std::path::Path;

use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::canvas::{invalid, render, Failure, Theme};
use crate::error::ReportError;
use crate::legend::{Legend, Swatch};
use crate::palette::colour;

/// One polyline of a scene.
#[derive(Debug, Clone)]
pub struct Polyline3<'a> {
    /// Legend text (empty: not in the legend).
    pub label: String,
    /// Points, world coordinates.
    pub points: &'a [[f64; 3]],
    /// Palette index of the colour.
    pub colour: usize,
    /// Line width, px.
    pub width: u32,
    /// Dashed instead of solid.
    pub dashed: bool,
    /// Draw a filled marker at every point too.
    pub markers: bool,
}

impl<'a> Polyline3<'a> {
    /// A solid polyline.
    pub fn new(
        label: impl Into<String>,
        points: &'a [[f64; 3]],
        colour: usize,
        width: u32,
    ) -> Self {
        Polyline3 {
            label: label.into(),
            points,
            colour,
            width,
            dashed: false,
            markers: false,
        }
    }

    /// Dashed.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }

    /// With markers at the points.
    pub fn with_markers(mut self) -> Self {
        self.markers = true;
        self
    }
}

/// The camera of a scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Azimuth of the viewing direction from +x towards +y, degrees.
    pub azimuth_deg: f64,
    /// Elevation above the x–y plane, degrees.
    pub elevation_deg: f64,
    /// Height of a ground grid (`None`: no grid).
    pub ground: Option<f64>,
}

impl Default for Camera {
    fn default() -> Self {
        Camera {
            azimuth_deg: -60.0,
            elevation_deg: 25.0,
            ground: None,
        }
    }
}

fn project(c: &Camera, p: &[f64; 3]) -> (f64, f64) {
    let (sa, ca) = c.azimuth_deg.to_radians().sin_cos();
    let (se, ce) = c.elevation_deg.to_radians().sin_cos();
    let r = [-sa, ca, 0.0];
    let u = [-se * ca, -se * sa, ce];
    (
        p[0] * r[0] + p[1] * r[1] + p[2] * r[2],
        p[0] * u[0] + p[1] * u[1] + p[2] * u[2],
    )
}

/// Draw the scene to `path` (PNG). Fails on an empty scene or a bad image size.
///
/// Beside the items: the world axes (x, y, z as seen from the camera) in the lower left corner
/// and a scale bar of a round length in the lower right.
pub fn scene3d(
    path: &Path,
    title: &str,
    items: &[Polyline3],
    camera: Camera,
    size: (u32, u32),
) -> Result<(), ReportError> {
    scene3d_inset(path, title, items, camera, size, &[], "")
}

/// A projection from world coordinates to pixels.
type ToPixel<'a> = dyn Fn(&[f64; 3]) -> (i32, i32) + 'a;

/// Share of the image height given to an inset (a band across the bottom).
const INSET_SHARE: f64 = 0.42;

/// A round length (1, 2 or 5 × 10^k m) close to `target` m, and its label.
fn round_length(target: f64) -> (f64, String) {
    let e = target.max(1e-9).log10().floor();
    let base = 10f64.powf(e);
    let m = target / base;
    let k = if m >= 5.0 {
        5.0
    } else if m >= 2.0 {
        2.0
    } else {
        1.0
    };
    let len = k * base;
    let label = if len >= 1.0 {
        format!("{} m", len)
    } else if len >= 0.01 {
        format!("{} cm", (len * 100.0).round())
    } else {
        format!("{} mm", (len * 1000.0 * 1000.0).round() / 1000.0)
    };
    (len, label)
}

/// As [`scene3d`], with an inset (a framed box at the lower right, the legend beside it) that shows the items `inset` (indices into
/// `items`) magnified to their own extent, titled `inset_title`, with its own scale bar; the
/// magnified region is outlined in the main view. An empty `inset` draws no inset.
pub fn scene3d_inset(
    path: &Path,
    title: &str,
    items: &[Polyline3],
    camera: Camera,
    size: (u32, u32),
    inset: &[usize],
    inset_title: &str,
) -> Result<(), ReportError> {
    if let Some(i) = inset.iter().find(|&&i| i >= items.len()) {
        return Err(invalid(
            path,
            format!("inset item {i}: the scene has {} items", items.len()),
        ));
    }
    let finite: Vec<&[f64; 3]> = items
        .iter()
        .flat_map(|i| i.points.iter())
        .filter(|p| p.iter().all(|v| v.is_finite()))
        .collect();
    if finite.is_empty() {
        return Err(invalid(path, "a 3-D scene needs at least one finite point"));
    }
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in &finite {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    // Ground grid: 0.1 m cells over the scene's x–y extent.
    let mut grid: Vec<[[f64; 3]; 2]> = Vec::new();
    if let Some(z) = camera.ground {
        let step = 0.1;
        let (x0, x1) = ((lo[0] / step).floor() * step, (hi[0] / step).ceil() * step);
        let (y0, y1) = (
            ((lo[1] - 0.2) / step).floor() * step,
            ((hi[1] + 0.2) / step).ceil() * step,
        );
        let mut x = x0;
        while x <= x1 + 1e-9 {
            grid.push([[x, y0, z], [x, y1, z]]);
            x += step;
        }
        let mut y = y0;
        while y <= y1 + 1e-9 {
            grid.push([[x0, y, z], [x1, y, z]]);
            y += step;
        }
    }
    let mut pts: Vec<(f64, f64)> = finite.iter().map(|p| project(&camera, p)).collect();
    pts.extend(
        grid.iter()
            .flat_map(|s| s.iter().map(|p| project(&camera, p))),
    );
    let (mut u0, mut u1, mut v0, mut v1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (u, v) in &pts {
        u0 = u0.min(*u);
        u1 = u1.max(*u);
        v0 = v0.min(*v);
        v1 = v1.max(*v);
    }
    let span = (u1 - u0).max(v1 - v0).max(1e-6);
    render(path, size, |root, theme: &Theme| {
        let (w, h) = root.dim_in_pixel();
        let top = (theme.title * 1.8) as i32;
        root.draw_text(
            title,
            &TextStyle::from(Theme::font(theme.title)).pos(Pos::new(HPos::Center, VPos::Top)),
            (w as i32 / 2, theme.gap),
        )?;
        // With an inset, the main view keeps the upper part and the inset the band below it.
        let inset_h = if inset.is_empty() {
            0
        } else {
            (f64::from(h) * INSET_SHARE) as i32
        };
        let (pw, ph) = (w as f64, (h as i32 - top - inset_h) as f64);
        let scale = 0.9 * (pw / (u1 - u0).max(1e-6 * span)).min(ph / (v1 - v0).max(1e-6 * span));
        let (cu, cv) = (0.5 * (u0 + u1), 0.5 * (v0 + v1));
        let px = |p: &[f64; 3]| -> (i32, i32) {
            let (u, v) = project(&camera, p);
            (
                (0.5 * pw + (u - cu) * scale).round() as i32,
                (top as f64 + 0.5 * ph - (v - cv) * scale).round() as i32,
            )
        };
        let grey = RGBColor(0xD0, 0xD0, 0xD0);
        for s in &grid {
            root.draw(&PathElement::new(
                vec![px(&s[0]), px(&s[1])],
                grey.stroke_width(1),
            ))?;
        }
        let mut legend = Legend::default();
        for it in items {
            let c = colour(it.colour);
            let mut run: Vec<(i32, i32)> = Vec::new();
            let flush = |run: &mut Vec<(i32, i32)>| -> Result<(), Failure> {
                if run.len() >= 2 {
                    if it.dashed {
                        root.draw(&DashedPathElement::new(
                            run.clone(),
                            8,
                            6,
                            c.stroke_width(it.width),
                        ))?;
                    } else {
                        root.draw(&PathElement::new(run.clone(), c.stroke_width(it.width)))?;
                    }
                }
                run.clear();
                Ok(())
            };
            for p in it.points {
                if p.iter().all(|v| v.is_finite()) {
                    run.push(px(p));
                    if it.markers {
                        root.draw(&Circle::new(px(p), (it.width + 2) as i32, c.filled()))?;
                    }
                } else {
                    flush(&mut run)?;
                }
            }
            flush(&mut run)?;
            if !it.label.is_empty() {
                // Isolated points (NaN-separated): a marker, not a line.
                let isolated = it.points.windows(2).all(|w| {
                    !(w[0].iter().all(|v| v.is_finite()) && w[1].iter().all(|v| v.is_finite()))
                });
                let sw = if it.markers && isolated {
                    Swatch::Marker(c)
                } else if it.dashed {
                    Swatch::Dashed(c, it.width)
                } else {
                    Swatch::Line(c, it.width)
                };
                legend.push(sw, &it.label);
            }
        }
        let ink = RGBColor(0x30, 0x30, 0x30);
        let font = TextStyle::from(Theme::font(theme.legend)).color(&ink);
        // World axes, lower left: each unit vector as the camera sees it.
        let len = 2.5 * theme.legend;
        let main_bottom = h as i32 - inset_h;
        let o = (
            (3.0 * theme.legend) as i32,
            main_bottom - (3.5 * theme.legend) as i32,
        );
        for (k, name) in ["x", "y", "z"].iter().enumerate() {
            let mut e = [0.0; 3];
            e[k] = 1.0;
            let (u, v) = project(&camera, &e);
            let tip = (
                o.0 + (u * len).round() as i32,
                o.1 - (v * len).round() as i32,
            );
            root.draw(&PathElement::new(vec![o, tip], ink.stroke_width(2)))?;
            let lab = (
                o.0 + (u * (len + 0.6 * theme.legend)).round() as i32,
                o.1 - (v * (len + 0.6 * theme.legend)).round() as i32,
            );
            root.draw_text(name, &font.pos(Pos::new(HPos::Center, VPos::Center)), lab)?;
        }
        // Scale bar, lower right.
        let (bar_m, bar_label) = round_length(0.15 * pw / scale);
        let bar_px = (bar_m * scale).round() as i32;
        let y = main_bottom - (1.5 * theme.legend) as i32;
        let x1 = w as i32 - (2.0 * theme.legend) as i32;
        root.draw(&PathElement::new(
            vec![(x1 - bar_px, y), (x1, y)],
            ink.stroke_width(3),
        ))?;
        for x in [x1 - bar_px, x1] {
            root.draw(&PathElement::new(
                vec![(x, y - 6), (x, y + 6)],
                ink.stroke_width(2),
            ))?;
        }
        root.draw_text(
            &bar_label,
            &font.pos(Pos::new(HPos::Center, VPos::Bottom)),
            (x1 - bar_px / 2, y - 8),
        )?;
        if !inset.is_empty() {
            draw_inset(
                root,
                items,
                inset,
                inset_title,
                &camera,
                (&px, scale),
                theme,
            )?;
        }
        if !legend.is_empty() {
            // Beside the inset in the bottom band when there is one, else the upper left.
            let at = if inset.is_empty() {
                (2 * theme.gap, top)
            } else {
                (2 * theme.gap, main_bottom + theme.gap)
            };
            legend.draw_inside(root, at, theme)?;
        }
        Ok(())
    })
}

/// The inset of [`scene3d_inset`]: the chosen items magnified in a framed box at the bottom, and the magnified region outlined in the main view (`main`: its projection to pixels
/// and its scale in px/m).
fn draw_inset(
    root: &crate::canvas::Area<'_>,
    items: &[Polyline3],
    inset: &[usize],
    inset_title: &str,
    camera: &Camera,
    main: (&ToPixel<'_>, f64),
    theme: &Theme,
) -> Result<(), Failure> {
    let (w, h) = root.dim_in_pixel();
    let pts: Vec<(f64, f64)> = inset
        .iter()
        .flat_map(|&i| items[i].points.iter())
        .filter(|p| p.iter().all(|v| v.is_finite()))
        .map(|p| project(camera, p))
        .collect();
    let Some(first) = pts.first() else {
        return Ok(());
    };
    let (mut u0, mut u1, mut v0, mut v1) = (first.0, first.0, first.1, first.1);
    for (u, v) in &pts {
        u0 = u0.min(*u);
        u1 = u1.max(*u);
        v0 = v0.min(*v);
        v1 = v1.max(*v);
    }
    let span = (u1 - u0).max(v1 - v0).max(1e-6);
    let (bw, bh) = (
        f64::from(w) * 0.6,
        f64::from(h) * INSET_SHARE - 2.0 * f64::from(theme.gap),
    );
    let cap = (theme.legend * 1.6) as i32;
    let bx0 = w as i32 - bw as i32 - 2 * theme.gap;
    let by0 = h as i32 - bh as i32 - theme.gap;
    let (bx1, by1) = (bx0 + bw as i32, by0 + bh as i32);
    let inner = (
        bw - 4.0 * f64::from(theme.gap),
        bh - f64::from(cap) - 4.0 * f64::from(theme.gap),
    );
    let scale = (inner.0 / (u1 - u0).max(1e-3 * span)).min(inner.1 / (v1 - v0).max(1e-3 * span));
    let (cu, cv) = (0.5 * (u0 + u1), 0.5 * (v0 + v1));
    let ccx = f64::from(bx0 + bx1) / 2.0;
    let ccy = f64::from(by0 + cap + by1) / 2.0;
    let ip = |p: &[f64; 3]| -> (i32, i32) {
        let (u, v) = project(camera, p);
        (
            (ccx + (u - cu) * scale).round() as i32,
            (ccy - (v - cv) * scale).round() as i32,
        )
    };
    let frame = RGBColor(0x60, 0x60, 0x60);
    // The region in the main view.
    let (mpx, mscale) = main;
    let half = (0.5 * (u1 - u0) * mscale, 0.5 * (v1 - v0) * mscale);
    let centre = {
        // Pixel of the region's centre in the main view: project back through any point's offset.
        let p0 = inset
            .iter()
            .flat_map(|&i| items[i].points.iter())
            .find(|p| p.iter().all(|v| v.is_finite()));
        p0.map(|p| {
            let (pu, pv) = project(camera, p);
            let (x, y) = mpx(p);
            (
                f64::from(x) + (cu - pu) * mscale,
                f64::from(y) - (cv - pv) * mscale,
            )
        })
    };
    if let Some((cx, cy)) = centre {
        let m = 4.0;
        root.draw(&Rectangle::new(
            [
                ((cx - half.0 - m) as i32, (cy - half.1 - m) as i32),
                ((cx + half.0 + m) as i32, (cy + half.1 + m) as i32),
            ],
            frame.stroke_width(1),
        ))?;
    }
    root.draw(&Rectangle::new([(bx0, by0), (bx1, by1)], WHITE.filled()))?;
    root.draw(&Rectangle::new(
        [(bx0, by0), (bx1, by1)],
        frame.stroke_width(1),
    ))?;
    root.draw_text(
        inset_title,
        &TextStyle::from(Theme::font(theme.legend)).pos(Pos::new(HPos::Center, VPos::Top)),
        ((bx0 + bx1) / 2, by0 + theme.gap),
    )?;
    for &i in inset {
        let it = &items[i];
        let c = colour(it.colour);
        let mut run: Vec<(i32, i32)> = Vec::new();
        let flush = |run: &mut Vec<(i32, i32)>| -> Result<(), Failure> {
            if run.len() >= 2 {
                if it.dashed {
                    root.draw(&DashedPathElement::new(
                        run.clone(),
                        8,
                        6,
                        c.stroke_width(it.width.max(2)),
                    ))?;
                } else {
                    root.draw(&PathElement::new(
                        run.clone(),
                        c.stroke_width(it.width.max(2)),
                    ))?;
                }
            }
            run.clear();
            Ok(())
        };
        for p in it.points {
            if p.iter().all(|v| v.is_finite()) {
                run.push(ip(p));
                if it.markers {
                    root.draw(&Circle::new(ip(p), (it.width + 2) as i32, c.filled()))?;
                }
            } else {
                flush(&mut run)?;
            }
        }
        flush(&mut run)?;
    }
    let (bar_m, bar_label) = round_length(0.2 * inner.0 / scale);
    let bar_px = (bar_m * scale).round() as i32;
    let ink = RGBColor(0x30, 0x30, 0x30);
    let y = by1 - 2 * theme.gap;
    let x1 = bx1 - 2 * theme.gap;
    root.draw(&PathElement::new(
        vec![(x1 - bar_px, y), (x1, y)],
        ink.stroke_width(3),
    ))?;
    root.draw_text(
        &bar_label,
        &TextStyle::from(Theme::font(theme.tick))
            .color(&ink)
            .pos(Pos::new(HPos::Center, VPos::Bottom)),
        (x1 - bar_px / 2, y - 4),
    )?;
    Ok(())
}
