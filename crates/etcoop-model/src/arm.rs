//! Parameters of one serial arm (`ArmModel`, immutable after validation) and its scratch memory
//! (`ArmData`, derived from the model, preallocated, never serialised).
//!
//! ## Chain layout
//! A chain of `n` revolute joints. Joint 1 sits at the base point `base = (x, z)` with base angle
//! `base_angle`. Link `j` starts at joint `j`, and its frame is rotated by the absolute angle
//! `θ_j = base_angle + offset_1 + q_1 + … + offset_j + q_j`. Joint `j+1` (or the tool point, for the
//! last link) sits at `length_j` along the link's x axis. Each link carries a mass, a centre of
//! mass `com` in its own frame, a rotational inertia about the centre of mass (about the axis
//! normal to the plane), a gear ratio `Ge` and rotor inertia `I_m` of the motor driving its joint
//! (reflected inertia `Ge² I_m` on the mass-matrix diagonal), and the joint friction
//! `B(q̇) = b q̇ + f_c tanh(q̇/ω_c)`: viscous `b` plus Coulomb `f_c`, regularised by `tanh` with the
//! velocity scale `ω_c` so that the plant stays smooth for RK4 (one law for the planar and the
//! spatial chain: [`crate::friction::joint_friction_torque`]).
//! The tool point is `tool_offset` in the last link's frame (default: its tip) and the tool angle
//! is `θ_n + tool_angle`.
//!
//! The layout keeps one record per link with its placement, so a spatial chain can later add a
//! joint axis and a 3-D placement per link without changing the algorithms' signatures.
use crate::error::ModelError;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Elbow branch for closed-form inverse kinematics.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Elbow {
    /// The elbow joint lies above (larger z than) the shoulder–wrist line.
    Up,
    /// The elbow joint lies below the shoulder–wrist line.
    Down,
}

/// Default velocity scale `ω_c` of the smoothed Coulomb friction, rad/s. `tanh(q̇/ω_c)` reaches
/// 96 % of the Coulomb level at 2ω_c; its slope at rest, `f_c/ω_c`, is the largest damping the
/// friction adds, which keeps the plant's RK4 step accurate (docs/theory.md §2).
pub const DEFAULT_COULOMB_VELOCITY: f64 = 0.05;

/// One link of a planar serial chain and the joint that drives it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Link {
    /// Distance from this link's joint to the next joint (or to the tool tip), m.
    pub length: f64,
    /// Constant angle added to this joint's angle, rad.
    pub offset: f64,
    /// Link mass, kg.
    pub mass: f64,
    /// Centre of mass in the link frame (along the link, normal to it), m.
    pub com: [f64; 2],
    /// Rotational inertia about the centre of mass (normal to the plane), kg·m².
    pub inertia: f64,
    /// Gear ratio of the joint motor (dimensionless).
    pub gear_ratio: f64,
    /// Rotor inertia of the joint motor, kg·m² (reflected: `gear_ratio² · rotor_inertia`).
    pub rotor_inertia: f64,
    /// Viscous friction coefficient, N·m·s/rad.
    pub friction: f64,
    /// Coulomb friction level `f_c`, N·m.
    pub coulomb: f64,
    /// Velocity scale `ω_c` of the smoothed Coulomb term `f_c tanh(q̇/ω_c)`, rad/s.
    pub coulomb_velocity: f64,
}

impl Link {
    /// A uniform rod: centre of mass at mid-link, inertia `m l² / 12`.
    pub fn rod(length: f64, mass: f64, gear_ratio: f64, rotor_inertia: f64) -> Self {
        Link {
            length,
            offset: 0.0,
            mass,
            com: [length / 2.0, 0.0],
            inertia: mass * length * length / 12.0,
            gear_ratio,
            rotor_inertia,
            friction: 0.0,
            coulomb: 0.0,
            coulomb_velocity: DEFAULT_COULOMB_VELOCITY,
        }
    }

    /// Joint friction torque `b q̇ + f_c tanh(q̇/ω_c)`, N·m.
    #[inline]
    pub fn friction_torque(&self, qd: f64) -> f64 {
        crate::friction::joint_friction_torque(
            self.friction,
            self.coulomb,
            self.coulomb_velocity,
            qd,
        )
    }

    /// Reflected rotor inertia `Ge² I_m`.
    pub fn reflected_inertia(&self) -> f64 {
        self.gear_ratio * self.gear_ratio * self.rotor_inertia
    }
}

/// An arm: a fixed base and a serial chain of revolute joints.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArmModel {
    /// Human-readable name.
    pub name: String,
    /// Base (first joint) position `(x, z)` in the world, m.
    pub base: [f64; 2],
    /// Base angle, rad.
    pub base_angle: f64,
    /// Links, from the base outwards.
    pub links: Vec<Link>,
    /// Tool point in the last link's frame, m.
    pub tool_offset: [f64; 2],
    /// Tool angle relative to the last link, rad.
    pub tool_angle: f64,
    /// Elbow branch used by inverse kinematics.
    pub elbow: Elbow,
}

impl ArmModel {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.links.len()
    }

    /// Task-space dimension of the tool pose (3 for the planar chain: x, z, φ).
    pub fn task_dim(&self) -> usize {
        3
    }

    /// Check physical ranges; `path` prefixes field names in errors (e.g. `arms[0]`).
    pub fn validate(&self, path: &str) -> Result<(), ModelError> {
        let bad = |field: String, reason: &str, value: f64| ModelError::InvalidParameter {
            field,
            reason: reason.to_string(),
            value,
        };
        if self.links.is_empty() {
            return Err(bad(
                format!("{path}.links"),
                "an arm needs at least one link",
                0.0,
            ));
        }
        for (name, v) in [
            ("base[0]", self.base[0]),
            ("base[1]", self.base[1]),
            ("base_angle", self.base_angle),
            ("tool_angle", self.tool_angle),
        ] {
            if !v.is_finite() {
                return Err(bad(format!("{path}.{name}"), "must be finite", v));
            }
        }
        for (j, l) in self.links.iter().enumerate() {
            let p = format!("{path}.links[{j}]");
            let fin = [
                ("length", l.length),
                ("offset", l.offset),
                ("mass", l.mass),
                ("com[0]", l.com[0]),
                ("com[1]", l.com[1]),
                ("inertia", l.inertia),
                ("gear_ratio", l.gear_ratio),
                ("rotor_inertia", l.rotor_inertia),
                ("friction", l.friction),
                ("coulomb", l.coulomb),
                ("coulomb_velocity", l.coulomb_velocity),
            ];
            for (name, v) in fin {
                if !v.is_finite() {
                    return Err(bad(format!("{p}.{name}"), "must be finite", v));
                }
            }
            if l.length <= 0.0 {
                return Err(bad(format!("{p}.length"), "must be positive", l.length));
            }
            if l.mass <= 0.0 {
                return Err(bad(format!("{p}.mass"), "must be positive", l.mass));
            }
            if l.inertia < 0.0 {
                return Err(bad(
                    format!("{p}.inertia"),
                    "must be non-negative",
                    l.inertia,
                ));
            }
            if l.gear_ratio <= 0.0 {
                return Err(bad(
                    format!("{p}.gear_ratio"),
                    "must be positive",
                    l.gear_ratio,
                ));
            }
            if l.rotor_inertia < 0.0 {
                return Err(bad(
                    format!("{p}.rotor_inertia"),
                    "must be non-negative",
                    l.rotor_inertia,
                ));
            }
            if l.friction < 0.0 {
                return Err(bad(
                    format!("{p}.friction"),
                    "must be non-negative",
                    l.friction,
                ));
            }
            if l.coulomb < 0.0 {
                return Err(bad(
                    format!("{p}.coulomb"),
                    "must be non-negative",
                    l.coulomb,
                ));
            }
            if l.coulomb > 0.0 && l.coulomb_velocity <= 0.0 {
                return Err(bad(
                    format!("{p}.coulomb_velocity"),
                    "must be positive when coulomb > 0",
                    l.coulomb_velocity,
                ));
            }
        }
        for (i, v) in self.tool_offset.iter().enumerate() {
            if !v.is_finite() {
                return Err(bad(
                    format!("{path}.tool_offset[{i}]"),
                    "must be finite",
                    *v,
                ));
            }
        }
        Ok(())
    }

    /// Scratch memory sized for this arm.
    pub fn data(&self) -> ArmData {
        ArmData::new(self)
    }
}

/// Scratch memory of one arm: kinematic quantities of the last `update_kinematics` call and the
/// buffers the algorithms write. Sizes: `n` joints, task dimension 3.
#[derive(Clone, Debug)]
pub struct ArmData {
    /// Absolute link angles `θ_j` (n).
    pub theta: Vec<f64>,
    /// Joint positions in the world (n), m.
    pub joint_pos: Vec<[f64; 2]>,
    /// Link centre-of-mass positions in the world (n), m.
    pub com_pos: Vec<[f64; 2]>,
    /// Tool pose `(x, z, φ)`.
    pub tool_pose: [f64; 3],
    /// Absolute angular rates `ω_j` (n), rad/s.
    pub omega: Vec<f64>,
    /// Joint point velocities (n), m/s.
    pub joint_vel: Vec<[f64; 2]>,
    /// Centre-of-mass velocities (n), m/s.
    pub com_vel: Vec<[f64; 2]>,
    /// Tool twist `(v_x, v_z, ω)`.
    pub tool_twist: [f64; 3],
    /// Tool Jacobian (3 × n).
    pub jac: DMatrix<f64>,
    /// Its time derivative (3 × n).
    pub jac_dot: DMatrix<f64>,
    /// `J̇ q̇` (3).
    pub jdot_qd: [f64; 3],
    /// Joint-space mass matrix incl. reflected rotor inertia (n × n).
    pub mass: DMatrix<f64>,
    /// Christoffel Coriolis matrix (n × n).
    pub coriolis: DMatrix<f64>,
    /// Gravity torque (n).
    pub gravity: DVector<f64>,
    /// Bias `C q̇ + G + B(q̇)` (n).
    pub bias: DVector<f64>,
    /// Spatial motion subspaces (ω, v_x, v_z at the world origin) per joint (n).
    pub(crate) s: Vec<[f64; 3]>,
    /// Spatial velocities per body (n).
    pub(crate) v: Vec<[f64; 3]>,
    /// Spatial accelerations per body (n).
    pub(crate) a: Vec<[f64; 3]>,
    /// Spatial forces per body (n).
    pub(crate) f: Vec<[f64; 3]>,
    /// Spatial inertias at the origin per body (n).
    pub(crate) inertia_o: Vec<[[f64; 3]; 3]>,
}

impl ArmData {
    /// Allocate for `model`.
    pub fn new(model: &ArmModel) -> Self {
        let n = model.dof();
        ArmData {
            theta: vec![0.0; n],
            joint_pos: vec![[0.0; 2]; n],
            com_pos: vec![[0.0; 2]; n],
            tool_pose: [0.0; 3],
            omega: vec![0.0; n],
            joint_vel: vec![[0.0; 2]; n],
            com_vel: vec![[0.0; 2]; n],
            tool_twist: [0.0; 3],
            jac: DMatrix::zeros(3, n),
            jac_dot: DMatrix::zeros(3, n),
            jdot_qd: [0.0; 3],
            mass: DMatrix::zeros(n, n),
            coriolis: DMatrix::zeros(n, n),
            gravity: DVector::zeros(n),
            bias: DVector::zeros(n),
            s: vec![[0.0; 3]; n],
            v: vec![[0.0; 3]; n],
            a: vec![[0.0; 3]; n],
            f: vec![[0.0; 3]; n],
            inertia_o: vec![[[0.0; 3]; 3]; n],
        }
    }
}
