//! The controllers' reduced model of the spatial closed chain on its motion manifold (theory
//! §12): task coordinates `ξ ∈ ℝ^m`, the maps `q̇ = η ξ̇` and `ν_o = S ξ̇`, their drift terms
//! `η̇ ξ̇`, `Ṡ ξ̇`, and the reduced inertia `M̄ = ηᵀM_rη + SᵀM_oS`.
//!
//! ## Task coordinates ([`TaskChart`])
//! Two 5-DOF arms facing each other along x hold the object rigidly: each SCORBOT's tool stays in
//! the vertical plane through its base axis and points along it, so the object's x axis lies in
//! both planes, i.e. in the plane of the two bases (y = 0): `p_y = 0` and yaw = 0 on the whole
//! manifold. The four free coordinates are the paper's `(p_x, p_z, φ)` and the **roll** `ϱ` of the
//! object about its own x axis (both wrist rolls turn together), with
//! `R_o = R_y(−φ) R_x(ϱ)`, `φ = atan2(R_zx, R_xx)` (the planar angle of the trace) and
//! `ϱ = atan2(−R_yz, R_yy)`. On the manifold `ξ̇ = T ν_o` with
//! `T = [e_1ᵀ; e_3ᵀ; −e_5ᵀ; (0, 0, 0, cos φ, 0, sin φ)]` (rows of `(v, ω)`).
//! [`TaskChart::XzPitch`] keeps the first three rows (joints 1 and 5 locked: the planar chain).
//!
//! ## The maps
//! Driven joints `D` (all, or a subset when some are held by local servos and taken as fixed).
//! Stack the grasp constraints `J_{i,D} q̇_{i,D} − W_iᵀ ν_o = 0` (6k rows) and `T ν_o = ξ̇` (m
//! rows): `K z = (0, ξ̇)` with `z = (q̇_D, ν_o)`, `K = [[J_D, −Wᵀ], [0, T]]` ((6k + m) × (n_D + 6)).
//! `K` has full column rank on the manifold away from singular arms, and `(0, ξ̇)` is in its
//! range, so `z = K⁺(0, ξ̇)` with `K⁺ = (KᵀK)⁻¹Kᵀ` is exact: the columns of `η` (rows of locked
//! joints zero) and `S` are `K⁺(0, e_c)`. For the full mode (`K` square, 16 × 16) this is
//! `η_i = J_i⁺W_iᵀS` with `S` a basis of `ker A` normalised by `T S = I` (theory §12).
//! Drift: differentiating `K z = (0, ξ̇)` along the motion, `K ż + K̇ z = (0, ξ̈)`, so
//! `(η̇ v, Ṡ v) = −K⁺ K̇ K⁺(0, v)` with `K̇ z = (J̇_{i,D} z_q − Ẇ_iᵀ z_ν, Ṫ z_ν)`,
//! `Ẇ_iᵀ z_ν = (z_ω × (ω_o × ρ_i), 0)`, `Ṫ z_ν = (0, 0, 0, −ω_y(−sin φ z_ωx + cos φ z_ωz))`
//! (the `(I − KK⁺)` term of `d/dt K⁺` vanishes on consistent right-hand sides).
//!
//! ## Reduced dynamics
//! Virtual power along admissible motions (constraint wrenches do no work, `ηᵀJᵀ = SᵀW`):
//! `M̄ ξ̈ + C̄ ξ̇ + Ḡ = ηᵀ(τ − τ_d)` with `M̄ = ηᵀM_rη + SᵀM_oS`,
//! `C̄ = ηᵀ(M_rη̇ + C_rη) + Sᵀ(M_oṠ + C_oS)`, `Ḡ = ηᵀG_r + SᵀG_o`, `C_o = diag(0, [ω]×I_W)`.
//! `M̄` is symmetric positive definite and `d/dt M̄ − 2C̄` skew-symmetric.
//!
//! Requires [`arm_terms`](super::arm_terms::arm_terms) at the state (Jacobians, `J̇`, masses,
//! `W_iᵀ`). No allocation.
use crate::error::ModelError;
use crate::linalg::{cholesky_in_place, cholesky_solve_in_place};
use crate::spatial::algorithms::grasp_map::grasp_lever;
use crate::spatial::se3::{Pose, Vec3};
use crate::spatial::system::{SpatialSystem, SpatialSystemData};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Task coordinates of the object on the chain's motion manifold.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TaskChart {
    /// `(p_x, p_z, φ, ϱ)`: the paper's x–z task plus the roll about the object's x axis.
    XzPitchRoll,
    /// `(p_x, p_z, φ)`: the planar task (the roll is held by the wrist servos).
    XzPitch,
}

impl TaskChart {
    /// Number of task coordinates `m`.
    pub fn dim(&self) -> usize {
        match self {
            TaskChart::XzPitchRoll => 4,
            TaskChart::XzPitch => 3,
        }
    }

    /// `ξ(x_o)` into `out` (first `m` entries used): `(p_x, p_z, φ, ϱ)`.
    pub fn coordinates(&self, x_o: &Pose) -> [f64; 4] {
        let r = &x_o.rotation;
        let p = &x_o.translation;
        [
            p.x,
            p.z,
            r[(2, 0)].atan2(r[(0, 0)]),
            (-r[(1, 2)]).atan2(r[(1, 1)]),
        ]
    }

    /// `ξ̇ = T ν_o` (first `m` entries used).
    pub fn rates(&self, x_o: &Pose, nu_o: &[f64; 6]) -> [f64; 4] {
        let phi = x_o.rotation[(2, 0)].atan2(x_o.rotation[(0, 0)]);
        let (s, c) = phi.sin_cos();
        [nu_o[0], nu_o[2], -nu_o[4], c * nu_o[3] + s * nu_o[5]]
    }

    /// Row `r` of `T` at `φ` (6 entries, `(v, ω)`).
    fn row(&self, r: usize, phi: f64) -> [f64; 6] {
        let (s, c) = phi.sin_cos();
        match r {
            0 => [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            1 => [0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
            2 => [0.0, 0.0, 0.0, 0.0, -1.0, 0.0],
            _ => [0.0, 0.0, 0.0, c, 0.0, s],
        }
    }
}

/// Scratch and results of [`spatial_reduced_model`] (sizes from the system, the chart and the
/// driven joints).
#[derive(Clone, Debug)]
pub struct SpatialReducedData {
    /// The task coordinates.
    pub chart: TaskChart,
    /// Which joints the model drives (Σn); the others are taken as fixed.
    pub driven: Vec<bool>,
    /// `η` (Σn × m): `q̇ = η ξ̇` (rows of fixed joints zero).
    pub eta: DMatrix<f64>,
    /// `S` (6 × m): `ν_o = S ξ̇`.
    pub s: DMatrix<f64>,
    /// `M̄ = ηᵀM_rη + SᵀM_oS` (m × m).
    pub mbar: DMatrix<f64>,
    /// Object pitch angle φ at the evaluation.
    pub phi: f64,
    /// Object angular velocity ω_o at the evaluation (world).
    pub omega: Vec3,
    /// Levers `ρ_i` at the evaluation.
    pub levers: Vec<Vec3>,
    /// Index of the driven joint `c` of the compacted column set in the stacked q.
    cols: Vec<usize>,
    /// Arm of each compacted joint column.
    col_arm: Vec<usize>,
    /// Offset of each arm in the stacked joints.
    arm_offsets: Vec<usize>,
    /// `K` ((6k + m) × (n_D + 6)).
    k: DMatrix<f64>,
    /// Cholesky factor of `KᵀK`.
    ktk: DMatrix<f64>,
    /// Scratch (6k + m) and (n_D + 6).
    rhs: Vec<f64>,
    z: Vec<f64>,
    /// `M_o` (6 × 6) at the evaluation.
    mo: nalgebra::Matrix6<f64>,
}

impl SpatialReducedData {
    /// Allocate for `sys` with task chart `chart` and the driven joints `driven` (Σn).
    pub fn new(sys: &SpatialSystem, chart: TaskChart, driven: Vec<bool>) -> Self {
        let nj = sys.n_joints();
        assert_eq!(driven.len(), nj, "one driven flag per joint");
        let m = chart.dim();
        let k6 = 6 * sys.n_arms();
        let mut cols = Vec::new();
        let mut col_arm = Vec::new();
        for i in 0..sys.n_arms() {
            let o = sys.offset(i);
            for j in 0..sys.arms[i].dof() {
                if driven[o + j] {
                    cols.push(o + j);
                    col_arm.push(i);
                }
            }
        }
        let nz = cols.len() + 6;
        SpatialReducedData {
            chart,
            driven,
            eta: DMatrix::zeros(nj, m),
            s: DMatrix::zeros(6, m),
            mbar: DMatrix::zeros(m, m),
            phi: 0.0,
            omega: Vec3::zeros(),
            levers: vec![Vec3::zeros(); sys.n_arms()],
            cols,
            col_arm,
            arm_offsets: (0..sys.n_arms()).map(|i| sys.offset(i)).collect(),
            k: DMatrix::zeros(k6 + m, nz),
            ktk: DMatrix::zeros(nz, nz),
            rhs: vec![0.0; k6 + m],
            z: vec![0.0; nz],
            mo: nalgebra::Matrix6::zeros(),
        }
    }

    /// Task dimension `m`.
    pub fn dim(&self) -> usize {
        self.chart.dim()
    }

    /// `z = K⁺ rhs` (uses `self.rhs`, result in `self.z`).
    fn solve(&mut self) {
        let (rows, nz) = self.k.shape();
        let ks = self.k.as_slice();
        for c in 0..nz {
            let mut s = 0.0;
            for r in 0..rows {
                s += ks[r + rows * c] * self.rhs[r];
            }
            self.z[c] = s;
        }
        cholesky_solve_in_place(&self.ktk, nz, &mut self.z);
    }

    /// `η v` into `out` (Σn).
    pub fn eta_mul(&self, v: &[f64], out: &mut [f64]) {
        let m = self.dim();
        for (r, o) in out.iter_mut().enumerate() {
            *o = (0..m).map(|c| self.eta[(r, c)] * v[c]).sum();
        }
    }

    /// `S v` (6).
    pub fn s_mul(&self, v: &[f64]) -> [f64; 6] {
        let m = self.dim();
        std::array::from_fn(|r| (0..m).map(|c| self.s[(r, c)] * v[c]).sum())
    }

    /// The drift terms `(η̇ v, Ṡ v)` for a task velocity `v` (m) at the last evaluation:
    /// `η̇ v` into `out_q` (Σn), `Ṡ v` returned. `ws` must be the workspace the evaluation used.
    pub fn drift(&mut self, ws: &SpatialSystemData, v: &[f64], out_q: &mut [f64]) -> [f64; 6] {
        let m = self.dim();
        let k6 = 6 * ws.arms.len();
        let nd = self.cols.len();
        // z = K⁺ (0, v): the admissible motion with ξ̇ = v.
        self.rhs.iter_mut().for_each(|r| *r = 0.0);
        self.rhs[k6..k6 + m].copy_from_slice(&v[..m]);
        self.solve();
        // rhs = −K̇ z.
        let zw = Vec3::new(self.z[nd + 3], self.z[nd + 4], self.z[nd + 5]);
        self.rhs.iter_mut().for_each(|r| *r = 0.0);
        for (c, (&jq, &arm)) in self.cols.iter().zip(&self.col_arm).enumerate() {
            let d = &ws.arms[arm];
            let local = jq - self.arm_offsets[arm];
            for r in 0..6 {
                self.rhs[6 * arm + r] -= d.jac_dot[(r, local)] * self.z[c];
            }
        }
        for (i, rho) in self.levers.iter().enumerate() {
            let a = zw.cross(&self.omega.cross(rho));
            for r in 0..3 {
                self.rhs[6 * i + r] += a[r];
            }
        }
        if m == 4 {
            let (s, c) = self.phi.sin_cos();
            // Ṫ z_ν = −ω_y (−sin φ z_ωx + cos φ z_ωz) on the roll row.
            self.rhs[k6 + 3] -= -self.omega.y * (-s * zw.x + c * zw.z);
        }
        self.solve();
        out_q.iter_mut().for_each(|o| *o = 0.0);
        for (c, &jq) in self.cols.iter().enumerate() {
            out_q[jq] = self.z[c];
        }
        std::array::from_fn(|r| self.z[nd + r])
    }
}

/// Evaluate the reduced model at the object state `(x_o, ν_o)`: fills `rd.eta`, `rd.s`,
/// `rd.mbar`. `ws` must hold [`arm_terms`](super::arm_terms::arm_terms) at the state.
/// Fails when `K` loses column rank (a singular arm, or a chart that does not parametrise the
/// manifold here).
pub fn spatial_reduced_model(
    sys: &SpatialSystem,
    ws: &SpatialSystemData,
    rd: &mut SpatialReducedData,
    x_o: &Pose,
    nu_o: &[f64; 6],
) -> Result<(), ModelError> {
    let m = rd.dim();
    let k6 = 6 * sys.n_arms();
    let nd = rd.cols.len();
    let nz = nd + 6;
    rd.phi = x_o.rotation[(2, 0)].atan2(x_o.rotation[(0, 0)]);
    rd.omega = Vec3::new(nu_o[3], nu_o[4], nu_o[5]);
    for (i, g) in sys.grasps.iter().enumerate() {
        rd.levers[i] = grasp_lever(x_o, g);
    }
    rd.k.fill(0.0);
    for (c, (&jq, &arm)) in rd.cols.iter().zip(&rd.col_arm).enumerate() {
        let local = jq - sys.offset(arm);
        for r in 0..6 {
            rd.k[(6 * arm + r, c)] = ws.arms[arm].jac[(r, local)];
        }
    }
    for i in 0..sys.n_arms() {
        for r in 0..6 {
            for c in 0..6 {
                rd.k[(6 * i + r, nd + c)] = -ws.wt[i][(r, c)];
            }
        }
    }
    for r in 0..m {
        let row = rd.chart.row(r, rd.phi);
        for c in 0..6 {
            rd.k[(k6 + r, nd + c)] = row[c];
        }
    }
    // KᵀK and its Cholesky factor.
    let rows = k6 + m;
    {
        let ks = rd.k.as_slice();
        for a in 0..nz {
            for b in 0..=a {
                let mut s = 0.0;
                for r in 0..rows {
                    s += ks[r + rows * a] * ks[r + rows * b];
                }
                rd.ktk[(a, b)] = s;
                rd.ktk[(b, a)] = s;
            }
        }
    }
    cholesky_in_place(&mut rd.ktk, nz).map_err(|(row, pivot)| ModelError::NotPositiveDefinite {
        what: "reduced-model constraint matrix KᵀK (singular arm or chart)",
        row,
        pivot,
    })?;
    rd.eta.fill(0.0);
    for c in 0..m {
        rd.rhs.iter_mut().for_each(|r| *r = 0.0);
        rd.rhs[k6 + c] = 1.0;
        rd.solve();
        for (cc, &jq) in rd.cols.iter().enumerate() {
            rd.eta[(jq, c)] = rd.z[cc];
        }
        for r in 0..6 {
            rd.s[(r, c)] = rd.z[nd + r];
        }
    }
    // M̄ = ηᵀ M_r η + Sᵀ M_o S.
    let r = x_o.rotation;
    let i_w = r * sys.object.inertia * r.transpose();
    let mut mo = nalgebra::Matrix6::zeros();
    for c in 0..3 {
        mo[(c, c)] = sys.object.mass;
    }
    mo.fixed_view_mut::<3, 3>(3, 3).copy_from(&i_w);
    rd.mo = mo;
    for a in 0..m {
        for b in 0..=a {
            let mut s = 0.0;
            for i in 0..sys.n_arms() {
                let o = sys.offset(i);
                let mass = &ws.arms[i].mass;
                let n = sys.arms[i].dof();
                for p in 0..n {
                    let ep = rd.eta[(o + p, a)];
                    if ep == 0.0 {
                        continue;
                    }
                    for q in 0..n {
                        s += ep * mass[(p, q)] * rd.eta[(o + q, b)];
                    }
                }
            }
            for p in 0..6 {
                for q in 0..6 {
                    s += rd.s[(p, a)] * mo[(p, q)] * rd.s[(q, b)];
                }
            }
            rd.mbar[(a, b)] = s;
            rd.mbar[(b, a)] = s;
        }
    }
    Ok(())
}
