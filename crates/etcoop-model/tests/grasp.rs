//! Grasp-map witnesses (theory §3): `W_iᵀ` against the finite difference of the grasp pose,
//! `Ẇ_iᵀ ẋ_o` against the finite difference of `W_iᵀ(x_o(t)) ẋ_o`, `W` as the statics of
//! wrenches applied at the grasp points, `W W† = I` and `W F_I = 0` for `F_I = (I − W†W) F`.
mod common;

use common::*;
use etcoop_model::algorithms::grasp_map::{
    grasp_bias, grasp_map, grasp_pose, grasp_pseudo_inverse, grasp_transpose,
};
use etcoop_model::{cross2, Grasp};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

fn random_grasps(rng: &mut Rng, k: usize) -> Vec<Grasp> {
    (0..k)
        .map(|_| Grasp {
            point: [rng.range(-0.8, 0.8), rng.range(-0.3, 0.3)],
            angle: rng.range(-PI, PI),
        })
        .collect()
}

fn random_pose(rng: &mut Rng) -> [f64; 3] {
    [
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
        rng.range(-PI, PI),
    ]
}

/// `W_iᵀ = ∂g_i/∂x_o` (central difference, h = 1e-6: truncation ~h²|ρ|/6 ≈ 1e-13, round-off
/// ~ε/h ≈ 2e-10; tolerance 1e-8 absolute on entries ≤ 1), and `Ẇ_iᵀ ẋ_o = d/dt(W_iᵀ(x_o + t ẋ_o)) ẋ_o`
/// (same h, |ẋ_o| ≤ 2: tolerance 1e-7 absolute).
#[test]
fn grasp_transpose_and_bias_match_finite_differences() {
    let mut rng = Rng::new(0x6A);
    let h = 1e-6;
    let (mut worst_w, mut worst_b): (f64, f64) = (0.0, 0.0);
    for case in 0..CASES {
        let g = &random_grasps(&mut rng, 1)[0];
        let xo = random_pose(&mut rng);
        let xod = [
            rng.range(-2.0, 2.0),
            rng.range(-2.0, 2.0),
            rng.range(-2.0, 2.0),
        ];
        let wt = grasp_transpose(xo, g);
        for c in 0..3 {
            let mut e = [0.0; 3];
            e[c] = h;
            let xp = grasp_pose([xo[0] + e[0], xo[1] + e[1], xo[2] + e[2]], g);
            let xm = grasp_pose([xo[0] - e[0], xo[1] - e[1], xo[2] - e[2]], g);
            for r in 0..3 {
                let fd = (xp[r] - xm[r]) / (2.0 * h);
                let err = (wt[r][c] - fd).abs();
                worst_w = worst_w.max(err);
                assert!(
                    err < 1e-8,
                    "case {case}: W_iᵀ[{r}][{c}] = {} vs FD {fd}",
                    wt[r][c]
                );
            }
        }
        let wt_xod = |t: f64| -> [f64; 3] {
            let x = [xo[0] + t * xod[0], xo[1] + t * xod[1], xo[2] + t * xod[2]];
            let w = grasp_transpose(x, g);
            [0, 1, 2].map(|r| (0..3).map(|c| w[r][c] * xod[c]).sum())
        };
        let (p, m) = (wt_xod(h), wt_xod(-h));
        let gb = grasp_bias(xo, xod, g);
        for r in 0..3 {
            let fd = (p[r] - m[r]) / (2.0 * h);
            let err = (gb[r] - fd).abs();
            worst_b = worst_b.max(err);
            assert!(err < 1e-7, "case {case}: Ẇᵀẋ[{r}] = {} vs FD {fd}", gb[r]);
        }
    }
    println!("W_iᵀ vs FD: {worst_w:e}; Ẇ_iᵀẋ_o vs FD: {worst_b:e}");
}

/// `W F` is the resultant wrench at the object centre of the wrenches `F_i = (f_i, μ_i)` applied at
/// the grasp points (`Σ f_i`, `Σ μ_i + ρ_i × f_i`); `W W† = I`; `W (I − W†W) F = 0`; the projector is
/// idempotent and symmetric. Tolerance 1e-12 × max(|F|, 1): all are O(k) products of O(1) numbers
/// (|ρ| ≤ 0.85 m), apart from the 3×3 inverse of `W Wᵀ`, whose condition number stays < 100 here.
#[test]
fn grasp_map_statics_and_internal_forces() {
    let mut rng = Rng::new(0x3A);
    let mut worst: f64 = 0.0;
    for case in 0..CASES {
        let k = rng.int(1, 4);
        let grasps = random_grasps(&mut rng, k);
        let xo = random_pose(&mut rng);
        let mut w = DMatrix::zeros(3, 3 * k);
        grasp_map(xo, &grasps, &mut w);
        let f = DVector::from_vec(rng.vec(3 * k, -50.0, 50.0));
        let wf = &w * &f;
        let mut res = [0.0; 3];
        for (i, g) in grasps.iter().enumerate() {
            let rho = etcoop_model::rot(xo[2], g.point);
            let fi = [f[3 * i], f[3 * i + 1]];
            res[0] += fi[0];
            res[1] += fi[1];
            res[2] += f[3 * i + 2] + cross2(rho, fi);
        }
        let tol = 1e-12 * f.abs().max().max(1.0);
        let e = max_abs_diff_slice(wf.as_slice(), &res);
        assert!(e < tol, "case {case}: W F ≠ resultant wrench ({e:e})");
        let (wp, proj) = grasp_pseudo_inverse(&w);
        let e_id = max_abs_diff(&(&w * &wp), &DMatrix::identity(3, 3));
        let fi = &proj * &f;
        let e_int = (&w * &fi).abs().max() / f.abs().max();
        let e_idem = max_abs_diff(&(&proj * &proj), &proj);
        let e_sym = max_abs_diff(&proj, &proj.transpose());
        for (name, e) in [
            ("W W† − I", e_id),
            ("W F_I", e_int),
            ("P² − P", e_idem),
            ("P − Pᵀ", e_sym),
        ] {
            worst = worst.max(e);
            assert!(e < 1e-12, "case {case}: |{name}| = {e:e}");
        }
    }
    println!("grasp map: max of |WW†−I|, |W F_I|/|F|, |P²−P|, |P−Pᵀ| = {worst:e}");
}
