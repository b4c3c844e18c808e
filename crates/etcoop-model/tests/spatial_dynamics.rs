//! Spatial dynamics witnesses (style.md §8) on seeded random trees with 1–7 bodies (full inertia
//! tensors, armature, viscous and Coulomb friction) and the SCORBOT preset:
//! - CRBA: against RNEA columns (independent algorithm), against the Jacobian sum
//!   `Σ m_k J_ckᵀJ_ck + J_ωkᵀ I_k J_ωk + diag(armature)` (independent algorithm), symmetric
//!   positive definite with `½ q̇ᵀ M q̇` equal to the bodies' kinetic energy (invariant);
//! - RNEA: against the Lagrange equations with finite-difference `∂M/∂q` and `∂V/∂q`, against
//!   `M q̈ + C q̇ + G + friction` (independent), and energy conservation of a free tree integrated
//!   with RK4 (invariant);
//! - Christoffel `C`: against the Christoffel symbols of finite-difference `∂M/∂q`, `C q̇` against
//!   RNEA, `Ṁ − 2C` skew-symmetric;
//! - gravity: against a finite-difference gradient of the potential energy, against RNEA with
//!   q̇ = q̈ = 0, and invariance under a rotation of the whole arm about the vertical axis.
mod common;

use common::spatial::*;
use common::*;
use etcoop_model::spatial::algorithms::coriolis::coriolis_matrix;
use etcoop_model::spatial::algorithms::crba::mass_matrix;
use etcoop_model::spatial::algorithms::forward_kinematics::{
    forward_kinematics, update_kinematics,
};
use etcoop_model::spatial::algorithms::gravity::gravity_torque;
use etcoop_model::spatial::algorithms::rnea::rnea;
use etcoop_model::spatial::se3::{rpy_to_rotation, Pose, Vec3};
use etcoop_model::spatial::SpatialArm;
use nalgebra::{DMatrix, DVector};

const G: f64 = 9.8;

type Case = (SpatialArm, Vec<f64>, Vec<f64>, Vec<f64>);

fn cases(seed: u64) -> Vec<Case> {
    let mut rng = Rng::new(seed);
    (0..CASES)
        .map(|c| {
            let arm = random_spatial_arm(&mut rng, c);
            let (q, qd, qdd) = random_state(&mut rng, arm.dof());
            (arm, q, qd, qdd)
        })
        .collect()
}

fn mass(arm: &SpatialArm, q: &[f64]) -> DMatrix<f64> {
    let mut d = arm.data();
    forward_kinematics(arm, &mut d, q);
    mass_matrix(arm, &mut d);
    d.mass.clone()
}

fn id(arm: &SpatialArm, q: &[f64], qd: &[f64], qdd: &[f64], g: f64) -> DVector<f64> {
    let mut d = arm.data();
    forward_kinematics(arm, &mut d, q);
    let mut tau = vec![0.0; arm.dof()];
    rnea(arm, &mut d, qd, qdd, g, &mut tau);
    DVector::from_vec(tau)
}

fn friction(arm: &SpatialArm, qd: &[f64]) -> DVector<f64> {
    DVector::from_iterator(
        arm.dof(),
        arm.bodies
            .iter()
            .zip(qd)
            .map(|(b, v)| b.friction_torque(*v)),
    )
}

fn potential(arm: &SpatialArm, q: &[f64]) -> f64 {
    let mut d = arm.data();
    forward_kinematics(arm, &mut d, q);
    arm.bodies
        .iter()
        .zip(&d.com_w)
        .map(|(b, c)| b.mass * G * c.z)
        .sum()
}

/// Kinetic energy from the body velocities: `Σ ½(m |v_c|² + ωᵀ I_W ω) + ½ Σ armature q̇²`.
fn kinetic(arm: &SpatialArm, q: &[f64], qd: &[f64]) -> f64 {
    let mut d = arm.data();
    update_kinematics(arm, &mut d, q, qd);
    let mut e = 0.0;
    for (j, b) in arm.bodies.iter().enumerate() {
        let v = d.v[j];
        let vc = v.point_velocity(&d.com_w[j]);
        let r = d.body_pose[j].rotation;
        let iw = r * b.inertia * r.transpose();
        e += 0.5 * (b.mass * vc.norm_squared() + v.ang.dot(&(iw * v.ang)));
        e += 0.5 * b.reflected_inertia() * qd[j] * qd[j];
    }
    e
}

#[test]
fn crba_rnea_columns_jacobian_sum_and_energy() {
    let (mut w_cols, mut w_jac, mut w_ke): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for (c, (arm, q, qd, _)) in cases(0x5C8A).into_iter().enumerate() {
        let n = arm.dof();
        let m = mass(&arm, &q);
        let zero = vec![0.0; n];
        let mut cols = DMatrix::zeros(n, n);
        for j in 0..n {
            let mut e = vec![0.0; n];
            e[j] = 1.0;
            cols.set_column(j, &id(&arm, &q, &zero, &e, 0.0));
        }
        w_cols = w_cols.max(max_abs_diff(&m, &cols) / scale(&m, 1.0));
        // Jacobian sum: the body point Jacobian at the centre of mass and the angular Jacobian.
        let mut d = arm.data();
        forward_kinematics(&arm, &mut d, &q);
        let mut mj = DMatrix::zeros(n, n);
        for k in 0..n {
            let mut jc = DMatrix::zeros(3, n);
            let mut jw = DMatrix::zeros(3, n);
            for i in 0..n {
                if arm.is_ancestor_or_self(i, k) {
                    let a = d.axis_w[i];
                    let l = a.cross(&(d.com_w[k] - d.body_pose[i].translation));
                    for r in 0..3 {
                        jc[(r, i)] = l[r];
                        jw[(r, i)] = a[r];
                    }
                }
            }
            let r = d.body_pose[k].rotation;
            let iw = r * arm.bodies[k].inertia * r.transpose();
            let iwd = DMatrix::from_fn(3, 3, |a, b| iw[(a, b)]);
            mj += arm.bodies[k].mass * jc.transpose() * &jc + jw.transpose() * iwd * &jw;
            mj[(k, k)] += arm.bodies[k].reflected_inertia();
        }
        w_jac = w_jac.max(max_abs_diff(&m, &mj) / scale(&m, 1.0));
        assert_eq!(
            max_abs_diff(&m, &m.transpose()),
            0.0,
            "case {c}: M not symmetric"
        );
        assert!(
            m.clone().cholesky().is_some(),
            "case {c}: M not positive definite"
        );
        let v = DVector::from_column_slice(&qd);
        let ke = 0.5 * (v.transpose() * &m * &v)[0];
        w_ke = w_ke.max((ke - kinetic(&arm, &q, &qd)).abs() / ke.max(1e-3));
        assert!(
            w_cols < 1e-13 && w_jac < 1e-13 && w_ke < 1e-13,
            "case {c}: {w_cols:e} {w_jac:e} {w_ke:e}"
        );
    }
    println!("CRBA vs RNEA columns: {w_cols:e}; vs Jacobian sum: {w_jac:e}; ½q̇ᵀMq̇ vs body energy: {w_ke:e} (relative)");
}

/// RNEA equals the Lagrange equations `M q̈ + Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q + ∂V/∂q + friction` with
/// central differences (h = 1e-6) of CRBA and of the potential energy (tolerance 1e-6 relative),
/// and `M q̈ + C q̇ + G + friction` exactly (1e-12 relative).
#[test]
fn rnea_lagrange_fd_and_decomposition() {
    let h = 1e-6;
    let (mut w_lag, mut w_dec): (f64, f64) = (0.0, 0.0);
    for (c, (arm, q, qd, qdd)) in cases(0x5E4E).into_iter().enumerate() {
        let n = arm.dof();
        let tau = id(&arm, &q, &qd, &qdd, G);
        let m = mass(&arm, &q);
        let v = DVector::from_column_slice(&qd);
        let mdot = (mass(&arm, &axpy(&q, h, &qd)) - mass(&arm, &axpy(&q, -h, &qd))) / (2.0 * h);
        let mut grad = DVector::zeros(n);
        for k in 0..n {
            let mut e = vec![0.0; n];
            e[k] = 1.0;
            let (qp, qm) = (axpy(&q, h, &e), axpy(&q, -h, &e));
            let dm = (mass(&arm, &qp) - mass(&arm, &qm)) / (2.0 * h);
            let dv = (potential(&arm, &qp) - potential(&arm, &qm)) / (2.0 * h);
            grad[k] = -0.5 * (v.transpose() * dm * &v)[0] + dv;
        }
        let lag = &m * DVector::from_column_slice(&qdd) + &mdot * &v + grad + friction(&arm, &qd);
        let s = tau.abs().max().max(1.0);
        w_lag = w_lag.max((&tau - &lag).abs().max() / s);
        let mut d = arm.data();
        update_kinematics(&arm, &mut d, &q, &qd);
        coriolis_matrix(&arm, &mut d);
        gravity_torque(&arm, &mut d, G);
        let dec = &m * DVector::from_column_slice(&qdd)
            + &d.coriolis * &v
            + &d.gravity
            + friction(&arm, &qd);
        w_dec = w_dec.max((&tau - dec).abs().max() / s);
        assert!(w_lag < 1e-6, "case {c}: RNEA vs Lagrange {w_lag:e}");
        assert!(w_dec < 1e-12, "case {c}: RNEA vs M q̈ + C q̇ + G {w_dec:e}");
    }
    println!("RNEA vs Lagrange (FD): {w_lag:e}; vs M q̈ + C q̇ + G + friction: {w_dec:e} (relative)");
}

/// `C` equals the Christoffel matrix of FD partials of `M` (tolerance 1e-6 relative) and
/// `Ṁ − 2C` is skew (Ṁ by central difference along q̇).
#[test]
fn coriolis_is_christoffel_and_skew() {
    let h = 1e-6;
    let (mut w_chr, mut w_skew): (f64, f64) = (0.0, 0.0);
    for (c, (arm, q, qd, _)) in cases(0x5C41).into_iter().enumerate() {
        let n = arm.dof();
        let mut d = arm.data();
        update_kinematics(&arm, &mut d, &q, &qd);
        coriolis_matrix(&arm, &mut d);
        let cm = d.coriolis.clone();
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
        let s = scale(&cm, 1.0);
        w_chr = w_chr.max(max_abs_diff(&cm, &chr) / s);
        let mdot = (mass(&arm, &axpy(&q, h, &qd)) - mass(&arm, &axpy(&q, -h, &qd))) / (2.0 * h);
        let nm = &mdot - 2.0 * &cm;
        w_skew = w_skew.max((&nm + nm.transpose()).abs().max() / s);
        assert!(w_chr < 1e-6, "case {c}: C vs Christoffel {w_chr:e}");
        assert!(w_skew < 1e-6, "case {c}: Ṁ − 2C not skew {w_skew:e}");
    }
    println!("C vs Christoffel (FD): {w_chr:e}; |Ṁ − 2C + (Ṁ − 2C)ᵀ|: {w_skew:e} (relative)");
}

/// `G` against the FD gradient of V, against RNEA(q, 0, 0, g), and invariant under a rotation of
/// the arm about the world z axis through the origin.
#[test]
fn gravity_fd_rnea_and_yaw_invariance() {
    let h = 1e-6;
    let (mut w_fd, mut w_rnea, mut w_yaw): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for (c, (arm, q, _, _)) in cases(0x5C9A).into_iter().enumerate() {
        let n = arm.dof();
        let mut d = arm.data();
        forward_kinematics(&arm, &mut d, &q);
        gravity_torque(&arm, &mut d, G);
        let g = d.gravity.clone();
        let s = g.abs().max().max(1.0);
        for k in 0..n {
            let mut e = vec![0.0; n];
            e[k] = 1.0;
            let fd = (potential(&arm, &axpy(&q, h, &e)) - potential(&arm, &axpy(&q, -h, &e)))
                / (2.0 * h);
            w_fd = w_fd.max((fd - g[k]).abs() / s);
        }
        let zero = vec![0.0; n];
        w_rnea = w_rnea.max((&g - id(&arm, &q, &zero, &zero, G)).abs().max() / s);
        let mut turned = arm.clone();
        let yaw = Pose::new(rpy_to_rotation([0.0, 0.0, 1.234]), Vec3::zeros());
        turned.base = yaw.compose(&arm.base);
        let mut d2 = turned.data();
        forward_kinematics(&turned, &mut d2, &q);
        gravity_torque(&turned, &mut d2, G);
        w_yaw = w_yaw.max((&g - &d2.gravity).abs().max() / s);
        assert!(
            w_fd < 1e-8 && w_rnea < 1e-13 && w_yaw < 1e-13,
            "case {c}: {w_fd:e} {w_rnea:e} {w_yaw:e}"
        );
    }
    println!("G vs FD of V: {w_fd:e}; vs RNEA: {w_rnea:e}; yaw invariance: {w_yaw:e} (relative)");
}

/// A free tree (no friction, g = 9.8) integrated with RK4 (h = 1e-4 s) for 1 s from a random
/// state: forward dynamics `q̈ = M⁻¹(−rnea(q, q̇, 0))`; the total energy `T + V` is conserved to
/// 1e-9 relative (RK4's local error is O(h⁵)).
#[test]
fn free_tree_conserves_energy() {
    let mut rng = Rng::new(0x5EE0);
    let mut worst: f64 = 0.0;
    for c in 0..12 {
        let mut arm = random_spatial_arm(&mut rng, c + 1);
        for b in &mut arm.bodies {
            b.friction = 0.0;
            b.coulomb = 0.0;
        }
        let n = arm.dof();
        let (q0, qd0, _) = random_state(&mut rng, n);
        let f = |y: &[f64]| -> Vec<f64> {
            let (q, qd) = y.split_at(n);
            let zero = vec![0.0; n];
            let b = id(&arm, q, qd, &zero, G);
            let m = mass(&arm, q);
            let qdd = m.cholesky().unwrap().solve(&(-b));
            qd.iter().copied().chain(qdd.iter().copied()).collect()
        };
        let energy = |y: &[f64]| kinetic(&arm, &y[..n], &y[n..]) + potential(&arm, &y[..n]);
        let mut y: Vec<f64> = q0.iter().chain(qd0.iter()).copied().collect();
        let e0 = energy(&y);
        let h = 1e-4;
        for _ in 0..10_000 {
            let k1 = f(&y);
            let k2 = f(&axpy(&y, 0.5 * h, &k1));
            let k3 = f(&axpy(&y, 0.5 * h, &k2));
            let k4 = f(&axpy(&y, h, &k3));
            for i in 0..2 * n {
                y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        let scale_e = kinetic(&arm, &q0, &qd0).max(1e-3);
        let drift = (energy(&y) - e0).abs() / scale_e;
        worst = worst.max(drift);
        assert!(drift < 1e-9, "case {c}: energy drift {drift:e}");
    }
    println!(
        "free-tree RK4 energy drift over 1 s: {worst:e} (relative to the initial kinetic energy)"
    );
}
