//! The task-space interface every model-based law is written against (theory §5–7, §12): the
//! controller's belief of the system evaluated at a measurement, the map `η` from task rates to
//! joint rates and its products, the reduced inertia `M̄`, the internal-wrench projector
//! `P = I − W†W`, the statics of the grasps and the regressor with its adaptation law.
//!
//! Two systems implement it: [`ObjectSpace`](super::object_space::ObjectSpace) (planar arms,
//! task `(p_x, p_z, φ)`, `m = 3`, wrenches `3k`) and
//! [`SpatialTaskSpace`](super::spatial_task_space::SpatialTaskSpace) (spatial arms, the chart's
//! task coordinates, `m = 3` or `4`, wrenches `6k`). Gravity compensation, ET-SMC, ET-AC and the
//! force loop are written once over this trait; every arithmetic step whose order matters for
//! reproducibility (fixed-size products of the planar model) stays inside the implementation, so
//! a law gives the same bits as before on the planar system.
//!
//! Conventions: task vectors are slices of length `m` (`dim`), joint vectors `Σn`, wrenches
//! `n_wrench`. Methods that evaluate take `&mut self` and fill scratch held by the task space; no
//! method allocates.
use super::{Measurement, Reference, TriggerSignals};
use crate::error::SimError;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Initial parameter estimate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InitialEstimate {
    /// The controller's belief of the physical parameters (disturbance estimates zero).
    Belief,
    /// Zero (the paper's Λ̂(0) = 0).
    Zero,
}

/// Largest task dimension of any task space (the spatial chart `(p_x, p_z, φ, ϱ)`).
pub const MAX_TASK_DIM: usize = 4;

/// The belief model of a system seen from its task coordinates.
pub trait TaskSpace: Clone + std::fmt::Debug + Send {
    /// The regressor and adaptation law of this system.
    type Estimator: Estimator<Self>;

    /// Task dimension `m`.
    fn dim(&self) -> usize;
    /// Total joints Σn.
    fn n_joints(&self) -> usize;
    /// Number of arms k.
    fn n_arms(&self) -> usize;
    /// Joints of arm `i`.
    fn arm_dof(&self, i: usize) -> usize;
    /// Stacked wrench length (`3k` planar, `6k` spatial).
    fn n_wrench(&self) -> usize;
    /// Whether task coordinate `i` is an angle (its errors are wrapped to (−π, π]).
    fn is_angle(&self, i: usize) -> bool;

    /// Trigger signals sized for this system (`η e3`, the internal map; the rest zero).
    fn signals(&self) -> TriggerSignals {
        TriggerSignals {
            eta_e3: vec![0.0; self.n_joints()],
            internal_map: DMatrix::zeros(self.n_wrench(), self.n_joints()),
            ..Default::default()
        }
    }

    /// Evaluate the belief at the measured state: arm terms, `η`, `M̄`, `P`, `P J⁻ᵀ`.
    fn evaluate(&mut self, m: &Measurement) -> Result<(), SimError>;
    /// Measured task coordinates `ξ` and rates `ξ̇` (first `m` entries written).
    fn measured(&self, m: &Measurement, xi: &mut [f64], xi_dot: &mut [f64]);
    /// The task reference `(ξ_d, ξ̇_d, ξ̈_d)` of an object reference.
    fn task_reference(&self, r: &Reference, x: &mut [f64], v: &mut [f64], a: &mut [f64]);

    /// `η v` into `out` (Σn).
    fn eta_mul(&self, v: &[f64], out: &mut [f64]);
    /// `(ηᵀ)⁺ v = η(ηᵀη)⁻¹ v` into `out` (Σn).
    fn eta_t_pinv_mul(&mut self, v: &[f64], out: &mut [f64]);
    /// `M̄ v` into `out` (m).
    fn mbar_mul(&self, v: &[f64], out: &mut [f64]);
    /// `vᵀ M̄ v`.
    fn mbar_quadratic(&self, v: &[f64]) -> f64;
    /// Reference joint motion of a task reference velocity `v` and acceleration `a`:
    /// `q̇_r = ηv`, `q̈_r = ηa + η̇v` (Σn each); the object's reference motion is kept for
    /// [`TaskSpace::desired_load`] and the regressor.
    fn reference_motion(
        &mut self,
        m: &Measurement,
        v: &[f64],
        a: &[f64],
        qd_r: &mut [f64],
        qdd_r: &mut [f64],
    );

    /// Internal-wrench projector `P = I − W†W` (n_wrench²).
    fn projector(&self) -> &DMatrix<f64>;
    /// `P J⁻ᵀ` (n_wrench × Σn): the internal wrench a joint-torque error causes.
    fn internal_map(&self) -> &DMatrix<f64>;
    /// Measured internal wrench `P F` into `out`.
    fn internal(&self, f: &[f64], out: &mut [f64]);
    /// `Jᵀ v` per arm for a stacked wrench `v` into `out` (Σn).
    fn jt_mul(&self, v: &[f64], out: &mut [f64]);

    /// The statics of the belief at the measurement (kinematics, tool Jacobians, gravity
    /// torques, grasp maps at the measured object pose), without the dynamics.
    fn statics(&mut self, m: &Measurement) -> Result<(), SimError>;
    /// The object's weight shared over the grasps, `W† G_o`, into `out` (after
    /// [`TaskSpace::statics`] or [`TaskSpace::evaluate`]).
    fn gravity_share(&mut self, out: &mut [f64]);
    /// `τ = G_r + Jᵀ f` into `tau` (Σn) for a stacked wrench `f`.
    fn gravity_plus_jt(&self, f: &[f64], tau: &mut [f64]);

    /// Desired joint motion `(q_d, q̇_d, q̈_d)` (Σn each) of the task reference `(x, v, a)` at
    /// the measurement (after [`TaskSpace::evaluate`]).
    #[allow(clippy::too_many_arguments)]
    fn desired_joint_motion(
        &mut self,
        m: &Measurement,
        x: &[f64],
        v: &[f64],
        a: &[f64],
        q_d: &mut [f64],
        qd_d: &mut [f64],
        qdd_d: &mut [f64],
    ) -> Result<(), SimError>;
    /// The load share `W†(M̂_o a_o + C_o ν_o + Ĝ_o)` of the desired object motion into `out`
    /// (after [`TaskSpace::desired_joint_motion`]).
    fn desired_load(&mut self, a: &[f64], out: &mut [f64]);
    /// Arm `i`'s model torque `Ĝ + B̂(q̇_r) + M̂ q̈_r + Ĉ(q, q̇) q̇_r + Jᵀ f_i` (n) into `out`, for
    /// the arm's reference rates `qd_r`, `qdd_r` (n) and the stacked load `f`.
    fn arm_model_torque(
        &mut self,
        i: usize,
        qd_r: &[f64],
        qdd_r: &[f64],
        f: &[f64],
        out: &mut [f64],
    );
}

/// A system's regressor `Φ` (`ΦΛ = M_r q̈_r + C_r q̇_r + G_r + …` along the reference motion)
/// with its adaptation law `Λ̂̇ = Proj(−ΓΦᵀw)`.
pub trait Estimator<T: TaskSpace>: Clone + std::fmt::Debug + Send {
    /// Initial estimate `Λ̂(0)` (projected onto the admissible box).
    fn theta0(&self) -> &[f64];
    /// Length of the adaptation law's own state (after `Λ̂` in the controller state).
    fn state_len(&self) -> usize;
    /// Fill `Φ` at the reference motion of the last [`TaskSpace::reference_motion`] (`a`: the
    /// task reference acceleration).
    fn fill(&mut self, ts: &mut T, m: &Measurement, qd_r: &[f64], qdd_r: &[f64], a: &[f64]);
    /// `τ = Φ Λ̂` into `tau` (Σn).
    fn times(&self, ts: &T, theta: &[f64], tau: &mut [f64]);
    /// `‖Φ‖²` (Frobenius).
    fn norm_squared(&self, ts: &T) -> f64;
    /// Advance `Λ̂` (and the law's state `xs`) by `dt` along the error direction `w` (Σn).
    #[allow(clippy::too_many_arguments)]
    fn step(
        &mut self,
        ts: &T,
        m: &Measurement,
        w: &[f64],
        dt: f64,
        theta: &mut [f64],
        xs: &mut [f64],
    );
    /// Names of the entries of `Λ̂`.
    fn names(&self, ts: &T) -> Vec<String>;
    /// The true value of each estimate from the plant, when it has one.
    fn truth(&self, ts: &T, plant: &crate::plant_kind::PlantKind) -> Option<Vec<f64>>;
}
