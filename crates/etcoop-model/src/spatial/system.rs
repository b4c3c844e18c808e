//! The spatial cooperative system: `k` spatial arms, one 6-DOF object, one rigid 6-D grasp per
//! arm (`SpatialSystem`), and its scratch memory (`SpatialSystemData`).
//!
//! Stacking: `q = [q_1; …; q_k]` (arm `i` at `offset(i)..offset(i)+n_i`), wrenches
//! `F = [F_1; …; F_k]`, each `F_i = (f, n)` (6, force first) applied by end-effector `i` on the
//! object at its tool point, world axes. Object state `(p_o, R_o, ν_o)` (see
//! [`object`](super::object)). Task dimension 6.
use super::algorithms::forward_kinematics::forward_kinematics;
use super::algorithms::grasp_map::grasp_pose;
use super::algorithms::inverse_kinematics::{inverse_kinematics, IkOptions};
use super::algorithms::jacobian::tool_jacobian;
use super::arm::{SpatialArm, SpatialArmData};
use super::object::{SpatialGrasp, SpatialObject};
use super::se3::{Mat3, Pose};
use crate::error::ModelError;
use nalgebra::{DMatrix, DVector, Matrix6};
use serde::{Deserialize, Serialize};

/// Parameters of the spatial closed-chain system.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpatialSystem {
    /// The arms.
    pub arms: Vec<SpatialArm>,
    /// The held object.
    pub object: SpatialObject,
    /// One grasp per arm.
    pub grasps: Vec<SpatialGrasp>,
    /// Gravity magnitude along −z, m/s².
    pub gravity: f64,
    /// Baumgarte position gain `K_p` of the grasp constraint, 1/s².
    pub baumgarte_kp: f64,
    /// Baumgarte velocity gain `K_d` of the grasp constraint, 1/s.
    pub baumgarte_kd: f64,
}

/// Residual (m, or rad for orientation) above which an inverse-kinematics solution of a grasp
/// counts as failed.
pub const GRASP_IK_TOLERANCE: f64 = 1e-10;

impl SpatialSystem {
    /// Number of arms `k`.
    pub fn n_arms(&self) -> usize {
        self.arms.len()
    }

    /// Total number of joints `Σ n_i`.
    pub fn n_joints(&self) -> usize {
        self.arms.iter().map(|a| a.dof()).sum()
    }

    /// Object pose dimension (6).
    pub fn task_dim(&self) -> usize {
        6
    }

    /// Offset of arm `i`'s joints in the stacked joint vector.
    pub fn offset(&self, i: usize) -> usize {
        self.arms[..i].iter().map(|a| a.dof()).sum()
    }

    /// Validate every parameter once.
    pub fn validate(&self) -> Result<(), ModelError> {
        if self.arms.is_empty() {
            return Err(ModelError::InvalidParameter {
                field: "arms".into(),
                reason: "at least one arm is needed".into(),
                value: 0.0,
            });
        }
        if self.grasps.len() != self.arms.len() {
            return Err(ModelError::InvalidParameter {
                field: "arms".into(),
                reason: "every arm needs exactly one grasp".into(),
                value: self.grasps.len() as f64,
            });
        }
        for (i, a) in self.arms.iter().enumerate() {
            a.validate(&format!("arms[{i}]"))?;
            self.grasps[i].validate(&format!("arms[{i}].grasp"))?;
        }
        self.object.validate("object")?;
        for (name, v) in [
            ("gravity", self.gravity),
            ("plant.baumgarte_kp", self.baumgarte_kp),
            ("plant.baumgarte_kd", self.baumgarte_kd),
        ] {
            if !v.is_finite() || v < 0.0 {
                return Err(ModelError::InvalidParameter {
                    field: name.into(),
                    reason: "must be non-negative and finite".into(),
                    value: v,
                });
            }
        }
        Ok(())
    }

    /// Scratch memory sized for this system.
    pub fn data(&self) -> SpatialSystemData {
        SpatialSystemData::new(self)
    }

    /// Joint configuration holding the object at pose `x_o`: numerical inverse kinematics per arm
    /// from the guesses `q_guess` (stacked, Σn) within the joint limits. Every arm must reach its
    /// grasp pose to [`GRASP_IK_TOLERANCE`]: a 5-DOF arm reaches only a 5-D family of poses, so
    /// an object pose off the chain's manifold is reported as unreachable.
    pub fn grasp_configuration(
        &self,
        x_o: &Pose,
        q_guess: &[f64],
    ) -> Result<DVector<f64>, ModelError> {
        let mut q = DVector::zeros(self.n_joints());
        for (i, arm) in self.arms.iter().enumerate() {
            let o = self.offset(i);
            let n = arm.dof();
            let target = grasp_pose(x_o, &self.grasps[i]);
            let sol = inverse_kinematics(arm, &target, &q_guess[o..o + n], &IkOptions::default());
            let (pos, rot) = (sol.position_error, sol.orientation_error);
            if pos > GRASP_IK_TOLERANCE || rot > GRASP_IK_TOLERANCE {
                return Err(ModelError::Unsupported(format!(
                    "arm {}: the grasp pose is not reachable within the joint limits (inverse kinematics from the guess ends {pos:.3e} m and {rot:.3e} rad away after {} iterations)",
                    i + 1,
                    sol.iterations
                )));
            }
            q.rows_mut(o, n).copy_from_slice(&sol.q);
        }
        Ok(q)
    }

    /// Smallest singular value of each arm's 6 × n tool Jacobian at `q` (allocates).
    pub fn jacobian_sigma_min(&self, q: &[f64]) -> Vec<f64> {
        self.arms
            .iter()
            .enumerate()
            .map(|(i, arm)| {
                let o = self.offset(i);
                let mut d = arm.data();
                forward_kinematics(arm, &mut d, &q[o..o + arm.dof()]);
                tool_jacobian(arm, &mut d);
                crate::linalg::sigma_min(&d.jac)
            })
            .collect()
    }
}

/// Scratch memory of the spatial closed-chain system (sizes from the model; never serialised).
#[derive(Clone, Debug)]
pub struct SpatialSystemData {
    /// Per-arm scratch.
    pub arms: Vec<SpatialArmData>,
    /// Per-arm `W_iᵀ` (6 × 6).
    pub wt: Vec<Matrix6<f64>>,
    /// Per-arm grasp bias `Ẇ_iᵀ ν_o` (6).
    pub grasp_bias: Vec<[f64; 6]>,
    /// Constraint matrix `J M⁻¹ Jᵀ + Wᵀ M_o⁻¹ W` (6k × 6k), Cholesky factor after a solve.
    pub a: DMatrix<f64>,
    /// Right-hand side, then the solved interaction wrenches `F` (6k).
    pub wrench: Vec<f64>,
    /// Joint accelerations `q̈` (Σn).
    pub qdd: Vec<f64>,
    /// Object acceleration `ν̇_o = (v̇_o, ω̇_o)`.
    pub xodd: [f64; 6],
    /// Grasp pose error per arm `ε_i` (6k: position, then the rotation vector `log(R_e R_gᵀ)`).
    pub eps: Vec<f64>,
    /// Grasp velocity error `ε̇_i = J_i q̇_i − W_iᵀ ν_o` (6k).
    pub eps_dot: Vec<f64>,
    /// Object inverse mass matrix `M_o⁻¹` (6 × 6) at the last evaluation.
    pub mo_inv: Matrix6<f64>,
    /// Object bias `C_o ν_o + G_o` at the last evaluation.
    pub object_bias: [f64; 6],
    /// `I_B⁻¹` of the object (constant).
    pub(crate) inertia_body_inv: Mat3,
    /// Per-arm Cholesky factor of `M_i`.
    pub(crate) chol: Vec<DMatrix<f64>>,
    /// Per-arm `M_i⁻¹ J_iᵀ` (n × 6).
    pub(crate) minv_jt: Vec<DMatrix<f64>>,
    /// Per-arm free acceleration `M_i⁻¹ (τ − τ_d − h)` (n).
    pub(crate) y: Vec<Vec<f64>>,
}

impl SpatialSystemData {
    /// Allocate for `model`.
    pub fn new(model: &SpatialSystem) -> Self {
        let k = model.n_arms();
        let nj = model.n_joints();
        SpatialSystemData {
            arms: model.arms.iter().map(|a| a.data()).collect(),
            wt: vec![Matrix6::identity(); k],
            grasp_bias: vec![[0.0; 6]; k],
            a: DMatrix::zeros(6 * k, 6 * k),
            wrench: vec![0.0; 6 * k],
            qdd: vec![0.0; nj],
            xodd: [0.0; 6],
            eps: vec![0.0; 6 * k],
            eps_dot: vec![0.0; 6 * k],
            mo_inv: Matrix6::zeros(),
            object_bias: [0.0; 6],
            inertia_body_inv: model
                .object
                .inertia
                .try_inverse()
                .unwrap_or_else(Mat3::zeros),
            chol: model
                .arms
                .iter()
                .map(|a| DMatrix::zeros(a.dof(), a.dof()))
                .collect(),
            minv_jt: model
                .arms
                .iter()
                .map(|a| DMatrix::zeros(a.dof(), 6))
                .collect(),
            y: model.arms.iter().map(|a| vec![0.0; a.dof()]).collect(),
        }
    }

    /// The grasp map `W` (6 × 6k) from the `W_iᵀ` blocks of the last evaluation. Allocates.
    pub fn w_from(&self) -> DMatrix<f64> {
        let k = self.wt.len();
        DMatrix::from_fn(6, 6 * k, |r, c| self.wt[c / 6][(c % 6, r)])
    }
}
