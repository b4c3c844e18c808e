//! The plant: the closed-chain system of `etcoop-model` as an ODE `ẏ = f(t, y, τ)` with a flat
//! state `y = [q (Σn), q̇ (Σn), x_o (3), ẋ_o (3)]`, the joint disturbance, and the checks that
//! turn a diverging run into a typed error instead of NaNs.
use crate::disturbance::Disturbance;
use crate::error::SimError;
use crate::integrator::OdePlant;
use etcoop_model::algorithms::closed_chain::{closed_chain_acceleration, closed_chain_dynamics};
use etcoop_model::{SystemData, SystemModel};

/// Thresholds that declare a run diverged.
#[derive(Clone, Debug, PartialEq)]
pub struct DivergenceLimits {
    /// Largest admissible grasp position error |ε| (m) before the constraint counts as blown up.
    pub max_constraint_error: f64,
    /// Largest admissible object displacement from its initial pose (m).
    pub max_object_excursion: f64,
    /// Largest admissible joint speed (rad/s).
    pub max_joint_speed: f64,
    /// Smallest admissible singular value of a tool Jacobian; 0 (default) disables the check:
    /// the closed-chain dynamics are well posed at kinematic singularities, so the plant only
    /// stops where a quantity it needs is undefined (controllers that invert J report their own
    /// singularity).
    pub min_sigma: f64,
}

impl Default for DivergenceLimits {
    fn default() -> Self {
        DivergenceLimits {
            max_constraint_error: 1e-3,
            max_object_excursion: 5.0,
            max_joint_speed: 200.0,
            min_sigma: 0.0,
        }
    }
}

/// The plant and its scratch memory.
#[derive(Clone, Debug)]
pub struct Plant {
    /// The true system (the controllers have their own belief).
    pub model: SystemModel,
    /// Scratch memory; after [`Plant::evaluate`] it holds the state's kinematics, `F`, `q̈`, `ẍ_o`.
    pub ws: SystemData,
    /// Joint disturbance.
    pub disturbance: Disturbance,
    /// Divergence thresholds.
    pub limits: DivergenceLimits,
    dofs: Vec<usize>,
    tau_d: Vec<f64>,
    x0: [f64; 3],
}

impl Plant {
    /// Build the plant; `model` must be validated.
    pub fn new(model: SystemModel, disturbance: Disturbance, limits: DivergenceLimits) -> Self {
        let ws = model.data();
        let dofs = model.arms.iter().map(|a| a.dof()).collect();
        let nj = model.n_joints();
        Plant {
            model,
            ws,
            disturbance,
            limits,
            dofs,
            tau_d: vec![0.0; nj],
            x0: [0.0; 3],
        }
    }

    /// Total joints `Σn`.
    pub fn nj(&self) -> usize {
        self.tau_d.len()
    }

    /// Length of the flat state.
    pub fn state_len(&self) -> usize {
        2 * self.nj() + 6
    }

    /// Joint counts per arm.
    pub fn dofs(&self) -> &[usize] {
        &self.dofs
    }

    /// Consistent initial state holding the object at `xo` with twist `xod`: IK per arm, then
    /// `q̇_i = J_i⁺ W_iᵀ ẋ_o`. Fails for unreachable or singular starts.
    pub fn initial_state(&mut self, xo: [f64; 3], xod: [f64; 3]) -> Result<Vec<f64>, SimError> {
        let q = self.model.grasp_configuration(xo)?;
        let qd = self.model.grasp_velocity(&q, xo, xod);
        let nj = self.nj();
        let mut y = vec![0.0; self.state_len()];
        y[..nj].copy_from_slice(q.as_slice());
        y[nj..2 * nj].copy_from_slice(qd.as_slice());
        y[2 * nj..2 * nj + 3].copy_from_slice(&xo);
        y[2 * nj + 3..].copy_from_slice(&xod);
        self.x0 = xo;
        Ok(y)
    }

    /// Split the flat state.
    pub fn split<'a>(&self, y: &'a [f64]) -> (&'a [f64], &'a [f64], [f64; 3], [f64; 3]) {
        let nj = self.nj();
        let xo = [y[2 * nj], y[2 * nj + 1], y[2 * nj + 2]];
        let xod = [y[2 * nj + 3], y[2 * nj + 4], y[2 * nj + 5]];
        (&y[..nj], &y[nj..2 * nj], xo, xod)
    }

    /// Evaluate the closed-chain dynamics at `(t, y)` with applied torque `tau`; results in `ws`.
    pub fn evaluate(&mut self, t: f64, y: &[f64], tau: &[f64]) -> Result<(), SimError> {
        self.evaluate_with::<true>(t, y, tau)
    }

    /// [`Plant::evaluate`] (`FULL`) or its integrator-stage variant (only `ws.qdd`, `ws.xodd`,
    /// `ws.wrench`, `ws.eps`, `ws.eps_dot` describe the state afterwards: the same values).
    #[inline]
    fn evaluate_with<const FULL: bool>(
        &mut self,
        t: f64,
        y: &[f64],
        tau: &[f64],
    ) -> Result<(), SimError> {
        self.disturbance.eval(t, &self.dofs, &mut self.tau_d);
        let nj = self.tau_d.len();
        let xo = [y[2 * nj], y[2 * nj + 1], y[2 * nj + 2]];
        let xod = [y[2 * nj + 3], y[2 * nj + 4], y[2 * nj + 5]];
        let f = if FULL {
            closed_chain_dynamics
        } else {
            closed_chain_acceleration
        };
        f(
            &self.model,
            &mut self.ws,
            &y[..nj],
            &y[nj..2 * nj],
            xo,
            xod,
            tau,
            &self.tau_d,
        )
        .map_err(|e| {
            crate::error::dynamics_failure(t, y, tau, e, |i| crate::error::planar_state_name(nj, i))
        })
    }

    /// The current joint disturbance (after the last evaluation).
    pub fn tau_d(&self) -> &[f64] {
        &self.tau_d
    }

    /// `ẏ = f(t, y, τ)` into `dy`.
    pub fn derivative(
        &mut self,
        t: f64,
        y: &[f64],
        tau: &[f64],
        dy: &mut [f64],
    ) -> Result<(), SimError> {
        self.derivative_with::<true>(t, y, tau, dy)
    }

    #[inline]
    fn derivative_with<const FULL: bool>(
        &mut self,
        t: f64,
        y: &[f64],
        tau: &[f64],
        dy: &mut [f64],
    ) -> Result<(), SimError> {
        self.evaluate_with::<FULL>(t, y, tau)?;
        let nj = self.nj();
        dy[..nj].copy_from_slice(&y[nj..2 * nj]);
        dy[nj..2 * nj].copy_from_slice(&self.ws.qdd);
        dy[2 * nj..2 * nj + 3].copy_from_slice(&y[2 * nj + 3..]);
        dy[2 * nj + 3..].copy_from_slice(&self.ws.xodd);
        Ok(())
    }

    /// Largest grasp position error `max_i |ε_i,pos|` (m) of the last evaluation.
    pub fn constraint_residual(&self) -> f64 {
        self.ws
            .eps
            .chunks(3)
            .map(|e| (e[0] * e[0] + e[1] * e[1]).sqrt())
            .fold(0.0, f64::max)
    }

    /// Check the state of the last evaluation against the divergence limits.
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
        let (_, qd, xo, _) = self.split(y);
        if let Some(v) = qd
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
        let ex = ((xo[0] - self.x0[0]).powi(2) + (xo[1] - self.x0[1]).powi(2)).sqrt();
        if ex > self.limits.max_object_excursion {
            return Err(SimError::Diverged {
                t,
                reason: format!(
                    "object moved {ex:.2} m from its start (limit {:.1} m)",
                    self.limits.max_object_excursion
                ),
            });
        }
        for (i, d) in self.ws.arms.iter().enumerate() {
            if self.limits.min_sigma > 0.0 && d.jac.ncols() == 3 {
                let j = std::array::from_fn(|r| std::array::from_fn(|c| d.jac[(r, c)]));
                let s = etcoop_model::linalg::sigma_min_3x3(&j);
                if s < self.limits.min_sigma {
                    return Err(SimError::Singular {
                        t,
                        arm: i,
                        sigma_min: s,
                    });
                }
            }
        }
        Ok(())
    }

    /// Kinetic energy of arms and object, `½ q̇ᵀ M q̇ + ½ ẋ_oᵀ M_o ẋ_o` (evaluates the model).
    pub fn kinetic_energy(&mut self, y: &[f64]) -> f64 {
        let nj = self.nj();
        let zeros = vec![0.0; nj];
        let _ = self.evaluate(0.0, y, &zeros);
        let (_, qd, _, xod) = self.split(y);
        let e = arms_kinetic_energy(self.ws.arms.iter().map(|d| &d.mass), qd);
        let mo = self.model.object.mass_diag();
        e + 0.5 * (mo[0] * xod[0] * xod[0] + mo[1] * xod[1] * xod[1] + mo[2] * xod[2] * xod[2])
    }

    /// Potential energy of arms and object (gravity along −z) at the state of the last
    /// evaluation; `y` supplies the object height.
    pub fn potential_energy(&self, y: &[f64]) -> f64 {
        let g = self.model.gravity;
        let mut e = 0.0;
        for (a, d) in self.model.arms.iter().zip(&self.ws.arms) {
            for (l, c) in a.links.iter().zip(&d.com_pos) {
                e += l.mass * g * c[1];
            }
        }
        let (_, _, xo, _) = self.split(y);
        e + self.model.object.mass * g * xo[1]
    }

    /// Power dissipated by joint friction, `q̇ᵀ B(q̇)` (W), at state `y`.
    pub fn friction_power(&self, y: &[f64]) -> f64 {
        let (_, qd, _, _) = self.split(y);
        let mut p = 0.0;
        let mut o = 0;
        for a in &self.model.arms {
            for (j, l) in a.links.iter().enumerate() {
                p += qd[o + j] * l.friction_torque(qd[o + j]);
            }
            o += a.dof();
        }
        p
    }
}

impl OdePlant for Plant {
    #[inline]
    fn derivative(
        &mut self,
        t: f64,
        y: &[f64],
        tau: &[f64],
        dy: &mut [f64],
    ) -> Result<(), SimError> {
        Plant::derivative(self, t, y, tau, dy)
    }
    #[inline]
    fn stage_derivative(
        &mut self,
        t: f64,
        y: &[f64],
        tau: &[f64],
        dy: &mut [f64],
    ) -> Result<(), SimError> {
        self.derivative_with::<false>(t, y, tau, dy)
    }
    #[inline]
    fn evaluate(&mut self, t: f64, y: &[f64], tau: &[f64]) -> Result<(), SimError> {
        Plant::evaluate(self, t, y, tau)
    }
    #[inline]
    fn constraint_residual(&self) -> f64 {
        Plant::constraint_residual(self)
    }
    #[inline]
    fn check(&mut self, t: f64, y: &[f64]) -> Result<(), SimError> {
        Plant::check(self, t, y)
    }
}

/// `Σ_i ½ q̇_iᵀ M_i q̇_i` over the arms' mass matrices, with `q̇` stacked arm after arm (the
/// planar and the spatial plant's kinetic energy share it).
pub(crate) fn arms_kinetic_energy<'a>(
    masses: impl Iterator<Item = &'a nalgebra::DMatrix<f64>>,
    qd: &[f64],
) -> f64 {
    let mut e = 0.0;
    let mut o = 0;
    for m in masses {
        let n = m.nrows();
        for r in 0..n {
            for c in 0..n {
                e += 0.5 * qd[o + r] * m[(r, c)] * qd[o + c];
            }
        }
        o += n;
    }
    e
}
