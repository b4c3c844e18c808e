//! Rendering to an in-memory RGB buffer, PNG encoding and writing the file.
//!
//! Every figure function validates its input first, then calls [`render`] with a drawing closure.
//! The closure draws on a white `width × height` bitmap; the buffer is encoded as an 8-bit RGB PNG
//! (no timestamps, no text chunks, fixed compression), so equal input gives byte-identical files.
//! The parent folder of the output is created when missing.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::ReportError;
use crate::font::{ensure_registered, FAMILY};

/// The drawing area handed to figure code.
pub(crate) type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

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

/// Draws with `draw` on a white `size` bitmap and writes it to `path` as PNG.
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
    let mut rgb = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        let drawn = root
            .fill(&WHITE)
            .map_err(Failure::from)
            .and_then(|()| draw(&root.margin(theme.gap, 0, 0, 0), &theme))
            .and_then(|()| root.present().map_err(Failure::from));
        drawn.map_err(|Failure::Draw(message)| ReportError::Draw {
            path: path.to_path_buf(),
            message,
        })?;
    }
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
