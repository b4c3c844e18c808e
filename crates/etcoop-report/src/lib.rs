//! # etcoop-report — figures (PNG, SVG) and tables (Markdown) from plain data
//!
//! This crate only *reads* data: it takes slices (time series from a trace, metrics computed
//! from it) and draws them. It never runs a simulation.
//!
//! ## API overview
//!
//! | function | draws |
//! | --- | --- |
//! | [`figure`] | a grid of [`Panel`]s of [`Series`] (line, sample-and-hold step, points, dashed), e.g. joint angles, torques, x–z paths (`equal_aspect`) |
//! | [`bar_chart`] | grouped bars: categories on x (controllers), one bar per group member (`e_px`, `e_pz`, `e_phi`), optional log scale |
//! | [`histogram`] | equal-width bins over one or several overlaid data sets (inter-event times) |
//! | [`event_raster`] | one row per label, a tick at each instant (triggering instants of several controllers) |
//! | [`schedule_plot`] | TrueTime-style schedule: one row per task or link, a trace at three heights (idle / waiting / running) over a time window |
//! | [`band_plot`] | mean line with a shaded band (mean ± std, min–max over seeds) vs a swept parameter, several [`BandCurve`]s |
//! | [`scene3d`], [`scene3d_inset`] | a 3-D scene (arms, object, paths) as an orthographic projection from a [`Camera`], with world axes, a scale bar and optionally a magnified inset |
//! | [`figure_weighted`] | as [`figure`], columns of unequal width (a time series with a histogram beside it) |
//! | [`markdown_table`] | a pipe table from already formatted cells |
//! | [`plain_text`] | a label's text with the math markup removed |
//! | [`fmt_num`] | compact number formatting with `sig` significant digits, scientific when very small/large |
//!
//! Every figure function writes one image — SVG when the path ends in `.svg`, PNG otherwise —
//! and returns `Result<(), ReportError>`; every
//! [`ReportError`] names the output path. Input is validated before anything is drawn (lengths
//! that do not match, zero bins, a grid too small, an image side outside 64..=16384 px).
//!
//! ## Conventions
//!
//! * **Robust to real data.** Non-finite points (NaN, ±inf) are skipped — a line is broken
//!   there. A panel with no finite point is drawn empty with "no data". A single point or
//!   constant data gets a sensible range around its value.
//! * **Fast on long traces.** Lines are decimated per pixel column to the first, lowest,
//!   highest and last point of each column, which is exact at pixel resolution (spikes such as
//!   chattering stay visible); 100 000 points per series render in milliseconds.
//! * **Deterministic.** The same input gives byte-identical PNGs and SVGs: the font is embedded,
//!   nothing depends on the system, the PNG holds no timestamp.
//! * **Self-contained.** Pure Rust: plotters' bitmap backend, text through `ab_glyph` with the
//!   embedded DejaVu Sans (Bitstream Vera licence, `assets/DejaVuSans-LICENSE.txt`), PNG through
//!   the `png` crate, SVG through plotters' SVG backend. No fontconfig, no freetype, no system
//!   library.
//! * **Math in every label.** Titles, axis descriptions, legends and ticks take a small markup
//!   (`e_{p_x}`, `F_{I,x}`, `10^{-3}`, `\hat{λ}` or `λ̂`): subscripts and superscripts lowered or
//!   raised at 70 % size, hats drawn, Greek as Unicode — the same on PNG and SVG.
//! * **Small SVGs.** A polyline is written with only the vertices that change it at pixel
//!   resolution (Douglas–Peucker, half a pixel), so an SVG stays a few hundred kB at most.
//! * **Readable.** Okabe–Ito colour-blind-safe [`PALETTE`] (series `i` → colour `i mod 8`),
//!   legends when a chart has more than one series (placed in the emptiest corner), font sizes
//!   tuned for 1200 × 800 px and scaled with the image size.
//!
//! ## Example
//!
//! ```no_run
//! use etcoop_report::{figure, Panel, Series, Style};
//! let t: Vec<f64> = (0..1000).map(|i| i as f64 * 1e-3).collect();
//! let q: Vec<f64> = t.iter().map(|t| (6.0 * t).sin()).collect();
//! let u: Vec<f64> = t.iter().map(|t| (6.0 * t).cos().signum()).collect();
//! let panel = Panel::new("joint 1", "t [s]", "q1 [rad], u1 [N m]")
//!     .with(Series::line("q1", &t, &q))
//!     .with(Series::new("u1", &t, &u, Style::Step));
//! figure("out/joint1.png".as_ref(), "Event-triggered PD", &[panel], 1, 1, (1200, 800))?;
//! # Ok::<(), etcoop_report::ReportError>(())
//! ```
#![warn(missing_docs)]

mod axes;
mod band_plot;
mod bar_chart;
mod canvas;
mod decimate;
mod error;
mod event_raster;
mod figure;
mod font;
mod frame;
mod histogram;
mod legend;
mod markup;
mod palette;
mod scene3d;
mod schedule_plot;
mod table;

pub use band_plot::{band_plot, BandCurve};
pub use bar_chart::bar_chart;
pub use error::ReportError;
pub use event_raster::event_raster;
pub use figure::{figure, figure_weighted, Panel, Series, Style};
pub use histogram::histogram;
pub use markup::plain as plain_text;
pub use palette::PALETTE;
pub use scene3d::{scene3d, scene3d_inset, Camera, Polyline3};
pub use schedule_plot::{schedule_plot, Level, ScheduleRow};
pub use table::{fmt_num, markdown_table};
