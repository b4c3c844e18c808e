//! Which parameter combinations a run identifies (docs/theory.md §5, "identifiability"): the
//! excitation Gramian of the prediction regressor along a recorded run,
//! `G = Γ^{1/2} (Σ_k P_kᵀ P_k dt) Γ^{1/2}` (p × p), in the coordinates `z = Γ^{-1/2} Λ̃` in which
//! the adaptation law's Lyapunov term is `½|z|²` and the prediction term contracts `z` along the
//! eigenvectors of `G` at rates proportional to their eigenvalues.
//!
//! `P_k` ([`Regressor::fill_prediction`]) is rebuilt from the trace (q, q̇, x_o, ẋ_o at the
//! samples; accelerations by backward differences, as the controller does), with the belief
//! model's geometry (exact) in `ObjectSpace`. A direction is *identifiable over the run* when
//! its eigenvalue is at least `rel_tol` times the largest; the error of the estimate in the
//! identifiable subspace is `‖V_rᵀ Γ^{-1/2}(Λ − Λ̂)‖`.
use crate::controllers::object_space::ObjectSpace;
use crate::controllers::regressor::Regressor;
use crate::error::SimError;
use crate::trace::Trace;
use etcoop_model::SystemModel;
use nalgebra::{DMatrix, Vector3};

/// The Gramian and its eigen-decomposition (eigenvalues descending).
#[derive(Clone, Debug)]
pub struct Excitation {
    /// `Γ^{1/2} Σ PᵀP dt Γ^{1/2}`.
    pub gramian: DMatrix<f64>,
    /// Eigenvalues, descending.
    pub eigenvalues: Vec<f64>,
    /// Unit eigenvectors as columns, in the order of `eigenvalues`.
    pub eigenvectors: DMatrix<f64>,
    /// `Γ^{1/2}` per parameter.
    pub gamma_sqrt: Vec<f64>,
}

impl Excitation {
    /// Number of directions with eigenvalue `≥ rel_tol · λ_max`.
    pub fn rank(&self, rel_tol: f64) -> usize {
        let top = self.eigenvalues.first().copied().unwrap_or(0.0);
        self.eigenvalues
            .iter()
            .filter(|&&l| top > 0.0 && l >= rel_tol * top)
            .count()
    }

    /// `(‖V_rᵀ z‖, ‖(I − V_rV_rᵀ) z‖)` with `z = Γ^{-1/2}(truth − estimate)`: the error in the
    /// first `rank` eigen-directions and in the rest. Parameters with Γ = 0 are left out.
    pub fn split_error(&self, rank: usize, estimate: &[f64], truth: &[f64]) -> (f64, f64) {
        let p = self.gamma_sqrt.len();
        let z: Vec<f64> = (0..p)
            .map(|c| {
                let g = self.gamma_sqrt[c];
                if g > 0.0 {
                    (truth[c] - estimate[c]) / g
                } else {
                    0.0
                }
            })
            .collect();
        let total: f64 = z.iter().map(|v| v * v).sum();
        let mut ident = 0.0;
        for i in 0..rank.min(p) {
            let c: f64 = (0..p).map(|r| self.eigenvectors[(r, i)] * z[r]).sum();
            ident += c * c;
        }
        (ident.sqrt(), (total - ident).max(0.0).sqrt())
    }
}

/// The excitation Gramian of `reg`'s prediction regressor along the rows of `trace` with
/// `t ≥ t0`, for the per-parameter adaptation gains `gamma`, with the belief `belief` (its
/// geometry) and sample period `dt`.
pub fn excitation(
    trace: &Trace,
    belief: &SystemModel,
    reg: &mut Regressor,
    gamma: &[f64],
    dt: f64,
    t0: f64,
) -> Result<Excitation, SimError> {
    let nj = belief.n_joints();
    let p = reg.len();
    let col = |name: &str| {
        trace
            .col_index(name)
            .ok_or_else(|| SimError::Config(format!("trace has no column `{name}`")))
    };
    let mut qc = Vec::with_capacity(nj);
    let mut qdc = Vec::with_capacity(nj);
    for (a, arm) in belief.arms.iter().enumerate() {
        for j in 0..arm.dof() {
            qc.push(col(&format!("q{}_{}", a + 1, j + 1))?);
            qdc.push(col(&format!("qd{}_{}", a + 1, j + 1))?);
        }
    }
    let xc = [col("px")?, col("pz")?, col("phi")?];
    let vc = [col("vx")?, col("vz")?, col("wphi")?];
    let tc = col("t")?;
    let mut os = ObjectSpace::new(belief.clone(), None);
    let mut pm = DMatrix::zeros(nj + 3, p);
    let mut g = DMatrix::zeros(p, p);
    let mut q = vec![0.0; nj];
    let mut qd = vec![0.0; nj];
    let mut qdd = vec![0.0; nj];
    for r in 1..trace.nrows() {
        let row = trace.row(r);
        let prev = trace.row(r - 1);
        let t = row[tc];
        if t < t0 {
            continue;
        }
        for j in 0..nj {
            q[j] = row[qc[j]];
            qd[j] = row[qdc[j]];
            qdd[j] = (row[qdc[j]] - prev[qdc[j]]) / dt;
        }
        let xo = xc.map(|c| row[c]);
        let xod = vc.map(|c| row[c]);
        let xodd = Vector3::new(
            (row[vc[0]] - prev[vc[0]]) / dt,
            (row[vc[1]] - prev[vc[1]]) / dt,
            (row[vc[2]] - prev[vc[2]]) / dt,
        );
        os.update(&q, &qd, xo, xod)?;
        reg.fill_prediction(&os, t, &qd, &qdd, xodd, &mut pm);
        g.gemm_tr(dt, &pm, &pm, 1.0);
    }
    let gs: Vec<f64> = gamma.iter().map(|v| v.max(0.0).sqrt()).collect();
    for a in 0..p {
        for b in 0..p {
            g[(a, b)] *= gs[a] * gs[b];
        }
    }
    let eig = g.clone().symmetric_eigen();
    let mut order: Vec<usize> = (0..p).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let eigenvalues = order.iter().map(|&i| eig.eigenvalues[i].max(0.0)).collect();
    let eigenvectors = DMatrix::from_fn(p, p, |r, c| eig.eigenvectors[(r, order[c])]);
    Ok(Excitation {
        gramian: g,
        eigenvalues,
        eigenvectors,
        gamma_sqrt: gs,
    })
}
