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
use super::task_space::{Estimator, InitialEstimate, TaskSpace};
use super::{Measurement, Reference};
use crate::error::SimError;
use etcoop_model::linalg::{cholesky_in_place, cholesky_solve_in_place};
use etcoop_model::spatial::algorithms::arm_terms::arm_terms;
use etcoop_model::spatial::algorithms::coriolis::coriolis_matrix;
use etcoop_model::spatial::algorithms::forward_kinematics::forward_kinematics;
use etcoop_model::spatial::algorithms::grasp_map::{
    grasp_map_apply, grasp_pinv_apply, grasp_transpose,
};
use etcoop_model::spatial::algorithms::gravity::gravity_torque;
use etcoop_model::spatial::algorithms::jacobian::tool_jacobian;
use etcoop_model::spatial::algorithms::reduced_model::{
    spatial_reduced_model, SpatialReducedData, TaskChart,
};
use etcoop_model::spatial::algorithms::regressor::{
    arm_regressor, body_parameters, inertia_basis, BODY_PARAMS, BODY_PARAM_NAMES,
};
use etcoop_model::spatial::se3::{quat_to_rotation, Pose, Vec3};
use etcoop_model::spatial::{SpatialSystem, SpatialSystemData};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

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
    /// The regulated roll `ϱ_d` of a chart with a roll coordinate, rad.
    pub roll_reference: f64,
    /// Object reference twist `ν_r = S v` of the last reference motion.
    pub nu_r: [f64; 6],
    /// `ν̇_r = S a + Ṡ v` of the last reference motion.
    pub nudot_r: [f64; 6],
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
            roll_reference: 0.0,
            nu_r: [0.0; 6],
            nudot_r: [0.0; 6],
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

impl SpatialTaskSpace {
    fn pose_of(m: &Measurement) -> Result<Pose, SimError> {
        let s = m.spatial.ok_or_else(|| {
            SimError::Config("a 3-D controller needs a spatial plant (Measurement::spatial)".into())
        })?;
        Ok(Pose::new(
            quat_to_rotation(s.quaternion),
            Vec3::new(s.position[0], s.position[1], s.position[2]),
        ))
    }
}

impl TaskSpace for SpatialTaskSpace {
    type Estimator = SpatialEstimator;

    fn dim(&self) -> usize {
        self.rd.dim()
    }

    fn n_joints(&self) -> usize {
        self.belief.n_joints()
    }

    fn n_arms(&self) -> usize {
        self.belief.n_arms()
    }

    fn arm_dof(&self, i: usize) -> usize {
        self.belief.arms[i].dof()
    }

    fn n_wrench(&self) -> usize {
        6 * self.belief.n_arms()
    }

    /// `(p_x, p_z, φ, ϱ)`: the pitch and the roll are angles.
    fn is_angle(&self, i: usize) -> bool {
        i >= 2
    }

    fn evaluate(&mut self, m: &Measurement) -> Result<(), SimError> {
        self.update(m)
    }

    fn measured(&self, _m: &Measurement, xi: &mut [f64], xi_dot: &mut [f64]) {
        let md = self.dim();
        xi[..md].copy_from_slice(&self.xi[..md]);
        xi_dot[..md].copy_from_slice(&self.xi_dot[..md]);
    }

    /// The planar reference `(p_x, p_z, φ)` and, with a roll coordinate, `ϱ_d` at rest.
    fn task_reference(&self, r: &Reference, x: &mut [f64], v: &mut [f64], a: &mut [f64]) {
        x[..3].copy_from_slice(&r.x);
        v[..3].copy_from_slice(&r.v);
        a[..3].copy_from_slice(&r.a);
        if self.dim() > 3 {
            x[3] = self.roll_reference;
            v[3] = 0.0;
            a[3] = 0.0;
        }
    }

    fn eta_mul(&self, v: &[f64], out: &mut [f64]) {
        self.rd.eta_mul(v, out);
    }

    fn eta_t_pinv_mul(&mut self, v: &[f64], out: &mut [f64]) {
        SpatialTaskSpace::eta_t_pinv_mul(self, v, out);
    }

    fn mbar_mul(&self, v: &[f64], out: &mut [f64]) {
        let w = SpatialTaskSpace::mbar_mul(self, v);
        let md = self.dim();
        out[..md].copy_from_slice(&w[..md]);
    }

    fn mbar_quadratic(&self, v: &[f64]) -> f64 {
        let w = SpatialTaskSpace::mbar_mul(self, v);
        (0..self.dim()).map(|i| v[i] * w[i]).sum::<f64>()
    }

    fn reference_motion(
        &mut self,
        _m: &Measurement,
        v: &[f64],
        a: &[f64],
        qd_r: &mut [f64],
        qdd_r: &mut [f64],
    ) {
        let (nu, nud) = SpatialTaskSpace::reference_motion(self, v, a, qd_r, qdd_r);
        self.nu_r = nu;
        self.nudot_r = nud;
    }

    fn projector(&self) -> &DMatrix<f64> {
        &self.proj
    }

    fn internal_map(&self) -> &DMatrix<f64> {
        &self.internal_map
    }

    fn internal(&self, f: &[f64], out: &mut [f64]) {
        for (r, o) in out.iter_mut().enumerate() {
            *o = (0..f.len()).map(|c| self.proj[(r, c)] * f[c]).sum();
        }
    }

    fn jt_mul(&self, v: &[f64], out: &mut [f64]) {
        SpatialTaskSpace::jt_mul(self, v, out);
    }

    fn statics(&mut self, m: &Measurement) -> Result<(), SimError> {
        let x = Self::pose_of(m)?;
        for (i, g) in self.belief.grasps.iter().enumerate() {
            self.ws.wt[i] = grasp_transpose(&x, g);
        }
        let mut off = 0;
        for (arm, d) in self.belief.arms.iter().zip(self.ws.arms.iter_mut()) {
            let n = arm.dof();
            forward_kinematics(arm, d, &m.q[off..off + n]);
            tool_jacobian(arm, d);
            gravity_torque(arm, d, self.belief.gravity);
            off += n;
        }
        self.pose = x;
        Ok(())
    }

    fn gravity_share(&mut self, out: &mut [f64]) {
        let go = self.belief.object.gravity_wrench(self.belief.gravity);
        grasp_pinv_apply(&self.ws.wt, &go, out);
    }

    fn gravity_plus_jt(&self, f: &[f64], tau: &mut [f64]) {
        let mut off = 0;
        for (i, d) in self.ws.arms.iter().enumerate() {
            let n = self.belief.arms[i].dof();
            for j in 0..n {
                let mut t = d.gravity[j];
                for r in 0..6 {
                    t += d.jac[(r, j)] * f[6 * i + r];
                }
                tau[off + j] = t;
            }
            off += n;
        }
    }

    /// The spatial arms have no closed-form inverse kinematics: the desired joint motion is
    /// taken on the motion manifold at the measured state, to first order in the task error:
    /// `q_d = q − η(ξ − ξ_d)`, `q̇_d = η ξ̇_d`, `q̈_d = η ξ̈_d + η̇ ξ̇_d` (so `q − q_d` and `q̇ − q̇_d`
    /// are the joint images of the task errors).
    fn desired_joint_motion(
        &mut self,
        m: &Measurement,
        x: &[f64],
        v: &[f64],
        a: &[f64],
        q_d: &mut [f64],
        qd_d: &mut [f64],
        qdd_d: &mut [f64],
    ) -> Result<(), SimError> {
        let md = self.dim();
        let mut dx = [0.0; 4];
        for i in 0..md {
            dx[i] = self.xi[i] - x[i];
            if TaskSpace::is_angle(self, i) {
                dx[i] = etcoop_model::wrap_angle(dx[i]);
            }
        }
        self.rd.eta_mul(&dx[..md], q_d);
        for (d, q) in q_d.iter_mut().zip(m.q) {
            *d = q - *d;
        }
        TaskSpace::reference_motion(self, m, v, a, qd_d, qdd_d);
        Ok(())
    }

    /// `W†(m̂_o v̇_d + Ĝ_o, Î_W ω̇_d + ω × Î_W ω_d)` at the desired object motion
    /// `(ν_d, ν̇_d) = (S ξ̇_d, S ξ̈_d + Ṡ ξ̇_d)`.
    fn desired_load(&mut self, _a: &[f64], out: &mut [f64]) {
        let o = &self.belief.object;
        let go = o.gravity_wrench(self.belief.gravity);
        let r = self.pose.rotation;
        let iw = r * o.inertia * r.transpose();
        let w = Vec3::new(self.twist[3], self.twist[4], self.twist[5]);
        let wd = Vec3::new(self.nu_r[3], self.nu_r[4], self.nu_r[5]);
        let wdd = Vec3::new(self.nudot_r[3], self.nudot_r[4], self.nudot_r[5]);
        let t = iw * wdd + w.cross(&(iw * wd));
        let n = &self.nudot_r;
        let wrench = [
            o.mass * n[0] + go[0],
            o.mass * n[1] + go[1],
            o.mass * n[2] + go[2],
            t.x,
            t.y,
            t.z,
        ];
        grasp_pinv_apply(&self.ws.wt, &wrench, out);
    }

    fn arm_model_torque(
        &mut self,
        i: usize,
        qd_r: &[f64],
        qdd_r: &[f64],
        f: &[f64],
        out: &mut [f64],
    ) {
        let arm = &self.belief.arms[i];
        let n = arm.dof();
        let off = self.belief.offset(i);
        let d = &mut self.ws.arms[i];
        gravity_torque(arm, d, self.belief.gravity);
        coriolis_matrix(arm, d);
        for j in 0..n {
            if !self.rd.driven[off + j] {
                out[j] = 0.0;
                continue;
            }
            let mut t = d.gravity[j] + arm.bodies[j].friction_torque(qd_r[j]);
            for c in 0..n {
                t += d.mass[(j, c)] * qdd_r[c] + d.coriolis[(j, c)] * qd_r[c];
            }
            for rr in 0..6 {
                t += d.jac[(rr, j)] * f[6 * i + rr];
            }
            out[j] = t;
        }
    }
}

/// The projected gradient law of the 3-D regressor.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpatialAdaptationParams {
    /// Γ of the arms' parameters (masses, inertias, armatures); 0 freezes them.
    pub links: f64,
    /// Γ of the object's mass; 0 freezes it.
    pub payload: f64,
    /// Γ of the object's inertia entries; 0 freezes them.
    pub payload_inertia: f64,
    /// Relative band b of the arms' parameters around the belief (`[(1 − b), (1 + b)]`).
    pub bound: f64,
    /// Upper bounds of the object's mass (kg) and inertia entries (kg·m²).
    pub payload_max: [f64; 2],
}

impl Default for SpatialAdaptationParams {
    fn default() -> Self {
        SpatialAdaptationParams {
            links: 0.0,
            payload: 3.0,
            payload_inertia: 0.0,
            bound: 0.5,
            payload_max: [20.0, 1.0],
        }
    }
}

/// The spatial regressor's projected gradient law `Λ̂̇ = Proj(−ΓΦᵀw)`: per parameter a gain
/// (`links` for the arms' bodies, `payload` for the object's mass, `payload_inertia` for its
/// inertia entries) and a box (the arms' parameters within `[(1 − b), (1 + b)]` of the belief,
/// the object's mass and principal moments in `[0, max]`, its products of inertia in
/// `[−max, max]`).
#[derive(Clone, Debug)]
pub struct SpatialEstimator {
    theta0: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    gamma: Vec<f64>,
    grad: Vec<f64>,
}

impl SpatialEstimator {
    /// For the belief in `ts`, the law `a` and the initial estimate.
    pub fn new(
        ts: &SpatialTaskSpace,
        a: &SpatialAdaptationParams,
        initial: InitialEstimate,
    ) -> Self {
        let nj = ts.belief.n_joints();
        let np = ts.n_params();
        let belief_params = ts.belief_parameters();
        let nlink = BODY_PARAMS * nj;
        let mut lo = vec![0.0; np];
        let mut hi = vec![0.0; np];
        let mut gamma = vec![0.0; np];
        for c in 0..np {
            if c < nlink {
                let (x, y) = (
                    (1.0 - a.bound) * belief_params[c],
                    (1.0 + a.bound) * belief_params[c],
                );
                lo[c] = x.min(y);
                hi[c] = x.max(y);
                gamma[c] = a.links;
            } else {
                let k = c - nlink;
                let max = if k == 0 {
                    a.payload_max[0]
                } else {
                    a.payload_max[1]
                };
                // Mass and principal moments are non-negative; products of inertia are signed.
                lo[c] = if k <= 3 { 0.0 } else { -max };
                hi[c] = max;
                gamma[c] = if k == 0 { a.payload } else { a.payload_inertia };
            }
        }
        let mut theta0 = match initial {
            InitialEstimate::Belief => belief_params,
            InitialEstimate::Zero => vec![0.0; np],
        };
        for c in 0..np {
            theta0[c] = theta0[c].clamp(lo[c], hi[c]);
        }
        debug_assert_eq!(np, nlink + OBJECT_PARAMS);
        SpatialEstimator {
            theta0,
            lo,
            hi,
            gamma,
            grad: vec![0.0; np],
        }
    }
}

impl Estimator<SpatialTaskSpace> for SpatialEstimator {
    fn theta0(&self) -> &[f64] {
        &self.theta0
    }

    fn state_len(&self) -> usize {
        0
    }

    fn fill(
        &mut self,
        ts: &mut SpatialTaskSpace,
        _m: &Measurement,
        qd_r: &[f64],
        qdd_r: &[f64],
        _a: &[f64],
    ) {
        let (nu, nud) = (ts.nu_r, ts.nudot_r);
        ts.regressor(qd_r, qdd_r, &nu, &nud);
    }

    fn times(&self, ts: &SpatialTaskSpace, theta: &[f64], tau: &mut [f64]) {
        ts.phi_times(theta, tau);
    }

    fn norm_squared(&self, ts: &SpatialTaskSpace) -> f64 {
        ts.phi.norm_squared()
    }

    fn step(
        &mut self,
        ts: &SpatialTaskSpace,
        _m: &Measurement,
        w: &[f64],
        dt: f64,
        theta: &mut [f64],
        _xs: &mut [f64],
    ) {
        if self.gamma.iter().any(|g| *g > 0.0) {
            let phi = &ts.phi;
            let nj = w.len();
            for (c, g) in self.grad.iter_mut().enumerate() {
                *g = (0..nj).map(|j| phi[(j, c)] * w[j]).sum();
            }
            for c in 0..theta.len() {
                theta[c] =
                    (theta[c] - dt * self.gamma[c] * self.grad[c]).clamp(self.lo[c], self.hi[c]);
            }
        }
    }

    fn names(&self, ts: &SpatialTaskSpace) -> Vec<String> {
        parameter_names(&ts.belief)
    }

    fn truth(
        &self,
        _ts: &SpatialTaskSpace,
        plant: &crate::plant_kind::PlantKind,
    ) -> Option<Vec<f64>> {
        use crate::plant_kind::PlantKind;
        let model = match plant {
            PlantKind::Spatial(p) => &p.model,
            PlantKind::Engine(p) => &p.exact().model,
            PlantKind::Planar(_) => return None,
        };
        let truth = system_parameters(model);
        (truth.len() == self.theta0.len()).then_some(truth)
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
