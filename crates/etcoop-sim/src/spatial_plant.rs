//! The spatial plant: the 3-D closed chain of `etcoop-model` (theory §4 in 3-D) as an ODE with a
//! flat state `y = [q (Σn), q̇ (Σn), p_o (3), quat_o (4: w, x, y, z), ν_o (6: v_o, ω_o)]`,
//! the joint disturbance, the joint friction of the model's bodies (`b q̇ + f_c tanh(q̇/ω_c)`,
//! the same law as the planar plant's, `etcoop_model::friction`), actuator saturation at the
//! effort limits, and the divergence checks.
//!
//! Orientation: the object's rotation is a unit quaternion integrated with the world-frame
//! angular velocity, `quaṫ = ½ (0, ω_o) ⊗ quat`; RK4 integrates all 4 components and the
//! quaternion is renormalised after every step ([`OdePlant::project`]); every evaluation also
//! normalises before building `R_o`. The grasp error is measured on SE(3)
//! (position difference and `log(R_e R_gᵀ)`, see `arm_terms`). Applied torque: the held command
//! clipped to `±effort_limit` per joint (joints without a limit are not clipped).
use crate::disturbance::Disturbance;
use crate::error::SimError;
use crate::integrator::OdePlant;
use crate::plant::DivergenceLimits;
use etcoop_model::linalg::sigma_min_into;
use etcoop_model::spatial::algorithms::closed_chain::closed_chain_dynamics;
use etcoop_model::spatial::algorithms::grasp_map::internal_wrench;
use etcoop_model::spatial::se3::{
    quat_normalise, quat_rate, quat_to_rotation, rotation_to_quat, Pose, Vec3,
};
use etcoop_model::spatial::{SpatialSystem, SpatialSystemData};
use nalgebra::DMatrix;

/// The initial state of a spatial run: object pose and twist, and the joint-angle guesses for
/// inverse kinematics (stacked, Σn).
#[derive(Clone, Debug, PartialEq)]
pub struct SpatialStart {
    /// `X_W_O(0)`.
    pub pose: Pose,
    /// `ν_o(0) = (v_o, ω_o)`, world axes.
    pub twist: [f64; 6],
    /// Inverse-kinematics start per joint (Σn).
    pub q_guess: Vec<f64>,
}

/// A local position servo at the actuator of one joint (the paper's likely V-REP setup holds
/// joints 1 and 5 this way): the applied torque is the held command plus
/// `−k_p (q − q_0) − k_d q̇`, evaluated at every plant evaluation, with `q_0` the joint's angle
/// at t = 0. It runs beside the network (no frames), before the effort-limit saturation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointServo {
    /// Stiffness, N·m/rad.
    pub kp: f64,
    /// Damping, N·m·s/rad.
    pub kd: f64,
}

/// Largest admissible mismatch `|J_i q̇_i − W_iᵀ ν_o|` of the initial velocity (the twist must be
/// one the chain can follow).
pub const INITIAL_TWIST_TOLERANCE: f64 = 1e-9;

/// The spatial plant and its scratch memory.
#[derive(Clone, Debug)]
pub struct SpatialPlant {
    /// The true system.
    pub model: SpatialSystem,
    /// Scratch memory; after [`SpatialPlant::evaluate`] it holds the state's kinematics, `F`, `q̈`, `ν̇_o`.
    pub ws: SpatialSystemData,
    /// Joint disturbance.
    pub disturbance: Disturbance,
    /// Divergence thresholds.
    pub limits: DivergenceLimits,
    /// Initial state.
    pub start: SpatialStart,
    dofs: Vec<usize>,
    tau_d: Vec<f64>,
    tau_applied: Vec<f64>,
    effort: Vec<f64>,
    gram: DMatrix<f64>,
    servos: Vec<Option<JointServo>>,
    servo_setpoint: Vec<f64>,
}

impl SpatialPlant {
    /// Build the plant; `model` must be validated.
    pub fn new(
        model: SpatialSystem,
        disturbance: Disturbance,
        limits: DivergenceLimits,
        start: SpatialStart,
    ) -> Self {
        let ws = model.data();
        let dofs: Vec<usize> = model.arms.iter().map(|a| a.dof()).collect();
        let nj = model.n_joints();
        let effort = model
            .arms
            .iter()
            .flat_map(|a| {
                a.bodies
                    .iter()
                    .map(|b| b.effort_limit.unwrap_or(f64::INFINITY))
            })
            .collect();
        let nmax = dofs.iter().copied().max().unwrap_or(1).min(6);
        SpatialPlant {
            model,
            ws,
            disturbance,
            limits,
            start,
            dofs,
            tau_d: vec![0.0; nj],
            tau_applied: vec![0.0; nj],
            effort,
            gram: DMatrix::zeros(nmax, nmax),
            servos: vec![None; nj],
            servo_setpoint: vec![0.0; nj],
        }
    }

    /// Hold some joints with local position servos (Σn entries, `None`: no servo); the
    /// set-points are the joints' angles in the initial state.
    pub fn with_servos(mut self, servos: Vec<Option<JointServo>>) -> Self {
        assert_eq!(servos.len(), self.nj(), "one servo entry per joint");
        self.servos = servos;
        self
    }

    /// The local servos (Σn).
    pub fn servos(&self) -> &[Option<JointServo>] {
        &self.servos
    }

    /// The local servos' torques `−k_p(q − q_s) − k_d q̇` at `(q, q̇)` into `out` (Σn; 0 where
    /// a joint has no servo); `q_s` is the start configuration.
    pub fn servo_torques(&self, q: &[f64], qd: &[f64], out: &mut [f64]) {
        for (j, o) in out.iter_mut().enumerate() {
            *o = match &self.servos[j] {
                Some(s) => -(s.kp * (q[j] - self.servo_setpoint[j]) + s.kd * qd[j]),
                None => 0.0,
            };
        }
    }

    /// Total joints `Σn`.
    pub fn nj(&self) -> usize {
        self.tau_d.len()
    }

    /// Length of the flat state, `2 Σn + 13`.
    pub fn state_len(&self) -> usize {
        2 * self.nj() + 13
    }

    /// Joint counts per arm.
    pub fn dofs(&self) -> &[usize] {
        &self.dofs
    }

    /// Consistent initial state from [`SpatialPlant::start`]: inverse kinematics per arm, then
    /// `q̇_i = J_i⁺ W_iᵀ ν_o`, which must reproduce `W_iᵀ ν_o` (an admissible twist).
    pub fn initial_state(&mut self) -> Result<Vec<f64>, SimError> {
        let st = self.start.clone();
        let q = self.model.grasp_configuration(&st.pose, &st.q_guess)?;
        for (i, s) in self
            .model
            .jacobian_sigma_min(q.as_slice())
            .iter()
            .enumerate()
        {
            if *s < self.limits.min_sigma {
                return Err(SimError::Singular {
                    t: 0.0,
                    arm: i,
                    sigma_min: *s,
                });
            }
        }
        let nj = self.nj();
        let mut y = vec![0.0; self.state_len()];
        y[..nj].copy_from_slice(q.as_slice());
        self.servo_setpoint.copy_from_slice(q.as_slice());
        let mut d = self.model.data();
        etcoop_model::spatial::algorithms::arm_terms::arm_terms(
            &self.model,
            &mut d,
            q.as_slice(),
            &vec![0.0; nj],
            &st.pose,
            &st.twist,
        );
        let mut o = 0;
        for (i, arm) in self.model.arms.iter().enumerate() {
            let n = arm.dof();
            let ve = d.wt[i] * nalgebra::Vector6::from_column_slice(&st.twist);
            let jac = &d.arms[i].jac;
            let pinv = jac
                .clone()
                .pseudo_inverse(1e-12)
                .map_err(|e| SimError::Config(format!("pseudo-inverse of J: {e}")))?;
            let ve_d = nalgebra::DVector::from_column_slice(ve.as_slice());
            let qd = &pinv * &ve_d;
            let err = (jac * &qd - ve_d).abs().max();
            if err > INITIAL_TWIST_TOLERANCE {
                return Err(SimError::Config(format!(
                    "object.initial_velocity: arm {} cannot follow this twist (|J q̇ − Wᵀν| = {err:.3e}); the chain's mobility is limited",
                    i + 1
                )));
            }
            y[nj + o..nj + o + n].copy_from_slice(qd.as_slice());
            o += n;
        }
        let p = st.pose.translation;
        y[2 * nj..2 * nj + 3].copy_from_slice(&[p.x, p.y, p.z]);
        y[2 * nj + 3..2 * nj + 7].copy_from_slice(&rotation_to_quat(&st.pose.rotation));
        y[2 * nj + 7..].copy_from_slice(&st.twist);
        Ok(y)
    }

    /// Split the flat state: `(q, q̇, X_W_O, ν_o)` (the rotation from the normalised quaternion).
    pub fn split<'a>(&self, y: &'a [f64]) -> (&'a [f64], &'a [f64], Pose, [f64; 6]) {
        let nj = self.nj();
        let p = Vec3::new(y[2 * nj], y[2 * nj + 1], y[2 * nj + 2]);
        let quat = [y[2 * nj + 3], y[2 * nj + 4], y[2 * nj + 5], y[2 * nj + 6]];
        let nu = std::array::from_fn(|c| y[2 * nj + 7 + c]);
        (
            &y[..nj],
            &y[nj..2 * nj],
            Pose::new(quat_to_rotation(quat), p),
            nu,
        )
    }

    /// The object quaternion `(w, x, y, z)` of a state.
    pub fn quaternion(&self, y: &[f64]) -> [f64; 4] {
        let nj = self.nj();
        quat_normalise([y[2 * nj + 3], y[2 * nj + 4], y[2 * nj + 5], y[2 * nj + 6]])
    }

    /// Evaluate the closed-chain dynamics at `(t, y)` with the held torque `tau` (clipped to the
    /// effort limits, after adding the local servos' torques); results in `ws`.
    pub fn evaluate(&mut self, t: f64, y: &[f64], tau: &[f64]) -> Result<(), SimError> {
        self.disturbance.eval(t, &self.dofs, &mut self.tau_d);
        let nj = self.nj();
        for j in 0..nj {
            let mut c = tau[j];
            if let Some(s) = &self.servos[j] {
                c -= s.kp * (y[j] - self.servo_setpoint[j]) + s.kd * y[nj + j];
            }
            let e = self.effort[j];
            self.tau_applied[j] = c.clamp(-e, e);
        }
        let (q, qd) = (&y[..nj], &y[nj..2 * nj]);
        let p = Vec3::new(y[2 * nj], y[2 * nj + 1], y[2 * nj + 2]);
        let quat = [y[2 * nj + 3], y[2 * nj + 4], y[2 * nj + 5], y[2 * nj + 6]];
        let x = Pose::new(quat_to_rotation(quat), p);
        let nu: [f64; 6] = std::array::from_fn(|c| y[2 * nj + 7 + c]);
        closed_chain_dynamics(
            &self.model,
            &mut self.ws,
            q,
            qd,
            &x,
            &nu,
            &self.tau_applied,
            &self.tau_d,
        )
        .map_err(|e| {
            crate::error::dynamics_failure(t, y, &self.tau_applied, e, |i| {
                crate::error::spatial_state_name(nj, i)
            })
        })
    }

    /// The joint disturbance of the last evaluation.
    pub fn tau_d(&self) -> &[f64] {
        &self.tau_d
    }

    /// The torque applied in the last evaluation (the command clipped to the effort limits).
    pub fn tau_applied(&self) -> &[f64] {
        &self.tau_applied
    }

    /// `ẏ = f(t, y, τ)` into `dy`.
    pub fn derivative(
        &mut self,
        t: f64,
        y: &[f64],
        tau: &[f64],
        dy: &mut [f64],
    ) -> Result<(), SimError> {
        self.evaluate(t, y, tau)?;
        let nj = self.nj();
        dy[..nj].copy_from_slice(&y[nj..2 * nj]);
        dy[nj..2 * nj].copy_from_slice(&self.ws.qdd);
        dy[2 * nj..2 * nj + 3].copy_from_slice(&y[2 * nj + 7..2 * nj + 10]);
        let quat = quat_normalise([y[2 * nj + 3], y[2 * nj + 4], y[2 * nj + 5], y[2 * nj + 6]]);
        let w = [y[2 * nj + 10], y[2 * nj + 11], y[2 * nj + 12]];
        dy[2 * nj + 3..2 * nj + 7].copy_from_slice(&quat_rate(quat, w));
        dy[2 * nj + 7..].copy_from_slice(&self.ws.xodd);
        Ok(())
    }

    /// Largest grasp position error `max_i |ε_i,pos|` (m) of the last evaluation.
    pub fn constraint_residual(&self) -> f64 {
        self.ws
            .eps
            .chunks(6)
            .map(|e| (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt())
            .fold(0.0, f64::max)
    }

    /// Largest grasp orientation error `max_i |log(R_e R_gᵀ)|` (rad) of the last evaluation.
    pub fn constraint_residual_rotation(&self) -> f64 {
        self.ws
            .eps
            .chunks(6)
            .map(|e| (e[3] * e[3] + e[4] * e[4] + e[5] * e[5]).sqrt())
            .fold(0.0, f64::max)
    }

    /// Internal wrenches `F_I = (I − W†W) F` (6k) of the last evaluation into `out`.
    pub fn internal_wrench(&self, out: &mut [f64]) {
        internal_wrench(&self.ws.wt, &self.ws.wrench, out);
    }

    /// Check the state of the last evaluation against the divergence limits (all but the
    /// singular-arm check, [`SpatialPlant::check_sigma`]). No allocation.
    pub fn check(&self, t: f64, y: &[f64]) -> Result<(), SimError> {
        if let Some(i) = y.iter().position(|v| !v.is_finite()) {
            return Err(SimError::Diverged {
                t,
                reason: format!("state component {i} is not finite"),
            });
        }
        let r = self.constraint_residual();
        if r.is_nan() || r > self.limits.max_constraint_error {
            return Err(SimError::Diverged {
                t,
                reason: format!(
                    "grasp constraint blew up (|ε| = {r:.3e} m > {:.1e} m)",
                    self.limits.max_constraint_error
                ),
            });
        }
        let nj = self.nj();
        if let Some(v) = y[nj..2 * nj]
            .iter()
            .map(|v| v.abs())
            .find(|v| *v > self.limits.max_joint_speed)
        {
            return Err(SimError::Diverged {
                t,
                reason: format!(
                    "joint speed {v:.1} rad/s exceeds {:.0} rad/s",
                    self.limits.max_joint_speed
                ),
            });
        }
        let p0 = self.start.pose.translation;
        let ex = (Vec3::new(y[2 * nj], y[2 * nj + 1], y[2 * nj + 2]) - p0).norm();
        if ex > self.limits.max_object_excursion {
            return Err(SimError::Diverged {
                t,
                reason: format!(
                    "object moved {ex:.2} m from its start (limit {:.1} m)",
                    self.limits.max_object_excursion
                ),
            });
        }
        Ok(())
    }

    /// The smallest singular value of each arm's 6 × n tool Jacobian in the last evaluation
    /// against `limits.min_sigma` (in-place Jacobi on `JᵀJ`; no allocation).
    pub fn check_sigma(&mut self, t: f64) -> Result<(), SimError> {
        for (i, d) in self.ws.arms.iter().enumerate() {
            let s = sigma_min_into(&d.jac, &mut self.gram);
            if s < self.limits.min_sigma {
                return Err(SimError::Singular {
                    t,
                    arm: i,
                    sigma_min: s,
                });
            }
        }
        Ok(())
    }

    /// Kinetic energy `½ q̇ᵀ M q̇ + ½ m |v_o|² + ½ ω_oᵀ I_W ω_o` at `y` (evaluates the model).
    pub fn kinetic_energy(&mut self, y: &[f64]) -> f64 {
        let nj = self.nj();
        let zeros = vec![0.0; nj];
        let _ = self.evaluate(0.0, y, &zeros);
        let (_, qd, x, nu) = self.split(y);
        let e = crate::plant::arms_kinetic_energy(self.ws.arms.iter().map(|d| &d.mass), qd);
        let v = Vec3::new(nu[0], nu[1], nu[2]);
        let w = Vec3::new(nu[3], nu[4], nu[5]);
        let iw = x.rotation * self.model.object.inertia * x.rotation.transpose();
        e + 0.5 * self.model.object.mass * v.norm_squared() + 0.5 * w.dot(&(iw * w))
    }
}

impl SpatialPlant {
    /// Potential energy `Σ m g z` of the arms' bodies and the object (gravity along −z) at the
    /// state of the last evaluation; `y` supplies the object height.
    pub fn potential_energy(&self, y: &[f64]) -> f64 {
        let g = self.model.gravity;
        let mut e = 0.0;
        for (a, d) in self.model.arms.iter().zip(&self.ws.arms) {
            for (b, c) in a.bodies.iter().zip(&d.com_w) {
                e += b.mass * g * c.z;
            }
        }
        e + self.model.object.mass * g * y[2 * self.nj() + 2]
    }

    /// Power dissipated by joint friction, `q̇ᵀ B(q̇)` (W), at state `y`.
    pub fn friction_power(&self, y: &[f64]) -> f64 {
        let nj = self.nj();
        let qd = &y[nj..2 * nj];
        self.model
            .arms
            .iter()
            .flat_map(|a| &a.bodies)
            .zip(qd)
            .map(|(b, v)| v * b.friction_torque(*v))
            .sum()
    }
}

impl OdePlant for SpatialPlant {
    #[inline]
    fn derivative(
        &mut self,
        t: f64,
        y: &[f64],
        tau: &[f64],
        dy: &mut [f64],
    ) -> Result<(), SimError> {
        SpatialPlant::derivative(self, t, y, tau, dy)
    }
    #[inline]
    fn evaluate(&mut self, t: f64, y: &[f64], tau: &[f64]) -> Result<(), SimError> {
        SpatialPlant::evaluate(self, t, y, tau)
    }
    #[inline]
    fn constraint_residual(&self) -> f64 {
        SpatialPlant::constraint_residual(self)
    }
    #[inline]
    fn check(&mut self, t: f64, y: &[f64]) -> Result<(), SimError> {
        SpatialPlant::check(self, t, y)?;
        self.check_sigma(t)
    }
    const PROJECTS: bool = true;
    #[inline]
    fn project(&self, y: &mut [f64]) {
        let nj = self.nj();
        let q = quat_normalise([y[2 * nj + 3], y[2 * nj + 4], y[2 * nj + 5], y[2 * nj + 6]]);
        y[2 * nj + 3..2 * nj + 7].copy_from_slice(&q);
    }
}
