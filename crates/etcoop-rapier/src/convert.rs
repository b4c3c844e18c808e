//! Conversions between the model's nalgebra types (`etcoop_model::spatial::se3`) and rapier's
//! glam types (rapier 0.36 uses `glamx`: `DVec3`, `DQuat`, `DPose3`). Both store matrices
//! column-major; a pose `X_A_B` maps B coordinates to A in both (`x_A = R x_B + p`).
use etcoop_model::spatial::se3::{Mat3, Pose, Vec3};
use rapier3d_f64::glamx::{DMat3, DQuat, DVec3};
use rapier3d_f64::math::Pose as RPose;

/// nalgebra 3-vector to glam.
#[inline]
pub fn vec_to_r(v: &Vec3) -> DVec3 {
    DVec3::new(v.x, v.y, v.z)
}

/// glam 3-vector to nalgebra.
#[inline]
pub fn vec_from_r(v: DVec3) -> Vec3 {
    Vec3::new(v.x, v.y, v.z)
}

/// nalgebra 3 × 3 matrix to glam (both column-major).
#[inline]
pub fn mat_to_r(m: &Mat3) -> DMat3 {
    let s = m.as_slice();
    DMat3::from_cols_array(&[s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7], s[8]])
}

/// glam 3 × 3 matrix to nalgebra.
#[inline]
pub fn mat_from_r(m: &DMat3) -> Mat3 {
    Mat3::from_column_slice(&m.to_cols_array())
}

/// A rotation matrix to a unit quaternion (normalised).
#[inline]
pub fn rot_to_r(r: &Mat3) -> DQuat {
    DQuat::from_mat3(&mat_to_r(r)).normalize()
}

/// A unit quaternion to a rotation matrix.
#[inline]
pub fn rot_from_r(q: DQuat) -> Mat3 {
    mat_from_r(&DMat3::from_quat(q))
}

/// A model pose to a rapier pose.
#[inline]
pub fn pose_to_r(x: &Pose) -> RPose {
    RPose::from_parts(vec_to_r(&x.translation), rot_to_r(&x.rotation))
}

/// A rapier pose to a model pose.
#[inline]
pub fn pose_from_r(x: &RPose) -> Pose {
    Pose::new(rot_from_r(x.rotation), vec_from_r(x.translation))
}
