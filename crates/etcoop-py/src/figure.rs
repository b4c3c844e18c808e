//! The key figure of a run, for a notebook (`RunResult.figure()`, embedded by
//! `RunResult._repr_html_`): drawn by the repository's figure code (`etcoop-report`, the one the
//! CLI's `trace.png` uses) from the trace columns only, found by name (docs/outputs.md), so any
//! scenario's trace works and a missing column gives a panel with "no data".
//!
//! One row of three panels: the object's path in the x–z plane against the desired one (equal
//! aspect); the tracking errors `epx`, `epz`, `ephi` (the pose `px`, `pz`, `phi` when the
//! scenario has no reference); the cumulative transmissions (the `sent` column) against what a
//! time-triggered run sends, one frame per sample.
use etcoop_report::{figure, Panel, Series, Style};
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};

/// The columns [`key_figure`] reads.
pub const KEY_COLUMNS: [&str; 10] = [
    "t", "px", "pz", "phi", "pxd", "pzd", "epx", "epz", "ephi", "sent",
];

/// Figure size, px: readable at a notebook's width.
const SIZE: (u32, u32) = (1500, 480);

/// Output format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// PNG bytes.
    Png,
    /// SVG text (as UTF-8 bytes).
    Svg,
}

impl Format {
    /// `"png"` or `"svg"` (case-insensitive).
    pub fn parse(s: &str) -> Option<Format> {
        match s.to_ascii_lowercase().as_str() {
            "png" => Some(Format::Png),
            "svg" => Some(Format::Svg),
            _ => None,
        }
    }

    fn ext(self) -> &'static str {
        match self {
            Format::Png => "png",
            Format::Svg => "svg",
        }
    }
}

/// A fresh scratch file name (the figure code writes files; the bytes are read back).
fn scratch(ext: &str) -> PathBuf {
    static N: AtomicU64 = AtomicU64::new(0);
    std::env::temp_dir().join(format!(
        "etcoop-figure-{}-{}.{ext}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ))
}

/// Running sum of `sent` (frames sent up to each row).
fn cumulative(sent: &[f64]) -> Vec<f64> {
    let mut acc = 0.0;
    sent.iter()
        .map(|s| {
            acc += s;
            acc
        })
        .collect()
}

/// The key figure of a trace; `col(name)` gives a column (`None` when the trace has none).
pub fn key_figure(
    col: &dyn Fn(&str) -> Option<Vec<f64>>,
    title: &str,
    format: Format,
) -> Result<Vec<u8>, String> {
    let get = |n: &str| col(n).unwrap_or_default();
    let t = get("t");
    let (px, pz) = (get("px"), get("pz"));
    let (pxd, pzd) = (get("pxd"), get("pzd"));

    let mut path = Panel::new("object path (x–z plane)", "p_x [m]", "p_z [m]")
        .equal_aspect(true)
        .with(Series::line("object", &px, &pz));
    if !pxd.is_empty() && pxd.len() == pzd.len() {
        path = path.with(Series::new("desired", &pxd, &pzd, Style::Dashed));
    }

    let errors: Vec<(&str, Vec<f64>)> = [
        ("e_px [m]", "epx"),
        ("e_pz [m]", "epz"),
        ("e_φ [rad]", "ephi"),
    ]
    .iter()
    .filter_map(|(label, n)| col(n).map(|v| (*label, v)))
    .collect();
    let pose: Vec<(&str, Vec<f64>)> = [("p_x [m]", "px"), ("p_z [m]", "pz"), ("φ [rad]", "phi")]
        .iter()
        .filter_map(|(label, n)| col(n).map(|v| (*label, v)))
        .collect();
    let (second_title, y_label, second) = if errors.is_empty() {
        ("object pose", "p_x, p_z [m];  φ [rad]", &pose)
    } else {
        (
            "tracking error x_d − x_o",
            "e_px, e_pz [m];  e_φ [rad]",
            &errors,
        )
    };
    let mut middle = Panel::new(second_title, "t [s]", y_label);
    for (label, v) in second {
        if v.len() == t.len() {
            middle = middle.with(Series::line(*label, &t, v));
        }
    }

    let sent = cumulative(&get("sent"));
    let tt: Vec<f64> = (1..=t.len()).map(|k| k as f64).collect();
    let mut frames = Panel::new("transmissions", "t [s]", "frames sent (cumulative)");
    if sent.len() == t.len() {
        frames = frames
            .with(Series::new("this run", &t, &sent, Style::Step))
            .with(Series::new("time-triggered", &t, &tt, Style::Dashed));
    }

    let file = scratch(format.ext());
    let drawn = figure(&file, title, &[path, middle, frames], 1, 3, SIZE)
        .map_err(|e| e.to_string())
        .and_then(|()| std::fs::read(&file).map_err(|e| format!("{}: {e}", file.display())));
    let _ = std::fs::remove_file(&file);
    drawn
}
