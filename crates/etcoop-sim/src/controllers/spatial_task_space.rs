//! Shared machinery of the 3-D laws (theory §12, docs/theory.md §13): the controller's belief of
//! the spatial system evaluated at the measured state — arm terms, the reduced model on the
//! motion manifold (`η`, `S`, `M̄`, drift, from
//! [`spatial_reduced_model`](etcoop_model::spatial::algorithms::reduced_model)), the internal-wrench
//! projector `P = I − W†W` (6k × 6k), the map `P J(JᵀJ)⁻¹` from a joint-torque error to the
//! internal wrench it causes, and the cooperative regressor
//! `Φ Λ = M_r q̈_r + C_r(q, q̇) q̇_r + G_r + JᵀW†(M_o ν̇_r + C_o ν_r + G_o)` with
//! `q̇_r = ηα`, `q̈_r = ηα̇ + η̇α`, `ν_r = Sα`, `ν̇_r = Sα̇ + Ṡα` (so `ηᵀΦΛ = M̄α̇ + C̄α + Ḡ`).
//!
//! Regressor layout: per arm and body the 8 parameters of
//! [`arm_regressor`](etcoop_model::spatial::algorithms::regressor) (mass, inertia tensor about the
//! centre of mass, armature), then the object's 7: `m_o` and `(I_xx, I_yy, I_zz, I_xy, I_xz,
//! I_yz)` in the object frame (`M_o = diag(m_o 1, R I_B Rᵀ)`, `C_o = diag(0, [ω]× I_W)`).
//! Rows of joints the law does not drive (held by local servos) are zero.
use super::Measurement;
use crate::error::SimError;
use etcoop_model::linalg::{cholesky_in_place, cholesky_solve_in_place};
use etcoop_model::spatial::algorithms::arm_terms::arm_terms;
use etcoop_model::spatial::algorithms::grasp_map::{grasp_map_apply, grasp_pinv_apply};
use etcoop_model::spatial::algorithms::reduced_model::{
    spatial_reduced_model, SpatialReducedData, TaskChart,
};
use etcoop_model::spatial::algorithms::regressor::{
    arm_regressor, body_parameters, inertia_basis, BODY_PARAMS, BODY_PARAM_NAMES,
};
use etcoop_model::spatial::se3::{quat_to_rotation, Pose, Vec3};
use etcoop_model::spatial::{SpatialSystem, SpatialSystemData};
use nalgebra::DMatrix;

/// Object parameters in the regressor (`m_o` and the six inertia entries).
pub const OBJECT_PARAMS: usize = 7;

/// The belief model and everything derived from it at one measured state.
#[derive(Clone, Debug)]
pub struct SpatialTaskSpace {
    /// The controller's belief of the system.
    pub belief: SpatialSystem,
    /// Scratch of the belief model (arm terms at the measured state).
    pub ws: SpatialSystemData,
    /// Reduced model: `η`, `S`, `M̄`.
    pub rd: SpatialReducedData,
    /// Measured object pose.
    pub pose: Pose,
    /// Measured object twist.
    pub twist: [f64; 6],
    /// Measured task coordinates `ξ` and rates `ξ̇` (first `m` used).
    pub xi: [f64; 4],
    /// `ξ̇ = T ν_o`.
    pub xi_dot: [f64; 4],
    /// `P = I − W†W` (6k × 6k).
    pub proj: DMatrix<f64>,
    /// `P J(JᵀJ)⁻¹` (6k × Σn): internal wrench caused by a joint-torque error.
    pub internal_map: DMatrix<f64>,
    /// Regressor Φ (Σn × p).
    pub phi: DMatrix<f64>,
    /// Cholesky factor of `ηᵀη` (m × m).
    etat_eta: DMatrix<f64>,
    buf6k: Vec<f64>,
    bufm: Vec<f64>,
    jtj: DMatrix<f64>,
    col: Vec<f64>,
}

impl SpatialTaskSpace {
    /// Set up for a belief model, a task chart and the driven joints (Σn).
    pub fn new(belief: SpatialSystem, chart: TaskChart, driven: Vec<bool>) -> Self {
        let ws = belief.data();
        let rd = SpatialReducedData::new(&belief, chart, driven);
        let nj = belief.n_joints();
        let k6 = 6 * belief.n_arms();
        let m = chart.dim();
        let p = BODY_PARAMS * nj + OBJECT_PARAMS;
        let nmax = belief.arms.iter().map(|a| a.dof()).max().unwrap_or(1);
        SpatialTaskSpace {
            ws,
            rd,
            pose: Pose::identity(),
            twist: [0.0; 6],
            xi: [0.0; 4],
            xi_dot: [0.0; 4],
            proj: DMatrix::zeros(k6, k6),
            internal_map: DMatrix::zeros(k6, nj),
            phi: DMatrix::zeros(nj, p),
            etat_eta: DMatrix::zeros(m, m),
            buf6k: vec![0.0; k6],
            bufm: vec![0.0; m],
            jtj: DMatrix::zeros(nmax, nmax),
            col: vec![0.0; nj],
            belief,
        }
    }

    /// Task dimension `m`.
    pub fn dim(&self) -> usize {
        self.rd.dim()
    }

    /// Number of regressor parameters.
    pub fn n_params(&self) -> usize {
        self.phi.ncols()
    }

    /// The belief's parameter vector Λ in the regressor's layout.
    pub fn belief_parameters(&self) -> Vec<f64> {
        system_parameters(&self.belief)
    }

    /// Evaluate the belief at the measured state.
    pub fn update(&mut self, m: &Measurement) -> Result<(), SimError> {
        let s = m.spatial.ok_or_else(|| {
            SimError::Config("a 3-D controller needs a spatial plant (Measurement::spatial)".into())
        })?;
        self.pose = Pose::new(
            quat_to_rotation(s.quaternion),
            Vec3::new(s.position[0], s.position[1], s.position[2]),
        );
        self.twist = s.twist;
        arm_terms(
            &self.belief,
            &mut self.ws,
            m.q,
            m.qd,
            &self.pose,
            &self.twist,
        );
        spatial_reduced_model(
            &self.belief,
            &self.ws,
            &mut self.rd,
            &self.pose,
            &self.twist,
        )
        .map_err(|e| SimError::Config(format!("3-D controller: {e}")))?;
        let chart = self.rd.chart;
        self.xi = chart.coordinates(&self.pose);
        self.xi_dot = chart.rates(&self.pose, &self.twist);
        // ηᵀη and its Cholesky factor.
        let md = self.dim();
        for a in 0..md {
            for b in 0..=a {
                let v: f64 = (0..self.rd.eta.nrows())
                    .map(|r| self.rd.eta[(r, a)] * self.rd.eta[(r, b)])
                    .sum();
                self.etat_eta[(a, b)] = v;
                self.etat_eta[(b, a)] = v;
            }
        }
        cholesky_in_place(&mut self.etat_eta, md)
            .map_err(|_| SimError::Config("3-D controller: ηᵀη is singular".into()))?;
        // P = I − W†W, column by column.
        let k6 = self.proj.nrows();
        for c in 0..k6 {
            self.buf6k.iter_mut().for_each(|v| *v = 0.0);
            self.buf6k[c] = 1.0;
            let w = grasp_map_apply(&self.ws.wt, &self.buf6k);
            grasp_pinv_apply(&self.ws.wt, &w, &mut self.buf6k);
            for r in 0..k6 {
                self.proj[(r, c)] = if r == c { 1.0 } else { 0.0 } - self.buf6k[r];
            }
        }
        // P J(JᵀJ)⁻¹ per arm.
        let mut off = 0;
        for i in 0..self.belief.n_arms() {
            let n = self.belief.arms[i].dof();
            let jac = &self.ws.arms[i].jac;
            for a in 0..n {
                for b in 0..n {
                    self.jtj[(a, b)] = (0..6).map(|r| jac[(r, a)] * jac[(r, b)]).sum();
                }
            }
            cholesky_in_place(&mut self.jtj, n).map_err(|_| {
                SimError::Config(format!(
                    "3-D controller: arm {} Jacobian is singular",
                    i + 1
                ))
            })?;
            for c in 0..n {
                // x = J (JᵀJ)⁻¹ e_c, then P x.
                let mut e = [0.0; 8];
                e[c] = 1.0;
                cholesky_solve_in_place(&self.jtj, n, &mut e[..n]);
                let x: [f64; 6] = std::array::from_fn(|r| (0..n).map(|j| jac[(r, j)] * e[j]).sum());
                for r in 0..k6 {
                    self.internal_map[(r, off + c)] =
                        (0..6).map(|l| self.proj[(r, 6 * i + l)] * x[l]).sum();
                }
            }
            off += n;
        }
        Ok(())
    }

    /// `η v` into `out` (Σn).
    pub fn eta_mul(&self, v: &[f64], out: &mut [f64]) {
        self.rd.eta_mul(v, out);
    }

    /// `(ηᵀ)⁺ v = η (ηᵀη)⁻¹ v` into `out` (Σn).
    pub fn eta_t_pinv_mul(&mut self, v: &[f64], out: &mut [f64]) {
        let md = self.dim();
        self.bufm[..md].copy_from_slice(&v[..md]);
        cholesky_solve_in_place(&self.etat_eta, md, &mut self.bufm);
        self.rd.eta_mul(&self.bufm, out);
    }

    /// `M̄ v` (m).
    pub fn mbar_mul(&self, v: &[f64]) -> [f64; 4] {
        let md = self.dim();
        std::array::from_fn(|r| {
            if r < md {
                (0..md).map(|c| self.rd.mbar[(r, c)] * v[c]).sum()
            } else {
                0.0
            }
        })
    }

    /// Reference motion for a task-space reference velocity `v` and acceleration `a`:
    /// `q̇_r = ηv`, `q̈_r = ηa + η̇v` (Σn each); returns `(ν_r, ν̇_r) = (Sv, Sa + Ṡv)`.
    pub fn reference_motion(
        &mut self,
        v: &[f64],
        a: &[f64],
        qd_r: &mut [f64],
        qdd_r: &mut [f64],
    ) -> ([f64; 6], [f64; 6]) {
        let sdv = self.rd.drift(&self.ws, v, qdd_r);
        let mut col = std::mem::take(&mut self.col);
        self.rd.eta_mul(a, &mut col);
        for (q, c) in qdd_r.iter_mut().zip(&col) {
            *q += c;
        }
        self.col = col;
        self.rd.eta_mul(v, qd_r);
        let nu_r = self.rd.s_mul(v);
        let sa = self.rd.s_mul(a);
        (nu_r, std::array::from_fn(|r| sa[r] + sdv[r]))
    }

    /// Fill `self.phi` at the reference motion (`q̇_r`, `q̈_r`, `ν_r`, `ν̇_r`); rows of joints
    /// the law does not drive are zero.
    pub fn regressor(&mut self, qd_r: &[f64], qdd_r: &[f64], nu_r: &[f64; 6], nudot_r: &[f64; 6]) {
        let g = self.belief.gravity;
        let k = self.belief.n_arms();
        let mut off = 0;
        for i in 0..k {
            let arm = &self.belief.arms[i];
            let n = arm.dof();
            arm_regressor(
                arm,
                &mut self.ws.arms[i],
                &qd_r[off..off + n],
                &qdd_r[off..off + n],
                g,
                &mut self.phi,
                off,
                BODY_PARAMS * off,
            );
            off += n;
        }
        // Object columns: JᵀW† w for the object wrench of each unit parameter.
        let c0 = BODY_PARAMS * self.belief.n_joints();
        let r = self.pose.rotation;
        let w = Vec3::new(self.twist[3], self.twist[4], self.twist[5]);
        let wr = Vec3::new(nu_r[3], nu_r[4], nu_r[5]);
        let wdr = Vec3::new(nudot_r[3], nudot_r[4], nudot_r[5]);
        for p in 0..OBJECT_PARAMS {
            let wrench: [f64; 6] = if p == 0 {
                [nudot_r[0], nudot_r[1], nudot_r[2] + g, 0.0, 0.0, 0.0]
            } else {
                let e = r * inertia_basis(p) * r.transpose();
                let t = e * wdr + w.cross(&(e * wr));
                [0.0, 0.0, 0.0, t.x, t.y, t.z]
            };
            grasp_pinv_apply(&self.ws.wt, &wrench, &mut self.buf6k);
            let mut o = 0;
            for i in 0..k {
                let n = self.belief.arms[i].dof();
                let jac = &self.ws.arms[i].jac;
                for j in 0..n {
                    self.phi[(o + j, c0 + p)] =
                        (0..6).map(|rr| jac[(rr, j)] * self.buf6k[6 * i + rr]).sum();
                }
                o += n;
            }
        }
        for (j, d) in self.rd.driven.iter().enumerate() {
            if !d {
                for c in 0..self.phi.ncols() {
                    self.phi[(j, c)] = 0.0;
                }
            }
        }
    }

    /// `τ = Φ Λ̂` into `tau` (Σn).
    pub fn phi_times(&self, theta: &[f64], tau: &mut [f64]) {
        for (j, t) in tau.iter_mut().enumerate() {
            *t = (0..theta.len()).map(|c| self.phi[(j, c)] * theta[c]).sum();
        }
    }

    /// `Jᵀ v` per arm for a stacked wrench `v` (6k) into `out` (Σn), zero on joints the law does
    /// not drive.
    pub fn jt_mul(&self, v: &[f64], out: &mut [f64]) {
        let mut o = 0;
        for (i, d) in self.ws.arms.iter().enumerate() {
            let n = d.jac.ncols();
            for j in 0..n {
                out[o + j] = if self.rd.driven[o + j] {
                    (0..6).map(|r| d.jac[(r, j)] * v[6 * i + r]).sum()
                } else {
                    0.0
                };
            }
            o += n;
        }
    }
}

/// Λ of a system in the regressor's layout: per arm and body `(m, I_xx, I_yy, I_zz, I_xy,
/// I_xz, I_yz, Ge² I_m)` ([`body_parameters`]), then the object's `(m, I_xx, I_yy, I_zz, I_xy,
/// I_xz, I_yz)` (inertia about its centre of mass, object frame). Of the belief: the
/// controller's initial estimate; of the plant's model: the truth.
pub fn system_parameters(system: &SpatialSystem) -> Vec<f64> {
    let mut p = Vec::new();
    for a in &system.arms {
        for b in &a.bodies {
            p.extend(body_parameters(b));
        }
    }
    let o = &system.object;
    let i = &o.inertia;
    p.extend([
        o.mass,
        i[(0, 0)],
        i[(1, 1)],
        i[(2, 2)],
        i[(0, 1)],
        i[(0, 2)],
        i[(1, 2)],
    ]);
    p
}

/// Names of [`system_parameters`]: `{p}{a}_{j}` for arm a, joint (body) j and `p` of
/// `BODY_PARAM_NAMES` (`m`, `Ixx`, …, `armature`), then `m_o`, `Ixx_o`, `Iyy_o`, `Izz_o`,
/// `Ixy_o`, `Ixz_o`, `Iyz_o`.
pub fn parameter_names(system: &SpatialSystem) -> Vec<String> {
    let mut n = Vec::new();
    for (a, arm) in system.arms.iter().enumerate() {
        for j in 0..arm.bodies.len() {
            for p in BODY_PARAM_NAMES {
                n.push(format!("{p}{}_{}", a + 1, j + 1));
            }
        }
    }
    for p in ["m", "Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz"] {
        n.push(format!("{p}_o"));
    }
    n
}
