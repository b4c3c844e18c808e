//! Metrics: pure functions of a [`Trace`] (style.md §10), the numbers of the paper's comparison.
//! - IAV (paper Eq. 38): `IAV(x) = Σ_k |x(t_k)| dt` over all rows, for e_px, e_pz, e_φ and each
//!   applied joint torque;
//! - max |error| and the IAV of the errors after a transient window `t ≥ t_w`;
//! - RMS of the internal wrench error `F_I − F_Id` (force components, both arms) after `t_w`;
//! - transmissions N (the sum of the `sent` column), `N_TT = T/dt`, bandwidth saving `1 − N/N_TT`,
//!   bits per second `N·bits/T`;
//! - inter-event times: the gaps between consecutive rows with a transmission, counted as whole
//!   numbers of samples (rows sit on the sample grid `t_k = k·dt`, so `k = round(t/dt)` is exact
//!   and the gaps are integers whatever the float noise in `t`): min, mean, max (gap × dt) and
//!   a histogram of the integer gaps ([`InterEvent`]);
//! - torque sign-change rate: sign changes of the torque increments per joint per second
//!   (a chattering indicator).
use crate::trace::Trace;
use serde::Serialize;

/// Inter-event statistics, from the gaps `g` (whole numbers of samples) between consecutive
/// rows with a transmission.
///
/// The histogram has one bin per gap length from the smallest gap `g_min` to the largest
/// `g_max` when there are at most `hist_bins` of them; otherwise each bin holds `w =
/// ⌈(g_max − g_min + 1)/hist_bins⌉` consecutive lengths. Bin `b` counts the gaps of `g_min + b·w`
/// … `g_min + (b+1)·w − 1` samples; its edges are half a sample outside them, `(g_min + b·w −
/// ½)·dt`, so a gap time `g·dt` is never on an edge and a reader re-binning the times of
/// trace.csv with these edges gets the same counts.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct InterEvent {
    /// Smallest inter-event time `g_min·dt`, s.
    pub min_s: f64,
    /// Mean `(Σg / count)·dt`, s.
    pub mean_s: f64,
    /// Largest `g_max·dt`, s.
    pub max_s: f64,
    /// Histogram bin edges, s (bins + 1 values, at half samples).
    pub hist_edges_s: Vec<f64>,
    /// Gaps per bin.
    pub hist_counts: Vec<u64>,
}

impl InterEvent {
    /// The statistics of the gaps `gaps` (samples, each ≥ 1) at sample period `dt` with at
    /// most `hist_bins` bins (default when `gaps` is empty).
    pub fn from_gaps(gaps: &[u64], dt: f64, hist_bins: usize) -> Self {
        let (Some(&gmin), Some(&gmax)) = (gaps.iter().min(), gaps.iter().max()) else {
            return InterEvent::default();
        };
        let span = gmax - gmin + 1;
        let width = span.div_ceil(hist_bins.max(1) as u64);
        let bins = span.div_ceil(width) as usize;
        let mut counts = vec![0u64; bins];
        for g in gaps {
            counts[((g - gmin) / width) as usize] += 1;
        }
        let total: u64 = gaps.iter().sum();
        InterEvent {
            min_s: gmin as f64 * dt,
            mean_s: total as f64 / gaps.len() as f64 * dt,
            max_s: gmax as f64 * dt,
            hist_edges_s: (0..=bins as u64)
                .map(|b| ((gmin + b * width) as f64 - 0.5) * dt)
                .collect(),
            hist_counts: counts,
        }
    }
}

/// The comparison metrics of one run.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct Metrics {
    /// Transient window: max errors and RMS are taken over `t ≥ this`, s.
    pub window_s: f64,
    /// IAV of (e_px, e_pz, e_φ), m·s, m·s, rad·s.
    pub iav_error: [f64; 3],
    /// IAV of each applied joint torque (Σn), N·m·s.
    pub iav_torque: Vec<f64>,
    /// Max |e_px|, |e_pz|, |e_φ| after the window.
    pub max_error_after_window: [f64; 3],
    /// IAV of (e_px, e_pz, e_φ) over the rows after the window, m·s, m·s, rad·s.
    pub iav_error_after_window: [f64; 3],
    /// RMS of the internal force error after the window (force components), N.
    pub internal_force_rms_after_window: f64,
    /// RMS of the internal force error over the whole run, N.
    pub internal_force_rms: f64,
    /// Transmissions N.
    pub transmissions: u64,
    /// Time-triggered count `N_TT` (samples of the run excluding t = 0: T/dt).
    pub transmissions_tt: u64,
    /// `1 − N/N_TT`.
    pub bandwidth_saving: f64,
    /// Control-frame payload bits per second, `N·bits/T`.
    pub bits_per_second: f64,
    /// Inter-event times.
    pub inter_event: InterEvent,
    /// Sign changes of the torque increments per joint per second (mean over joints).
    pub torque_sign_change_rate: f64,
}

fn cols(trace: &Trace, prefix: &str) -> Vec<usize> {
    trace
        .names
        .iter()
        .enumerate()
        .filter(|(_, n)| {
            n.starts_with(prefix)
                && n[prefix.len()..]
                    .chars()
                    .next()
                    .is_some_and(|c| c.is_ascii_digit())
        })
        .map(|(i, _)| i)
        .collect()
}

/// Compute the metrics of a trace with sample period `dt`, transient window `window`,
/// payload `bits` per frame and desired internal wrench zero.
pub fn compute(trace: &Trace, dt: f64, window: f64, bits: u32, hist_bins: usize) -> Metrics {
    let n = trace.nrows();
    let mut m = Metrics {
        window_s: window,
        ..Default::default()
    };
    if n == 0 {
        return m;
    }
    let t_end = trace.row(n - 1)[0];
    let err = ["epx", "epz", "ephi"].map(|c| trace.col_index(c));
    let tau = cols(trace, "tau");
    let fi: Vec<usize> = trace
        .names
        .iter()
        .enumerate()
        .filter(|(_, nm)| nm.starts_with("FI") && (nm.ends_with("_x") || nm.ends_with("_z")))
        .map(|(i, _)| i)
        .collect();
    let sent = trace.col_index("sent");
    m.iav_torque = vec![0.0; tau.len()];
    let (mut fi2, mut fi2_w, mut nw, mut nfi) = (0.0, 0.0, 0usize, 0usize);
    // Sample indices of the rows with a transmission (inter-event times are at row resolution)
    // and the count of transmissions (a row may carry several with continuous evaluation).
    let mut tx_rows: Vec<u64> = Vec::new();
    let mut n_tx = 0u64;
    for r in 0..n {
        let row = trace.row(r);
        let t = row[0];
        for (c, e) in err.iter().enumerate() {
            if let Some(i) = e {
                m.iav_error[c] += row[*i].abs() * dt;
                if t >= window - 1e-12 {
                    m.max_error_after_window[c] = m.max_error_after_window[c].max(row[*i].abs());
                    m.iav_error_after_window[c] += row[*i].abs() * dt;
                }
            }
        }
        for (j, &i) in tau.iter().enumerate() {
            m.iav_torque[j] += row[i].abs() * dt;
        }
        let s: f64 = fi.iter().map(|&i| row[i] * row[i]).sum();
        fi2 += s;
        nfi += fi.len();
        if t >= window - 1e-12 {
            fi2_w += s;
            nw += fi.len();
        }
        if let Some(i) = sent {
            if row[i] > 0.5 {
                tx_rows.push((t / dt).round().max(0.0) as u64);
                n_tx += row[i].round() as u64;
            }
        }
    }
    m.internal_force_rms = if nfi > 0 {
        (fi2 / nfi as f64).sqrt()
    } else {
        0.0
    };
    m.internal_force_rms_after_window = if nw > 0 {
        (fi2_w / nw as f64).sqrt()
    } else {
        0.0
    };
    m.transmissions = n_tx;
    m.transmissions_tt = (t_end / dt).round() as u64;
    m.bandwidth_saving = if m.transmissions_tt > 0 {
        1.0 - m.transmissions as f64 / m.transmissions_tt as f64
    } else {
        0.0
    };
    m.bits_per_second = if t_end > 0.0 {
        m.transmissions as f64 * bits as f64 / t_end
    } else {
        0.0
    };
    let gaps: Vec<u64> = tx_rows
        .windows(2)
        .map(|w| w[1].saturating_sub(w[0]))
        .collect();
    m.inter_event = InterEvent::from_gaps(&gaps, dt, hist_bins);
    // Chattering: sign changes of Δτ per joint per second.
    if n > 2 && !tau.is_empty() {
        let mut changes = 0usize;
        for &i in &tau {
            let mut prev = 0.0f64;
            for r in 1..n {
                let d = trace.row(r)[i] - trace.row(r - 1)[i];
                if d != 0.0 {
                    if prev != 0.0 && d.signum() != prev.signum() {
                        changes += 1;
                    }
                    prev = d;
                }
            }
        }
        m.torque_sign_change_rate = changes as f64 / tau.len() as f64 / t_end.max(dt);
    }
    m
}
