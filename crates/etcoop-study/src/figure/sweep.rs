//! The figure of `etcoop sweep` (`sweep.png`): a metric's mean ± one standard deviation over
//! the seeds against the swept parameter.
use crate::Result;
use etcoop_report::{band_plot, BandCurve};
use std::path::Path;

/// Draw `sweep.png` at `path`: `points` are (parameter value, mean, standard deviation) of
/// `metric` over `seeds` seeds, against `param`, titled `scenario: metric`.
pub fn plot_sweep(
    path: &Path,
    scenario: &str,
    param: &str,
    metric: &str,
    seeds: u64,
    points: &[(f64, f64, f64)],
) -> Result<()> {
    let x: Vec<f64> = points.iter().map(|f| f.0).collect();
    let mean: Vec<f64> = points.iter().map(|f| f.1).collect();
    let lo: Vec<f64> = points.iter().map(|f| f.1 - f.2).collect();
    let hi: Vec<f64> = points.iter().map(|f| f.1 + f.2).collect();
    let curve = BandCurve {
        label: format!("mean ± std over {seeds} seeds"),
        x: &x,
        mean: &mean,
        lo: &lo,
        hi: &hi,
    };
    band_plot(
        path,
        &format!("{scenario}: {metric}"),
        param,
        metric,
        &[curve],
        (900, 600),
    )?;
    Ok(())
}
