//! The cooperative system: `k` arms, one object, one rigid grasp per arm (`SystemModel`), and
//! its scratch memory (`SystemData`).
//!
//! Stacking: joint vectors are `q = [q_1; …; q_k]` (arm `i` occupies `offset(i)..offset(i)+n_i`),
//! wrenches `F = [F_1; …; F_k]`, each `F_i = (f_x, f_z, μ)` applied by end-effector `i` on the
//! object at its grasp point.
use crate::algorithms::forward_kinematics::forward_kinematics;
use crate::algorithms::grasp_map::grasp_pose;
use crate::algorithms::inverse_kinematics::inverse_kinematics_3r;
use crate::algorithms::jacobian::tool_jacobian;
use crate::arm::{ArmData, ArmModel};
use crate::error::ModelError;
use crate::linalg::sigma_min;
use crate::object::{Grasp, ObjectModel};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Parameters of the closed-chain system.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SystemModel {
    /// The arms.
    pub arms: Vec<ArmModel>,
    /// The held object.
    pub object: ObjectModel,
    /// One grasp per arm.
    pub grasps: Vec<Grasp>,
    /// Gravity magnitude along −z, m/s².
    pub gravity: f64,
    /// Baumgarte position gain `K_p` of the grasp constraint, 1/s².
    pub baumgarte_kp: f64,
    /// Baumgarte velocity gain `K_d` of the grasp constraint, 1/s.
    pub baumgarte_kd: f64,
}

/// Smallest singular value of a tool Jacobian below which a configuration counts as singular.
pub const SINGULAR_SIGMA: f64 = 1e-3;

impl SystemModel {
    /// Number of arms `k`.
    pub fn n_arms(&self) -> usize {
        self.arms.len()
    }

    /// Total number of joints `Σ n_i`.
    pub fn n_joints(&self) -> usize {
        self.arms.iter().map(|a| a.dof()).sum()
    }

    /// Object pose dimension `m` (3 in the plane).
    pub fn task_dim(&self) -> usize {
        3
    }

    /// Offset of arm `i`'s joints in the stacked joint vector.
    pub fn offset(&self, i: usize) -> usize {
        self.arms[..i].iter().map(|a| a.dof()).sum()
    }

    /// Validate every parameter once (field paths as in scenario files).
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
            let g = &self.grasps[i];
            for (j, v) in g.point.iter().chain(std::iter::once(&g.angle)).enumerate() {
                if !v.is_finite() {
                    return Err(ModelError::InvalidParameter {
                        field: format!("arms[{i}].grasp[{j}]"),
                        reason: "must be finite".into(),
                        value: *v,
                    });
                }
            }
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
    pub fn data(&self) -> SystemData {
        SystemData::new(self)
    }

    /// Joint configuration holding the object at pose `xo`: closed-form IK per arm (elbow branch
    /// from each arm), then a check that no arm is singular. Writes the stacked `q`.
    pub fn grasp_configuration(&self, xo: [f64; 3]) -> Result<DVector<f64>, ModelError> {
        let mut q = DVector::zeros(self.n_joints());
        for (i, arm) in self.arms.iter().enumerate() {
            let target = grasp_pose(xo, &self.grasps[i]);
            let qi = inverse_kinematics_3r(arm, i, target)?;
            let o = self.offset(i);
            q.rows_mut(o, 3).copy_from_slice(&qi);
            let mut d = arm.data();
            forward_kinematics(arm, &mut d, &qi);
            tool_jacobian(arm, &mut d);
            let s = sigma_min(&d.jac);
            if s < SINGULAR_SIGMA {
                return Err(ModelError::Singular {
                    arm: i,
                    sigma_min: s,
                    limit: SINGULAR_SIGMA,
                });
            }
        }
        Ok(q)
    }

    /// Joint velocities consistent with the object twist `xod` at configuration `q`:
    /// `q̇_i = J_i⁺ W_iᵀ ẋ_o` (the pseudo-inverse equals `J_i⁻¹` for square, non-singular J_i).
    pub fn grasp_velocity(&self, q: &DVector<f64>, xo: [f64; 3], xod: [f64; 3]) -> DVector<f64> {
        let mut qd = DVector::zeros(self.n_joints());
        for (i, arm) in self.arms.iter().enumerate() {
            let o = self.offset(i);
            let n = arm.dof();
            let mut d = arm.data();
            forward_kinematics(arm, &mut d, q.rows(o, n).as_slice());
            tool_jacobian(arm, &mut d);
            let wt = crate::algorithms::grasp_map::grasp_transpose(xo, &self.grasps[i]);
            let ve = nalgebra::DVector::from_iterator(
                3,
                (0..3).map(|r| (0..3).map(|c| wt[r][c] * xod[c]).sum()),
            );
            let pinv = d
                .jac
                .clone()
                .pseudo_inverse(1e-12)
                .expect("SVD of a 3×n matrix converges");
            qd.rows_mut(o, n).copy_from(&(pinv * ve));
        }
        qd
    }
}

/// Scratch memory of the closed-chain system (sizes from the model; never serialised).
#[derive(Clone, Debug)]
pub struct SystemData {
    /// Per-arm scratch.
    pub arms: Vec<ArmData>,
    /// Grasp map `W` (3 × 3k).
    pub w: DMatrix<f64>,
    /// Constraint matrix `J M⁻¹ Jᵀ + Wᵀ M_o⁻¹ W` (3k × 3k), Cholesky factor after a solve.
    pub a: DMatrix<f64>,
    /// Right-hand side, then the solved interaction wrenches `F` (3k).
    pub wrench: Vec<f64>,
    /// Joint accelerations `q̈` (Σn).
    pub qdd: Vec<f64>,
    /// Object acceleration `ẍ_o`.
    pub xodd: [f64; 3],
    /// Grasp pose error per arm `ε_i = x_{e,i} − g_i(x_o)` (3k; angles wrapped).
    pub eps: Vec<f64>,
    /// Grasp velocity error `ε̇` (3k).
    pub eps_dot: Vec<f64>,
    /// Per-arm Cholesky factor of `M_i`.
    pub(crate) chol: Vec<DMatrix<f64>>,
    /// Per-arm `M_i⁻¹ J_iᵀ` (n × 3).
    pub(crate) minv_jt: Vec<DMatrix<f64>>,
    /// Per-arm free acceleration `M_i⁻¹ (τ − τ_d − h)` (n).
    pub(crate) y: Vec<Vec<f64>>,
    /// Per-arm `W_iᵀ` (row major).
    pub wt: Vec<[[f64; 3]; 3]>,
    /// Per-arm scratch (n).
    pub(crate) tmp: Vec<Vec<f64>>,
    /// Per-arm RNEA output buffer (n).
    pub(crate) bias_buf: Vec<Vec<f64>>,
}

impl SystemData {
    /// The grasp map `W` (3 × 3k) from the `W_iᵀ` blocks of the last evaluation. Allocates.
    pub fn w_from(&self) -> DMatrix<f64> {
        let k = self.wt.len();
        DMatrix::from_fn(3, 3 * k, |r, c| self.wt[c / 3][c % 3][r])
    }

    /// Allocate for `model`.
    pub fn new(model: &SystemModel) -> Self {
        let k = model.n_arms();
        let nj = model.n_joints();
        SystemData {
            arms: model.arms.iter().map(|a| a.data()).collect(),
            w: DMatrix::zeros(3, 3 * k),
            a: DMatrix::zeros(3 * k, 3 * k),
            wrench: vec![0.0; 3 * k],
            qdd: vec![0.0; nj],
            xodd: [0.0; 3],
            eps: vec![0.0; 3 * k],
            eps_dot: vec![0.0; 3 * k],
            chol: model
                .arms
                .iter()
                .map(|a| DMatrix::zeros(a.dof(), a.dof()))
                .collect(),
            minv_jt: model
                .arms
                .iter()
                .map(|a| DMatrix::zeros(a.dof(), 3))
                .collect(),
            y: model.arms.iter().map(|a| vec![0.0; a.dof()]).collect(),
            wt: vec![[[0.0; 3]; 3]; k],
            tmp: model.arms.iter().map(|a| vec![0.0; a.dof()]).collect(),
            bias_buf: model.arms.iter().map(|a| vec![0.0; a.dof()]).collect(),
        }
    }
}
