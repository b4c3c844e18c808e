//! Parameters of one spatial arm (`SpatialArm`, immutable after validation) and its scratch
//! memory (`SpatialArmData`, derived from the model, preallocated, never serialised).
//!
//! ## Kinematic tree
//! An arm is a tree of `n` bodies, each driven by one revolute joint, listed so that every
//! body's parent comes before it (`parent < j`; `None` is the arm's fixed base). Body `j`'s frame
//! `B_j` is placed, at joint angle `q_j`, by `X_W_Bj = X_W_parent · X_origin,j · Rot(a_j, q_j)`,
//! where `X_origin,j` is the joint frame in the parent's frame at `q = 0` (URDF `<origin>`) and
//! `a_j` the unit joint axis in the joint frame (URDF `<axis>`); for the base, `X_W_parent` is the
//! arm's base pose `X_W_base`. Each body carries its inertial parameters in its own frame (mass,
//! centre of mass, full inertia tensor about the centre of mass), and its joint the drive and
//! friction parameters: reflected rotor inertia `Ge² I_m` on the mass-matrix diagonal (MuJoCo's
//! and Pinocchio's *armature*), viscous friction `b q̇`, Coulomb friction `f_c tanh(q̇/ω_c)`
//! (smoothed so the ODE stays Lipschitz), position limits (used by inverse kinematics and the
//! URDF export; `None` = continuous) and an effort limit `|τ| ≤ τ_max` (the plant saturates the
//! applied torque).
//!
//! The tool frame is a named frame rigidly attached to one body (`X_Bj_tool`): the arm's
//! end-effector, whose pose, twist and 6 × n Jacobian the algorithms compute.
use super::se3::{Mat3, Pose, Vec3};
use crate::error::ModelError;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::algebra::{Force, Inertia, Motion};

/// One body of a spatial tree and the revolute joint that drives it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpatialBody {
    /// Link (body) name.
    pub name: String,
    /// Joint name.
    pub joint_name: String,
    /// Index of the parent body (`None`: the arm's base).
    pub parent: Option<usize>,
    /// Joint frame in the parent's frame at `q = 0` (URDF `<origin>`).
    pub origin: Pose,
    /// Unit joint axis in the joint frame (URDF `<axis>`).
    pub axis: Vec3,
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass in the body frame, m.
    pub com: Vec3,
    /// Inertia tensor about the centre of mass in the body frame, kg·m² (symmetric, positive
    /// semi-definite, satisfying the triangle inequality).
    pub inertia: Mat3,
    /// Gear ratio of the joint motor.
    pub gear_ratio: f64,
    /// Rotor inertia of the joint motor, kg·m² (reflected: `gear_ratio² · rotor_inertia`).
    pub rotor_inertia: f64,
    /// Viscous friction coefficient `b`, N·m·s/rad.
    pub friction: f64,
    /// Coulomb friction level `f_c`, N·m.
    pub coulomb: f64,
    /// Velocity scale `ω_c` of the smoothed Coulomb term `f_c tanh(q̇/ω_c)`, rad/s.
    pub coulomb_velocity: f64,
    /// Position limits `[lower, upper]`, rad (`None`: continuous joint).
    pub limits: Option<[f64; 2]>,
    /// Effort limit `τ_max`, N·m (`None`: unlimited).
    pub effort_limit: Option<f64>,
}

impl SpatialBody {
    /// Reflected rotor inertia `Ge² I_m` (armature), kg·m².
    pub fn reflected_inertia(&self) -> f64 {
        self.gear_ratio * self.gear_ratio * self.rotor_inertia
    }

    /// Joint friction torque `b q̇ + f_c tanh(q̇/ω_c)`.
    #[inline]
    pub fn friction_torque(&self, qd: f64) -> f64 {
        crate::friction::joint_friction_torque(
            self.friction,
            self.coulomb,
            self.coulomb_velocity,
            qd,
        )
    }
}

/// The arm's end-effector frame, rigidly attached to one body.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ToolFrame {
    /// Frame name (e.g. the URDF link it came from).
    pub name: String,
    /// Body it is attached to.
    pub body: usize,
    /// `X_B_tool`: the tool frame in that body's frame.
    pub placement: Pose,
}

/// A spatial arm: a fixed base pose and a tree of revolute joints.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpatialArm {
    /// Human-readable name.
    pub name: String,
    /// `X_W_base`: the base frame in the world.
    pub base: Pose,
    /// Bodies, parents before children.
    pub bodies: Vec<SpatialBody>,
    /// The end-effector frame.
    pub tool: ToolFrame,
}

impl SpatialArm {
    /// Number of joints `n`.
    pub fn dof(&self) -> usize {
        self.bodies.len()
    }

    /// Task-space dimension of the tool pose (6: position and orientation).
    pub fn task_dim(&self) -> usize {
        6
    }

    /// Whether body `i` is `j` or one of its ancestors.
    pub fn is_ancestor_or_self(&self, i: usize, j: usize) -> bool {
        let mut k = Some(j);
        while let Some(b) = k {
            if b == i {
                return true;
            }
            if b < i {
                return false;
            }
            k = self.bodies[b].parent;
        }
        false
    }

    /// Scratch memory sized for this arm.
    pub fn data(&self) -> SpatialArmData {
        SpatialArmData::new(self)
    }

    /// Check physical ranges and the tree structure; `path` prefixes field names (e.g. `arms[0]`).
    pub fn validate(&self, path: &str) -> Result<(), ModelError> {
        let bad = |field: String, reason: &str, value: f64| ModelError::InvalidParameter {
            field,
            reason: reason.to_string(),
            value,
        };
        if self.bodies.is_empty() {
            return Err(bad(
                format!("{path}.bodies"),
                "an arm needs at least one joint",
                0.0,
            ));
        }
        check_pose(&self.base, &format!("{path}.base"))?;
        for (j, b) in self.bodies.iter().enumerate() {
            let p = format!("{path}.bodies[{j}]");
            if let Some(par) = b.parent {
                if par >= j {
                    return Err(bad(
                        format!("{p}.parent"),
                        "must index an earlier body (parents before children)",
                        par as f64,
                    ));
                }
            }
            check_pose(&b.origin, &format!("{p}.origin"))?;
            let an = b.axis.norm();
            if !an.is_finite() || (an - 1.0).abs() > 1e-9 {
                return Err(bad(format!("{p}.axis"), "must be a unit vector", an));
            }
            let fin = [
                ("mass", b.mass),
                ("com[0]", b.com.x),
                ("com[1]", b.com.y),
                ("com[2]", b.com.z),
                ("gear_ratio", b.gear_ratio),
                ("rotor_inertia", b.rotor_inertia),
                ("friction", b.friction),
                ("coulomb", b.coulomb),
                ("coulomb_velocity", b.coulomb_velocity),
            ];
            for (name, v) in fin {
                if !v.is_finite() {
                    return Err(bad(format!("{p}.{name}"), "must be finite", v));
                }
            }
            if b.mass <= 0.0 {
                return Err(bad(format!("{p}.mass"), "must be positive", b.mass));
            }
            check_inertia(&b.inertia, &format!("{p}.inertia"))?;
            if b.gear_ratio <= 0.0 {
                return Err(bad(
                    format!("{p}.gear_ratio"),
                    "must be positive",
                    b.gear_ratio,
                ));
            }
            for (name, v) in [
                ("rotor_inertia", b.rotor_inertia),
                ("friction", b.friction),
                ("coulomb", b.coulomb),
            ] {
                if v < 0.0 {
                    return Err(bad(format!("{p}.{name}"), "must be non-negative", v));
                }
            }
            if b.coulomb > 0.0 && b.coulomb_velocity <= 0.0 {
                return Err(bad(
                    format!("{p}.coulomb_velocity"),
                    "must be positive when coulomb > 0",
                    b.coulomb_velocity,
                ));
            }
            if let Some([lo, hi]) = b.limits {
                if !lo.is_finite() || !hi.is_finite() || lo > hi {
                    return Err(bad(
                        format!("{p}.limits"),
                        "must be finite with lower <= upper",
                        hi - lo,
                    ));
                }
            }
            if let Some(e) = b.effort_limit {
                if !e.is_finite() || e <= 0.0 {
                    return Err(bad(
                        format!("{p}.effort_limit"),
                        "must be positive and finite",
                        e,
                    ));
                }
            }
        }
        if self.tool.body >= self.bodies.len() {
            return Err(bad(
                format!("{path}.tool.body"),
                "must index a body of the arm",
                self.tool.body as f64,
            ));
        }
        check_pose(&self.tool.placement, &format!("{path}.tool.placement"))?;
        Ok(())
    }
}

/// A pose must be finite with an orthonormal, right-handed rotation (to 1e-9).
pub(crate) fn check_pose(x: &Pose, path: &str) -> Result<(), ModelError> {
    if x.rotation
        .iter()
        .chain(x.translation.iter())
        .any(|v| !v.is_finite())
    {
        return Err(ModelError::InvalidParameter {
            field: path.to_string(),
            reason: "must be finite".into(),
            value: f64::NAN,
        });
    }
    let e = x.orthonormality_error();
    if e > 1e-9 {
        return Err(ModelError::InvalidParameter {
            field: format!("{path}.rotation"),
            reason: "must be a rotation matrix (orthonormal, det +1)".into(),
            value: e,
        });
    }
    Ok(())
}

/// An inertia tensor must be finite, symmetric, positive semi-definite and satisfy the triangle
/// inequality of its principal moments (`I_a + I_b ≥ I_c`), which every physical body does.
pub(crate) fn check_inertia(i: &Mat3, path: &str) -> Result<(), ModelError> {
    let bad = |reason: &str, value: f64| ModelError::InvalidParameter {
        field: path.to_string(),
        reason: reason.to_string(),
        value,
    };
    if i.iter().any(|v| !v.is_finite()) {
        return Err(bad("must be finite", f64::NAN));
    }
    let asym = (i - i.transpose()).abs().max();
    let scale = i.abs().max().max(1e-300);
    if asym > 1e-12 * scale.max(1.0) {
        return Err(bad("must be symmetric", asym));
    }
    let ev = i.symmetric_eigenvalues();
    let tol = 1e-12 * scale;
    for k in 0..3 {
        if ev[k] < -tol {
            return Err(bad("must be positive semi-definite", ev[k]));
        }
        let others = ev[(k + 1) % 3] + ev[(k + 2) % 3];
        if others < ev[k] - tol {
            return Err(bad(
                "principal moments must satisfy the triangle inequality",
                others - ev[k],
            ));
        }
    }
    Ok(())
}

/// Scratch memory of one spatial arm: the kinematic quantities of the last
/// [`update_kinematics`](super::algorithms::forward_kinematics::update_kinematics) call and the
/// buffers the algorithms write. Sizes: `n` joints; task dimension 6 (linear rows first).
#[derive(Clone, Debug)]
pub struct SpatialArmData {
    /// `X_W_Bj` per body (n).
    pub body_pose: Vec<Pose>,
    /// Joint axis in world coordinates per body (n).
    pub axis_w: Vec<Vec3>,
    /// Centre of mass in the world per body (n), m.
    pub com_w: Vec<Vec3>,
    /// Joint motion subspace `s_j = (p_j × a_j, a_j)` at the world origin (n).
    pub s: Vec<Motion>,
    /// Body spatial velocities at the world origin (n).
    pub v: Vec<Motion>,
    /// Body spatial accelerations (RNEA scratch, n).
    pub a: Vec<Motion>,
    /// Body forces (RNEA scratch, n).
    pub f: Vec<Force>,
    /// Body spatial inertias at the world origin (n).
    pub inertia_w: Vec<Inertia>,
    /// Composite inertias (CRBA scratch, n).
    pub composite: Vec<Inertia>,
    /// Whether each body lies on the path from the base to the tool (n).
    pub on_tool_path: Vec<bool>,
    /// Tool pose `X_W_tool`.
    pub tool_pose: Pose,
    /// Tool twist `(v, ω)`: velocity of the tool point and angular velocity, world axes.
    pub tool_twist: [f64; 6],
    /// Tool Jacobian `J` (6 × n, rows `v_x, v_y, v_z, ω_x, ω_y, ω_z`, world axes at the tool point).
    pub jac: DMatrix<f64>,
    /// `J̇` (6 × n).
    pub jac_dot: DMatrix<f64>,
    /// `J̇ q̇` (6).
    pub jdot_qd: [f64; 6],
    /// Joint-space mass matrix incl. reflected rotor inertia (n × n).
    pub mass: DMatrix<f64>,
    /// Christoffel Coriolis matrix (n × n).
    pub coriolis: DMatrix<f64>,
    /// Gravity torque (n).
    pub gravity: DVector<f64>,
    /// Bias `C q̇ + G + friction(q̇)` (n).
    pub bias: DVector<f64>,
    /// Coriolis scratch: `ṡ_j` (n).
    pub(crate) sdot: Vec<Motion>,
    /// Coriolis scratch: composite `B` matrices (n).
    pub(crate) b_comp: Vec<nalgebra::Matrix6<f64>>,
    /// Coriolis scratch: composite inertia matrices (n).
    pub(crate) i_comp: Vec<nalgebra::Matrix6<f64>>,
    /// Per-joint scratch (n).
    pub(crate) tmp: Vec<f64>,
}

impl SpatialArmData {
    /// Allocate for `arm`.
    pub fn new(arm: &SpatialArm) -> Self {
        let n = arm.dof();
        let on_tool_path = (0..n)
            .map(|j| arm.is_ancestor_or_self(j, arm.tool.body))
            .collect();
        SpatialArmData {
            body_pose: vec![Pose::identity(); n],
            axis_w: vec![Vec3::zeros(); n],
            com_w: vec![Vec3::zeros(); n],
            s: vec![Motion::zero(); n],
            v: vec![Motion::zero(); n],
            a: vec![Motion::zero(); n],
            f: vec![Force::zero(); n],
            inertia_w: vec![Inertia::zero(); n],
            composite: vec![Inertia::zero(); n],
            on_tool_path,
            tool_pose: Pose::identity(),
            tool_twist: [0.0; 6],
            jac: DMatrix::zeros(6, n),
            jac_dot: DMatrix::zeros(6, n),
            jdot_qd: [0.0; 6],
            mass: DMatrix::zeros(n, n),
            coriolis: DMatrix::zeros(n, n),
            gravity: DVector::zeros(n),
            bias: DVector::zeros(n),
            sdot: vec![Motion::zero(); n],
            b_comp: vec![nalgebra::Matrix6::zeros(); n],
            i_comp: vec![nalgebra::Matrix6::zeros(); n],
            tmp: vec![0.0; n],
        }
    }
}
