//! Axis ranges, tick positions and tick labels.
//!
//! Ranges come from the finite data with a small margin; a degenerate range (one value, or all
//! values equal) is widened around the value. Ticks are "nice" steps `{1, 2, 5} × 10^k` chosen
//! for a target count; labels use one number of decimals per axis (from the step), or scientific
//! notation when the values are very large or the step very small. Log axes are drawn as linear
//! axes over `log10(value)` with ticks at whole decades.

/// One axis of a chart: its data range, tick positions and the label of each tick.
#[derive(Debug, Clone)]
pub(crate) struct Axis {
    /// Lower end of the drawn range (data units, or decades for a log axis).
    pub lo: f64,
    /// Upper end of the drawn range.
    pub hi: f64,
    /// Tick positions, inside `lo..=hi`.
    pub ticks: Vec<f64>,
    /// One label per tick.
    pub labels: Vec<String>,
    /// Whether grid lines are drawn at the ticks.
    pub grid: bool,
}

impl Axis {
    /// A linear axis over `lo..hi` with about `target` ticks.
    pub fn linear(lo: f64, hi: f64, target: usize) -> Self {
        let (ticks, step) = nice_ticks(lo, hi, target);
        let labels = tick_labels(&ticks, step);
        Axis {
            lo,
            hi,
            ticks,
            labels,
            grid: true,
        }
    }

    /// A log axis, in decades: the range is `lo_dec..hi_dec` (exponents of ten, whole numbers),
    /// with a tick at each decade (every other decade, or sparser, when there are many).
    pub fn log10(lo_dec: f64, hi_dec: f64, target: usize) -> Self {
        let span = (hi_dec - lo_dec).max(1.0);
        let every = (span / target.max(1) as f64).ceil().max(1.0);
        let mut ticks = Vec::new();
        let mut k = (lo_dec / every).ceil() * every;
        while k <= hi_dec + 1e-9 {
            ticks.push(k);
            k += every;
        }
        let labels = ticks.iter().map(|&k| decade_label(k)).collect();
        Axis {
            lo: lo_dec,
            hi: hi_dec,
            ticks,
            labels,
            grid: true,
        }
    }

    /// A categorical axis: category `i` sits at coordinate `i`, the range is `-0.5..n-0.5`.
    pub fn categorical(names: &[String]) -> Self {
        let n = names.len().max(1);
        Axis {
            lo: -0.5,
            hi: n as f64 - 0.5,
            ticks: (0..names.len()).map(|i| i as f64).collect(),
            labels: names.to_vec(),
            grid: false,
        }
    }

    /// The label of the tick nearest to `v` (plotters asks for labels by value).
    pub fn label_of(&self, v: f64) -> String {
        self.ticks
            .iter()
            .zip(&self.labels)
            .min_by(|a, b| (a.0 - v).abs().total_cmp(&(b.0 - v).abs()))
            .map(|(_, l)| l.clone())
            .unwrap_or_default()
    }
}

/// Smallest and largest finite value, if any.
pub(crate) fn finite_range(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// Merges two optional ranges.
pub(crate) fn union(a: Option<(f64, f64)>, b: Option<(f64, f64)>) -> Option<(f64, f64)> {
    match (a, b) {
        (Some((a0, a1)), Some((b0, b1))) => Some((a0.min(b0), a1.max(b1))),
        (a, None) => a,
        (None, b) => b,
    }
}

/// `lo..hi` widened by `frac` of its span on each side; a degenerate range is widened around
/// its value (by 10 % of it, or by 1 around zero).
pub(crate) fn padded((lo, hi): (f64, f64), frac: f64) -> (f64, f64) {
    let span = hi - lo;
    if span > 0.0 && span.is_finite() && span > 1e-12 * lo.abs().max(hi.abs()) {
        (lo - frac * span, hi + frac * span)
    } else {
        let c = 0.5 * (lo + hi);
        let half = if c == 0.0 { 1.0 } else { 0.1 * c.abs() };
        (c - half, c + half)
    }
}

/// Nice tick positions in `lo..=hi`, about `target` of them, and their step.
pub(crate) fn nice_ticks(lo: f64, hi: f64, target: usize) -> (Vec<f64>, f64) {
    let span = hi - lo;
    if span.is_nan() || span <= 0.0 || !span.is_finite() {
        return (vec![lo], 1.0);
    }
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let norm = raw / mag;
    // The nice step nearest to the raw one (thresholds at the geometric means).
    let step = mag
        * if norm < std::f64::consts::SQRT_2 {
            1.0
        } else if norm < 10f64.sqrt() {
            2.0
        } else if norm < 50f64.sqrt() {
            5.0
        } else {
            10.0
        };
    let k0 = (lo / step - 1e-9).ceil() as i64;
    let k1 = (hi / step + 1e-9).floor() as i64;
    let ticks = (k0..=k1)
        .map(|k| {
            let v = k as f64 * step;
            if v.abs() < step * 1e-9 {
                0.0
            } else {
                v
            }
        })
        .collect();
    (ticks, step)
}

/// Labels for ticks spaced `step` apart: the same number of decimals for all of them.
pub(crate) fn tick_labels(ticks: &[f64], step: f64) -> Vec<String> {
    let max_abs = ticks.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let step_dec = step.log10().floor();
    let scientific = max_abs >= 1e5 || (step < 1e-3 && max_abs > 0.0);
    ticks
        .iter()
        .map(|&v| {
            if v == 0.0 {
                "0".to_string()
            } else if scientific {
                let e = max_abs.log10().floor();
                let digits = (e - step_dec).clamp(0.0, 6.0) as usize;
                format!("{v:.digits$e}")
            } else {
                let decimals = (-step_dec).clamp(0.0, 9.0) as usize;
                format!("{v:.decimals$}")
            }
        })
        .collect()
}

/// The label of decade `k` on a log axis: plain for 1e-3 ..= 1e4, `1e{k}` beyond.
pub(crate) fn decade_label(k: f64) -> String {
    let k = k.round() as i32;
    if (0..=4).contains(&k) {
        format!("{}", 10i64.pow(k as u32))
    } else if (-3..0).contains(&k) {
        format!("{:.*}", (-k) as usize, 10f64.powi(k))
    } else {
        format!("1e{k}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_nice_and_labelled_consistently() {
        let (t, step) = nice_ticks(0.0, 10.0, 6);
        assert_eq!(step, 2.0);
        assert_eq!(t, vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        assert_eq!(tick_labels(&t, step), ["0", "2", "4", "6", "8", "10"]);
        let (t, step) = nice_ticks(-0.13, 0.27, 5);
        assert_eq!(tick_labels(&t, step), ["-0.1", "0", "0.1", "0.2"]);
        let (t, step) = nice_ticks(0.0, 3e-5, 3);
        assert_eq!(tick_labels(&t, step), ["0", "1e-5", "2e-5", "3e-5"]);
        let (t, step) = nice_ticks(0.0, 2e6, 5);
        assert_eq!(
            tick_labels(&t, step),
            ["0", "5.0e5", "1.0e6", "1.5e6", "2.0e6"]
        );
    }

    #[test]
    fn degenerate_ranges_are_widened() {
        assert_eq!(padded((5.0, 5.0), 0.05), (4.5, 5.5));
        assert_eq!(padded((0.0, 0.0), 0.05), (-1.0, 1.0));
        let (lo, hi) = padded((0.0, 10.0), 0.05);
        assert!((lo + 0.5).abs() < 1e-12 && (hi - 10.5).abs() < 1e-12);
    }

    #[test]
    fn decades() {
        assert_eq!(decade_label(-2.0), "0.01");
        assert_eq!(decade_label(0.0), "1");
        assert_eq!(decade_label(3.0), "1000");
        assert_eq!(decade_label(-6.0), "1e-6");
        let a = Axis::log10(-6.0, 2.0, 4);
        assert_eq!(a.ticks, vec![-6.0, -4.0, -2.0, 0.0, 2.0]);
    }
}
