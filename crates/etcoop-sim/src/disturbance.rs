//! Joint disturbance torques `τ_d(t)` (Σn), added on the plant side (theory §2).
use serde::{Deserialize, Serialize};

/// A disturbance profile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", tag = "kind", deny_unknown_fields)]
pub enum Disturbance {
    /// `τ_d = 0`.
    None,
    /// The paper's profile, the same for each arm (3 joints):
    /// `τ_{d,i} = scale · [2 + cos 2t, sin t + cos t, 2 + sin 2t]ᵀ` N·m.
    Paper {
        /// Multiplier (1 = the paper's).
        #[serde(default = "one")]
        scale: f64,
    },
}

fn one() -> f64 {
    1.0
}

impl Disturbance {
    /// Write `τ_d(t)` into `out` (Σn; joints beyond the third of an arm get 0 for `Paper`).
    pub fn eval(&self, t: f64, dofs: &[usize], out: &mut [f64]) {
        match self {
            Disturbance::None => out.iter_mut().for_each(|x| *x = 0.0),
            Disturbance::Paper { scale } => {
                let prof = [
                    2.0 + (2.0 * t).cos(),
                    t.sin() + t.cos(),
                    2.0 + (2.0 * t).sin(),
                ];
                let mut o = 0;
                for &n in dofs {
                    for j in 0..n {
                        out[o + j] = if j < 3 { scale * prof[j] } else { 0.0 };
                    }
                    o += n;
                }
            }
        }
    }
}
