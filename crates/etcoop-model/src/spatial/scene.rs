//! Drawing geometry of a spatial system at one state (for replays and figures; no dynamics):
//! each arm as a skeleton polyline through its base, its joint points and its tool point, and
//! the object as the eight corners of its box.
//!
//! Skeleton of arm `i` at `q_i`: `X_W_base.p`, then `p_j` (the translation of `X_W_Bj`, the
//! joint point of body `j`, parents first; a point equal to the previous one is skipped, e.g.
//! two joints at one place), then the tool point. Box corners: `p_o + R_o (±a/2, ±b/2, ±c/2)`
//! with corner `k`'s signs from bits 0, 1, 2 of `k` (bit set = +); [`BOX_EDGES`] lists the 12
//! edges as corner pairs.
use super::algorithms::forward_kinematics::forward_kinematics;
use super::arm::{SpatialArm, SpatialArmData};
use super::se3::{Pose, Vec3};

/// Edges of a box as pairs of corner indices of [`box_corners`].
pub const BOX_EDGES: [(usize, usize); 12] = [
    (0, 1),
    (2, 3),
    (4, 5),
    (6, 7),
    (0, 2),
    (1, 3),
    (4, 6),
    (5, 7),
    (0, 4),
    (1, 5),
    (2, 6),
    (3, 7),
];

/// The skeleton of `arm` at joint angles `q` into `out` (cleared first), world coordinates.
/// `data` is the arm's scratch (its kinematics are overwritten).
pub fn arm_skeleton(arm: &SpatialArm, data: &mut SpatialArmData, q: &[f64], out: &mut Vec<Vec3>) {
    forward_kinematics(arm, data, q);
    out.clear();
    out.push(arm.base.translation);
    let push = |p: Vec3, out: &mut Vec<Vec3>| {
        if out.last().is_none_or(|l| (l - p).norm() > 1e-12) {
            out.push(p);
        }
    };
    for pose in &data.body_pose {
        push(pose.translation, out);
    }
    push(data.tool_pose.translation, out);
}

/// The eight corners of a box of `size` (along the object's x, y, z) at `pose`.
pub fn box_corners(pose: &Pose, size: [f64; 3]) -> [Vec3; 8] {
    std::array::from_fn(|k| {
        let s = |bit: usize| if k & (1 << bit) != 0 { 0.5 } else { -0.5 };
        pose.transform_point(&Vec3::new(s(0) * size[0], s(1) * size[1], s(2) * size[2]))
    })
}
