//! The cooperative regressor `Φ` (Σn × p) of the object-space adaptive laws (theory §6,
//! docs/theory.md §5): `Φ Λ = H` with
//! `H = M_r q̈_r + C_r(q, q̇) q̇_r + G_r + B_r(q̇_r) + JᵀW†(M_o α̇2 + G_o) + τ_d(t)`,
//! linear in the parameter vector `Λ`, which has three groups:
//!
//! 1. **physical** (per arm i, link l: mass `m_l`, inertia about the centre of mass `I_l`,
//!    reflected rotor inertia `Ge_l² I_{m,l}`; then the object's `m_o`, `I_o`), with columns
//!    - `m_l`: `J_{c,l}ᵀ(J_{c,l} q̈_r + J̇_{c,l} q̇_r) + g J_{c,l,z}ᵀ` (Slotine–Li with the
//!      Christoffel C; the centre-of-mass positions are known geometry),
//!    - `I_l`: `Σ_{j≤l} q̈_{r,j}` on rows `≤ l`, rotor: `q̈_{r,l}` on row `l`,
//!    - `m_o`: `JᵀW†(α̇2_x, α̇2_z + g, 0)`, `I_o`: `JᵀW†(0, 0, α̇2_φ)`;
//! 2. **friction** (`terms.friction`): per joint the viscous `b_j` (column `q̇_{r,j}` on row j)
//!    and the Coulomb `f_c,j` (column `tanh(q̇_{r,j}/ω_c,j)`, the plant's smooth sign with the
//!    belief's ω_c). Evaluated at `q̇_r`, not at `q̇`: the difference `B(q̇) − B(q̇_r)` meets
//!    `(q̇ − q̇_r)ᵀ(B(q̇) − B(q̇_r)) ≥ 0` (B monotone), so it only adds dissipation;
//! 3. **disturbance** (`terms.bias`, `terms.harmonics = H`): per joint a constant bias and, for
//!    `h = 1 … H`, `cos(hωt)` and `sin(hωt)` with ω the fundamental frequency of the task (the
//!    controller's own reference period, `terms.frequency`). Any T-periodic joint disturbance
//!    has such a Fourier series; the paper's `τ_d` lies exactly in it for H ≥ 2 at ω = 1.
//!
//! [`RegressorKind::Lumped`] is the paper's literal reading `Φ = I` (one lumped torque per
//! joint). Layout, names and the parameter vector of a model: [`Regressor::names`],
//! [`Regressor::parameters`].
use super::object_space::ObjectSpace;
use crate::disturbance::Disturbance;
use etcoop_model::algorithms::grasp_map::grasp_pinv_apply;
use etcoop_model::{perp, SystemModel};
use nalgebra::{DMatrix, Vector3};
use serde::{Deserialize, Serialize};

/// Regressor choice.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RegressorKind {
    /// Slotine–Li arms + object columns (physical parameters) and the optional friction and
    /// disturbance groups.
    Cooperative,
    /// `Φ = I` (one lumped torque estimate per joint, the paper's Ω = 6500 I6 reading).
    Lumped,
}

/// Which groups beyond the physical parameters the cooperative regressor has.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RegressorTerms {
    /// Viscous and Coulomb friction columns per joint.
    pub friction: bool,
    /// A constant bias per joint.
    pub bias: bool,
    /// Harmonics `h = 1 … H` of the task frequency per joint (0: none).
    pub harmonics: usize,
    /// Fundamental frequency ω of the harmonics, rad/s. Absent: the reference's own (the
    /// lemniscate's `rate`); a scenario whose reference has no period needs it when
    /// `harmonics > 0`.
    pub frequency: Option<f64>,
}

impl Default for RegressorTerms {
    fn default() -> Self {
        RegressorTerms {
            friction: true,
            bias: true,
            harmonics: 2,
            frequency: None,
        }
    }
}

/// The group of one parameter (adaptation gains and projection bounds are set per group).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Group {
    /// Link mass, kg.
    LinkMass,
    /// Link inertia about its centre of mass, kg·m².
    LinkInertia,
    /// Reflected rotor inertia Ge²·I_m, kg·m².
    RotorInertia,
    /// Object mass, kg.
    ObjectMass,
    /// Object inertia, kg·m².
    ObjectInertia,
    /// Viscous friction, N·m·s/rad.
    Viscous,
    /// Coulomb friction level, N·m.
    Coulomb,
    /// Constant joint disturbance, N·m.
    Bias,
    /// Amplitude of a cosine or sine of the task frequency, N·m.
    Harmonic,
    /// A lumped joint torque (`Φ = I`), N·m.
    Lumped,
}

/// Which equation of the prediction model a parameter enters ([`Regressor::owners`]): the rows
/// of one arm, the row of one joint, or the object's rows. Parameters of different owners that
/// share no row never couple, so the excitation memory splits into independent blocks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Owner {
    /// Physical parameter of arm `i` (its rows).
    Arm(usize),
    /// Friction or disturbance parameter of stacked joint `j` (its row).
    Joint(usize),
    /// Object parameter (the object's rows).
    Object,
}

impl Group {
    /// Part of the physical group (masses and inertias).
    pub fn is_physical(self) -> bool {
        matches!(
            self,
            Group::LinkMass
                | Group::LinkInertia
                | Group::RotorInertia
                | Group::ObjectMass
                | Group::ObjectInertia
        )
    }
}

/// The regressor: layout of Λ and the matrix Φ of the last [`Regressor::fill`].
#[derive(Clone, Debug)]
pub struct Regressor {
    kind: RegressorKind,
    terms: RegressorTerms,
    omega: f64,
    names: Vec<String>,
    groups: Vec<Group>,
    owners: Vec<Owner>,
    arm_of_joint: Vec<usize>,
    n_joints: usize,
    /// Φ (Σn × p) of the last fill.
    pub phi: DMatrix<f64>,
    buf3k: Vec<f64>,
}

impl Regressor {
    /// The layout for a belief model. `terms.frequency` must be set when `terms.harmonics > 0`
    /// (the scenario compiler fills it from the reference).
    pub fn new(kind: RegressorKind, terms: &RegressorTerms, belief: &SystemModel) -> Self {
        let nj = belief.n_joints();
        let mut names = Vec::new();
        let mut groups = Vec::new();
        let mut owners = Vec::new();
        let mut push = |n: String, g: Group, o: Owner| {
            names.push(n);
            groups.push(g);
            owners.push(o);
        };
        let joints: Vec<(usize, usize)> = belief
            .arms
            .iter()
            .enumerate()
            .flat_map(|(i, a)| (0..a.dof()).map(move |j| (i + 1, j + 1)))
            .collect();
        let mut terms = terms.clone();
        match kind {
            RegressorKind::Lumped => {
                for (g, &(i, j)) in joints.iter().enumerate() {
                    push(format!("tau{i}_{j}"), Group::Lumped, Owner::Joint(g));
                }
                terms = RegressorTerms {
                    friction: false,
                    bias: false,
                    harmonics: 0,
                    frequency: None,
                };
            }
            RegressorKind::Cooperative => {
                for (i, a) in belief.arms.iter().enumerate() {
                    let n = a.dof();
                    let o = Owner::Arm(i);
                    for l in 1..=n {
                        push(format!("m{}_{l}", i + 1), Group::LinkMass, o);
                    }
                    for l in 1..=n {
                        push(format!("I{}_{l}", i + 1), Group::LinkInertia, o);
                    }
                    for l in 1..=n {
                        push(format!("Jm{}_{l}", i + 1), Group::RotorInertia, o);
                    }
                }
                push("m_o".into(), Group::ObjectMass, Owner::Object);
                push("I_o".into(), Group::ObjectInertia, Owner::Object);
                if terms.friction {
                    for (g, &(i, j)) in joints.iter().enumerate() {
                        push(format!("b{i}_{j}"), Group::Viscous, Owner::Joint(g));
                    }
                    for (g, &(i, j)) in joints.iter().enumerate() {
                        push(format!("fc{i}_{j}"), Group::Coulomb, Owner::Joint(g));
                    }
                }
                if terms.bias {
                    for (g, &(i, j)) in joints.iter().enumerate() {
                        push(format!("bias{i}_{j}"), Group::Bias, Owner::Joint(g));
                    }
                }
                for h in 1..=terms.harmonics {
                    for (g, &(i, j)) in joints.iter().enumerate() {
                        push(format!("cos{h}_{i}_{j}"), Group::Harmonic, Owner::Joint(g));
                    }
                    for (g, &(i, j)) in joints.iter().enumerate() {
                        push(format!("sin{h}_{i}_{j}"), Group::Harmonic, Owner::Joint(g));
                    }
                }
            }
        }
        let p = names.len();
        Regressor {
            kind,
            omega: terms.frequency.unwrap_or(0.0),
            terms,
            names,
            groups,
            owners,
            arm_of_joint: joints.iter().map(|&(i, _)| i - 1).collect(),
            n_joints: nj,
            phi: DMatrix::zeros(nj, p),
            buf3k: vec![0.0; 3 * belief.n_arms()],
        }
    }

    /// Number of parameters p.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// No parameters (never: at least the lumped torques or the physical group).
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// The kind.
    pub fn kind(&self) -> RegressorKind {
        self.kind
    }

    /// Parameter names in Λ order (`m1_2` = mass of arm 1, link 2; `Jm…` rotor, `m_o`, `I_o`,
    /// `b…`/`fc…` viscous/Coulomb friction, `bias…`, `cos{h}_…`/`sin{h}_…` harmonics).
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Group of each parameter, in Λ order.
    pub fn groups(&self) -> &[Group] {
        &self.groups
    }

    /// Owner of each parameter, in Λ order.
    pub fn owners(&self) -> &[Owner] {
        &self.owners
    }

    /// The prediction rows ([`Regressor::fill_prediction`]) parameter `c` can appear in: its
    /// arm's rows, its joint's row, or the object's rows.
    pub fn prediction_rows(&self, c: usize) -> Vec<usize> {
        let nj = self.n_joints;
        match self.owners[c] {
            Owner::Arm(i) => (0..nj).filter(|&g| self.arm_of_joint[g] == i).collect(),
            Owner::Joint(g) => vec![g],
            Owner::Object => (nj..nj + 3).collect(),
        }
    }

    /// The independent blocks of the prediction model: for each block, its parameter indices
    /// (ascending) and the prediction rows that can involve them. A block is the parameters of
    /// one arm with those of its joints (that arm's rows), or the object's (rows `Σn..Σn+3`).
    /// Parameters of different blocks share no row, so `PᵀP` is block diagonal.
    pub fn prediction_blocks(&self) -> Vec<(Vec<usize>, Vec<usize>)> {
        let nj = self.n_joints;
        let n_arms = self.arm_of_joint.iter().map(|a| a + 1).max().unwrap_or(0);
        let mut blocks: Vec<(Vec<usize>, Vec<usize>)> = (0..n_arms)
            .map(|i| {
                let rows: Vec<usize> = (0..nj).filter(|&g| self.arm_of_joint[g] == i).collect();
                let params = (0..self.len())
                    .filter(|&c| match self.owners[c] {
                        Owner::Arm(a) => a == i,
                        Owner::Joint(g) => self.arm_of_joint[g] == i,
                        Owner::Object => false,
                    })
                    .collect();
                (params, rows)
            })
            .collect();
        let obj: Vec<usize> = (0..self.len())
            .filter(|&c| self.owners[c] == Owner::Object)
            .collect();
        if !obj.is_empty() {
            blocks.push((obj, (nj..nj + 3).collect()));
        }
        blocks.retain(|(p, _)| !p.is_empty());
        blocks
    }

    /// Λ of a model: its physical parameters and friction coefficients, and — for the
    /// disturbance group — the Fourier coefficients of `disturbance` at the regressor's
    /// frequency (zero where it has none, or for `None`). For a belief model this is the
    /// controller's initial estimate; for the plant with its disturbance, the true Λ (exact
    /// when the disturbance lies in the span of the columns, see
    /// [`Disturbance::fourier_coefficients`]).
    pub fn parameters(&self, model: &SystemModel, disturbance: Option<&Disturbance>) -> Vec<f64> {
        let nj = self.n_joints;
        if self.kind == RegressorKind::Lumped {
            return vec![0.0; nj];
        }
        let mut p = Vec::with_capacity(self.len());
        for a in &model.arms {
            p.extend(a.links.iter().map(|l| l.mass));
            p.extend(a.links.iter().map(|l| l.inertia));
            p.extend(a.links.iter().map(|l| l.reflected_inertia()));
        }
        p.push(model.object.mass);
        p.push(model.object.inertia);
        if self.terms.friction {
            let links = || model.arms.iter().flat_map(|a| a.links.iter());
            p.extend(links().map(|l| l.friction));
            p.extend(links().map(|l| l.coulomb));
        }
        let dofs: Vec<usize> = model.arms.iter().map(|a| a.dof()).collect();
        let coeff = disturbance
            .map(|d| d.fourier_coefficients(&dofs, self.omega, self.terms.harmonics))
            .unwrap_or_else(|| vec![vec![0.0; nj]; 1 + 2 * self.terms.harmonics]);
        if self.terms.bias {
            p.extend_from_slice(&coeff[0]);
        }
        for h in 0..self.terms.harmonics {
            p.extend_from_slice(&coeff[1 + 2 * h]);
            p.extend_from_slice(&coeff[2 + 2 * h]);
        }
        p
    }

    /// Fill Φ at time `t` for the reference joint velocity/acceleration `qd_r`, `qdd_r` and
    /// the object reference acceleration `a2` (α̇2), with the belief evaluated at the
    /// measured state in `os`.
    pub fn fill(
        &mut self,
        os: &ObjectSpace,
        t: f64,
        qd_r: &[f64],
        qdd_r: &[f64],
        a2: Vector3<f64>,
    ) {
        let mut phi = std::mem::take(&mut self.phi);
        let mut buf = std::mem::take(&mut self.buf3k);
        self.fill_into(os, t, qd_r, qdd_r, Some(a2), &mut phi, &mut buf);
        self.phi = phi;
        self.buf3k = buf;
    }

    /// The prediction regressor `P` ((Σn + 3) × p) of the measured dynamics at time `t`
    /// (docs/theory.md §5, composite law): rows `0..Σn` the arms' equation with the measured
    /// wrenches, `τ̄ − JᵀF = M_r q̈ + C_r q̇ + G_r + B_r(q̇) + τ_d` (physical arm, friction and
    /// disturbance columns at the measured `q̇` and the acceleration estimate `qdd`; the object
    /// columns zero), rows `Σn..Σn+3` the object's, `W F = M_o ẍ_o + G_o` (columns m_o, I_o).
    /// The lumped regressor has no prediction model: `out` is zero.
    #[allow(clippy::too_many_arguments)]
    pub fn fill_prediction(
        &mut self,
        os: &ObjectSpace,
        t: f64,
        qd: &[f64],
        qdd: &[f64],
        xodd: Vector3<f64>,
        out: &mut DMatrix<f64>,
    ) {
        out.fill(0.0);
        if self.kind == RegressorKind::Lumped {
            return;
        }
        let mut buf = std::mem::take(&mut self.buf3k);
        self.fill_into(os, t, qd, qdd, None, out, &mut buf);
        self.buf3k = buf;
        let nj = self.n_joints;
        let c = self.object_column();
        let g = os.belief.gravity;
        out[(nj, c)] = xodd[0];
        out[(nj + 1, c)] = xodd[1] + g;
        out[(nj + 2, c + 1)] = xodd[2];
    }

    /// Index of `m_o` (`I_o` follows).
    fn object_column(&self) -> usize {
        3 * self.n_joints
    }

    /// Rows `0..Σn` of `out`: the columns at `(v, a)` for the joints, at time `t`; the object
    /// columns at `a2` (left as they are when `None`).
    #[allow(clippy::too_many_arguments)]
    fn fill_into(
        &self,
        os: &ObjectSpace,
        t: f64,
        qd_r: &[f64],
        qdd_r: &[f64],
        a2: Option<Vector3<f64>>,
        phi: &mut DMatrix<f64>,
        buf3k: &mut [f64],
    ) {
        for r in 0..self.n_joints {
            for c in 0..phi.ncols() {
                phi[(r, c)] = 0.0;
            }
        }
        if self.kind == RegressorKind::Lumped {
            for j in 0..self.n_joints {
                phi[(j, j)] = 1.0;
            }
            return;
        }
        let belief = &os.belief;
        let g = belief.gravity;
        let mut off = 0;
        let mut col = 0;
        let k = belief.n_arms();
        for i in 0..k {
            let arm = &belief.arms[i];
            let n = arm.dof();
            let d = &os.ws.arms[i];
            for l in 0..n {
                // J_{c,l} q̈_r + J̇_{c,l} q̇_r  (2-vector) and the columns of J_{c,l}.
                let c = d.com_pos[l];
                let cv = d.com_vel[l];
                let mut acc = [0.0; 2];
                for j in 0..=l {
                    let pj = d.joint_pos[j];
                    let jc = perp([c[0] - pj[0], c[1] - pj[1]]);
                    let vj = d.joint_vel[j];
                    let jdc = perp([cv[0] - vj[0], cv[1] - vj[1]]);
                    acc[0] += jc[0] * qdd_r[off + j] + jdc[0] * qd_r[off + j];
                    acc[1] += jc[1] * qdd_r[off + j] + jdc[1] * qd_r[off + j];
                }
                for j in 0..=l {
                    let pj = d.joint_pos[j];
                    let jc = perp([c[0] - pj[0], c[1] - pj[1]]);
                    phi[(off + j, col + l)] = jc[0] * acc[0] + jc[1] * (acc[1] + g);
                }
                // I_l: Σ_{j≤l} q̈_r,j on rows ≤ l.
                let s: f64 = (0..=l).map(|j| qdd_r[off + j]).sum();
                for j in 0..=l {
                    phi[(off + j, col + n + l)] = s;
                }
                // Reflected rotor inertia.
                phi[(off + l, col + 2 * n + l)] = qdd_r[off + l];
            }
            off += n;
            col += 3 * n;
        }
        // Object columns: Jᵀ W† (α̇2_x, α̇2_z + g, 0) and Jᵀ W† (0, 0, α̇2_φ).
        if let Some(a2) = a2 {
            for (c, v) in [(col, [a2[0], a2[1] + g, 0.0]), (col + 1, [0.0, 0.0, a2[2]])] {
                grasp_pinv_apply(&os.ws.wt, v, buf3k);
                let mut o = 0;
                for i in 0..k {
                    let n = belief.arms[i].dof();
                    let d = &os.ws.arms[i];
                    for j in 0..n {
                        let mut s = 0.0;
                        for r in 0..3 {
                            s += d.jac[(r, j)] * buf3k[3 * i + r];
                        }
                        phi[(o + j, c)] = s;
                    }
                    o += n;
                }
            }
        }
        col += 2;
        let nj = self.n_joints;
        if self.terms.friction {
            let mut j = 0;
            for a in &belief.arms {
                for l in &a.links {
                    phi[(j, col + j)] = qd_r[j];
                    let w = l.coulomb_velocity.max(f64::MIN_POSITIVE);
                    phi[(j, col + nj + j)] = (qd_r[j] / w).tanh();
                    j += 1;
                }
            }
            col += 2 * nj;
        }
        if self.terms.bias {
            for j in 0..nj {
                phi[(j, col + j)] = 1.0;
            }
            col += nj;
        }
        for h in 1..=self.terms.harmonics {
            let (s, c) = (h as f64 * self.omega * t).sin_cos();
            for j in 0..nj {
                phi[(j, col + j)] = c;
                phi[(j, col + nj + j)] = s;
            }
            col += 2 * nj;
        }
    }

    /// `τ = Φ Λ̂` into `tau` (Σn) with the last Φ.
    pub fn times(&self, theta: &[f64], tau: &mut [f64]) {
        for (j, t) in tau.iter_mut().enumerate() {
            *t = (0..theta.len()).map(|c| self.phi[(j, c)] * theta[c]).sum();
        }
    }

    /// `Φᵀ w` into `out` (p) for a joint-space vector `w` (Σn).
    pub fn transpose_times(&self, w: &[f64], out: &mut [f64]) {
        for (c, o) in out.iter_mut().enumerate() {
            *o = (0..w.len()).map(|j| self.phi[(j, c)] * w[j]).sum();
        }
    }

    /// `‖Φ‖²` (Frobenius) of the last fill.
    pub fn norm_squared(&self) -> f64 {
        self.phi.norm_squared()
    }
}

/// The true Λ of a planar plant in `reg`'s layout ([`Regressor::parameters`] of the plant's
/// model and disturbance); `None` for the lumped regressor (its estimates are torques, not
/// constants) or a plant that is not planar.
pub fn planar_truth(reg: &Regressor, plant: &crate::plant_kind::PlantKind) -> Option<Vec<f64>> {
    match plant {
        crate::plant_kind::PlantKind::Planar(p) if reg.kind() == RegressorKind::Cooperative => {
            Some(reg.parameters(&p.model, Some(&p.disturbance)))
        }
        _ => None,
    }
}
