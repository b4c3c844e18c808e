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
pub fn scene3d(
    path: &Path,
    title: &str,
    items: &[Polyline3],
    camera: Camera,
    size: (u32, u32),
) -> Result<(), ReportError> {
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
        let (pw, ph) = (w as f64, (h as i32 - top) as f64);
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
                let sw = if it.markers && it.points.len() == 1 {
                    Swatch::Marker(c)
                } else if it.dashed {
                    Swatch::Dashed(c, it.width)
                } else {
                    Swatch::Line(c, it.width)
                };
                legend.push(sw, &it.label);
            }
        }
        if !legend.is_empty() {
            legend.draw_inside(root, (2 * theme.gap, top), theme)?;
        }
        Ok(())
    })
}
