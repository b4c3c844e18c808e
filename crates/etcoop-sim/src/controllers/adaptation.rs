//! The composite adaptation law shared by the adaptive laws (theory §6, docs/theory.md §5):
//!
//! `Λ̂̇ = Proj_Ω(−Γ Φᵀw − ρ Γ (Q Λ̂ − r))`
//!
//! - the **tracking term** `Φᵀw` with `w = η e3` (backstepping family) or `η s` (ET-AC) cancels
//!   the cross term `−(ηe3)ᵀΦΛ̃` of the Lyapunov derivative;
//! - the **prediction term** uses an excitation memory of the measured dynamics `y = P Λ`
//!   ([`Regressor::fill_prediction`]: the arms' equation `τ̄ − JᵀF` with the measured wrist
//!   wrenches and the torque the actuator holds, and the object's `W F`):
//!   `Q̇ = −λ_m Q + PᵀP`, `ṙ = −λ_m r + Pᵀy`, so `QΛ̂ − r = −QΛ̃` whenever `y = PΛ`. It adds
//!   `−ρΛ̃ᵀQΛ̃ ≤ 0` to `V̇_Λ` (`V_Λ = V + ½Λ̃ᵀΓ⁻¹Λ̃`) and makes Λ̂ converge in every direction the
//!   last ~1/λ_m seconds have excited, with rates set by ρΓQ rather than by the closed loop;
//! - `Γ = gain · diag(γ_group)`; `Proj_Ω` clamps each parameter to a box of physically
//!   admissible values that contains the true Λ: with a diagonal Γ that is the Γ⁻¹-weighted
//!   projection, so `Λ̃ᵀΓ⁻¹(Proj(y) − y) ≤ 0`.
//!
//! Sampled at dt: the tracking term is an explicit Euler step; the prediction term an implicit
//! one, `(I + dtρ Γ^{1/2}QΓ^{1/2}) Γ^{-1/2}Δ = −dtρ Γ^{1/2}(QΛ̂ − r)`, whose matrix is SPD and
//! commutes with the quadratic form, so the term still only dissipates and the step is stable for
//! any ρ. The accelerations in `P` are backward differences of the sampled velocities. `PᵀP` is
//! block diagonal ([`Regressor::prediction_blocks`]: one block per arm with its joints, one for
//! the object), so `Q` is stored and solved per block. `Q`, `r` and the previous velocities are
//! part of the controller state ([`Adaptation::state_len`]).
//!
//! The box per group ([`Group`]): link masses, inertias and rotor inertias in
//! `[(1 − b), (1 + b)] ×` belief; the object's mass and inertia in `[0, payload_max]`; friction
//! in `[0, friction_max]`; bias and harmonic amplitudes in `[−disturbance_max,
//! disturbance_max]`; lumped torques in `[−b, b]`.
use super::object_space::ObjectSpace;
use super::regressor::{Group, Regressor, RegressorKind};
use super::Measurement;
use etcoop_model::algorithms::grasp_map::grasp_map_apply;
use etcoop_model::linalg::{cholesky_in_place, cholesky_solve_in_place};
use nalgebra::{DMatrix, Vector3};
use serde::{Deserialize, Serialize};

/// Gains and bounds of the adaptation law.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AdaptationParams {
    /// Master gain: `Γ = gain · diag(γ_group)`. 0 freezes every estimate at `Λ̂(0)`.
    pub gain: f64,
    /// γ of the physical group (link and object masses and inertias).
    pub physical: f64,
    /// γ of the friction group.
    pub friction: f64,
    /// γ of the disturbance group (bias and harmonics).
    pub disturbance: f64,
    /// ρ: weight of the prediction term (0: the plain tracking-error gradient law).
    pub prediction: f64,
    /// Forgetting rate λ_m of the excitation memory, 1/s (> 0).
    pub memory: f64,
    /// Relative band b of the link parameters around the belief (`[(1 − b), (1 + b)]`); the
    /// absolute band `[−b, b]` of the lumped regressor.
    pub bound: f64,
    /// Upper bounds of the object's mass (kg) and inertia (kg·m²) estimates.
    pub payload_max: [f64; 2],
    /// Upper bounds of the viscous (N·m·s/rad) and Coulomb (N·m) friction estimates.
    pub friction_max: [f64; 2],
    /// Bound of the bias and harmonic amplitudes, N·m.
    pub disturbance_max: f64,
}

impl Default for AdaptationParams {
    fn default() -> Self {
        AdaptationParams {
            gain: 1.0,
            physical: 0.5,
            friction: 1.0,
            disturbance: 1.0,
            prediction: 1000.0,
            memory: 0.2,
            bound: 1.0,
            payload_max: [20.0, 2.0],
            friction_max: [5.0, 5.0],
            disturbance_max: 10.0,
        }
    }
}

/// One independent block of the excitation memory: its parameters, rows and scratch.
#[derive(Clone, Debug)]
struct Block {
    params: Vec<usize>,
    /// The pairs `(ia, ib)`, `ia ≤ ib` (block-local), whose parameters share a row, with the
    /// shared rows: the only entries of `PᵀP` that can be non-zero.
    pairs: Vec<(usize, usize, Vec<usize>)>,
    /// Rows of each block parameter.
    rows_of: Vec<Vec<usize>>,
    a: DMatrix<f64>,
    u: Vec<f64>,
}

/// The law for one regressor layout: per-parameter gain and box, the prediction's blocks and
/// scratch.
#[derive(Clone, Debug)]
pub struct Adaptation {
    gamma: Vec<f64>,
    gamma_sqrt: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    rho: f64,
    memory: f64,
    nj: usize,
    blocks: Vec<Block>,
    grad: Vec<f64>,
    step_p: Vec<f64>,
    pred: DMatrix<f64>,
    y: Vec<f64>,
    qdd: Vec<f64>,
}

impl Adaptation {
    /// Gains and box for `reg` around the belief parameters `belief` (Λ in `reg`'s layout),
    /// for a system with `nj` joints.
    pub fn new(p: &AdaptationParams, reg: &Regressor, belief: &[f64], nj: usize) -> Self {
        let n = reg.len();
        let mut gamma = vec![0.0; n];
        let mut lo = vec![0.0; n];
        let mut hi = vec![0.0; n];
        for (c, g) in reg.groups().iter().enumerate() {
            let b = belief[c].abs();
            let (gr, l, h) = match g {
                Group::LinkMass | Group::LinkInertia | Group::RotorInertia => {
                    (p.physical, (1.0 - p.bound) * b, (1.0 + p.bound) * b)
                }
                Group::ObjectMass => (p.physical, 0.0, p.payload_max[0]),
                Group::ObjectInertia => (p.physical, 0.0, p.payload_max[1]),
                Group::Viscous => (p.friction, 0.0, p.friction_max[0]),
                Group::Coulomb => (p.friction, 0.0, p.friction_max[1]),
                Group::Bias | Group::Harmonic => {
                    (p.disturbance, -p.disturbance_max, p.disturbance_max)
                }
                Group::Lumped => (1.0, -p.bound, p.bound),
            };
            gamma[c] = p.gain * gr;
            lo[c] = l;
            hi[c] = h;
        }
        // The lumped regressor has no prediction model.
        let rho = if reg.kind() == RegressorKind::Lumped || p.memory <= 0.0 {
            0.0
        } else {
            p.prediction
        };
        let blocks = if rho > 0.0 {
            reg.prediction_blocks()
                .into_iter()
                .map(|(params, _rows)| {
                    let rows_of: Vec<Vec<usize>> =
                        params.iter().map(|&c| reg.prediction_rows(c)).collect();
                    let mut pairs = Vec::new();
                    for ia in 0..params.len() {
                        for ib in ia..params.len() {
                            let shared: Vec<usize> = rows_of[ia]
                                .iter()
                                .copied()
                                .filter(|r| rows_of[ib].contains(r))
                                .collect();
                            if !shared.is_empty() {
                                pairs.push((ia, ib, shared));
                            }
                        }
                    }
                    Block {
                        a: DMatrix::zeros(params.len(), params.len()),
                        u: vec![0.0; params.len()],
                        params,
                        pairs,
                        rows_of,
                    }
                })
                .collect()
        } else {
            Vec::new()
        };
        let gamma_sqrt = gamma.iter().map(|g: &f64| g.max(0.0).sqrt()).collect();
        Adaptation {
            gamma,
            gamma_sqrt,
            lo,
            hi,
            rho,
            memory: p.memory,
            nj,
            blocks,
            grad: vec![0.0; n],
            step_p: vec![0.0; n],
            pred: DMatrix::zeros(nj + 3, n),
            y: vec![0.0; nj + 3],
            qdd: vec![0.0; nj],
        }
    }

    /// Γ (diagonal), per parameter.
    pub fn gamma(&self) -> &[f64] {
        &self.gamma
    }

    /// ρ of the prediction term (0 when it is off).
    pub fn rho(&self) -> f64 {
        self.rho
    }

    /// The box: lower and upper bounds per parameter.
    pub fn bounds(&self) -> (&[f64], &[f64]) {
        (&self.lo, &self.hi)
    }

    /// Whether any gain is positive (otherwise [`Adaptation::step`] is a no-op).
    pub fn active(&self) -> bool {
        self.gamma.iter().any(|g| *g > 0.0)
    }

    /// Length of the law's own state: the previous joint and object velocities (Σn + 3), a flag
    /// that they are set (1), and per block of the excitation memory `Q_b` (n_b², row-major)
    /// and `r_b` (n_b); 0 without the prediction term.
    pub fn state_len(&self) -> usize {
        if self.rho > 0.0 {
            self.nj
                + 4
                + self
                    .blocks
                    .iter()
                    .map(|b| b.params.len() * (b.params.len() + 1))
                    .sum::<usize>()
        } else {
            0
        }
    }

    /// Clamp `theta` into the box (the initial estimate must lie in Ω for the proof).
    pub fn project(&self, theta: &mut [f64]) {
        for c in 0..theta.len() {
            theta[c] = theta[c].clamp(self.lo[c], self.hi[c]);
        }
    }

    /// One step `Λ̂ ← Proj(Λ̂ − dt ΓΦᵀw + Δ_p)` with the regressor's last Φ, the joint-space
    /// error direction `w` (Σn), the measurement `m` (its applied torque and wrenches feed the
    /// prediction) and the law's state `xs` ([`Adaptation::state_len`]); `Δ_p` is the implicit
    /// step of the prediction term.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        reg: &mut Regressor,
        os: &ObjectSpace,
        m: &Measurement,
        w: &[f64],
        dt: f64,
        theta: &mut [f64],
        xs: &mut [f64],
    ) {
        if !self.active() {
            return;
        }
        reg.transpose_times(w, &mut self.grad);
        let predict = self.prediction(reg, os, m, dt, theta, xs);
        for c in 0..theta.len() {
            let dp = if predict { self.step_p[c] } else { 0.0 };
            theta[c] =
                (theta[c] - dt * self.gamma[c] * self.grad[c] + dp).clamp(self.lo[c], self.hi[c]);
        }
    }

    /// Update the excitation memory with this sample and put the implicit prediction step
    /// `Δ_p` into `step_p`. False when there is no prediction this step (no ρ, no applied torque
    /// reported, the first sample, or a failed factorisation).
    fn prediction(
        &mut self,
        reg: &mut Regressor,
        os: &ObjectSpace,
        m: &Measurement,
        dt: f64,
        theta: &[f64],
        xs: &mut [f64],
    ) -> bool {
        let nj = self.nj;
        if self.rho <= 0.0 || m.tau_applied.len() != nj || xs.is_empty() {
            return false;
        }
        let (prev, rest) = xs.split_at_mut(nj + 3);
        let (flag, mem) = rest.split_at_mut(1);
        let valid = flag[0] > 0.5;
        let mut ok = valid;
        if valid {
            for j in 0..nj {
                self.qdd[j] = (m.qd[j] - prev[j]) / dt;
            }
            let xodd = Vector3::new(
                (m.xod[0] - prev[nj]) / dt,
                (m.xod[1] - prev[nj + 1]) / dt,
                (m.xod[2] - prev[nj + 2]) / dt,
            );
            reg.fill_prediction(os, m.t, m.qd, &self.qdd, xodd, &mut self.pred);
            // y = [τ̄ − JᵀF; W F].
            os.jt_mul(m.wrench, &mut self.y[..nj]);
            for j in 0..nj {
                self.y[j] = m.tau_applied[j] - self.y[j];
            }
            let wf = grasp_map_apply(&os.ws.wt, m.wrench);
            self.y[nj..].copy_from_slice(&wf);
            let f = (-self.memory * dt).exp();
            let k = dt * self.rho;
            let mut off = 0;
            for b in &mut self.blocks {
                let n = b.params.len();
                let (q, rest) = mem[off..].split_at_mut(n * n);
                let r = &mut rest[..n];
                off += n * (n + 1);
                // Q_b ← f Q_b + dt Σ_rows P_rᵀP_r, r_b ← f r_b + dt Σ_rows P_rᵀ y_r (only the
                // entries whose parameters share a row can change).
                let nr = self.pred.nrows();
                let pm = self.pred.as_slice();
                q.iter_mut().for_each(|v| *v *= f);
                for (ia, ib, rows) in &b.pairs {
                    let (ca, cb) = (b.params[*ia], b.params[*ib]);
                    let v: f64 = rows
                        .iter()
                        .map(|&row| pm[ca * nr + row] * pm[cb * nr + row])
                        .sum();
                    q[ia * n + ib] += dt * v;
                    if ia != ib {
                        q[ib * n + ia] += dt * v;
                    }
                }
                for (ia, &ca) in b.params.iter().enumerate() {
                    let v: f64 = b.rows_of[ia]
                        .iter()
                        .map(|&row| pm[ca * nr + row] * self.y[row])
                        .sum();
                    r[ia] = f * r[ia] + dt * v;
                }
                // (I + dtρ Γ^{1/2} Q Γ^{1/2}) u = −dtρ Γ^{1/2}(Q θ − r), Δ = Γ^{1/2} u.
                for (ia, &ca) in b.params.iter().enumerate() {
                    let ga = self.gamma_sqrt[ca];
                    let row = &q[ia * n..(ia + 1) * n];
                    let qt: f64 = row
                        .iter()
                        .zip(&b.params)
                        .map(|(qv, &cb)| qv * theta[cb])
                        .sum();
                    b.u[ia] = -k * ga * (qt - r[ia]);
                    for (ib, &cb) in b.params.iter().enumerate().take(ia + 1) {
                        let v = k * ga * self.gamma_sqrt[cb] * row[ib]
                            + if ia == ib { 1.0 } else { 0.0 };
                        b.a[(ia, ib)] = v;
                        b.a[(ib, ia)] = v;
                    }
                }
                if cholesky_in_place(&mut b.a, n).is_ok() {
                    cholesky_solve_in_place(&b.a, n, &mut b.u);
                    for (ia, &ca) in b.params.iter().enumerate() {
                        self.step_p[ca] = self.gamma_sqrt[ca] * b.u[ia];
                    }
                } else {
                    ok = false;
                }
            }
        }
        prev[..nj].copy_from_slice(m.qd);
        prev[nj..].copy_from_slice(&m.xod);
        flag[0] = 1.0;
        ok
    }
}
