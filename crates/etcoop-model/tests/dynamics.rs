//! Dynamics witnesses (style.md §8) on seeded random arms with 2–5 joints:
//! - independent algorithm: CRBA mass matrix against RNEA columns; `C q̇ + G + B q̇` and `G`
//!   against RNEA; `G` against a hand-written sum;
//! - finite differences: `Ṁ` (FD of CRBA along q̇) and the Christoffel formula for `C`; `G`
//!   against the gradient of the potential energy;
//! - physical invariants: `Ṁ − 2C` skew-symmetric, kinetic energy from the link velocities.
mod common;

use common::*;
use etcoop_model::algorithms::coriolis::coriolis_matrix;
use etcoop_model::algorithms::crba::mass_matrix;
use etcoop_model::algorithms::forward_kinematics::{forward_kinematics, update_kinematics};
use etcoop_model::algorithms::gravity::gravity_torque;
use etcoop_model::algorithms::rnea::rnea;
use etcoop_model::presets::paper_system;
use etcoop_model::ArmModel;
use nalgebra::{DMatrix, DVector};

const G: f64 = 9.8;

fn mass(arm: &ArmModel, q: &[f64]) -> DMatrix<f64> {
    let mut d = arm.data();
    forward_kinematics(arm, &mut d, q);
    mass_matrix(arm, &mut d);
    d.mass.clone()
}

fn coriolis(arm: &ArmModel, q: &[f64], qd: &[f64]) -> DMatrix<f64> {
    let mut d = arm.data();
    update_kinematics(arm, &mut d, q, qd);
    coriolis_matrix(arm, &mut d);
    d.coriolis.clone()
}

fn inverse_dynamics(arm: &ArmModel, q: &[f64], qd: &[f64], qdd: &[f64], g: f64) -> Vec<f64> {
    let mut d = arm.data();
    forward_kinematics(arm, &mut d, q);
    let mut tau = vec![0.0; arm.dof()];
    rnea(arm, &mut d, qd, qdd, g, &mut tau);
    tau
}

fn gravity(arm: &ArmModel, q: &[f64]) -> Vec<f64> {
    let mut d = arm.data();
    forward_kinematics(arm, &mut d, q);
    gravity_torque(arm, &mut d, G);
    d.gravity.as_slice().to_vec()
}

/// (arm, q, q̇, q̈).
type Case = (ArmModel, Vec<f64>, Vec<f64>, Vec<f64>);

/// Random arms plus the paper's two arms (the presets must pass the same checks).
fn arms(seed: u64) -> Vec<Case> {
    let mut rng = Rng::new(seed);
    let mut out = Vec::new();
    for arm in paper_system().arms {
        let s = random_state(&mut rng, 3);
        out.push((arm, s.0, s.1, s.2));
    }
    for _ in 0..CASES {
        let arm = random_arm_any(&mut rng);
        let s = random_state(&mut rng, arm.dof());
        out.push((arm, s.0, s.1, s.2));
    }
    out
}

/// CRBA equals the matrix whose columns are `rnea(q, 0, e_j, g = 0)` (friction·0 = 0).
/// Tolerance 1e-10 absolute on entries of size ≤ ~5 kg m²: both are sums of < 100 products.
/// Also: symmetric, positive definite, and `rnea(q, q̇, q̈) = M q̈ + rnea(q, q̇, 0)`.
#[test]
fn crba_equals_rnea_columns() {
    let mut worst: f64 = 0.0;
    let mut worst_lin: f64 = 0.0;
    for (case, (arm, q, qd, qdd)) in arms(0xC0BA).into_iter().enumerate() {
        let n = arm.dof();
        let m = mass(&arm, &q);
        let zero = vec![0.0; n];
        let mut cols = DMatrix::zeros(n, n);
        for j in 0..n {
            let mut e = vec![0.0; n];
            e[j] = 1.0;
            cols.set_column(
                j,
                &DVector::from_vec(inverse_dynamics(&arm, &q, &zero, &e, 0.0)),
            );
        }
        let err = max_abs_diff(&m, &cols);
        worst = worst.max(err);
        assert!(err < 1e-10, "case {case}: |M_crba − M_rnea| = {err:e}");
        assert!(
            max_abs_diff(&m, &m.transpose()) == 0.0,
            "case {case}: M not symmetric"
        );
        assert!(
            m.clone().cholesky().is_some(),
            "case {case}: M not positive definite"
        );
        let full = DVector::from_vec(inverse_dynamics(&arm, &q, &qd, &qdd, G));
        let bias = DVector::from_vec(inverse_dynamics(&arm, &q, &qd, &zero, G));
        let lin = (&full - (&m * DVector::from_column_slice(&qdd) + bias))
            .abs()
            .max();
        worst_lin = worst_lin.max(lin);
        assert!(lin < 1e-10, "case {case}: rnea not affine in q̈: {lin:e}");
    }
    println!("CRBA vs RNEA columns: max |Δ| = {worst:e}; RNEA affinity: {worst_lin:e}");
}

/// `Ṁ − 2C` is skew-symmetric, with `Ṁ` the central difference of CRBA along q̇ (h = 1e-6;
/// truncation ~1e-12, round-off ~ε|M|/h ≈ 1e-9), tolerance 1e-6 absolute; and `C` equals the
/// Christoffel formula `C_ij = Σ_k ½(∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i) q̇_k` with FD partials
/// (same error budget, summed over ≤ 5 k: tolerance 1e-6).
#[test]
fn coriolis_is_christoffel_and_mdot_minus_2c_is_skew() {
    let h = 1e-6;
    let mut worst_skew: f64 = 0.0;
    let mut worst_chr: f64 = 0.0;
    let mut worst_mdot: f64 = 0.0;
    for (case, (arm, q, qd, _)) in arms(0xC041).into_iter().enumerate() {
        let n = arm.dof();
        let c = coriolis(&arm, &q, &qd);
        let mdot = (mass(&arm, &axpy(&q, h, &qd)) - mass(&arm, &axpy(&q, -h, &qd))) / (2.0 * h);
        let n_mat = &mdot - 2.0 * &c;
        let skew = (&n_mat + n_mat.transpose()).abs().max();
        worst_skew = worst_skew.max(skew);
        assert!(skew < 1e-6, "case {case}: |N + Nᵀ| = {skew:e}");
        // Christoffel symbols from FD partials dM[k] = ∂M/∂q_k.
        let dm: Vec<DMatrix<f64>> = (0..n)
            .map(|k| {
                let mut e = vec![0.0; n];
                e[k] = 1.0;
                (mass(&arm, &axpy(&q, h, &e)) - mass(&arm, &axpy(&q, -h, &e))) / (2.0 * h)
            })
            .collect();
        let chr = DMatrix::from_fn(n, n, |i, j| {
            (0..n)
                .map(|k| 0.5 * (dm[k][(i, j)] + dm[j][(i, k)] - dm[i][(j, k)]) * qd[k])
                .sum::<f64>()
        });
        let err = max_abs_diff(&c, &chr);
        worst_chr = worst_chr.max(err);
        assert!(err < 1e-6, "case {case}: |C − Christoffel| = {err:e}");
        // Ṁ = C + Cᵀ for the Christoffel matrix.
        let e2 = max_abs_diff(&mdot, &(&c + c.transpose()));
        worst_mdot = worst_mdot.max(e2);
        assert!(e2 < 1e-6, "case {case}: |Ṁ − (C + Cᵀ)| = {e2:e}");
    }
    println!("Ṁ−2C skew: max |N+Nᵀ| = {worst_skew:e}; |C − Christoffel| = {worst_chr:e}; |Ṁ − C − Cᵀ| = {worst_mdot:e}");
}

/// `C q̇ + G + B q̇` (what `arm_terms` stores as the bias) equals `rnea(q, q̇, 0)`; `gravity_torque`
/// equals `rnea(q, 0, 0)` and the FD gradient of `V = Σ m g c_z` (c_z from the independent
/// reference FK). Tolerances: 1e-10 absolute for the algorithm comparisons (torques ≤ ~50 N m,
/// sums of ≤ 25 products: ~1e-13 expected); 1e-7 relative for the gradient (h = 1e-6 central
/// difference of V ≤ ~100 J: round-off ~ε·V/h ≈ 1e-8).
#[test]
fn bias_and_gravity_match_rnea_and_potential_gradient() {
    let mut worst_bias: f64 = 0.0;
    let mut worst_g: f64 = 0.0;
    let mut worst_grad: f64 = 0.0;
    let potential = |arm: &ArmModel, q: &[f64]| -> f64 {
        let (_, coms, _, _) = reference_fk(arm, q);
        arm.links
            .iter()
            .zip(&coms)
            .map(|(l, c)| l.mass * G * c[1])
            .sum()
    };
    for (case, (arm, q, qd, _)) in arms(0xB1A5).into_iter().enumerate() {
        let n = arm.dof();
        let zero = vec![0.0; n];
        let c = coriolis(&arm, &q, &qd);
        let g = DVector::from_vec(gravity(&arm, &q));
        let qdv = DVector::from_column_slice(&qd);
        // B(q̇) written out independently of `Link::friction_torque`.
        let b = DVector::from_iterator(
            n,
            arm.links
                .iter()
                .zip(&qd)
                .map(|(l, v)| l.friction * v + l.coulomb * (v / l.coulomb_velocity).tanh()),
        );
        let ours = &c * &qdv + &g + b;
        let rn = DVector::from_vec(inverse_dynamics(&arm, &q, &qd, &zero, G));
        let e = (&ours - &rn).abs().max();
        worst_bias = worst_bias.max(e);
        assert!(e < 1e-10, "case {case}: |Cq̇ + G + B(q̇) − RNEA| = {e:e}");
        let rg = DVector::from_vec(inverse_dynamics(&arm, &q, &zero, &zero, G));
        let e = (&g - &rg).abs().max();
        worst_g = worst_g.max(e);
        assert!(e < 1e-10, "case {case}: |G − RNEA(q,0,0)| = {e:e}");
        let h = 1e-6;
        let grad: Vec<f64> = (0..n)
            .map(|k| {
                let mut e = vec![0.0; n];
                e[k] = 1.0;
                (potential(&arm, &axpy(&q, h, &e)) - potential(&arm, &axpy(&q, -h, &e))) / (2.0 * h)
            })
            .collect();
        let e = max_abs_diff_slice(g.as_slice(), &grad) / g.abs().max().max(1.0);
        worst_grad = worst_grad.max(e);
        assert!(e < 1e-7, "case {case}: |G − ∇V| rel = {e:e}");
    }
    println!("bias vs RNEA: {worst_bias:e}; G vs RNEA: {worst_g:e}; G vs ∇V (rel): {worst_grad:e}");
}

/// Kinetic energy: `½ q̇ᵀ M q̇ = Σ_k (½ m_k |ċ_k|² + ½ I_k ω_k²) + ½ Σ_j Ge_j² I_m,j q̇_j²`, with `ċ_k` the
/// central difference (h = 1e-6) of the independent reference FK along q̇ and `ω_k = Σ_{i≤k} q̇_i`.
/// Tolerance 1e-8 relative to max(T, 1e-3): FD velocity error ≈ 1e-10 m/s on |ċ| ≤ 3 m/s.
#[test]
fn kinetic_energy_matches_link_velocities() {
    let mut worst: f64 = 0.0;
    let h = 1e-6;
    for (case, (arm, q, qd, _)) in arms(0xE4E).into_iter().enumerate() {
        let m = mass(&arm, &q);
        let qdv = DVector::from_column_slice(&qd);
        let t_m = 0.5 * qdv.dot(&(&m * &qdv));
        let (_, cp, _, _) = reference_fk(&arm, &axpy(&q, h, &qd));
        let (_, cm, _, _) = reference_fk(&arm, &axpy(&q, -h, &qd));
        let mut t_links = 0.0;
        let mut w = 0.0;
        for (k, l) in arm.links.iter().enumerate() {
            w += qd[k];
            let v = [
                (cp[k][0] - cm[k][0]) / (2.0 * h),
                (cp[k][1] - cm[k][1]) / (2.0 * h),
            ];
            t_links += 0.5 * l.mass * (v[0] * v[0] + v[1] * v[1]) + 0.5 * l.inertia * w * w;
            t_links += 0.5 * l.gear_ratio * l.gear_ratio * l.rotor_inertia * qd[k] * qd[k];
        }
        let e = (t_m - t_links).abs() / t_m.max(1e-3);
        worst = worst.max(e);
        assert!(
            e < 1e-8,
            "case {case}: ½q̇ᵀMq̇ = {t_m}, Σ link energies = {t_links}"
        );
    }
    println!("kinetic energy: max relative difference = {worst:e}");
}

/// Energy balance of the unforced, frictionless arm: with the forward-dynamics `q̈ = −M⁻¹(C q̇ + G)`
/// (from RNEA), `dT/dt = q̇ᵀ M q̈ + ½ q̇ᵀ Ṁ q̇` (FD Ṁ) and `dV/dt = q̇ᵀ G` must cancel.
/// Tolerance 1e-6 relative to max(|dT/dt|, |dV/dt|, 1) (FD Ṁ budget as in the skew test).
#[test]
fn energy_is_conserved_by_forward_dynamics() {
    let h = 1e-6;
    let mut worst: f64 = 0.0;
    for (case, (mut arm, q, qd, _)) in arms(0xE6).into_iter().enumerate() {
        arm.links.iter_mut().for_each(|l| {
            l.friction = 0.0;
            l.coulomb = 0.0;
        });
        let n = arm.dof();
        let m = mass(&arm, &q);
        let zero = vec![0.0; n];
        let bias = DVector::from_vec(inverse_dynamics(&arm, &q, &qd, &zero, G));
        let qdd = m.clone().cholesky().unwrap().solve(&(-&bias));
        let qdv = DVector::from_column_slice(&qd);
        let mdot = (mass(&arm, &axpy(&q, h, &qd)) - mass(&arm, &axpy(&q, -h, &qd))) / (2.0 * h);
        let g = DVector::from_vec(gravity(&arm, &q));
        let p_kin = qdv.dot(&(&m * &qdd)) + 0.5 * qdv.dot(&(&mdot * &qdv));
        let p_pot = qdv.dot(&g);
        let e = (p_kin + p_pot).abs() / p_pot.abs().max(p_kin.abs()).max(1.0);
        worst = worst.max(e);
        assert!(e < 1e-6, "case {case}: dE/dt = {}", p_kin + p_pot);
    }
    println!("energy rate: max relative |dE/dt| = {worst:e}");
}
