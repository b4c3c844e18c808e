//! Numerical inverse kinematics of a spatial arm with joint limits: damped least squares with a
//! Levenberg–Marquardt damping schedule and projection onto the joint limits (Wampler 1986;
//! Sugihara, "Solvability-unconcerned inverse kinematics by the Levenberg–Marquardt method",
//! IEEE T-RO 27(5), 2011).
//!
//! Pose error of the tool (world axes): `e = (p* − p_t, w_r · log(R* R_tᵀ))` (6), with the
//! orientation weighted by the length `w_r` (m/rad) so that both parts are in metres. Step:
//! `Δq = (J_wᵀ J_w + λ 1)⁻¹ J_wᵀ e`, `J_w = diag(1, w_r) J`, then `q ← clamp(q + Δq, limits)`;
//! `λ` shrinks (× 1/3) after a step that lowers `|e|` and grows (× 4) otherwise (the step is then
//! rejected). For a 5-DOF arm and a 6-D target the method converges to the least-squares pose if
//! the target is off the arm's 5-D reachable set; the caller checks the residual. Set-up code:
//! allocates (not used in the simulation hot path).
use super::forward_kinematics::forward_kinematics;
use super::jacobian::tool_jacobian;
use crate::spatial::arm::SpatialArm;
use crate::spatial::se3::{so3_log, Pose};
use nalgebra::{DMatrix, DVector};

/// Options of the solver.
#[derive(Clone, Debug, PartialEq)]
pub struct IkOptions {
    /// Iteration cap.
    pub max_iterations: usize,
    /// Stop when both the position error (m) and the orientation error (rad) are below this.
    pub tolerance: f64,
    /// Orientation weight `w_r`, m/rad.
    pub orientation_weight: f64,
    /// Initial damping `λ`.
    pub damping: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            max_iterations: 500,
            tolerance: 1e-12,
            orientation_weight: 0.2,
            damping: 1e-3,
        }
    }
}

/// Result of [`inverse_kinematics`].
#[derive(Clone, Debug, PartialEq)]
pub struct IkSolution {
    /// Joint angles (within the limits).
    pub q: Vec<f64>,
    /// `|p* − p_t|`, m.
    pub position_error: f64,
    /// `|log(R* R_tᵀ)|`, rad.
    pub orientation_error: f64,
    /// Iterations used.
    pub iterations: usize,
}

fn clamp_limits(arm: &SpatialArm, q: &mut [f64]) {
    for (j, b) in arm.bodies.iter().enumerate() {
        if let Some([lo, hi]) = b.limits {
            q[j] = q[j].clamp(lo, hi);
        }
    }
}

/// Solve for joint angles placing the tool at `target`, starting from `q0`.
pub fn inverse_kinematics(
    arm: &SpatialArm,
    target: &Pose,
    q0: &[f64],
    opts: &IkOptions,
) -> IkSolution {
    let n = arm.dof();
    let mut d = arm.data();
    let wr = opts.orientation_weight;
    let mut q = q0.to_vec();
    clamp_limits(arm, &mut q);
    let error = |d: &mut crate::spatial::arm::SpatialArmData, q: &[f64]| {
        forward_kinematics(arm, d, q);
        let t = d.tool_pose;
        let ep = target.translation - t.translation;
        let er = so3_log(&(target.rotation * t.rotation.transpose()));
        (ep, er)
    };
    let (mut ep, mut er) = error(&mut d, &q);
    let cost = |ep: &nalgebra::Vector3<f64>, er: &nalgebra::Vector3<f64>| {
        ep.norm_squared() + wr * wr * er.norm_squared()
    };
    let mut c = cost(&ep, &er);
    let mut lambda = opts.damping;
    let mut it = 0;
    let mut trial = vec![0.0; n];
    while it < opts.max_iterations {
        if ep.norm() < opts.tolerance && er.norm() < opts.tolerance {
            break;
        }
        it += 1;
        tool_jacobian(arm, &mut d);
        let mut jw = d.jac.clone();
        for j in 0..n {
            for r in 3..6 {
                jw[(r, j)] *= wr;
            }
        }
        let e = DVector::from_column_slice(&[ep.x, ep.y, ep.z, wr * er.x, wr * er.y, wr * er.z]);
        let jtj = jw.transpose() * &jw;
        let g = jw.transpose() * e;
        let mut accepted = false;
        for _ in 0..30 {
            let a = &jtj + DMatrix::identity(n, n) * lambda;
            let Some(ch) = a.cholesky() else {
                lambda *= 4.0;
                continue;
            };
            let dq = ch.solve(&g);
            for j in 0..n {
                trial[j] = q[j] + dq[j];
            }
            clamp_limits(arm, &mut trial);
            let (tp, tr) = error(&mut d, &trial);
            let tc = cost(&tp, &tr);
            if tc < c {
                q.copy_from_slice(&trial);
                ep = tp;
                er = tr;
                c = tc;
                lambda = (lambda / 3.0).max(1e-15);
                accepted = true;
                break;
            }
            lambda *= 4.0;
        }
        if !accepted {
            // No descent direction left (converged to a least-squares point or a limit).
            let _ = error(&mut d, &q);
            break;
        }
    }
    IkSolution {
        q,
        position_error: ep.norm(),
        orientation_error: er.norm(),
        iterations: it,
    }
}
