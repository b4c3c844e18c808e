//! The held object (rigid body in the plane) and the rigid grasps that fix each end-effector to it.
use crate::error::ModelError;
use serde::{Deserialize, Serialize};

/// A rigid object moving in the x–z plane: `M_o ẍ_o + G_o = W F` with `M_o = diag(m, m, I)`,
/// `G_o = (0, m g, 0)` (theory §3; `C_o = 0` for a planar body).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectModel {
    /// Mass, kg.
    pub mass: f64,
    /// Rotational inertia about the centre of mass (normal to the plane), kg·m².
    pub inertia: f64,
    /// Size along the object's x axis, m (for drawing and URDF export only).
    pub length: f64,
    /// Size along the object's z axis, m (for drawing only).
    pub height: f64,
}

impl ObjectModel {
    /// Check physical ranges.
    pub fn validate(&self, path: &str) -> Result<(), ModelError> {
        for (name, v, strict) in [
            ("mass", self.mass, true),
            ("inertia", self.inertia, true),
            ("length", self.length, false),
            ("height", self.height, false),
        ] {
            if !v.is_finite() || v < 0.0 || (strict && v == 0.0) {
                return Err(ModelError::InvalidParameter {
                    field: format!("{path}.{name}"),
                    reason: if strict {
                        "must be positive and finite"
                    } else {
                        "must be non-negative and finite"
                    }
                    .into(),
                    value: v,
                });
            }
        }
        Ok(())
    }

    /// Diagonal of `M_o`.
    pub fn mass_diag(&self) -> [f64; 3] {
        [self.mass, self.mass, self.inertia]
    }

    /// Gravity wrench `G_o = (0, m g, 0)` (what the grasps must supply to hold it still).
    pub fn gravity_wrench(&self, g: f64) -> [f64; 3] {
        [0.0, self.mass * g, 0.0]
    }
}

/// A rigid grasp: the end-effector's tool point sits at `point` in the object frame and its tool
/// angle is `φ + angle`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Grasp {
    /// Grasp point in the object frame, m.
    pub point: [f64; 2],
    /// Tool angle relative to the object angle, rad.
    pub angle: f64,
}
