//! Distributions of measured times: latency, round trip, pacing lateness.
use serde::Serialize;

/// Samples in seconds, in arrival order.
#[derive(Clone, Debug, Default)]
pub struct Samples {
    v: Vec<f64>,
}

/// Nearest-rank percentiles (`sorted[ceil(p n) − 1]`), mean and the mean absolute difference
/// of consecutive samples (the jitter of RFC 3550 §6.4.1, without its 1/16 smoothing), in s.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Distribution {
    /// Number of samples.
    pub count: usize,
    /// Smallest.
    pub min_s: f64,
    /// Median.
    pub p50_s: f64,
    /// 99th percentile.
    pub p99_s: f64,
    /// Largest.
    pub max_s: f64,
    /// Mean.
    pub mean_s: f64,
    /// Mean |x_i − x_{i−1}| over consecutive samples.
    pub jitter_s: f64,
}

impl Samples {
    /// Add one sample.
    pub fn push(&mut self, x: f64) {
        self.v.push(x);
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.v.len()
    }

    /// No samples.
    pub fn is_empty(&self) -> bool {
        self.v.is_empty()
    }

    /// The summary (all zero when empty).
    pub fn summary(&self) -> Distribution {
        let n = self.v.len();
        if n == 0 {
            return Distribution::default();
        }
        let mut s = self.v.clone();
        s.sort_by(f64::total_cmp);
        let rank = |p: f64| s[((p * n as f64).ceil() as usize).clamp(1, n) - 1];
        let jitter = if n > 1 {
            self.v.windows(2).map(|w| (w[1] - w[0]).abs()).sum::<f64>() / (n - 1) as f64
        } else {
            0.0
        };
        Distribution {
            count: n,
            min_s: s[0],
            p50_s: rank(0.5),
            p99_s: rank(0.99),
            max_s: s[n - 1],
            mean_s: self.v.iter().sum::<f64>() / n as f64,
            jitter_s: jitter,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_and_jitter() {
        let mut s = Samples::default();
        assert_eq!(s.summary(), Distribution::default());
        for x in [3.0, 1.0, 2.0, 5.0, 4.0] {
            s.push(x);
        }
        let d = s.summary();
        assert_eq!(d.count, 5);
        assert_eq!(d.p50_s, 3.0);
        assert_eq!(d.p99_s, 5.0);
        assert_eq!(d.min_s, 1.0);
        assert_eq!(d.max_s, 5.0);
        assert_eq!(d.mean_s, 3.0);
        // |1-3| + |2-1| + |5-2| + |4-5| = 7 over 4 differences.
        assert_eq!(d.jitter_s, 1.75);
    }
}
