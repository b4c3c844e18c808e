//! Closed-form inverse kinematics of a planar 3R chain for a tool pose `(x, z, φ)`.
//!
//! The last link's angle is `θ_3 = φ − tool_angle`; the wrist (joint 3) is at
//! `p_3 = p_t − R(θ_3) tool_offset`. With `w = p_3 − base`, `d = |w|`, the elbow angle
//! `β = θ_2 − θ_1` solves `cos β = (d² − l_1² − l_2²)/(2 l_1 l_2)`; the two branches `±β` give
//! elbow points on either side of the shoulder–wrist line, and `Elbow::Up` takes the one whose
//! elbow has the larger z. `θ_1 = atan2(w) − atan2(l_2 sin β, l_1 + l_2 cos β)`. Joint angles
//! subtract the base angle and the link offsets and are wrapped to (−π, π].
use crate::arm::{ArmModel, Elbow};
use crate::error::ModelError;
use crate::{rot, wrap_angle};

/// Joint angles (3) reaching tool pose `target`; `arm` is the index used in errors.
pub fn inverse_kinematics_3r(
    model: &ArmModel,
    arm: usize,
    target: [f64; 3],
) -> Result<[f64; 3], ModelError> {
    if model.dof() != 3 {
        return Err(ModelError::Unsupported(format!(
            "arm {arm}: closed-form inverse kinematics needs a 3-joint chain, this one has {}",
            model.dof()
        )));
    }
    let l1 = model.links[0].length;
    let l2 = model.links[1].length;
    let th3 = target[2] - model.tool_angle;
    let t = rot(th3, model.tool_offset);
    let w = [
        target[0] - t[0] - model.base[0],
        target[1] - t[1] - model.base[1],
    ];
    let d2 = w[0] * w[0] + w[1] * w[1];
    let c = (d2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
    if !(-1.0..=1.0).contains(&c) || !c.is_finite() {
        return Err(ModelError::Unreachable {
            arm,
            x: target[0],
            z: target[1],
            phi: target[2],
            dist: d2.sqrt(),
            reach: l1 + l2,
        });
    }
    let solve = |beta: f64| {
        let th1 = w[1].atan2(w[0]) - (l2 * beta.sin()).atan2(l1 + l2 * beta.cos());
        let elbow_z = model.base[1] + l1 * th1.sin();
        (th1, beta, elbow_z)
    };
    let b = c.acos();
    let s1 = solve(b);
    let s2 = solve(-b);
    let (th1, beta, _) = match model.elbow {
        Elbow::Up => {
            if s1.2 >= s2.2 {
                s1
            } else {
                s2
            }
        }
        Elbow::Down => {
            if s1.2 <= s2.2 {
                s1
            } else {
                s2
            }
        }
    };
    let th2 = th1 + beta;
    let q1 = wrap_angle(th1 - model.base_angle - model.links[0].offset);
    let q2 = wrap_angle(beta - model.links[1].offset);
    let q3 = wrap_angle(th3 - th2 - model.links[2].offset);
    Ok([q1, q2, q3])
}
