//! Execution times of a task's jobs: constant, a seeded distribution, or the measured cost of
//! the job's own computation.
//!
//! | kind | one job takes |
//! |---|---|
//! | `Constant(c)` | `c` |
//! | `Uniform { min, max }` | `min + (max − min)·U`, U uniform on [0, 1) |
//! | `Normal { mean, std }` | `max(0, mean + std·N)`, N standard normal (clamped at 0) |
//! | `Measured { scale }` | `scale ×` the wall-clock time of the job's start action (the controller's update and trigger); **not reproducible** from run to run |
//!
//! Draws come from the task's own stream (forked from the scenario seed), one per job, at the
//! job's start.
use etcoop_net::Rng;

/// How long a job computes, s.
#[derive(Clone, Debug, PartialEq)]
pub enum ExecTime {
    /// Always the same.
    Constant(f64),
    /// Uniform on `[min, max)`.
    Uniform {
        /// Smallest, s.
        min: f64,
        /// Largest, s.
        max: f64,
    },
    /// Normal, clamped at 0.
    Normal {
        /// Mean, s.
        mean: f64,
        /// Standard deviation, s.
        std: f64,
    },
    /// The job's measured wall-clock cost times `scale` (a slower target CPU: `scale > 1`).
    Measured {
        /// Factor on the measured cost.
        scale: f64,
    },
}

impl ExecTime {
    /// One job's execution time; `measured` is the wall-clock cost of its start action (used by
    /// [`ExecTime::Measured`] only; 0 when the action did not measure itself).
    pub fn draw(&self, rng: &mut Rng, measured: Option<f64>) -> f64 {
        match *self {
            ExecTime::Constant(c) => c,
            ExecTime::Uniform { min, max } => min + (max - min) * rng.uniform(),
            ExecTime::Normal { mean, std } => (mean + std * rng.normal()).max(0.0),
            ExecTime::Measured { scale } => scale * measured.unwrap_or(0.0),
        }
    }

    /// Whether the start action must measure its wall-clock cost.
    pub fn is_measured(&self) -> bool {
        matches!(self, ExecTime::Measured { .. })
    }

    /// Whether every draw is 0.
    pub fn is_zero(&self) -> bool {
        match *self {
            ExecTime::Constant(c) => c == 0.0,
            ExecTime::Uniform { min, max } => min == 0.0 && max == 0.0,
            ExecTime::Normal { mean, std } => mean <= 0.0 && std == 0.0,
            ExecTime::Measured { .. } => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_stay_in_their_ranges_and_are_seeded() {
        let mut a = Rng::new(7);
        let mut b = Rng::new(7);
        let u = ExecTime::Uniform {
            min: 1e-3,
            max: 2e-3,
        };
        let n = ExecTime::Normal {
            mean: 1e-4,
            std: 1e-3,
        };
        let (mut zeros, mut sum) = (0, 0.0);
        for _ in 0..10_000 {
            let x = u.draw(&mut a, None);
            assert!((1e-3..2e-3).contains(&x));
            assert_eq!(x, u.draw(&mut b, None));
            sum += x;
            let y = n.draw(&mut a, None);
            assert!(y >= 0.0);
            zeros += usize::from(y == 0.0);
            n.draw(&mut b, None);
        }
        // Mean of U[1, 2) ms ≈ 1.5 ms; P(N(0.1, 1) < 0) ≈ 0.46.
        assert!((sum / 10_000.0 - 1.5e-3).abs() < 2e-5);
        assert!((4300..4900).contains(&zeros), "{zeros} clamped draws");
        assert_eq!(ExecTime::Constant(3e-3).draw(&mut a, None), 3e-3);
        assert_eq!(
            ExecTime::Measured { scale: 2.0 }.draw(&mut a, Some(1e-4)),
            2e-4
        );
    }
}
