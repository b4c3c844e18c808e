//! In-place dense kernels against nalgebra.
mod common;

use common::*;
use etcoop_model::linalg::{
    cholesky_in_place, cholesky_solve_in_place, mat_t_vec, mat_vec, norm, sigma_min,
};
use nalgebra::{DMatrix, DVector};

/// Random SPD `A = B Bᵀ + n·0.1 I` (cond < 1e4 for n ≤ 12). The factor equals nalgebra's `L`
/// and the solve equals nalgebra's to 1e-12 relative (both are the same backward-stable
/// algorithm; error ≲ cond·ε ≈ 1e-12). Only the leading n×n block of a larger buffer is used.
#[test]
fn cholesky_matches_nalgebra() {
    let mut rng = Rng::new(0xC4);
    let mut worst: f64 = 0.0;
    for case in 0..CASES {
        let n = rng.int(1, 12);
        let b = DMatrix::from_fn(n, n, |_, _| rng.range(-1.0, 1.0));
        let a = &b * b.transpose() + DMatrix::identity(n, n) * (0.1 * n as f64);
        let rhs = DVector::from_fn(n, |_, _| rng.range(-10.0, 10.0));
        // Larger buffer with garbage outside the leading block.
        let mut buf = DMatrix::from_element(n + 2, n + 2, 7.0);
        buf.view_mut((0, 0), (n, n)).copy_from(&a);
        cholesky_in_place(&mut buf, n).expect("SPD");
        let chol = a.clone().cholesky().unwrap();
        let l_ref = chol.l();
        let mut e_l: f64 = 0.0;
        for i in 0..n {
            for j in 0..=i {
                e_l = e_l.max((buf[(i, j)] - l_ref[(i, j)]).abs());
            }
        }
        let mut x = rhs.as_slice().to_vec();
        cholesky_solve_in_place(&buf, n, &mut x);
        let x_ref = chol.solve(&rhs);
        let e_x = max_abs_diff_slice(&x, x_ref.as_slice()) / x_ref.abs().max().max(1.0);
        worst = worst.max(e_l).max(e_x);
        assert!(
            e_l < 1e-12 && e_x < 1e-12,
            "case {case} (n = {n}): |ΔL| = {e_l:e}, |Δx| rel = {e_x:e}"
        );
    }
    println!("Cholesky vs nalgebra: max error = {worst:e}");
}

/// Non-PD and non-finite input is reported with the failing row.
#[test]
fn cholesky_rejects_indefinite() {
    let mut a = DMatrix::from_row_slice(3, 3, &[4.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
    assert_eq!(cholesky_in_place(&mut a, 3).unwrap_err().0, 1);
    let mut a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, f64::NAN]);
    assert_eq!(cholesky_in_place(&mut a, 2).unwrap_err().0, 1);
    let mut a = DMatrix::from_row_slice(1, 1, &[-1.0]);
    assert_eq!(cholesky_in_place(&mut a, 1).unwrap_err().0, 0);
}

/// `mat_vec`, `mat_t_vec`, `norm`, `sigma_min` against nalgebra (1e-12 relative: short dot
/// products; σ_min from the eigenvalues of the Gram matrix loses half the digits, so it is
/// compared to 1e-7 relative to σ_max).
#[test]
fn small_kernels_match_nalgebra() {
    let mut rng = Rng::new(0x11);
    for case in 0..CASES {
        let (r, c) = (rng.int(1, 6), rng.int(1, 6));
        let a = DMatrix::from_fn(r, c, |_, _| rng.range(-1.0, 1.0));
        let x = DVector::from_fn(c, |_, _| rng.range(-1.0, 1.0));
        let y = DVector::from_fn(r, |_, _| rng.range(-1.0, 1.0));
        let mut out = vec![0.0; r];
        mat_vec(&a, x.as_slice(), &mut out);
        assert!(
            max_abs_diff_slice(&out, (&a * &x).as_slice()) < 1e-12,
            "case {case}"
        );
        let mut out = vec![0.0; c];
        mat_t_vec(&a, y.as_slice(), &mut out);
        assert!(
            max_abs_diff_slice(&out, (a.transpose() * &y).as_slice()) < 1e-12,
            "case {case}"
        );
        assert!((norm(x.as_slice()) - x.norm()).abs() < 1e-14);
        let sv = a.singular_values();
        let s_ref = sv.min();
        assert!(
            (sigma_min(&a) - s_ref).abs() < 1e-7 * sv.max(),
            "case {case}: σ_min {} vs {}",
            sigma_min(&a),
            s_ref
        );
    }
}

/// The in-place Jacobi σ_min equals nalgebra's SVD on random 6 × n and n × 6 matrices (n = 1..8).
#[test]
fn sigma_min_into_matches_svd() {
    let mut s = 99u64;
    let mut next = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let mut worst: f64 = 0.0;
    for n in 1..=8 {
        for shape in [(6, n), (n, 6)] {
            let j = nalgebra::DMatrix::from_fn(shape.0, shape.1, |_, _| next());
            let mut g = nalgebra::DMatrix::zeros(8, 8);
            let a = etcoop_model::linalg::sigma_min_into(&j, &mut g);
            let b = j.clone().svd(false, false).singular_values.min();
            worst = worst.max((a - b).abs() / b.max(1e-3));
        }
    }
    assert!(worst < 1e-10, "Jacobi σ_min vs SVD: {worst:e}");
}

/// `sigma_min_3x3` (closed form) against nalgebra's SVD on random, scaled, near-singular and
/// rank-deficient 3 × 3 matrices.
#[test]
fn closed_form_sigma_min_matches_svd() {
    use etcoop_model::linalg::sigma_min_3x3;
    let mut x: u64 = 0x2545F4914F6CDD1D;
    let mut rnd = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut worst = 0.0f64;
    for case in 0..20_000 {
        let mut a = [[0.0; 3]; 3];
        for r in a.iter_mut() {
            for v in r.iter_mut() {
                *v = rnd();
            }
        }
        // Every fourth case near-singular: third row = combination of the first two + tiny.
        if case % 4 == 1 {
            let (s, t, e) = (rnd(), rnd(), 10f64.powf(-3.0 - 9.0 * rnd().abs()));
            for c in 0..3 {
                a[2][c] = s * a[0][c] + t * a[1][c] + e * rnd();
            }
        }
        let scale = 10f64.powf(3.0 * rnd());
        for r in a.iter_mut() {
            for v in r.iter_mut() {
                *v *= scale;
            }
        }
        let m = nalgebra::Matrix3::from_fn(|r, c| a[r][c]);
        let sv = m.singular_values();
        let (smin, smax) = (sv.min(), sv.max());
        let got = sigma_min_3x3(&a);
        // Both are backward stable: each is off by a few ulps of σ_max (the SVD's own error,
        // ≈ 1e-14 σ_max), so the difference is measured against 1e-9 σ_min + 1e-13 σ_max.
        let err = (got - smin).abs() / (1e-9 * smin + 1e-13 * smax);
        worst = worst.max(err);
        assert!(
            err <= 1.0,
            "case {case}: {got:e} vs {smin:e} (σ_max {smax:e})"
        );
    }
    println!(
        "closed-form σ_min vs SVD: largest difference {worst:.2e} of (1e-9 σ_min + 1e-13 σ_max)"
    );
    assert_eq!(sigma_min_3x3(&[[0.0; 3]; 3]), 0.0);
    assert_eq!(
        sigma_min_3x3(&[[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 3.0]]),
        1.0
    );
    let rank1 = [[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [-1.0, -2.0, -3.0]];
    assert!(sigma_min_3x3(&rank1) < 1e-12);
}
