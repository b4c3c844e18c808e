//! Singularity-robust inverse (theory §9): exact inverse away from singularities, bounded near
//! them, continuous weight at both blend edges.
mod common;

use common::*;
use etcoop_model::algorithms::forward_kinematics::forward_kinematics;
use etcoop_model::algorithms::jacobian::tool_jacobian;
use etcoop_model::algorithms::sr_inverse::SrInverse;
use etcoop_model::presets::scorbot_planar_3r;
use etcoop_model::{ArmModel, Elbow};
use nalgebra::Matrix3;

fn jac3(arm: &ArmModel, q: &[f64]) -> Matrix3<f64> {
    let mut d = arm.data();
    forward_kinematics(arm, &mut d, q);
    tool_jacobian(arm, &mut d);
    Matrix3::from_fn(|r, c| d.jac[(r, c)])
}

/// For σ_min ≥ λ⁺, `J^#` equals `J⁻¹`: tolerance 1e-12 relative to |J⁻¹| (an SVD reconstruction
/// versus an LU inverse; both backward stable, cond(J) < 1e3 for σ_min ≥ 0.02 and |J| ≤ 2).
/// The returned σ_min equals nalgebra's to 1e-14.
#[test]
fn equals_inverse_away_from_singularities() {
    let sr = SrInverse::default();
    let mut rng = Rng::new(0x5E);
    let mut worst: f64 = 0.0;
    let mut cases = 0;
    while cases < CASES {
        let arm = random_arm(&mut rng, 3);
        let (q, _, _) = random_state(&mut rng, 3);
        let j = jac3(&arm, &q);
        let smin = j.singular_values().min();
        if smin < sr.lambda_plus {
            continue;
        }
        cases += 1;
        let (js, s) = sr.invert3(&j);
        let inv = j.try_inverse().unwrap();
        let e = (js - inv).abs().max() / inv.abs().max();
        worst = worst.max(e);
        assert!(e < 1e-12, "case {cases}: |J^# − J⁻¹| rel = {e:e}");
        assert!((s - smin).abs() < 1e-14);
    }
    println!("SR inverse vs J⁻¹ (σ_min ≥ λ⁺): max rel = {worst:e}");
}

/// Near the stretched-elbow singularity of the SCORBOT 3R arm (q2 → 0), `‖J^#‖₂` stays bounded by
/// `max(1/(2√ς), 1/λ⁺, sup w)` where `sup w` is the largest weight over the blend band: the damped
/// branch alone peaks at `1/(2√ς)` at λ = √ς, but just below λ⁺ the weight is ≈ 1/λ > 1/λ⁺. With
/// the defaults (λ⁺ = 0.02, ς = 1e-4) both limits are 50; the measured sup is printed. Also:
/// `J^# J → rank-2 projector` at q2 = 0 (the singular direction is damped to 0).
#[test]
fn bounded_near_singularity() {
    let sr = SrInverse::default();
    let arm = scorbot_planar_3r("a", [0.0, 0.0], Elbow::Up);
    // Largest weight over a fine grid of λ in (0, 2λ⁺].
    let sup_w = (1..=200_000)
        .map(|i| sr.weight(2.0 * sr.lambda_plus * i as f64 / 200_000.0))
        .fold(0.0_f64, f64::max);
    let damped_peak = 1.0 / (2.0 * sr.damping.sqrt());
    let bound = sup_w.max(damped_peak).max(1.0 / sr.lambda_plus);
    let mut worst_norm: f64 = 0.0;
    for k in 0..=60 {
        let q2 = 10f64.powf(-(k as f64) / 6.0) * 0.3; // 0.3 … 3e-11
        let q2 = if k == 60 { 0.0 } else { q2 };
        let j = jac3(&arm, &[0.3, q2, -0.4]);
        let (js, smin) = sr.invert3(&j);
        let norm = js.singular_values().max();
        worst_norm = worst_norm.max(norm);
        assert!(
            norm.is_finite() && norm <= bound * (1.0 + 1e-12),
            "q2 = {q2:e}: ‖J^#‖ = {norm} > {bound}"
        );
        if smin <= sr.lambda_minus {
            // Only the damped term acts on the smallest singular value.
            assert!(norm <= damped_peak.max(1.0 / sr.lambda_plus) * (1.0 + 1e-12));
        }
    }
    // Regression guard on the overshoot of the blend band (measured 73.24 with the defaults).
    assert!(sup_w < 2.0 * damped_peak, "sup w = {sup_w}");
    println!(
        "SR inverse: sup w = {sup_w:.6} (1/(2√ς) = {damped_peak}, 1/λ⁺ = {}), max ‖J^#‖ along q2 → 0 = {worst_norm:.6}",
        1.0 / sr.lambda_plus
    );
    // At the exact singularity J^# J is symmetric and has the singular direction in its kernel.
    let j = jac3(&arm, &[0.3, 0.0, -0.4]);
    let (js, smin) = sr.invert3(&j);
    assert!(smin < 1e-12);
    let svd = j.svd(true, true);
    let i_min = (0..3)
        .min_by(|a, b| svd.singular_values[*a].total_cmp(&svd.singular_values[*b]))
        .unwrap();
    let v_null = svd.v_t.unwrap().row(i_min).transpose();
    assert!((js * j * v_null).norm() < 1e-9);
}

/// `w(λ)` is continuous at λ⁺ and λ⁻ (jump across each edge ≤ 1e-6 relative for a step of 1e-12:
/// the blend is C^∞ with all derivatives 0 at λ⁻, and has slope 0 at λ⁺), and `s` is monotone.
#[test]
fn weight_continuous_at_blend_edges() {
    for sr in [
        SrInverse::default(),
        SrInverse {
            lambda_plus: 0.1,
            lambda_minus: 0.01,
            damping: 1e-3,
        },
    ] {
        for edge in [sr.lambda_plus, sr.lambda_minus] {
            let d = 1e-12;
            let (a, b) = (sr.weight(edge - d), sr.weight(edge + d));
            assert!(
                (a - b).abs() <= 1e-6 * a.abs().max(b.abs()),
                "edge {edge}: w jumps {a} → {b}"
            );
            let (sa, sb) = (sr.blend(edge - d), sr.blend(edge + d));
            assert!((sa - sb).abs() < 1e-6, "edge {edge}: s jumps {sa} → {sb}");
        }
        assert_eq!(sr.blend(sr.lambda_plus), 1.0);
        assert_eq!(sr.blend(sr.lambda_minus), 0.0);
        assert_eq!(
            sr.weight(sr.lambda_plus * 2.0),
            1.0 / (sr.lambda_plus * 2.0)
        );
        let mut prev = 0.0;
        for i in 0..=10_000 {
            let l = sr.lambda_minus + (sr.lambda_plus - sr.lambda_minus) * i as f64 / 10_000.0;
            let s = sr.blend(l);
            assert!(
                (0.0..=1.0).contains(&s) && s >= prev,
                "s not monotone at λ = {l}"
            );
            prev = s;
        }
    }
}
