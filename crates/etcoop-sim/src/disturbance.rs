//! Joint disturbance torques `τ_d(t)` (Σn), added on the plant side (theory §2).
use serde::{Deserialize, Serialize};

/// A disturbance profile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", tag = "kind", deny_unknown_fields)]
pub enum Disturbance {
    /// `τ_d = 0`.
    None,
    /// The paper's profile, the same for each arm:
    /// `τ_{d,i} = scale · [2 + cos 2t, sin t + cos t, 2 + sin 2t]ᵀ` N·m on three joints of the
    /// arm (by default its first three, the planar 3R arm's; on a spatial arm any three, e.g.
    /// the SCORBOT-ER VPlus's pitch joints 2, 3, 4), 0 on the others.
    Paper {
        /// Multiplier (1 = the paper's).
        #[serde(default = "one")]
        scale: f64,
        /// The joints of each arm (1-based, distinct) that receive the profile's three
        /// components, in order.
        #[serde(default = "first_three", skip_serializing_if = "is_first_three")]
        joints: [usize; 3],
    },
}

fn one() -> f64 {
    1.0
}

/// The default joints of the paper's profile: an arm's first three.
pub const FIRST_THREE: [usize; 3] = [1, 2, 3];

fn first_three() -> [usize; 3] {
    FIRST_THREE
}

fn is_first_three(j: &[usize; 3]) -> bool {
    *j == FIRST_THREE
}

impl Disturbance {
    /// The paper's profile on the first three joints of each arm.
    pub fn paper(scale: f64) -> Self {
        Disturbance::Paper {
            scale,
            joints: FIRST_THREE,
        }
    }
}

impl Disturbance {
    /// Write `τ_d(t)` into `out` (Σn; for `Paper`, 0 on the joints outside `joints`, and a
    /// component whose joint an arm does not have is left out).
    pub fn eval(&self, t: f64, dofs: &[usize], out: &mut [f64]) {
        match self {
            Disturbance::None => out.iter_mut().for_each(|x| *x = 0.0),
            Disturbance::Paper { scale, joints } => {
                let prof = [
                    2.0 + (2.0 * t).cos(),
                    t.sin() + t.cos(),
                    2.0 + (2.0 * t).sin(),
                ];
                let mut o = 0;
                for &n in dofs {
                    out[o..o + n].iter_mut().for_each(|x| *x = 0.0);
                    for (c, &j) in joints.iter().enumerate() {
                        if (1..=n).contains(&j) {
                            out[o + j - 1] = scale * prof[c];
                        }
                    }
                    o += n;
                }
            }
        }
    }
}

impl Disturbance {
    /// Fourier coefficients of `τ_d` on the basis `1, cos(hωt), sin(hωt)` (`h = 1 … H`): rows
    /// `[bias, cos 1, sin 1, cos 2, sin 2, …]`, each Σn. Components at frequencies that are not
    /// a multiple `hω` (`|hω − ν| ≤ 1e-9`) are left out: see [`Disturbance::in_span`].
    pub fn fourier_coefficients(
        &self,
        dofs: &[usize],
        omega: f64,
        harmonics: usize,
    ) -> Vec<Vec<f64>> {
        let nj: usize = dofs.iter().sum();
        let mut c = vec![vec![0.0; nj]; 1 + 2 * harmonics];
        if let Disturbance::Paper { scale, joints } = self {
            // Per joint of an arm: (bias, [(ν, cos coeff, sin coeff)]).
            type Term = (f64, f64, f64);
            let prof: [(f64, [Term; 1]); 3] = [
                (2.0, [(2.0, 1.0, 0.0)]),
                (0.0, [(1.0, 1.0, 1.0)]),
                (2.0, [(2.0, 0.0, 1.0)]),
            ];
            let mut o = 0;
            for &n in dofs {
                for (&jn, (bias, terms)) in joints.iter().zip(&prof) {
                    if !(1..=n).contains(&jn) {
                        continue;
                    }
                    let j = jn - 1;
                    c[0][o + j] = scale * bias;
                    for &(nu, a, b) in terms {
                        for h in 1..=harmonics {
                            if (h as f64 * omega - nu).abs() <= 1e-9 {
                                c[2 * h - 1][o + j] += scale * a;
                                c[2 * h][o + j] += scale * b;
                            }
                        }
                    }
                }
                o += n;
            }
        }
        c
    }

    /// Whether `τ_d` lies exactly in the span of `1, cos(hωt), sin(hωt)`, `h = 1 … H`.
    pub fn in_span(&self, omega: f64, harmonics: usize) -> bool {
        match self {
            Disturbance::None => true,
            Disturbance::Paper { scale, .. } => {
                *scale == 0.0
                    || [1.0, 2.0]
                        .iter()
                        .all(|nu| (1..=harmonics).any(|h| (h as f64 * omega - nu).abs() <= 1e-9))
            }
        }
    }
}
