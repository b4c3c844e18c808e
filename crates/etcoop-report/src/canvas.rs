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
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind,
};

use crate::error::ReportError;
use crate::font::{ensure_registered, FAMILY};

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
        each!(self, b => b.draw_path(path, style))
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
        each!(self, b => b.draw_text(text, style, pos))
    }
    fn estimate_text_size<T: BackendTextStyle>(
        &self,
        text: &str,
        style: &T,
    ) -> Result<(u32, u32), DrawingErrorKind<BackendError>> {
        each!(self, b => b.estimate_text_size(text, style))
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
}

impl Theme {
    /// The theme for an image of `size` pixels.
    pub fn for_size((w, h): (u32, u32)) -> Self {
        // Linear above 1200 × 800 (like a higher DPI); below it, text shrinks more slowly than
        // the image so that small figures stay readable.
        let r = (f64::from(w) / 1200.0).min(f64::from(h) / 800.0);
        let s = if r >= 1.0 { r } else { r.sqrt() }.clamp(0.7, 3.0);
        Theme {
            title: (26.0 * s).round(),
            caption: (20.0 * s).round(),
            axis: (18.0 * s).round(),
            tick: (15.0 * s).round(),
            legend: (15.0 * s).round(),
            line: if s >= 0.9 { 2 } else { 1 },
            gap: (6.0 * s).round().max(3.0) as i32,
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
    let theme = Theme::for_size(size);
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
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("svg"))
    {
        let mut svg = String::new();
        pass(Backend::Svg(SVGBackend::with_string(&mut svg, size)), draw)?;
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
