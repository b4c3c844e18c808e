//! Shared object-space machinery of the backstepping family (theory §5–7, §9): the controller's
//! belief model evaluated at the measured state (`J`, `M_r`, `C_r`, `G_r`, `W`, `W†`), the map
//! `η = J^{-1}Wᵀ` with the exact or singularity-robust inverse, the cooperative regressor
//! `Φ(q, q̇, q̇_r, q̈_r, α̇2)` such that `Φ Λ = M_r q̈_r + C_r(q, q̇) q̇_r + G_r + JᵀW†(M_o α̇2 + G_o)`,
//! and the null-space force loop.
//!
//! ## Regressor (linear in the physical parameters)
//! Parameters per arm `i` and link `l`: `m_l` (mass), `I_l` (inertia about the centre of mass),
//! `Ge_l² I_{m,l}` (reflected rotor inertia); then the object's `m_o`, `I_o`. With the centre-of-mass positions
//! known (geometry is not uncertain here), the columns are
//! - `m_l`: `J_{c,l}ᵀ(J_{c,l} q̈_r + J̇_{c,l} q̇_r) + g J_{c,l,z}ᵀ` (Slotine–Li with the Christoffel C);
//! - `I_l`: `J_ωᵀ J_ω q̈_r`, i.e. `Σ_{j≤l} q̈_{r,j}` on rows `≤ l`;
//! - `Ge_l² I_{m,l}` (reflected rotor inertia, the parameter itself so that the columns are of
//!   the same scale as the others): `q̈_{r,l}` on row `l`;
//! - `m_o`: `JᵀW†(α̇2_x, α̇2_z + g, 0)`, `I_o`: `JᵀW†(0, 0, α̇2_φ)`.
//!
//! ## Force loop (theory §6)
//! `e_F = F_Id − F_I`, `ż_F = e_F`, `τ_f = Jᵀ(I − W†W)(F_Id + k_fp e_F + k_fi z_F)`; since
//! `ηᵀτ_f = W(I − W†W)(·) = 0` it does not act on the object motion.
use etcoop_model::algorithms::arm_terms::arm_terms;
use etcoop_model::algorithms::coriolis::coriolis_matrix;
use etcoop_model::algorithms::grasp_map::{grasp_map_apply, grasp_pinv_apply};
use etcoop_model::algorithms::reduced_model::{reduced_model, ReducedData};
use etcoop_model::algorithms::sr_inverse::SrInverse;
use etcoop_model::{perp, SystemData, SystemModel};
use nalgebra::{DMatrix, Matrix3, Vector3};

use crate::error::SimError;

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
    /// Number of regressor columns.
    pub n_params: usize,
    /// Regressor Φ (Σn × p).
    pub phi: DMatrix<f64>,
    /// Scratch Σn.
    buf: Vec<f64>,
    buf3k: Vec<f64>,
}

impl ObjectSpace {
    /// Set up for a belief model.
    pub fn new(belief: SystemModel, sr: Option<SrInverse>) -> Self {
        let ws = belief.data();
        let rd = ReducedData::new(&belief);
        let nj = belief.n_joints();
        let k = belief.n_arms();
        let n_params = belief.arms.iter().map(|a| 3 * a.dof()).sum::<usize>() + 2;
        ObjectSpace {
            ws,
            rd,
            sr,
            etat_eta_inv: Matrix3::identity(),
            proj: DMatrix::zeros(3 * k, 3 * k),
            internal_map: DMatrix::zeros(3 * k, nj),
            n_params,
            phi: DMatrix::zeros(nj, n_params),
            buf: vec![0.0; nj],
            buf3k: vec![0.0; 3 * k],
            belief,
        }
    }

    /// The true parameter vector Λ of the belief model (masses, inertias, rotor inertias per
    /// link, arm by arm; then m_o, I_o).
    pub fn belief_parameters(&self) -> Vec<f64> {
        let mut p = Vec::with_capacity(self.n_params);
        for a in &self.belief.arms {
            p.extend(a.links.iter().map(|l| l.mass));
            p.extend(a.links.iter().map(|l| l.inertia));
            p.extend(a.links.iter().map(|l| l.reflected_inertia()));
        }
        p.push(self.belief.object.mass);
        p.push(self.belief.object.inertia);
        p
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

    /// Fill `self.phi` for reference joint velocity/acceleration `qd_r`, `qdd_r` and object
    /// reference acceleration `a2` (α̇2).
    pub fn regressor(&mut self, qd_r: &[f64], qdd_r: &[f64], a2: Vector3<f64>) {
        self.phi.fill(0.0);
        let g = self.belief.gravity;
        let mut off = 0;
        let mut col = 0;
        let k = self.belief.n_arms();
        for i in 0..k {
            let arm = &self.belief.arms[i];
            let n = arm.dof();
            let d = &self.ws.arms[i];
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
                    self.phi[(off + j, col + l)] = jc[0] * acc[0] + jc[1] * (acc[1] + g);
                }
                // I_l: Σ_{j≤l} q̈_r,j on rows ≤ l.
                let s: f64 = (0..=l).map(|j| qdd_r[off + j]).sum();
                for j in 0..=l {
                    self.phi[(off + j, col + n + l)] = s;
                }
                // Reflected rotor inertia.
                self.phi[(off + l, col + 2 * n + l)] = qdd_r[off + l];
            }
            off += n;
            col += 3 * n;
        }
        // Object columns: Jᵀ W† (α̇2_x, α̇2_z + g, 0) and Jᵀ W† (0, 0, α̇2_φ).
        for (c, v) in [(col, [a2[0], a2[1] + g, 0.0]), (col + 1, [0.0, 0.0, a2[2]])] {
            let mut f = std::mem::take(&mut self.buf3k);
            grasp_pinv_apply(&self.ws.wt, v, &mut f);
            let mut o = 0;
            for i in 0..k {
                let n = self.belief.arms[i].dof();
                let d = &self.ws.arms[i];
                for j in 0..n {
                    let mut s = 0.0;
                    for r in 0..3 {
                        s += d.jac[(r, j)] * f[3 * i + r];
                    }
                    self.phi[(o + j, c)] = s;
                }
                o += n;
            }
            self.buf3k = f;
        }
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

    /// `τ = Φ Λ̂` into `tau` (Σn) with the last regressor.
    pub fn phi_times(&self, theta: &[f64], tau: &mut [f64]) {
        for (j, t) in tau.iter_mut().enumerate() {
            *t = (0..theta.len()).map(|c| self.phi[(j, c)] * theta[c]).sum();
        }
    }

    /// One step of the projected gradient law of the cooperative regressor,
    /// `Λ̂ ← Π(Λ̂ − dt Γ Φᵀ w / (1 + ν‖Φ‖²‖η‖²))` with ν = 1 when `normalised`, where `w` is the
    /// joint-space error direction (`η e3` or `η s`), and Π clamps each parameter to the band
    /// `[(1 − b)|Λ_b|, (1 + b)|Λ_b|]` around the belief parameters `Λ_b`. `grad`: p scratch.
    #[allow(clippy::too_many_arguments)]
    pub fn adapt_cooperative(
        &self,
        theta: &mut [f64],
        belief: &[f64],
        w: &[f64],
        gain: f64,
        normalised: bool,
        bound: f64,
        dt: f64,
        grad: &mut [f64],
    ) {
        let norm = if normalised {
            1.0 + self.phi.norm_squared() * self.rd.eta.norm_squared()
        } else {
            1.0
        };
        for (c, g) in grad.iter_mut().enumerate() {
            *g = (0..w.len()).map(|j| self.phi[(j, c)] * w[j]).sum();
        }
        for c in 0..theta.len() {
            let b = belief[c].abs();
            theta[c] =
                (theta[c] - dt * gain * grad[c] / norm).clamp((1.0 - bound) * b, (1.0 + bound) * b);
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

#[allow(clippy::too_many_arguments)]
/// The force loop's computation: given measured F, returns τ_f into `tau_f` and advances z_F
/// (slice of the controller state, 3k) by dt. Returns ‖e_F‖.
pub fn force_loop(
    os: &ObjectSpace,
    p: &ForceLoopParams,
    f_meas: &[f64],
    z: &mut [f64],
    dt: f64,
    scratch: &mut [f64],
    scratch2: &mut [f64],
    tau_f: &mut [f64],
) -> f64 {
    let k3 = f_meas.len();
    os.internal(f_meas, scratch);
    let mut ef2 = 0.0;
    for r in 0..k3 {
        let fid = p.desired.get(r).copied().unwrap_or(0.0);
        let ef = fid - scratch[r];
        ef2 += ef * ef;
        scratch[r] = fid + p.kfp * ef + p.kfi * z[r];
        z[r] += dt * ef;
    }
    if !p.enabled {
        tau_f.iter_mut().for_each(|v| *v = 0.0);
        return ef2.sqrt();
    }
    for r in 0..k3 {
        scratch2[r] = (0..k3).map(|c| os.proj[(r, c)] * scratch[c]).sum();
    }
    os.jt_mul(scratch2, tau_f);
    ef2.sqrt()
}
