//! Rendering to an in-memory RGB buffer, PNG encoding, SVG, and writing the files.
//!
//! Every figure function validates its input first, then calls [`render`] with a drawing closure.
//! The closure draws on a white `width × height` canvas chosen by the output's extension: a
//! bitmap encoded as an 8-bit RGB PNG (no timestamps, no text chunks, fixed compression) for any
//! path not ending in `.svg`, plotters' SVG backend for `.svg` (vector lines, text as `<text>` in
//! the embedded font's family; pure Rust, no system library). Equal input gives byte-identical
//! files. The parent folder of the output is created when missing. [`Backend`] is the one backend
//! type the drawing code sees.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters_backend::text_anchor::{HPos, Pos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind, FontFamily,
};

use crate::decimate::simplify_pixels;
use crate::error::ReportError;
use crate::font::{ensure_registered, FAMILY};
use crate::markup;

/// The drawing area handed to figure code.
pub(crate) type Area<'a> = DrawingArea<Backend<'a>, Shift>;

/// The bitmap (PNG) or SVG backend behind one drawing pass.
pub(crate) enum Backend<'a> {
    /// RGB bitmap, encoded as PNG.
    Bitmap(BitMapBackend<'a>),
    /// SVG document in a string.
    Svg(SVGBackend<'a>),
}

/// A backend error, as text (the two backends have different error types).
#[derive(Debug)]
pub(crate) struct BackendError(String);

impl std::fmt::Display for BackendError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BackendError {}

fn conv<E: std::error::Error + Send + Sync>(
    e: DrawingErrorKind<E>,
) -> DrawingErrorKind<BackendError> {
    match e {
        DrawingErrorKind::DrawingError(e) => {
            DrawingErrorKind::DrawingError(BackendError(e.to_string()))
        }
        DrawingErrorKind::FontError(f) => DrawingErrorKind::FontError(f),
    }
}

/// `match` on the backend, the same expression for both, errors converted.
macro_rules! each {
    ($self:ident, $b:ident => $e:expr) => {
        match $self {
            Backend::Bitmap($b) => $e.map_err(conv),
            Backend::Svg($b) => $e.map_err(conv),
        }
    };
}

impl DrawingBackend for Backend<'_> {
    type ErrorType = BackendError;
    fn get_size(&self) -> (u32, u32) {
        match self {
            Backend::Bitmap(b) => b.get_size(),
            Backend::Svg(b) => b.get_size(),
        }
    }
    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<BackendError>> {
        each!(self, b => b.ensure_prepared())
    }
    fn present(&mut self) -> Result<(), DrawingErrorKind<BackendError>> {
        each!(self, b => b.present())
    }
    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<BackendError>> {
        each!(self, b => b.draw_pixel(point, color))
    }
    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<BackendError>> {
        each!(self, b => b.draw_line(from, to, style))
    }
    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<BackendError>> {
        each!(self, b => b.draw_rect(upper_left, bottom_right, style, fill))
    }
    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<BackendError>> {
        match self {
            Backend::Bitmap(b) => b.draw_path(path, style).map_err(conv),
            // A polyline is written as text: only the vertices that change the drawn line at
            // pixel resolution are kept (crate::decimate::simplify_pixels).
            Backend::Svg(b) => {
                let pts: Vec<BackendCoord> = path.into_iter().collect();
                b.draw_path(simplify_pixels(&pts), style).map_err(conv)
            }
        }
    }
    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<BackendError>> {
        each!(self, b => b.draw_circle(center, radius, style, fill))
    }
    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<BackendError>> {
        each!(self, b => b.fill_polygon(vert, style))
    }
    fn draw_text<T: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &T,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<BackendError>> {
        if !markup::has_markup(text) {
            return each!(self, b => b.draw_text(text, style, pos));
        }
        self.draw_marked_text(text, style, pos)
    }
    fn estimate_text_size<T: BackendTextStyle>(
        &self,
        text: &str,
        style: &T,
    ) -> Result<(u32, u32), DrawingErrorKind<BackendError>> {
        if !markup::has_markup(text) {
            return each!(self, b => b.estimate_text_size(text, style));
        }
        let (w, h, _) = self.layout_runs(text, style)?;
        Ok((w.max(0) as u32, h.max(0) as u32))
    }
    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<BackendError>> {
        each!(self, b => b.blit_bitmap(pos, size, src))
    }
}

/// A run of marked-up text, measured: its style (size, anchor top-left), its x offset from the
/// text's left edge and its baseline shift, px.
struct PlacedRun<'a> {
    run: markup::Run,
    style: TextStyle<'a>,
    x: i32,
    shift: f64,
}

impl Backend<'_> {
    /// Where a text's baseline sits below the top of its box, as a fraction of the font size
    /// (the bitmap backend draws the baseline at half the size; the SVG one at 0.76 em).
    fn baseline_fraction(&self) -> f64 {
        match self {
            Backend::Bitmap(_) => 0.5,
            Backend::Svg(_) => 0.76 / 1.24,
        }
    }

    /// The font size over the em: the bitmap backend scales the glyphs to ascent − descent
    /// (1.164 em for DejaVu Sans), the SVG one writes `font-size = size / 1.24`.
    fn em_divisor(&self) -> f64 {
        match self {
            Backend::Bitmap(_) => 1.164,
            Backend::Svg(_) => 1.24,
        }
    }

    /// Measures the runs of `text`: total width, height (the base size's box) and the runs.
    #[allow(clippy::type_complexity)]
    fn layout_runs<'s, T: BackendTextStyle>(
        &self,
        text: &str,
        style: &'s T,
    ) -> Result<(i32, i32, Vec<PlacedRun<'s>>), DrawingErrorKind<BackendError>> {
        let base = style.size();
        let family = style.family();
        let family: &'s str = match family {
            FontFamily::Name(name) => name,
            _ => FAMILY,
        };
        let c = style.color();
        let color = BackendColor {
            alpha: c.alpha,
            rgb: c.rgb,
        };
        let mut x = 0;
        let mut placed = Vec::new();
        for run in markup::parse(text) {
            let size = markup::run_size(base, run.level);
            let font = FontDesc::new(FontFamily::Name(family), size, style.style())
                .transform(style.transform());
            let run_style = TextStyle {
                font,
                color,
                pos: Pos::new(HPos::Left, VPos::Top),
            };
            let (w, _) = each!(self, b => b.estimate_text_size(&run.text, &run_style))?;
            let width = w as i32;
            placed.push(PlacedRun {
                shift: markup::run_shift(base, run.level),
                run,
                style: run_style,
                x,
            });
            x += width;
        }
        Ok((x, (base / 1.24) as i32, placed))
    }

    /// Draws marked-up text (see [`markup`]): each run at its size on the common baseline, in
    /// the text's rotation, anchored as a whole like plain text.
    fn draw_marked_text<T: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &T,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<BackendError>> {
        let (w, h, runs) = self.layout_runs(text, style)?;
        let anchor = style.anchor();
        let dx = match anchor.h_pos {
            HPos::Left => 0,
            HPos::Center => -w / 2,
            HPos::Right => -w,
        };
        let dy = match anchor.v_pos {
            VPos::Top => 0,
            VPos::Center => -h / 2,
            VPos::Bottom => -h,
        };
        let k = self.baseline_fraction();
        let base = style.size();
        let baseline = f64::from(dy) + k * base;
        let trans = style.transform();
        let c = style.color();
        let hat_style = Color::stroke_width(
            &RGBAColor(c.rgb.0, c.rgb.1, c.rgb.2, c.alpha),
            ((base / 16.0).round() as u32).max(1),
        );
        for r in &runs {
            let size = r.style.font.get_size();
            let top = baseline + r.shift - k * size;
            let (lx, ly) = (dx + r.x, top.round() as i32);
            let (ox, oy) = trans.transform(lx, ly);
            each!(self, b => b.draw_text(&r.run.text, &r.style, (pos.0 + ox, pos.1 + oy)))?;
            if r.run.hats.is_empty() {
                continue;
            }
            // Each hat: a chevron above the letter, from its advance box and the run's x-height.
            let mut left = 0;
            for (i, ch) in r.run.text.chars().enumerate() {
                let mut buf = [0u8; 4];
                let (cw, _) =
                    each!(self, b => b.estimate_text_size(ch.encode_utf8(&mut buf), &r.style))?;
                let cw = cw as i32;
                if r.run.hats.contains(&i) {
                    let x0 = f64::from(lx + left);
                    // Above the letter's top: the ascender for capitals, digits and tall
                    // letters, the x-height for the others (DejaVu Sans's metrics, in em).
                    let tall =
                        ch.is_uppercase() || ch.is_ascii_digit() || "bdfhkltλδθβζξ".contains(ch);
                    let feet = if tall { 0.84 } else { 0.64 };
                    let em = size / self.em_divisor();
                    let baseline_y = top + k * size;
                    let pts = [
                        (x0 + 0.2 * f64::from(cw), baseline_y - feet * em),
                        (x0 + 0.5 * f64::from(cw), baseline_y - (feet + 0.17) * em),
                        (x0 + 0.8 * f64::from(cw), baseline_y - feet * em),
                    ];
                    let path: Vec<BackendCoord> = pts
                        .iter()
                        .map(|&(px, py)| {
                            let (tx, ty) = trans.transform(px.round() as i32, py.round() as i32);
                            (pos.0 + tx, pos.1 + ty)
                        })
                        .collect();
                    each!(self, b => b.draw_path(path.iter().copied(), &hat_style))?;
                }
                left += cw;
            }
        }
        Ok(())
    }
}

/// Smallest and largest accepted image side, in pixels.
const MIN_SIDE: u32 = 64;
const MAX_SIDE: u32 = 16_384;

/// An error raised inside a drawing closure, before it is tied to the output path.
#[derive(Debug)]
pub(crate) enum Failure {
    /// The renderer failed.
    Draw(String),
}

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for Failure {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        Failure::Draw(e.to_string())
    }
}

/// Font sizes and strokes, scaled with the image so that 1200 × 800 reads well.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Theme {
    /// Figure title, px.
    pub title: f64,
    /// Panel caption, px.
    pub caption: f64,
    /// Axis description, px.
    pub axis: f64,
    /// Tick labels, px.
    pub tick: f64,
    /// Legend entries, px.
    pub legend: f64,
    /// Width of data lines, px.
    pub line: u32,
    /// Generic gap, px.
    pub gap: i32,
    /// Drawing a vector image (SVG): polylines go out whole, not segment by segment.
    pub vector: bool,
}

impl Theme {
    /// The theme for an image of `size` pixels.
    pub fn for_size((w, h): (u32, u32)) -> Self {
        // Linear above 1200 × 800 (like a higher DPI); below it, text shrinks more slowly than
        // the image so that small figures stay readable.
        let r = (f64::from(w) / 1200.0).min(f64::from(h) / 800.0);
        let s = if r >= 1.0 { r } else { r.sqrt() }.clamp(0.7, 3.0);
        // Sizes chosen so that a figure printed at a column's or a page's width keeps 6–9 pt
        // text and lines heavier than the grid.
        Theme {
            title: (30.0 * s).round(),
            caption: (24.0 * s).round(),
            axis: (22.0 * s).round(),
            tick: (19.0 * s).round(),
            legend: (19.0 * s).round(),
            line: if s >= 1.2 {
                3
            } else if s >= 0.9 {
                2
            } else {
                1
            },
            gap: (6.0 * s).round().max(3.0) as i32,
            vector: false,
        }
    }

    /// The embedded font at `size` px.
    pub fn font(size: f64) -> FontDesc<'static> {
        (FAMILY, size).into_font()
    }
}

/// Checks the requested image size.
pub(crate) fn check_size(path: &Path, (w, h): (u32, u32)) -> Result<(), ReportError> {
    let ok = |v: u32| (MIN_SIDE..=MAX_SIDE).contains(&v);
    if ok(w) && ok(h) {
        Ok(())
    } else {
        Err(invalid(
            path,
            format!("image size {w}×{h} px: each side must be in {MIN_SIDE}..={MAX_SIDE}"),
        ))
    }
}

/// Shorthand for [`ReportError::InvalidInput`].
pub(crate) fn invalid(path: &Path, message: impl Into<String>) -> ReportError {
    ReportError::InvalidInput {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// Draws with `draw` on a white `size` canvas and writes it to `path`: SVG when its extension
/// is `svg`, PNG otherwise.
pub(crate) fn render<F>(path: &Path, size: (u32, u32), draw: F) -> Result<(), ReportError>
where
    F: FnOnce(&Area<'_>, &Theme) -> Result<(), Failure>,
{
    check_size(path, size)?;
    if !ensure_registered() {
        return Err(ReportError::Font {
            path: path.to_path_buf(),
        });
    }
    let svg_out = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("svg"));
    let theme = Theme {
        vector: svg_out,
        ..Theme::for_size(size)
    };
    let (w, h) = size;
    let pass = |backend: Backend<'_>, draw: F| {
        let root = backend.into_drawing_area();
        root.fill(&WHITE)
            .map_err(Failure::from)
            .and_then(|()| draw(&root.margin(theme.gap, 0, 0, 0), &theme))
            .and_then(|()| root.present().map_err(Failure::from))
            .map_err(|Failure::Draw(message)| ReportError::Draw {
                path: path.to_path_buf(),
                message,
            })
    };
    if svg_out {
        let mut svg = String::new();
        pass(Backend::Svg(SVGBackend::with_string(&mut svg, size)), draw)?;
        // The embedded font is registered under a private name; a viewer has DejaVu Sans or a
        // close sans-serif (the text was measured with DejaVu Sans's advances).
        let svg = svg.replace(
            &format!("font-family=\"{FAMILY}\""),
            "font-family=\"DejaVu Sans,Verdana,Arial,sans-serif\"",
        );
        return write_file(path, svg.as_bytes());
    }
    let mut rgb = vec![255u8; w as usize * h as usize * 3];
    pass(
        Backend::Bitmap(BitMapBackend::with_buffer(&mut rgb, size)),
        draw,
    )?;
    let png = encode_png(&rgb, size).map_err(|message| ReportError::Encode {
        path: path.to_path_buf(),
        message,
    })?;
    write_file(path, &png)
}

/// Encodes an RGB8 buffer as PNG bytes.
fn encode_png(rgb: &[u8], (w, h): (u32, u32)) -> Result<Vec<u8>, String> {
    let mut out = Vec::with_capacity(rgb.len() / 8);
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Default);
        enc.set_filter(png::FilterType::Paeth);
        // 300 dpi: a 1500 px wide figure prints 12.7 cm wide, a page's text width.
        enc.set_pixel_dims(Some(png::PixelDimensions {
            xppu: 11_811,
            yppu: 11_811,
            unit: png::Unit::Meter,
        }));
        let mut writer = enc.write_header().map_err(|e| e.to_string())?;
        writer.write_image_data(rgb).map_err(|e| e.to_string())?;
        writer.finish().map_err(|e| e.to_string())?;
    }
    Ok(out)
}

/// Writes `bytes` to `path`, creating the parent folder if needed.
fn write_file(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    let io = |source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    };
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(io)?;
    }
    std::fs::write(path, bytes).map_err(io)
}
