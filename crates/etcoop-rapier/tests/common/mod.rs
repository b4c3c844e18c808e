//! Shared test helpers: the paper's 3-D system at its start pose and an RK4 integration of the
//! exact closed-chain dynamics (`etcoop_model::spatial::algorithms::closed_chain`) with the object
//! orientation as a unit quaternion (renormalised after every step).
#![allow(dead_code)]
use etcoop_model::spatial::algorithms::closed_chain::closed_chain_dynamics;
use etcoop_model::spatial::presets::{paper_3d_ik_guess, paper_3d_system};
use etcoop_model::spatial::se3::{quat_normalise, quat_rate, quat_to_rotation, Pose, Vec3};
use etcoop_model::spatial::{SpatialSystem, SpatialSystemData};

/// The paper's start pose of the object: centre (0.15, 0, 0.1) m, level.
pub fn start_pose() -> Pose {
    Pose::from_translation([0.15, 0.0, 0.1])
}

/// `paper_3d_system()` and the joint angles holding the object at [`start_pose`].
pub fn paper_3d_passive() -> (SpatialSystem, Vec<f64>) {
    let sys = paper_3d_system();
    let q0 = sys
        .grasp_configuration(&start_pose(), &paper_3d_ik_guess())
        .expect("start pose reachable")
        .as_slice()
        .to_vec();
    (sys, q0)
}

/// Exact plant state `[q, q̇, p_o, quat (w,x,y,z), ν_o]`, integrated by RK4.
pub struct Exact {
    pub sys: SpatialSystem,
    pub ws: SpatialSystemData,
    pub y: Vec<f64>,
    pub t: f64,
    nj: usize,
    k: [Vec<f64>; 4],
    tmp: Vec<f64>,
    zeros: Vec<f64>,
}

impl Exact {
    pub fn new(sys: &SpatialSystem, q0: &[f64], x_o: &Pose) -> Self {
        let nj = sys.n_joints();
        let mut y = vec![0.0; 2 * nj + 13];
        y[..nj].copy_from_slice(q0);
        let p = x_o.translation;
        y[2 * nj..2 * nj + 3].copy_from_slice(&[p.x, p.y, p.z]);
        let q = etcoop_model::spatial::se3::rotation_to_quat(&x_o.rotation);
        y[2 * nj + 3..2 * nj + 7].copy_from_slice(&q);
        let len = y.len();
        Exact {
            sys: sys.clone(),
            ws: sys.data(),
            y,
            t: 0.0,
            nj,
            k: std::array::from_fn(|_| vec![0.0; len]),
            tmp: vec![0.0; len],
            zeros: vec![0.0; nj],
        }
    }

    pub fn q(&self) -> &[f64] {
        &self.y[..self.nj]
    }

    pub fn qd(&self) -> &[f64] {
        &self.y[self.nj..2 * self.nj]
    }

    pub fn object_pose(&self) -> Pose {
        pose_of(&self.y[2 * self.nj..2 * self.nj + 7])
    }

    pub fn object_twist(&self) -> [f64; 6] {
        std::array::from_fn(|c| self.y[2 * self.nj + 7 + c])
    }

    fn deriv(
        sys: &SpatialSystem,
        ws: &mut SpatialSystemData,
        nj: usize,
        y: &[f64],
        tau: &[f64],
        tau_d: &[f64],
        out: &mut [f64],
    ) {
        let x = pose_of(&y[2 * nj..2 * nj + 7]);
        let nu: [f64; 6] = std::array::from_fn(|c| y[2 * nj + 7 + c]);
        closed_chain_dynamics(sys, ws, &y[..nj], &y[nj..2 * nj], &x, &nu, tau, tau_d)
            .expect("closed chain solves");
        out[..nj].copy_from_slice(&y[nj..2 * nj]);
        out[nj..2 * nj].copy_from_slice(&ws.qdd);
        out[2 * nj..2 * nj + 3].copy_from_slice(&nu[..3]);
        let quat = [y[2 * nj + 3], y[2 * nj + 4], y[2 * nj + 5], y[2 * nj + 6]];
        let qr = quat_rate(quat, [nu[3], nu[4], nu[5]]);
        out[2 * nj + 3..2 * nj + 7].copy_from_slice(&qr);
        out[2 * nj + 7..2 * nj + 13].copy_from_slice(&ws.xodd);
    }

    /// One RK4 step of length `h` with `tau` held.
    pub fn step(&mut self, tau: &[f64], h: f64) {
        let n = self.y.len();
        let zeros = std::mem::take(&mut self.zeros);
        let coef = [0.0, 0.5, 0.5, 1.0];
        for s in 0..4 {
            if s == 0 {
                self.tmp.copy_from_slice(&self.y);
            } else {
                for i in 0..n {
                    self.tmp[i] = self.y[i] + coef[s] * h * self.k[s - 1][i];
                }
            }
            let (sys, ws, nj) = (&self.sys, &mut self.ws, self.nj);
            let mut ks = std::mem::take(&mut self.k[s]);
            Self::deriv(sys, ws, nj, &self.tmp, tau, &zeros, &mut ks);
            self.k[s] = ks;
        }
        for i in 0..n {
            self.y[i] +=
                h / 6.0 * (self.k[0][i] + 2.0 * self.k[1][i] + 2.0 * self.k[2][i] + self.k[3][i]);
        }
        let o = 2 * self.nj + 3;
        let qn = quat_normalise([self.y[o], self.y[o + 1], self.y[o + 2], self.y[o + 3]]);
        self.y[o..o + 4].copy_from_slice(&qn);
        self.zeros = zeros;
        self.t += h;
    }
}

fn pose_of(s: &[f64]) -> Pose {
    Pose::new(
        quat_to_rotation([s[3], s[4], s[5], s[6]]),
        Vec3::new(s[0], s[1], s[2]),
    )
}
