//! # etcoop-model
//!
//! Models of `k` serial arms rigidly holding one rigid object: parameters (`ArmModel`,
//! `ObjectModel`, `SystemModel`), preallocated scratch memory (`ArmData`, `SystemData`), and the
//! algorithms that read the former and write the latter (one per file in [`algorithms`]).
//!
//! Conventions (docs/theory.md §1): the task is planar in the world x–z plane, gravity along −z,
//! angles counter-clockwise from +x towards +z. A pose is `(x, z, φ)`, a wrench `(f_x, f_z, μ)`,
//! a twist `(v_x, v_z, ω)`. Matrices are `nalgebra::DMatrix<f64>` sized once from the model; the
//! algorithms never allocate.
//!
//! The spatial model (3-D arms, 6-DOF object, task dimension 6) lives in [`spatial`], beside the
//! planar one; [`CooperativeSystem`] holds either.
//!
//! Planar scalar cross product: `a × b = a_x b_z − a_z b_x`; rotation rate times a vector:
//! `ω × r = ω·(−r_z, r_x)` (we write `perp(r) = (−r_z, r_x)`).

#![warn(missing_docs)]
#![allow(clippy::needless_range_loop)]

pub mod algorithms;
pub mod arm;
pub mod error;
pub mod friction;
pub mod linalg;
pub mod object;
pub mod presets;
pub mod spatial;
pub mod system;
pub mod urdf;
mod urdf_text;

pub use arm::{ArmData, ArmModel, Elbow, Link};
pub use error::ModelError;
pub use object::{Grasp, ObjectModel};
pub use system::{SystemData, SystemModel};

/// A cooperative system of either kind: the task dimension is 3 (planar: `(x, z, φ)`) or 6
/// (spatial: position and orientation).
#[derive(Clone, Debug, PartialEq)]
pub enum CooperativeSystem {
    /// Planar arms in the x–z plane (theory §1–5).
    Planar(SystemModel),
    /// Spatial arms and a 6-DOF object (theory §12).
    Spatial(spatial::SpatialSystem),
}

impl CooperativeSystem {
    /// Object pose dimension: 3 (planar) or 6 (spatial).
    pub fn task_dim(&self) -> usize {
        match self {
            CooperativeSystem::Planar(s) => s.task_dim(),
            CooperativeSystem::Spatial(s) => s.task_dim(),
        }
    }
    /// Number of arms.
    pub fn n_arms(&self) -> usize {
        match self {
            CooperativeSystem::Planar(s) => s.n_arms(),
            CooperativeSystem::Spatial(s) => s.n_arms(),
        }
    }
    /// Joint count of each arm.
    pub fn dofs(&self) -> Vec<usize> {
        match self {
            CooperativeSystem::Planar(s) => s.arms.iter().map(|a| a.dof()).collect(),
            CooperativeSystem::Spatial(s) => s.arms.iter().map(|a| a.dof()).collect(),
        }
    }
    /// Validate every parameter.
    pub fn validate(&self) -> Result<(), ModelError> {
        match self {
            CooperativeSystem::Planar(s) => s.validate(),
            CooperativeSystem::Spatial(s) => s.validate(),
        }
    }
}

/// Planar perpendicular: `perp(r) = (−r_z, r_x)`, so that `ω × r = ω·perp(r)`.
#[inline]
pub fn perp(r: [f64; 2]) -> [f64; 2] {
    [-r[1], r[0]]
}

/// Planar scalar cross product `a × b = a_x b_z − a_z b_x`.
#[inline]
pub fn cross2(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// Planar rotation of `r` by angle `th`.
#[inline]
pub fn rot(th: f64, r: [f64; 2]) -> [f64; 2] {
    let (s, c) = th.sin_cos();
    [c * r[0] - s * r[1], s * r[0] + c * r[1]]
}

/// Wrap an angle to (−π, π].
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    // `a % 2π` without the fmod call where it is exact by other means: `a` itself when
    // |a| < 2π, and ±(|a| − 2π) when 2π ≤ |a| < 4π (exact by Sterbenz's lemma; the sign of `a`
    // as fmod gives it, zero included).
    let m = a.abs();
    let mut x = if m < two_pi {
        a
    } else if m < 2.0 * two_pi {
        (m - two_pi).copysign(a)
    } else {
        a % two_pi
    };
    if x <= -std::f64::consts::PI {
        x += two_pi;
    } else if x > std::f64::consts::PI {
        x -= two_pi;
    }
    x
}
