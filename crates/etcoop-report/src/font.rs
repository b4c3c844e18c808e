//! The embedded font: DejaVu Sans 2.37 (Bitstream Vera licence, see
//! `assets/DejaVuSans-LICENSE.txt`), registered once with plotters' `ab_glyph` text backend.
//!
//! Nothing is read from the system: no fontconfig, no freetype, the same glyphs on every machine,
//! which is what makes the PNGs reproducible byte for byte.

use std::sync::OnceLock;

use plotters::style::{register_font, FontStyle};

/// The TTF bytes compiled into the library.
static FONT_TTF: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// The family name the font is registered under. Crate-specific, so that another user of
/// plotters in the same process keeps its own "sans-serif".
pub(crate) const FAMILY: &str = "etcoop-report-dejavu-sans";

static REGISTERED: OnceLock<bool> = OnceLock::new();

/// Registers the embedded font (once per process); `false` if the bytes do not parse.
pub(crate) fn ensure_registered() -> bool {
    *REGISTERED.get_or_init(|| register_font(FAMILY, FontStyle::Normal, FONT_TTF).is_ok())
}
