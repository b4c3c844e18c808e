//! Desired object trajectories `x_d(t)` with exact first and second derivatives (second-order
//! forward-mode differentiation with [`Jet`], so `ẋ_d` and `ẍ_d` carry no finite-difference error).
use crate::controllers::Reference;
use serde::{Deserialize, Serialize};
use std::ops::{Add, Div, Mul, Sub};

/// A value with its first and second time derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jet {
    /// f
    pub v: f64,
    /// ḟ
    pub d: f64,
    /// f̈
    pub dd: f64,
}

impl Jet {
    /// The independent variable `t` (ṫ = 1).
    pub fn var(t: f64) -> Self {
        Jet {
            v: t,
            d: 1.0,
            dd: 0.0,
        }
    }
    /// A constant.
    pub fn c(v: f64) -> Self {
        Jet { v, d: 0.0, dd: 0.0 }
    }
    /// sin.
    pub fn sin(self) -> Self {
        let (s, c) = self.v.sin_cos();
        Jet {
            v: s,
            d: c * self.d,
            dd: c * self.dd - s * self.d * self.d,
        }
    }
    /// cos.
    pub fn cos(self) -> Self {
        let (s, c) = self.v.sin_cos();
        Jet {
            v: c,
            d: -s * self.d,
            dd: -s * self.dd - c * self.d * self.d,
        }
    }
}

impl Add for Jet {
    type Output = Jet;
    fn add(self, o: Jet) -> Jet {
        Jet {
            v: self.v + o.v,
            d: self.d + o.d,
            dd: self.dd + o.dd,
        }
    }
}
impl Sub for Jet {
    type Output = Jet;
    fn sub(self, o: Jet) -> Jet {
        Jet {
            v: self.v - o.v,
            d: self.d - o.d,
            dd: self.dd - o.dd,
        }
    }
}
impl Mul for Jet {
    type Output = Jet;
    fn mul(self, o: Jet) -> Jet {
        Jet {
            v: self.v * o.v,
            d: self.d * o.v + self.v * o.d,
            dd: self.dd * o.v + 2.0 * self.d * o.d + self.v * o.dd,
        }
    }
}
impl Div for Jet {
    type Output = Jet;
    fn div(self, o: Jet) -> Jet {
        let q = self.v / o.v;
        let d = (self.d - q * o.d) / o.v;
        let dd = (self.dd - 2.0 * d * o.d - q * o.dd) / o.v;
        Jet { v: q, d, dd }
    }
}

/// A desired object trajectory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", tag = "kind", deny_unknown_fields)]
pub enum Trajectory {
    /// Hold a fixed pose.
    Hold {
        /// The pose `(p_x, p_z, φ)`.
        pose: [f64; 3],
    },
    /// The paper's lemniscate of Gerono–Bernoulli type:
    /// `x_d = c_x + a sin(ωt)/(1 + sin²(ωt))`, `z_d = c_z + a sin(ωt)cos(ωt)/(1 + sin²(ωt))`, `φ_d = φ_0`.
    Lemniscate {
        /// Centre `(c_x, c_z)`, m (paper: (0.1, 0.1)).
        center: [f64; 2],
        /// Amplitude `a`, m (paper: 0.05).
        amplitude: f64,
        /// Angular rate `ω`, rad/s (paper: 1).
        #[serde(default = "one")]
        rate: f64,
        /// Constant orientation, rad (paper: 0).
        #[serde(default)]
        phi: f64,
    },
}

fn one() -> f64 {
    1.0
}

impl Trajectory {
    /// `x_d, ẋ_d, ẍ_d` at `t`.
    pub fn eval(&self, t: f64) -> Reference {
        match self {
            Trajectory::Hold { pose } => Reference {
                x: *pose,
                v: [0.0; 3],
                a: [0.0; 3],
            },
            Trajectory::Lemniscate {
                center,
                amplitude,
                rate,
                phi,
            } => {
                let th = Jet::var(t) * Jet::c(*rate);
                let s = th.sin();
                let c = th.cos();
                let den = Jet::c(1.0) + s * s;
                let a = Jet::c(*amplitude);
                let x = Jet::c(center[0]) + a * s / den;
                let z = Jet::c(center[1]) + a * s * c / den;
                Reference {
                    x: [x.v, z.v, *phi],
                    v: [x.d, z.d, 0.0],
                    a: [x.dd, z.dd, 0.0],
                }
            }
        }
    }
}
