//! Slotine–Li regressor of a spatial arm, linear in each body's inertial parameters with the
//! centres of mass known (geometry is not uncertain):
//! `Y(q, q̇, q̇_r, q̈_r) θ = M(q) q̈_r + C(q, q̇) q̇_r + G(q)` with the Christoffel `C` of
//! [`coriolis`](super::coriolis) and the armature on the diagonal.
//!
//! Parameters of body `k` ([`body_parameters`], [`BODY_PARAMS`] = 8): `θ_k = (m, I_xx, I_yy,
//! I_zz, I_xy, I_xz, I_yz, Ge² I_m)`: the mass, the inertia tensor about the centre of mass in
//! the body frame, the reflected rotor inertia. The body's spatial inertia at the world origin is
//! linear in them: `I_k = m [[1, −[c]×], [[c]×, −[c]×[c]×]] + [[0, 0], [0, R I_c Rᵀ]]`.
//! With the Echeandia–Wensing form of `C` (see [`coriolis`](super::coriolis)),
//! `τ = Σ_k J_kᵀ f_k`, `f_k = I_k a_k + B(I_k, v_k) v_{r,k}`,
//! `a_k = a_g + J_k q̈_r + J̇_k q̇_r` (`a_g = (0, 0, g, 0, 0, 0)` for gravity, `J̇_k q̇_r =
//! Σ_j ṡ_j q̇_{r,j}`, `ṡ_j = v_j × s_j`), `v_{r,k} = J_k q̇_r`,
//! `B(I, v) u = ½[v ×* (I u) + u ×* (I v) − I (v × u)]`, all linear in `I_k`; the armature adds
//! `q̈_{r,k}` on row `k`. Column `8k + p` is the torque of the unit parameter `p` of body `k`.
//! Requires [`update_kinematics`](super::forward_kinematics::update_kinematics) at `(q, q̇)`.
//! O(n·depth). No allocation.
use crate::spatial::algebra::{Inertia, Motion};
use crate::spatial::arm::{SpatialArm, SpatialArmData, SpatialBody};
use crate::spatial::se3::{skew, Mat3, Vec3};
use nalgebra::DMatrix;

/// Parameters per body.
pub const BODY_PARAMS: usize = 8;

/// Names of the parameters of one body, in column order.
pub const BODY_PARAM_NAMES: [&str; BODY_PARAMS] =
    ["m", "Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz", "armature"];

/// `θ_k` of a body: `(m, I_xx, I_yy, I_zz, I_xy, I_xz, I_yz, Ge² I_m)`.
pub fn body_parameters(b: &SpatialBody) -> [f64; BODY_PARAMS] {
    let i = &b.inertia;
    [
        b.mass,
        i[(0, 0)],
        i[(1, 1)],
        i[(2, 2)],
        i[(0, 1)],
        i[(0, 2)],
        i[(1, 2)],
        b.reflected_inertia(),
    ]
}

/// The symmetric basis tensor of inertia entry `p` (1…6 as in [`body_parameters`]).
pub fn inertia_basis(p: usize) -> Mat3 {
    let mut e = Mat3::zeros();
    let (a, b) = match p {
        1 => (0, 0),
        2 => (1, 1),
        3 => (2, 2),
        4 => (0, 1),
        5 => (0, 2),
        _ => (1, 2),
    };
    e[(a, b)] = 1.0;
    e[(b, a)] = 1.0;
    e
}

/// `f = I a + ½[v ×* (I u) + u ×* (I v) − I (v × u)]` for one inertia.
#[inline]
fn body_force(i: &Inertia, a: &Motion, v: &Motion, u: &Motion) -> [f64; 6] {
    let ia = i.apply(a);
    let iu = i.apply(u);
    let iv = i.apply(v);
    let ivu = i.apply(&v.cross(u));
    let t1 = v.cross_force(&iu);
    let t2 = u.cross_force(&iv);
    let lin = ia.lin + 0.5 * (t1.lin + t2.lin - ivu.lin);
    let ang = ia.ang + 0.5 * (t1.ang + t2.ang - ivu.ang);
    [lin.x, lin.y, lin.z, ang.x, ang.y, ang.z]
}

/// Fill rows `row0..row0+n`, columns `col0..col0+8n` of `out` with the arm's regressor for the
/// reference joint velocity `qd_r` and acceleration `qdd_r` under gravity `g` (m/s², along −z).
/// `data` must hold [`update_kinematics`](super::forward_kinematics::update_kinematics) at the
/// actual `(q, q̇)`; its scratch `a` and the Coriolis scratch are overwritten.
#[allow(clippy::too_many_arguments)]
pub fn arm_regressor(
    arm: &SpatialArm,
    data: &mut SpatialArmData,
    qd_r: &[f64],
    qdd_r: &[f64],
    g: f64,
    out: &mut DMatrix<f64>,
    row0: usize,
    col0: usize,
) {
    let n = arm.dof();
    for r in 0..n {
        for c in 0..BODY_PARAMS * n {
            out[(row0 + r, col0 + c)] = 0.0;
        }
    }
    let a_g = Motion::new(Vec3::new(0.0, 0.0, g), Vec3::zeros());
    // Forward pass: reference velocities v_r,k (in the Coriolis scratch `sdot`) and reference
    // accelerations a_k (in the RNEA scratch `a`).
    for k in 0..n {
        let s = data.s[k];
        let (vrp, ap) = match arm.bodies[k].parent {
            Some(p) => (data.sdot[p], data.a[p]),
            None => (Motion::zero(), a_g),
        };
        let sdot = data.v[k].cross(&s);
        let vrk = vrp.add_scaled(&s, qd_r[k]);
        data.a[k] = ap.add_scaled(&s, qdd_r[k]).add_scaled(&sdot, qd_r[k]);
        data.sdot[k] = vrk;
    }
    for k in 0..n {
        let rot = data.body_pose[k].rotation;
        let c = data.com_w[k];
        let v = data.v[k];
        let u = data.sdot[k];
        let a = data.a[k];
        for p in 0..BODY_PARAMS - 1 {
            let inertia = if p == 0 {
                let cx = skew(&c);
                Inertia {
                    mass: 1.0,
                    h: c,
                    i_o: -(cx * cx),
                }
            } else {
                Inertia {
                    mass: 0.0,
                    h: Vec3::zeros(),
                    i_o: rot * inertia_basis(p) * rot.transpose(),
                }
            };
            let f = body_force(&inertia, &a, &v, &u);
            let mut j = Some(k);
            while let Some(jj) = j {
                let sj = data.s[jj];
                let tau = sj.lin.x * f[0]
                    + sj.lin.y * f[1]
                    + sj.lin.z * f[2]
                    + sj.ang.x * f[3]
                    + sj.ang.y * f[4]
                    + sj.ang.z * f[5];
                out[(row0 + jj, col0 + BODY_PARAMS * k + p)] = tau;
                j = arm.bodies[jj].parent;
            }
        }
        out[(row0 + k, col0 + BODY_PARAMS * k + BODY_PARAMS - 1)] = qdd_r[k];
    }
}
