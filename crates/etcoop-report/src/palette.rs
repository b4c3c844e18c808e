//! The colour palette: Okabe & Ito (2008), "Color Universal Design", a set of eight colours
//! that stay distinguishable under the common forms of colour-vision deficiency.
//!
//! Order: blue, vermillion, bluish green, reddish purple, orange, sky blue, black, yellow
//! (yellow last: it is hard to see on white). Series `i` gets colour `i mod 8` in every kind
//! of figure, so the same controller keeps its colour across figures when callers keep the order.

use plotters::style::RGBColor;

/// Okabe–Ito colours in the order series use them.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0x00, 0x72, 0xB2), // blue
    RGBColor(0xD5, 0x5E, 0x00), // vermillion
    RGBColor(0x00, 0x9E, 0x73), // bluish green
    RGBColor(0xCC, 0x79, 0xA7), // reddish purple
    RGBColor(0xE6, 0x9F, 0x00), // orange
    RGBColor(0x56, 0xB4, 0xE9), // sky blue
    RGBColor(0x00, 0x00, 0x00), // black
    RGBColor(0xF0, 0xE4, 0x42), // yellow
];

/// The colour of series number `i` (wraps around after eight).
pub fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}
