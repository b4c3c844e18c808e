//! The shared object-space machinery of the model-based controllers (theory §5–7, §9): the
//! controller's belief model evaluated at the measured state (`J`, `M_r`, `C_r`, `G_r`, `W`,
//! `W†`), the map `η = J^{-1}Wᵀ` (exact or singularity-robust inverse), the products with `η`,
//! `(ηᵀ)⁺ = η(ηᵀη)⁻¹` and `η̇`, the reference joint motion `q̇_r = ηv`, `q̈_r = ηa + η̇v`, the
//! internal-force projector `I − W†W`, and the null-space force loop.
//!
//! ## Interface
//! - [`ObjectSpace::begin`]: the common prologue of every object-space law: check that the run
//!   has a reference and evaluate the belief at the measurement;
//! - dimensions: Σn joints, `m = 3` object coordinates, `3k` stacked wrenches; the task-space
//!   helpers take and return `m`-vectors (`Vector3` in the plane), the joint-space ones `Σn`
//!   slices. The laws written once for every system reach it through
//!   [`TaskSpace`] (implemented in `planar_task_space.rs`).
//!
//! ## Force loop (theory §6; on any [`TaskSpace`], wrenches `3k` or `6k`)
//! `e_F = F_Id − F_I`, `ż_F = e_F`, `τ_f = Jᵀ(I − W†W)(F_Id + k_fp e_F + k_fi z_F)`; since
//! `ηᵀτ_f = W(I − W†W)(·) = 0` it does not act on the object motion.
use super::task_space::TaskSpace;
use super::{Measurement, Reference, TriggerSignals};
use etcoop_model::algorithms::arm_terms::arm_terms;
use etcoop_model::algorithms::coriolis::coriolis_matrix;
use etcoop_model::algorithms::grasp_map::{grasp_map_apply, grasp_pinv_apply};
use etcoop_model::algorithms::reduced_model::{reduced_model, ReducedData};
use etcoop_model::algorithms::sr_inverse::SrInverse;
use etcoop_model::{SystemData, SystemModel};
use nalgebra::{DMatrix, Matrix3, Vector3};

use crate::error::SimError;

/// An object-space vector (`m = 3` in the plane) from an array.
pub fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

/// The belief model and everything derived from it at one measured state.
#[derive(Clone, Debug)]
pub struct ObjectSpace {
    /// The controller's belief of the system.
    pub belief: SystemModel,
    /// Scratch of the belief model.
    pub ws: SystemData,
    /// η, W†, J⁻¹, M̄, …
    pub rd: ReducedData,
    /// Singularity-robust inverse (None: exact inverse).
    pub sr: Option<SrInverse>,
    /// `(ηᵀη)⁻¹`.
    pub etat_eta_inv: Matrix3<f64>,
    /// Internal-force projector `(I − W†W)` (3k × 3k).
    pub proj: DMatrix<f64>,
    /// `(I − W†W)J⁻ᵀ` (3k × Σn).
    pub internal_map: DMatrix<f64>,
    /// Belief scratch evaluated at the desired configuration q_d (ET-SMC).
    pub(super) wsd: SystemData,
    buf: Vec<f64>,
    pub(super) buf2: Vec<f64>,
    buf3k: Vec<f64>,
}

impl ObjectSpace {
    /// Set up for a belief model.
    pub fn new(belief: SystemModel, sr: Option<SrInverse>) -> Self {
        let ws = belief.data();
        let rd = ReducedData::new(&belief);
        let nj = belief.n_joints();
        let k = belief.n_arms();
        ObjectSpace {
            ws,
            rd,
            sr,
            etat_eta_inv: Matrix3::identity(),
            proj: DMatrix::zeros(3 * k, 3 * k),
            internal_map: DMatrix::zeros(3 * k, nj),
            wsd: belief.data(),
            buf: vec![0.0; nj],
            buf2: vec![0.0; nj],
            buf3k: vec![0.0; 3 * k],
            belief,
        }
    }

    /// Total joints Σn.
    pub fn n_joints(&self) -> usize {
        self.belief.n_joints()
    }

    /// Stacked wrench length `3k`.
    pub fn n_wrench(&self) -> usize {
        3 * self.belief.n_arms()
    }

    /// The common prologue of the object-space laws: the reference (an error naming `law` if
    /// the scenario has none) and the belief evaluated at the measurement ([`Self::update`]).
    pub fn begin(
        &mut self,
        law: &str,
        m: &Measurement,
        r: Option<&Reference>,
    ) -> Result<Reference, SimError> {
        let r = *super::required_reference(r, || law.to_string())?;
        self.update(m.q, m.qd, m.xo, m.xod)?;
        Ok(r)
    }

    /// Evaluate the belief at the measured state: arm terms, Christoffel C, η, W†, projector.
    pub fn update(
        &mut self,
        q: &[f64],
        qd: &[f64],
        xo: [f64; 3],
        xod: [f64; 3],
    ) -> Result<(), SimError> {
        arm_terms(&self.belief, &mut self.ws, q, qd, xo, xod);
        for (a, d) in self.belief.arms.iter().zip(self.ws.arms.iter_mut()) {
            coriolis_matrix(a, d);
        }
        reduced_model(&self.belief, &self.ws, &mut self.rd, xod, self.sr.as_ref())?;
        let eta = &self.rd.eta;
        let mut ete = Matrix3::zeros();
        for r in 0..eta.nrows() {
            for a in 0..3 {
                for b in 0..3 {
                    ete[(a, b)] += eta[(r, a)] * eta[(r, b)];
                }
            }
        }
        self.etat_eta_inv = ete
            .try_inverse()
            .ok_or_else(|| SimError::Config("ηᵀη is singular".into()))?;
        // Projector I − W†W, column by column.
        let k3 = self.proj.nrows();
        for c in 0..k3 {
            self.buf3k.iter_mut().for_each(|v| *v = 0.0);
            self.buf3k[c] = 1.0;
            let w = grasp_map_apply(&self.ws.wt, &self.buf3k);
            let mut col = std::mem::take(&mut self.buf3k);
            grasp_pinv_apply(&self.ws.wt, w, &mut col);
            for r in 0..k3 {
                self.proj[(r, c)] = if r == c { 1.0 } else { 0.0 } - col[r];
            }
            self.buf3k = col;
        }
        // (I − W†W) J⁻ᵀ: block column of arm i uses J_i⁻ᵀ.
        let mut off = 0;
        for (i, a) in self.belief.arms.iter().enumerate() {
            let n = a.dof();
            let jit = self.rd.j_inv[i].transpose();
            for r in 0..k3 {
                for c in 0..n {
                    let mut s = 0.0;
                    for l in 0..3 {
                        s += self.proj[(r, 3 * i + l)] * jit[(l, c)];
                    }
                    self.internal_map[(r, off + c)] = s;
                }
            }
            off += n;
        }
        Ok(())
    }

    /// `η v` into `out` (Σn).
    pub fn eta_mul(&self, v: Vector3<f64>, out: &mut [f64]) {
        for (r, o) in out.iter_mut().enumerate() {
            *o = self.rd.eta[(r, 0)] * v[0]
                + self.rd.eta[(r, 1)] * v[1]
                + self.rd.eta[(r, 2)] * v[2];
        }
    }

    /// `ηᵀ w` for a joint-space vector `w` (Σn): the object-space wrench it produces.
    pub fn eta_t_mul(&self, w: &[f64]) -> Vector3<f64> {
        let mut v = Vector3::zeros();
        for (r, x) in w.iter().enumerate() {
            for a in 0..3 {
                v[a] += self.rd.eta[(r, a)] * x;
            }
        }
        v
    }

    /// `(ηᵀ)⁺ v = η (ηᵀη)⁻¹ v` into `out` (Σn).
    pub fn eta_t_pinv_mul(&self, v: Vector3<f64>, out: &mut [f64]) {
        self.eta_mul(self.etat_eta_inv * v, out);
    }

    /// `η̇ v = J⁻¹(Ẇᵀ v − J̇ η v)` into `out` (Σn).
    pub fn eta_dot_mul(&mut self, v: Vector3<f64>, xod: [f64; 3], out: &mut [f64]) {
        let mut ev = std::mem::take(&mut self.buf);
        self.eta_mul(v, &mut ev);
        let mut off = 0;
        for i in 0..self.belief.n_arms() {
            let n = self.belief.arms[i].dof();
            let d = &self.ws.arms[i];
            // ρ from W_iᵀ: [0][2] = −ρ_z, [1][2] = ρ_x. Ẇ_iᵀ v = (−φ̇ ρ_x v_φ, −φ̇ ρ_z v_φ, 0).
            let rho = [self.ws.wt[i][1][2], -self.ws.wt[i][0][2]];
            let wv = Vector3::new(-xod[2] * rho[0] * v[2], -xod[2] * rho[1] * v[2], 0.0);
            let mut jd = Vector3::zeros();
            for r in 0..3 {
                for c in 0..n {
                    jd[r] += d.jac_dot[(r, c)] * ev[off + c];
                }
            }
            let x = self.rd.j_inv[i] * (wv - jd);
            for r in 0..n.min(3) {
                out[off + r] = x[r];
            }
            off += n;
        }
        self.buf = ev;
    }

    /// Reference joint motion for an object-space reference velocity `v` and acceleration `a`:
    /// `q̇_r = η v`, `q̈_r = η a + η̇ v` (`tmp`: Σn scratch).
    pub fn reference_motion(
        &mut self,
        v: Vector3<f64>,
        a: Vector3<f64>,
        xod: [f64; 3],
        qd_r: &mut [f64],
        qdd_r: &mut [f64],
        tmp: &mut [f64],
    ) {
        self.eta_mul(v, qd_r);
        self.eta_mul(a, qdd_r);
        self.eta_dot_mul(v, xod, tmp);
        for (q, t) in qdd_r.iter_mut().zip(tmp.iter()) {
            *q += t;
        }
    }

    /// `Jᵀ v` per arm for a stacked wrench `v` (3k) into `out` (Σn).
    pub fn jt_mul(&self, v: &[f64], out: &mut [f64]) {
        let mut o = 0;
        for (i, d) in self.ws.arms.iter().enumerate() {
            let n = d.jac.ncols();
            for j in 0..n {
                out[o + j] = (0..3).map(|r| d.jac[(r, j)] * v[3 * i + r]).sum();
            }
            o += n;
        }
    }

    /// Measured internal wrench `F_I = (I − W†W) F` into `out`.
    pub fn internal(&self, f: &[f64], out: &mut [f64]) {
        for (r, o) in out.iter_mut().enumerate() {
            *o = (0..f.len()).map(|c| self.proj[(r, c)] * f[c]).sum();
        }
    }
}

/// Parameters of the null-space PI force loop.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ForceLoopParams {
    /// Proportional gain k_fp.
    pub kfp: f64,
    /// Integral gain k_fi, 1/s.
    pub kfi: f64,
    /// Desired internal wrench F_Id (3k; empty = zero).
    pub desired: Vec<f64>,
    /// Switch the loop off.
    pub enabled: bool,
}

impl Default for ForceLoopParams {
    fn default() -> Self {
        ForceLoopParams {
            kfp: 0.1,
            kfi: 20.0,
            desired: Vec::new(),
            enabled: true,
        }
    }
}

/// The force loop with its scratch memory.
#[derive(Clone, Debug)]
pub struct ForceLoop {
    /// Gains.
    pub p: ForceLoopParams,
    s3k: Vec<f64>,
    s3k2: Vec<f64>,
    /// τ_f of the last update (Σn).
    pub tau_f: Vec<f64>,
}

impl ForceLoop {
    /// For a system with `nj` joints and `k3` wrench components (`3k` planar, `6k` spatial).
    pub fn new(p: ForceLoopParams, nj: usize, k3: usize) -> Self {
        ForceLoop {
            p,
            s3k: vec![0.0; k3],
            s3k2: vec![0.0; k3],
            tau_f: vec![0.0; nj],
        }
    }

    /// Given the measured F, compute τ_f, add it to `tau` (Σn), advance z_F (the loop's slice of
    /// the controller state, 3k) by dt, and refresh the trigger signals' internal map and
    /// `‖e_F‖`.
    pub fn apply<T: TaskSpace>(
        &mut self,
        os: &T,
        f_meas: &[f64],
        z: &mut [f64],
        dt: f64,
        tau: &mut [f64],
        sig: &mut TriggerSignals,
    ) {
        let k3 = f_meas.len();
        os.internal(f_meas, &mut self.s3k);
        let mut ef2 = 0.0;
        for r in 0..k3 {
            let fid = self.p.desired.get(r).copied().unwrap_or(0.0);
            let ef = fid - self.s3k[r];
            ef2 += ef * ef;
            self.s3k[r] = fid + self.p.kfp * ef + self.p.kfi * z[r];
            z[r] += dt * ef;
        }
        if self.p.enabled {
            let proj = os.projector();
            for r in 0..k3 {
                self.s3k2[r] = (0..k3).map(|c| proj[(r, c)] * self.s3k[c]).sum();
            }
            os.jt_mul(&self.s3k2, &mut self.tau_f);
        } else {
            self.tau_f.iter_mut().for_each(|v| *v = 0.0);
        }
        for (t, f) in tau.iter_mut().zip(&self.tau_f) {
            *t += f;
        }
        sig.internal_force_error = ef2.sqrt();
        sig.internal_map.copy_from(os.internal_map());
    }
}
