//! Rigid transforms and rotations for the spatial model: `Pose` (an element of SE(3)), the
//! skew-symmetric map, Rodrigues' formula, the SO(3) exponential and logarithm, roll–pitch–yaw
//! angles in the URDF convention and unit quaternions in `(w, x, y, z)` order.
//!
//! A `Pose` `X_A_B = (R, p)` maps coordinates in frame B to frame A: `x_A = R x_B + p`. Composition
//! `X_A_C = X_A_B · X_B_C`. URDF's `rpy = (r, p, y)` is the fixed-axis rotation
//! `R = R_z(y) R_y(p) R_x(r)`. The logarithm returns the rotation vector `θ u` with `θ ∈ [0, π]`.
//! Reference: Murray, Li, Sastry, *A Mathematical Introduction to Robotic Manipulation* (1994),
//! §2.2–2.3; ROS REP 103 / the URDF specification for `rpy`.
use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// 3-vector of `f64`.
pub type Vec3 = Vector3<f64>;
/// 3 × 3 matrix of `f64`.
pub type Mat3 = Matrix3<f64>;

/// A rigid transform `X_A_B = (R, p)`: `x_A = R x_B + p`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Rotation `R` (orthonormal, det +1).
    pub rotation: Mat3,
    /// Translation `p`, m.
    pub translation: Vec3,
}

impl Default for Pose {
    fn default() -> Self {
        Pose::identity()
    }
}

impl Pose {
    /// The identity transform.
    pub fn identity() -> Self {
        Pose {
            rotation: Mat3::identity(),
            translation: Vec3::zeros(),
        }
    }

    /// From a rotation and a translation.
    pub fn new(rotation: Mat3, translation: Vec3) -> Self {
        Pose {
            rotation,
            translation,
        }
    }

    /// From URDF `xyz` and `rpy` (`R = R_z(y) R_y(p) R_x(r)`).
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        Pose {
            rotation: rpy_to_rotation(rpy),
            translation: Vec3::new(xyz[0], xyz[1], xyz[2]),
        }
    }

    /// A pure translation.
    pub fn from_translation(xyz: [f64; 3]) -> Self {
        Pose::from_xyz_rpy(xyz, [0.0; 3])
    }

    /// `self · other`.
    #[inline]
    pub fn compose(&self, other: &Pose) -> Pose {
        Pose {
            rotation: self.rotation * other.rotation,
            translation: self.translation + self.rotation * other.translation,
        }
    }

    /// `self⁻¹ = (Rᵀ, −Rᵀ p)`.
    #[inline]
    pub fn inverse(&self) -> Pose {
        let rt = self.rotation.transpose();
        Pose {
            rotation: rt,
            translation: -(rt * self.translation),
        }
    }

    /// `R x + p`.
    #[inline]
    pub fn transform_point(&self, x: &Vec3) -> Vec3 {
        self.rotation * x + self.translation
    }

    /// `(xyz, rpy)` with `rpy` as URDF reads it.
    pub fn xyz_rpy(&self) -> ([f64; 3], [f64; 3]) {
        let t = self.translation;
        ([t.x, t.y, t.z], rotation_to_rpy(&self.rotation))
    }

    /// Largest deviation of `RᵀR` from the identity and `det R − 1` (0 for a proper rotation).
    pub fn orthonormality_error(&self) -> f64 {
        let r = &self.rotation;
        let e = (r.transpose() * r - Mat3::identity()).abs().max();
        e.max((r.determinant() - 1.0).abs())
    }
}

/// `[v]×`: `skew(v) w = v × w`.
#[inline]
pub fn skew(v: &Vec3) -> Mat3 {
    Mat3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Rotation by `angle` about the unit vector `axis` (Rodrigues).
#[inline]
pub fn axis_angle(axis: &Vec3, angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    let k = skew(axis);
    Mat3::identity() + k * s + k * k * (1.0 - c)
}

/// SO(3) exponential of a rotation vector `w = θ u`.
pub fn so3_exp(w: &Vec3) -> Mat3 {
    let th = w.norm();
    if th < 1e-12 {
        let k = skew(w);
        Mat3::identity() + k + 0.5 * k * k
    } else {
        axis_angle(&(w / th), th)
    }
}

/// SO(3) logarithm: the rotation vector `θ u` (θ ∈ [0, π]) of a rotation matrix.
pub fn so3_log(r: &Mat3) -> Vec3 {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    q.scaled_axis()
}

/// URDF `rpy` to a rotation matrix: `R_z(y) R_y(p) R_x(r)`.
pub fn rpy_to_rotation(rpy: [f64; 3]) -> Mat3 {
    let (sr, cr) = rpy[0].sin_cos();
    let (sp, cp) = rpy[1].sin_cos();
    let (sy, cy) = rpy[2].sin_cos();
    Mat3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// Rotation matrix to URDF `rpy` (pitch in [−π/2, π/2]; at the gimbal lock roll is 0).
pub fn rotation_to_rpy(r: &Mat3) -> [f64; 3] {
    let sp = (-r[(2, 0)]).clamp(-1.0, 1.0);
    let pitch = sp.asin();
    if sp.abs() < 1.0 - 1e-12 {
        [
            r[(2, 1)].atan2(r[(2, 2)]),
            pitch,
            r[(1, 0)].atan2(r[(0, 0)]),
        ]
    } else {
        // Gimbal lock: only yaw ∓ roll is defined; take roll = 0.
        [0.0, pitch, (-r[(0, 1)]).atan2(r[(1, 1)])]
    }
}

/// Unit quaternion `(w, x, y, z)` to a rotation matrix (normalises first).
#[inline]
pub fn quat_to_rotation(q: [f64; 4]) -> Mat3 {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    let (w, x, y, z) = (q[0] / n, q[1] / n, q[2] / n, q[3] / n);
    Mat3::new(
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - w * z),
        2.0 * (x * z + w * y),
        2.0 * (x * y + w * z),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - w * x),
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        1.0 - 2.0 * (x * x + y * y),
    )
}

/// Rotation matrix to a unit quaternion `(w, x, y, z)` with `w ≥ 0`.
pub fn rotation_to_quat(r: &Mat3) -> [f64; 4] {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    let c = q.into_inner().coords; // (x, y, z, w)
    let s = if c[3] < 0.0 { -1.0 } else { 1.0 };
    [s * c[3], s * c[0], s * c[1], s * c[2]]
}

/// Quaternion rate for a world-frame angular velocity `ω`: `q̇ = ½ (0, ω) ⊗ q`.
#[inline]
pub fn quat_rate(q: [f64; 4], w: [f64; 3]) -> [f64; 4] {
    let (qw, qx, qy, qz) = (q[0], q[1], q[2], q[3]);
    [
        0.5 * (-w[0] * qx - w[1] * qy - w[2] * qz),
        0.5 * (w[0] * qw + w[1] * qz - w[2] * qy),
        0.5 * (-w[0] * qz + w[1] * qw + w[2] * qx),
        0.5 * (w[0] * qy - w[1] * qx + w[2] * qw),
    ]
}

/// `q / |q|`.
#[inline]
pub fn quat_normalise(q: [f64; 4]) -> [f64; 4] {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    [q[0] / n, q[1] / n, q[2] / n, q[3] / n]
}

/// Hamilton product `a ⊗ b` of quaternions `(w, x, y, z)`.
pub fn quat_mul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    let qa = Quaternion::new(a[0], a[1], a[2], a[3]);
    let qb = Quaternion::new(b[0], b[1], b[2], b[3]);
    let r = qa * qb;
    [r.w, r.i, r.j, r.k]
}
