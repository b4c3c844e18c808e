//! Metrics: pure functions of a [`Trace`] (style.md §10), the numbers of the paper's comparison.
//! - IAV (paper Eq. 38): `IAV(x) = Σ_k |x(t_k)| dt` over all rows, for e_px, e_pz, e_φ and each
//!   applied joint torque;
//! - max |error| and the IAV of the errors after a transient window `t ≥ t_w`;
//! - RMS of the internal wrench error `F_I − F_Id` (force components, both arms) after `t_w`;
//! - transmissions N (the sum of the `sent` column), `N_TT = T/dt`, bandwidth saving `1 − N/N_TT`,
//!   bits per second `N·bits/T`;
//! - inter-event times (differences of the transmission instants): min, mean, max and a
//!   histogram;
//! - torque sign-change rate: sign changes of the torque increments per joint per second
//!   (a chattering indicator).
use crate::trace::Trace;
use serde::Serialize;

/// Inter-event statistics.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct InterEvent {
    /// Smallest inter-event time, s.
    pub min_s: f64,
    /// Mean, s.
    pub mean_s: f64,
    /// Largest, s.
    pub max_s: f64,
    /// Histogram bin edges, s (bins + 1 values).
    pub hist_edges_s: Vec<f64>,
    /// Counts per bin.
    pub hist_counts: Vec<u64>,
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
    // Rows with a transmission (inter-event times are at row resolution) and the count of
    // transmissions (a row may carry several with continuous evaluation).
    let mut tx_times = Vec::new();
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
                tx_times.push(t);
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
    let iet: Vec<f64> = tx_times.windows(2).map(|w| w[1] - w[0]).collect();
    if !iet.is_empty() {
        let min = iet.iter().cloned().fold(f64::INFINITY, f64::min);
        let max = iet.iter().cloned().fold(0.0, f64::max);
        let bins = hist_bins.max(1);
        let width = ((max - min) / bins as f64).max(dt);
        let mut counts = vec![0u64; bins];
        for v in &iet {
            let b = (((v - min) / width) as usize).min(bins - 1);
            counts[b] += 1;
        }
        m.inter_event = InterEvent {
            min_s: min,
            mean_s: iet.iter().sum::<f64>() / iet.len() as f64,
            max_s: max,
            hist_edges_s: (0..=bins).map(|b| min + b as f64 * width).collect(),
            hist_counts: counts,
        };
    }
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
