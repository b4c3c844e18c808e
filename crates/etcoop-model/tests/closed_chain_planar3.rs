//! Witnesses of the one-pass kernel for two planar 3-joint arms (`closed_chain_planar3.rs`, the
//! path `closed_chain_dynamics` takes for the paper's shape):
//! - independent algorithm: bit-identical to the component-wise path
//!   (`closed_chain_dynamics_general`: `arm_terms`, the per-arm blocks, the tail) in every output
//!   and every piece of scratch data it hands on, on the paper preset and on random systems with
//!   friction, at consistent and at inconsistent states (ε ≠ 0);
//! - the integrator-stage variant (`closed_chain_acceleration`) gives the same bits in what it
//!   promises (q̈, ẍ_o, F, ε, ε̇), starting from a workspace that holds another state;
//! - finite differences: its tool Jacobian is the derivative of its own tool pose, its `ε̇` the
//!   derivative of its own `ε` along the motion;
//! - invariant: the power balance `d/dt (T + V) = q̇ᵀ(τ − τ_d) − q̇ᵀB(q̇)` at consistent states
//!   (the grasp wrenches do no work when `ε̇ = 0`), with `d/dt T` from the kernel's `q̈`, `ẍ_o`
//!   and a central difference of its `M`.
mod common;

use common::*;
use etcoop_model::algorithms::closed_chain::{
    closed_chain_acceleration, closed_chain_dynamics, closed_chain_dynamics_general,
};
use etcoop_model::presets::paper_system;
use etcoop_model::{wrap_angle, SystemData, SystemModel};
use nalgebra::DVector;

struct Case {
    sys: SystemModel,
    q: Vec<f64>,
    qd: Vec<f64>,
    xo: [f64; 3],
    xod: [f64; 3],
    tau: Vec<f64>,
    tau_d: Vec<f64>,
}

/// Paper-preset and random two-arm 3-joint systems; `perturb` adds joint offsets so that ε ≠ 0.
fn cases(n: usize, perturb: f64) -> Vec<Case> {
    let mut rng = Rng::new(0x91A3);
    (0..n)
        .map(|i| {
            let (sys, xo, q) = if i % 2 == 0 {
                let sys = paper_system();
                let xo = [
                    0.1 + rng.range(-0.05, 0.05),
                    0.1 + rng.range(-0.05, 0.05),
                    rng.range(-0.1, 0.1),
                ];
                let q = sys.grasp_configuration(xo).expect("reachable");
                (sys, xo, q.as_slice().to_vec())
            } else {
                random_system(&mut rng, &[3, 3])
            };
            let xod = [
                rng.range(-0.5, 0.5),
                rng.range(-0.5, 0.5),
                rng.range(-1.0, 1.0),
            ];
            let mut qd = sys
                .grasp_velocity(&DVector::from_vec(q.clone()), xo, xod)
                .as_slice()
                .to_vec();
            let mut q = q;
            for v in q.iter_mut().chain(qd.iter_mut()) {
                *v += perturb * rng.range(-1.0, 1.0);
            }
            let tau = rng.vec(6, -5.0, 5.0);
            let tau_d = rng.vec(6, -1.0, 1.0);
            Case {
                sys,
                q,
                qd,
                xo,
                xod,
                tau,
                tau_d,
            }
        })
        .collect()
}

fn eval(c: &Case, general: bool) -> SystemData {
    let mut ws = c.sys.data();
    let f = if general {
        closed_chain_dynamics_general
    } else {
        closed_chain_dynamics
    };
    f(&c.sys, &mut ws, &c.q, &c.qd, c.xo, c.xod, &c.tau, &c.tau_d).expect("solves");
    ws
}

fn bits(v: impl IntoIterator<Item = f64>) -> Vec<u64> {
    v.into_iter().map(f64::to_bits).collect()
}

fn flat2(v: &[[f64; 2]]) -> Vec<f64> {
    v.iter().flatten().copied().collect()
}

#[test]
fn one_pass_kernel_is_bit_identical_to_the_general_path() {
    let mut checked = 0;
    for perturb in [0.0, 1e-3, 0.2] {
        for c in cases(400, perturb) {
            let (a, b) = (eval(&c, false), eval(&c, true));
            let same = |what: &str, x: Vec<f64>, y: Vec<f64>| {
                assert_eq!(bits(x), bits(y), "{what} differs (perturb {perturb})");
            };
            same("qdd", a.qdd.clone(), b.qdd.clone());
            same("xodd", a.xodd.to_vec(), b.xodd.to_vec());
            same("wrench", a.wrench.clone(), b.wrench.clone());
            same("eps", a.eps.clone(), b.eps.clone());
            same("eps_dot", a.eps_dot.clone(), b.eps_dot.clone());
            same(
                "constraint matrix factor",
                a.a.as_slice().to_vec(),
                b.a.as_slice().to_vec(),
            );
            same(
                "wt",
                a.wt.iter().flatten().flatten().copied().collect(),
                b.wt.iter().flatten().flatten().copied().collect(),
            );
            for (da, db) in a.arms.iter().zip(&b.arms) {
                same("theta", da.theta.clone(), db.theta.clone());
                same("joint_pos", flat2(&da.joint_pos), flat2(&db.joint_pos));
                same("com_pos", flat2(&da.com_pos), flat2(&db.com_pos));
                same("tool_pose", da.tool_pose.to_vec(), db.tool_pose.to_vec());
                same("omega", da.omega.clone(), db.omega.clone());
                same("joint_vel", flat2(&da.joint_vel), flat2(&db.joint_vel));
                same("com_vel", flat2(&da.com_vel), flat2(&db.com_vel));
                same("tool_twist", da.tool_twist.to_vec(), db.tool_twist.to_vec());
                same(
                    "jac",
                    da.jac.as_slice().to_vec(),
                    db.jac.as_slice().to_vec(),
                );
                same(
                    "jac_dot",
                    da.jac_dot.as_slice().to_vec(),
                    db.jac_dot.as_slice().to_vec(),
                );
                same("jdot_qd", da.jdot_qd.to_vec(), db.jdot_qd.to_vec());
                same(
                    "mass",
                    da.mass.as_slice().to_vec(),
                    db.mass.as_slice().to_vec(),
                );
                same(
                    "bias",
                    da.bias.as_slice().to_vec(),
                    db.bias.as_slice().to_vec(),
                );
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 1200);
}

#[test]
fn kernel_jacobian_and_eps_dot_match_finite_differences() {
    let h = 1e-6;
    let mut worst_j = 0.0f64;
    let mut worst_e = 0.0f64;
    for c in cases(100, 1e-3) {
        let base = eval(&c, false);
        // J: ∂ tool_pose / ∂q_j, central differences of the kernel's own tool pose.
        for j in 0..6 {
            let mut cp = clone_case(&c);
            let mut cm = clone_case(&c);
            cp.q[j] += h;
            cm.q[j] -= h;
            let (wp, wm) = (eval(&cp, false), eval(&cm, false));
            let arm = j / 3;
            for r in 0..3 {
                let fd = (wp.arms[arm].tool_pose[r] - wm.arms[arm].tool_pose[r]) / (2.0 * h);
                worst_j = worst_j.max((fd - base.arms[arm].jac[(r, j % 3)]).abs());
            }
        }
        // ε̇: d/dt ε along (q̇, ẋ_o).
        let mut cp = clone_case(&c);
        let mut cm = clone_case(&c);
        for j in 0..6 {
            cp.q[j] += h * c.qd[j];
            cm.q[j] -= h * c.qd[j];
        }
        for l in 0..3 {
            cp.xo[l] += h * c.xod[l];
            cm.xo[l] -= h * c.xod[l];
        }
        let (wp, wm) = (eval(&cp, false), eval(&cm, false));
        for r in 0..6 {
            let fd = (wp.eps[r] - wm.eps[r]) / (2.0 * h);
            worst_e = worst_e.max((fd - base.eps_dot[r]).abs());
        }
    }
    assert!(worst_j < 1e-8, "J vs finite differences: {worst_j:e}");
    assert!(worst_e < 1e-8, "eps_dot vs finite differences: {worst_e:e}");
}

fn clone_case(c: &Case) -> Case {
    Case {
        sys: c.sys.clone(),
        q: c.q.clone(),
        qd: c.qd.clone(),
        xo: c.xo,
        xod: c.xod,
        tau: c.tau.clone(),
        tau_d: c.tau_d.clone(),
    }
}

#[test]
fn kernel_satisfies_the_power_balance_at_consistent_states() {
    let h = 1e-6;
    let mut worst = 0.0f64;
    for c in cases(200, 0.0) {
        let ws = eval(&c, false);
        let sys = &c.sys;
        // d/dt T = q̇ᵀ M q̈ + ½ q̇ᵀ Ṁ q̇ + ẋ_oᵀ M_o ẍ_o, Ṁ by central differences along q̇.
        let mut cp = clone_case(&c);
        let mut cm = clone_case(&c);
        for j in 0..6 {
            cp.q[j] += h * c.qd[j];
            cm.q[j] -= h * c.qd[j];
        }
        let (wp, wm) = (eval(&cp, false), eval(&cm, false));
        let mut dt = 0.0;
        let mut scale = 0.0f64;
        for i in 0..2 {
            let m = &ws.arms[i].mass;
            let mdot = (&wp.arms[i].mass - &wm.arms[i].mass) / (2.0 * h);
            for r in 0..3 {
                for s in 0..3 {
                    let (qr, qs) = (c.qd[3 * i + r], c.qd[3 * i + s]);
                    let t1 = qr * m[(r, s)] * ws.qdd[3 * i + s];
                    let t2 = 0.5 * qr * mdot[(r, s)] * qs;
                    dt += t1 + t2;
                    scale = scale.max(t1.abs()).max(t2.abs());
                }
            }
        }
        let mo = sys.object.mass_diag();
        for l in 0..3 {
            let t = c.xod[l] * mo[l] * ws.xodd[l];
            dt += t;
            scale = scale.max(t.abs());
        }
        // d/dt V = Σ m g ċ_z + m_o g ż_o.
        let g = sys.gravity;
        let mut dv = sys.object.mass * g * c.xod[1];
        for (arm, d) in sys.arms.iter().zip(&ws.arms) {
            for (l, v) in arm.links.iter().zip(&d.com_vel) {
                dv += l.mass * g * v[1];
            }
        }
        // Power in: q̇ᵀ(τ − τ_d − B(q̇)).
        let mut p = 0.0;
        for (i, arm) in sys.arms.iter().enumerate() {
            for (j, l) in arm.links.iter().enumerate() {
                let k = 3 * i + j;
                let t = c.qd[k] * (c.tau[k] - c.tau_d[k] - l.friction_torque(c.qd[k]));
                p += t;
                scale = scale.max(t.abs());
            }
        }
        worst = worst.max((dt + dv - p).abs() / scale.max(1.0));
    }
    assert!(worst < 1e-6, "power balance residual {worst:e}");
}

#[test]
fn stage_variant_gives_the_same_accelerations() {
    let cs = cases(300, 1e-3);
    let mut checked = 0;
    for (c, other) in cs.iter().zip(cs.iter().skip(2)) {
        if c.sys != other.sys {
            continue;
        }
        let full = eval(c, false);
        // A workspace that last described another state of the same system.
        let mut ws = eval(other, false);
        closed_chain_acceleration(&c.sys, &mut ws, &c.q, &c.qd, c.xo, c.xod, &c.tau, &c.tau_d)
            .expect("solves");
        assert_eq!(bits(ws.qdd.clone()), bits(full.qdd.clone()));
        assert_eq!(bits(ws.xodd), bits(full.xodd));
        assert_eq!(bits(ws.wrench.clone()), bits(full.wrench.clone()));
        assert_eq!(bits(ws.eps.clone()), bits(full.eps.clone()));
        assert_eq!(bits(ws.eps_dot.clone()), bits(full.eps_dot.clone()));
        checked += 1;
    }
    assert!(checked > 100, "{checked} pairs");
}

/// `wrap_angle` skips the fmod for |a| < 2π: the same bits as the plain `%` formula everywhere.
#[test]
fn wrap_angle_fast_path_matches_the_fmod_formula() {
    let tau = std::f64::consts::TAU;
    let reference = |a: f64| {
        let mut x = a % tau;
        if x <= -std::f64::consts::PI {
            x += tau;
        } else if x > std::f64::consts::PI {
            x -= tau;
        }
        x
    };
    let mut rng = Rng::new(0xA16);
    let mut vals = vec![
        0.0,
        -0.0,
        tau,
        -tau,
        tau.next_down(),
        (-tau).next_up(),
        2.0 * tau,
        -2.0 * tau,
        (2.0 * tau).next_down(),
        (-2.0 * tau).next_up(),
        1e300,
        -3.5e-310,
        f64::INFINITY,
    ];
    vals.extend((0..200_000).map(|_| rng.range(-40.0, 40.0)));
    vals.extend((0..10_000).map(|_| rng.range(-1e-12, 1e-12)));
    for a in vals {
        assert_eq!(wrap_angle(a).to_bits(), reference(a).to_bits(), "a = {a:e}");
    }
}
