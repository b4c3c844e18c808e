//! The held 6-DOF rigid object and the rigid 6-D grasps (theory §12).
//!
//! Object state: pose `X_W_O = (R_o, p_o)` (centre of mass `p_o`, orientation `R_o`, kept as a unit
//! quaternion `(w, x, y, z)` in the plant state) and twist `ν_o = (v_o, ω_o)`: the velocity of
//! the centre of mass and the angular velocity, both in world axes. Newton–Euler:
//! `M_o ν̇_o + C_o ν_o + G_o = W F` with `M_o = diag(m 1, I_W)`, `I_W = R_o I_B R_oᵀ`,
//! `C_o ν_o = (0, ω_o × I_W ω_o)` (gyroscopic), `G_o = (0, 0, m g, 0, 0, 0)` (gravity along −z).
//!
//! Grasp `i` is a constant offset `G_i = X_O_Ei`: tool pose `X_W_Ei = X_W_O · G_i`. With the lever
//! `ρ_i = R_o r_i` (`r_i` the translation of `G_i`) the tool twist (tool point velocity, world
//! angular velocity) is `ν_Ei = W_iᵀ ν_o`, `W_iᵀ = [[1, −[ρ_i]×], [0, 1]]` — the adjoint of the
//! translation `ρ_i` in world-aligned coordinates (in body coordinates it is `Ad_{G_i⁻¹}`).
use super::arm::{check_inertia, check_pose};
use super::se3::{Mat3, Pose};
use crate::error::ModelError;
use serde::{Deserialize, Serialize};

/// A rigid object moving freely in space.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpatialObject {
    /// Mass, kg.
    pub mass: f64,
    /// Inertia tensor about the centre of mass in the object frame, kg·m².
    pub inertia: Mat3,
    /// Box size along the object's x, y, z axes, m (for drawing and URDF export only).
    pub size: [f64; 3],
}

impl SpatialObject {
    /// A uniform box of mass `m` and size `(a, b, c)`: `I = m/12 diag(b²+c², a²+c², a²+b²)`.
    pub fn uniform_box(mass: f64, size: [f64; 3]) -> Self {
        let [a, b, c] = size;
        let k = mass / 12.0;
        SpatialObject {
            mass,
            inertia: Mat3::from_diagonal(&nalgebra::Vector3::new(
                k * (b * b + c * c),
                k * (a * a + c * c),
                k * (a * a + b * b),
            )),
            size,
        }
    }

    /// Check physical ranges.
    pub fn validate(&self, path: &str) -> Result<(), ModelError> {
        if !self.mass.is_finite() || self.mass <= 0.0 {
            return Err(ModelError::InvalidParameter {
                field: format!("{path}.mass"),
                reason: "must be positive and finite".into(),
                value: self.mass,
            });
        }
        check_inertia(&self.inertia, &format!("{path}.inertia"))?;
        if self.inertia.symmetric_eigenvalues().min() <= 0.0 {
            return Err(ModelError::InvalidParameter {
                field: format!("{path}.inertia"),
                reason: "must be positive definite (a free body needs M_o invertible)".into(),
                value: self.inertia.symmetric_eigenvalues().min(),
            });
        }
        for (i, v) in self.size.iter().enumerate() {
            if !v.is_finite() || *v < 0.0 {
                return Err(ModelError::InvalidParameter {
                    field: format!("{path}.size[{i}]"),
                    reason: "must be non-negative and finite".into(),
                    value: *v,
                });
            }
        }
        Ok(())
    }

    /// Gravity wrench `G_o = (0, 0, m g, 0, 0, 0)` (what the grasps must supply to hold it still).
    pub fn gravity_wrench(&self, g: f64) -> [f64; 6] {
        [0.0, 0.0, self.mass * g, 0.0, 0.0, 0.0]
    }
}

/// A rigid 6-D grasp: the tool frame of the arm sits at `offset = G_i = X_O_E` in the object frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpatialGrasp {
    /// `G_i = X_O_E`.
    pub offset: Pose,
}

impl SpatialGrasp {
    /// Check that the offset is a rigid transform.
    pub fn validate(&self, path: &str) -> Result<(), ModelError> {
        check_pose(&self.offset, &format!("{path}.offset"))
    }
}
