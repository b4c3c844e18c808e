//! The closed chain linearised on its minimal coordinates: `δẋ = A δx + B δτ`, `y = C x + D τ`
//! about an operating point `(x₀, τ₀)` under a held torque (docs/python.md, "Linearisation").
//!
//! ## Coordinates
//! The chain's state is its motion manifold's chart (theory §4 and §13):
//! - planar, `k` three-joint arms holding the object: `ξ = (p_x, p_z, φ)` (3 DOF);
//! - spatial, two five-joint arms (the SCORBOT chain of `paper-3d`): `ξ = (p_x, p_z, φ, ϱ)` with
//!   `R_o = R_y(−φ) R_x(ϱ)`, `p_y = 0` and yaw = 0 on the whole manifold
//!   ([`TaskChart::XzPitchRoll`](etcoop_model::spatial::algorithms::reduced_model::TaskChart)),
//!   4 DOF.
//!
//! `x = (ξ, ξ̇)` (2m), input `u = τ` (all joint torques, Σn, arm after arm), output `y = ξ`
//! (`C = [I 0]`, `D = 0`).
//!
//! ## Method
//! [`MinimalChain`] maps a minimal state to a consistent plant state (inverse kinematics of
//! every arm for the object pose of `ξ`, then `q̇_i = J_i⁺ W_iᵀ ν_o` for the object twist of
//! `ξ̇`, both checked), evaluates the plant's exact constrained dynamics (the Baumgarte-stabilised
//! closed chain the simulator integrates, with the local joint servos, the effort limits and the
//! joint disturbance at `t`) and projects the object's acceleration back on the chart
//! (`ξ̈ = T ν̇_o + Ṫ ν_o`). [`MinimalChain::linearize`] differentiates `ẋ = f(x, τ)` by central
//! differences with the step `h` (states) and `h·max(1, |τ_j|)` (torques), repeats with `2h` and
//! reports `max |J_h − J_2h| / max |J_h|` as the accuracy estimate (the error of `J_h` is about a
//! third of it for a smooth `f`). The kinematic rows (`d ξ / dt = ξ̇`) are exact: `[0 I]`, `0`.
//!
//! Not a hot path: it allocates.
use crate::error::SimError;
use crate::plant::Plant;
use crate::plant_kind::PlantKind;
use crate::spatial_plant::SpatialPlant;
use etcoop_model::spatial::algorithms::arm_terms::arm_terms;
use etcoop_model::spatial::algorithms::grasp_map::grasp_pose;
use etcoop_model::spatial::algorithms::inverse_kinematics::{inverse_kinematics, IkOptions};
use etcoop_model::spatial::se3::{axis_angle, rotation_to_quat, Pose, Vec3};
use etcoop_model::spatial::system::GRASP_IK_TOLERANCE;
use nalgebra::{DMatrix, DVector};

/// Default relative step of the central differences.
pub const DEFAULT_STEP: f64 = 1e-5;

/// Largest distance (m, rad, m/s, rad/s) of an operating point from the chart before it is
/// refused (the state is not one the chart describes).
pub const CHART_TOLERANCE: f64 = 1e-6;

/// Largest admissible `|J_i q̇_i − W_iᵀ ν_o|` of a mapped state.
const TWIST_TOLERANCE: f64 = 1e-9;

/// The linear model about one operating point.
#[derive(Clone, Debug, PartialEq)]
pub struct Linearization {
    /// `A` (2m × 2m).
    pub a: DMatrix<f64>,
    /// `B` (2m × Σn).
    pub b: DMatrix<f64>,
    /// `C = [I 0]` (m × 2m).
    pub c: DMatrix<f64>,
    /// `D = 0` (m × Σn).
    pub d: DMatrix<f64>,
    /// Names of the minimal coordinates `ξ` (`p_x`, `p_z`, `phi`, and `rho` in 3-D).
    pub coordinates: Vec<String>,
    /// Names of the states `x = (ξ, ξ̇)`: the coordinates, then `<name>_dot`.
    pub states: Vec<String>,
    /// Names of the inputs, the trace's torque columns (`tau1_1` …).
    pub inputs: Vec<String>,
    /// Time of the operating point, s.
    pub t: f64,
    /// Operating state `x₀`.
    pub x0: Vec<f64>,
    /// Operating (held) torque `τ₀`.
    pub u0: Vec<f64>,
    /// `f(x₀, τ₀)`: zero at an equilibrium; the linear model holds for deviations from the
    /// trajectory through `x₀` otherwise.
    pub xdot0: Vec<f64>,
    /// The central-difference step used.
    pub step: f64,
    /// `max(|A_h − A_2h|/|A_h|, |B_h − B_2h|/|B_h|)` (max norms).
    pub accuracy: f64,
}

impl Linearization {
    /// Eigenvalues of `A` as `(re, im)`, sorted by decreasing real part.
    pub fn poles(&self) -> Vec<(f64, f64)> {
        let ev = self.a.complex_eigenvalues();
        let mut p: Vec<(f64, f64)> = ev.iter().map(|c| (c.re, c.im)).collect();
        p.sort_by(|x, y| y.0.total_cmp(&x.0).then(y.1.total_cmp(&x.1)));
        p
    }
}

/// Which chart, with what it needs.
#[derive(Clone, Debug)]
enum Chart {
    Planar(Box<Plant>),
    Spatial {
        plant: Box<SpatialPlant>,
        /// The inverse-kinematics start (the operating configuration, Σn).
        guess: Vec<f64>,
    },
}

/// The chain on its minimal coordinates: maps minimal states to plant states and evaluates
/// `ẋ = f(x, τ)` with a copy of the plant.
#[derive(Clone, Debug)]
pub struct MinimalChain {
    chart: Chart,
    nj: usize,
}

fn config(msg: String) -> SimError {
    SimError::Config(format!("linearize: {msg}"))
}

impl MinimalChain {
    /// The chart of `plant` (a copy is kept), with the joint configuration of the flat plant
    /// state `y_ref` as the inverse-kinematics start of a spatial chain. A plant on an external engine is
    /// linearised on its exact model. Fails for systems the charts do not cover.
    pub fn new(plant: &PlantKind, y_ref: &[f64]) -> Result<Self, SimError> {
        if y_ref.len() != plant.state_len() {
            return Err(config(format!(
                "the plant state has {} entries, the plant {}",
                y_ref.len(),
                plant.state_len()
            )));
        }
        let nj = plant.nj();
        let dofs = plant.dofs().to_vec();
        let chart = match plant {
            PlantKind::Planar(p) => {
                if dofs.iter().any(|&n| n != 3) {
                    return Err(config(format!(
                        "the planar chart (p_x, p_z, φ) needs three-joint arms (these have {dofs:?} joints)"
                    )));
                }
                Chart::Planar(Box::new(p.clone()))
            }
            PlantKind::Spatial(_) | PlantKind::Engine(_) => {
                let p = plant.spatial().expect("a spatial plant").clone();
                if dofs != [5, 5] {
                    return Err(config(format!(
                        "the spatial chart (p_x, p_z, φ, ϱ) covers two five-joint arms (the paper-3d chain); these have {dofs:?} joints"
                    )));
                }
                Chart::Spatial {
                    plant: Box::new(p),
                    guess: y_ref[..nj].to_vec(),
                }
            }
        };
        Ok(MinimalChain { chart, nj })
    }

    /// Number of minimal coordinates `m`.
    pub fn dof(&self) -> usize {
        match self.chart {
            Chart::Planar(_) => 3,
            Chart::Spatial { .. } => 4,
        }
    }

    /// Number of inputs (Σn).
    pub fn inputs(&self) -> usize {
        self.nj
    }

    /// Names of the minimal coordinates.
    pub fn coordinate_names(&self) -> Vec<String> {
        let mut v = vec!["p_x".to_string(), "p_z".into(), "phi".into()];
        if self.dof() == 4 {
            v.push("rho".into());
        }
        v
    }

    fn dofs(&self) -> &[usize] {
        match &self.chart {
            Chart::Planar(p) => p.dofs(),
            Chart::Spatial { plant, .. } => plant.dofs(),
        }
    }

    /// The minimal state `x = (ξ, ξ̇)` of a flat plant state; fails when the state is off the
    /// chart by more than [`CHART_TOLERANCE`].
    pub fn minimal_state(&self, y: &[f64]) -> Result<Vec<f64>, SimError> {
        match &self.chart {
            Chart::Planar(p) => {
                let (_, _, xo, xod) = p.split(y);
                Ok(vec![xo[0], xo[1], xo[2], xod[0], xod[1], xod[2]])
            }
            Chart::Spatial { plant, .. } => {
                let (_, _, pose, nu) = plant.split(y);
                let r = &pose.rotation;
                let p = &pose.translation;
                let phi = r[(2, 0)].atan2(r[(0, 0)]);
                let rho = (-r[(1, 2)]).atan2(r[(1, 1)]);
                let (s, c) = phi.sin_cos();
                let rates = [nu[0], nu[2], -nu[4], c * nu[3] + s * nu[5]];
                let (pose2, nu2) = spatial_pose([p.x, p.z, phi, rho], rates);
                let off_pose = (pose2.rotation - r).abs().max().max(p.y.abs());
                let off_twist = (0..6).map(|i| (nu[i] - nu2[i]).abs()).fold(0.0, f64::max);
                if off_pose.is_nan()
                    || off_twist.is_nan()
                    || off_pose > CHART_TOLERANCE
                    || off_twist > CHART_TOLERANCE
                {
                    return Err(config(format!(
                        "the state is off the (p_x, p_z, φ, ϱ) chart (p_y = {:.3e} m, rotation off by {off_pose:.3e}, twist off by {off_twist:.3e}; limit {CHART_TOLERANCE:.0e}): the chart covers the chain whose arms' bases lie on the x axis",
                        p.y
                    )));
                }
                Ok(vec![
                    p.x, p.z, phi, rho, rates[0], rates[1], rates[2], rates[3],
                ])
            }
        }
    }

    /// A consistent flat plant state for the minimal state `x`.
    pub fn full_state(&mut self, x: &[f64]) -> Result<Vec<f64>, SimError> {
        let m = self.dof();
        if x.len() != 2 * m {
            return Err(config(format!(
                "the state has {} entries, the chain's minimal state {} ({:?} and their rates)",
                x.len(),
                2 * m,
                self.coordinate_names()
            )));
        }
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(config(format!("state[{i}] is not finite")));
        }
        match &mut self.chart {
            Chart::Planar(p) => p.initial_state([x[0], x[1], x[2]], [x[3], x[4], x[5]]),
            Chart::Spatial { plant, guess } => spatial_full_state(
                plant,
                guess,
                [x[0], x[1], x[2], x[3]],
                [x[4], x[5], x[6], x[7]],
            ),
        }
    }

    /// `ẋ = f(x, τ)` at time `t` (the joint disturbance evaluated at `t`).
    pub fn derivative(&mut self, t: f64, x: &[f64], tau: &[f64]) -> Result<Vec<f64>, SimError> {
        if tau.len() != self.nj {
            return Err(config(format!(
                "the torque has {} entries, the chain {} joints",
                tau.len(),
                self.nj
            )));
        }
        if let Some(i) = tau.iter().position(|v| !v.is_finite()) {
            return Err(config(format!("torque[{i}] is not finite")));
        }
        let y = self.full_state(x)?;
        let m = self.dof();
        let mut dx = vec![0.0; 2 * m];
        dx[..m].copy_from_slice(&x[m..]);
        match &mut self.chart {
            Chart::Planar(p) => {
                p.evaluate(t, &y, tau)?;
                dx[m..].copy_from_slice(&p.ws.xodd);
            }
            Chart::Spatial { plant, .. } => {
                plant.evaluate(t, &y, tau)?;
                let a = plant.ws.xodd;
                let (s, c) = x[2].sin_cos();
                let phid = x[6];
                let (_, nu) = spatial_pose([x[0], x[1], x[2], x[3]], [x[4], x[5], x[6], x[7]]);
                dx[4] = a[0];
                dx[5] = a[2];
                dx[6] = -a[4];
                dx[7] = c * a[3] + s * a[5] + phid * (-s * nu[3] + c * nu[5]);
            }
        }
        if let Some(i) = dx.iter().position(|v| !v.is_finite()) {
            return Err(SimError::Diverged {
                t,
                reason: format!("linearize: the acceleration component {i} is not finite"),
            });
        }
        Ok(dx)
    }

    fn jacobians(
        &mut self,
        t: f64,
        x0: &[f64],
        u0: &[f64],
        h: f64,
    ) -> Result<(DMatrix<f64>, DMatrix<f64>), SimError> {
        let m = self.dof();
        let (nx, nu) = (2 * m, self.nj);
        let mut a = DMatrix::zeros(nx, nx);
        let mut b = DMatrix::zeros(nx, nu);
        for i in 0..m {
            a[(i, m + i)] = 1.0;
        }
        let mut x = x0.to_vec();
        for j in 0..nx {
            x[j] = x0[j] + h;
            let fp = self.derivative(t, &x, u0)?;
            x[j] = x0[j] - h;
            let fm = self.derivative(t, &x, u0)?;
            x[j] = x0[j];
            for r in m..nx {
                a[(r, j)] = (fp[r] - fm[r]) / (2.0 * h);
            }
        }
        let mut u = u0.to_vec();
        for j in 0..nu {
            let hu = h * u0[j].abs().max(1.0);
            u[j] = u0[j] + hu;
            let fp = self.derivative(t, x0, &u)?;
            u[j] = u0[j] - hu;
            let fm = self.derivative(t, x0, &u)?;
            u[j] = u0[j];
            for r in m..nx {
                b[(r, j)] = (fp[r] - fm[r]) / (2.0 * hu);
            }
        }
        Ok((a, b))
    }

    /// Linearise about `(x0, u0)` at time `t` with the central-difference step `step`
    /// ([`DEFAULT_STEP`] is a good default).
    pub fn linearize(
        &mut self,
        t: f64,
        x0: &[f64],
        u0: &[f64],
        step: f64,
    ) -> Result<Linearization, SimError> {
        if !(step.is_finite() && step > 0.0 && step < 0.1) {
            return Err(config(format!(
                "step = {step}: expected a positive step below 0.1"
            )));
        }
        let xdot0 = self.derivative(t, x0, u0)?;
        let (a, b) = self.jacobians(t, x0, u0, step)?;
        let (a2, b2) = self.jacobians(t, x0, u0, 2.0 * step)?;
        let rel = |p: &DMatrix<f64>, q: &DMatrix<f64>| {
            let s = p.abs().max();
            if s > 0.0 {
                (p - q).abs().max() / s
            } else {
                (p - q).abs().max()
            }
        };
        let accuracy = rel(&a, &a2).max(rel(&b, &b2));
        let m = self.dof();
        let mut c = DMatrix::zeros(m, 2 * m);
        for i in 0..m {
            c[(i, i)] = 1.0;
        }
        let coordinates = self.coordinate_names();
        let mut states = coordinates.clone();
        states.extend(coordinates.iter().map(|n| format!("{n}_dot")));
        let mut inputs = Vec::with_capacity(self.nj);
        for (arm, &n) in self.dofs().iter().enumerate() {
            for j in 0..n {
                inputs.push(format!("tau{}_{}", arm + 1, j + 1));
            }
        }
        Ok(Linearization {
            a,
            b,
            c,
            d: DMatrix::zeros(m, self.nj),
            coordinates,
            states,
            inputs,
            t,
            x0: x0.to_vec(),
            u0: u0.to_vec(),
            xdot0,
            step,
            accuracy,
        })
    }
}

/// The object pose and twist of the spatial chart's `(ξ, ξ̇)`: `R_o = R_y(−φ) R_x(ϱ)`,
/// `p = (p_x, 0, p_z)`, `v = (ṗ_x, 0, ṗ_z)`, `ω = −φ̇ e_y + ϱ̇ (cos φ, 0, sin φ)`.
fn spatial_pose(xi: [f64; 4], rates: [f64; 4]) -> (Pose, [f64; 6]) {
    let [px, pz, phi, rho] = xi;
    let rot = axis_angle(&Vec3::y(), -phi) * axis_angle(&Vec3::x(), rho);
    let (s, c) = phi.sin_cos();
    let nu = [
        rates[0],
        0.0,
        rates[1],
        rates[3] * c,
        -rates[2],
        rates[3] * s,
    ];
    (Pose::new(rot, Vec3::new(px, 0.0, pz)), nu)
}

/// Inverse kinematics to the solver's precision (the Baumgarte terms amplify a residual grasp
/// error by `K_p`), then `q̇_i = J_i⁺ W_iᵀ ν_o`.
fn spatial_full_state(
    plant: &SpatialPlant,
    guess: &[f64],
    xi: [f64; 4],
    rates: [f64; 4],
) -> Result<Vec<f64>, SimError> {
    let (pose, nu) = spatial_pose(xi, rates);
    let sys = &plant.model;
    let nj = plant.nj();
    let opts = IkOptions {
        tolerance: 1e-15,
        ..IkOptions::default()
    };
    let mut y = vec![0.0; plant.state_len()];
    for (i, arm) in sys.arms.iter().enumerate() {
        let o = sys.offset(i);
        let n = arm.dof();
        let target = grasp_pose(&pose, &sys.grasps[i]);
        let sol = inverse_kinematics(arm, &target, &guess[o..o + n], &opts);
        if sol.position_error > GRASP_IK_TOLERANCE || sol.orientation_error > GRASP_IK_TOLERANCE {
            return Err(config(format!(
                "arm {}: the grasp pose of ξ = {xi:?} is not reachable (inverse kinematics ends {:.3e} m and {:.3e} rad away)",
                i + 1,
                sol.position_error,
                sol.orientation_error
            )));
        }
        y[o..o + n].copy_from_slice(&sol.q);
    }
    let mut d = sys.data();
    arm_terms(sys, &mut d, &y[..nj], &vec![0.0; nj], &pose, &nu);
    for (i, arm) in sys.arms.iter().enumerate() {
        let o = sys.offset(i);
        let n = arm.dof();
        let jac = d.arms[i].jac.clone();
        let rhs = d.wt[i] * nalgebra::Vector6::from_column_slice(&nu);
        let rhs = DVector::from_column_slice(rhs.as_slice());
        let qd = jac
            .clone()
            .svd(true, true)
            .solve(&rhs, 1e-12)
            .map_err(|e| config(format!("arm {}: J⁺: {e}", i + 1)))?;
        let err = (&jac * &qd - &rhs).abs().max();
        if err > TWIST_TOLERANCE * rhs.abs().max().max(1.0) {
            return Err(config(format!(
                "arm {}: the rates {rates:?} are not a motion of the chain here (|J q̇ − Wᵀν| = {err:.3e})",
                i + 1
            )));
        }
        y[nj + o..nj + o + n].copy_from_slice(qd.as_slice());
    }
    let p = pose.translation;
    y[2 * nj..2 * nj + 3].copy_from_slice(&[p.x, p.y, p.z]);
    y[2 * nj + 3..2 * nj + 7].copy_from_slice(&rotation_to_quat(&pose.rotation));
    y[2 * nj + 7..].copy_from_slice(&nu);
    Ok(y)
}

/// Linearise `plant` about the flat plant state `y` at time `t` under the held torque `tau`
/// (the operating point's minimal state is read from `y`; see the module doc).
pub fn linearize(
    plant: &PlantKind,
    t: f64,
    y: &[f64],
    tau: &[f64],
    step: f64,
) -> Result<Linearization, SimError> {
    let mut chain = MinimalChain::new(plant, y)?;
    let x0 = chain.minimal_state(y)?;
    chain.linearize(t, &x0, tau, step)
}
