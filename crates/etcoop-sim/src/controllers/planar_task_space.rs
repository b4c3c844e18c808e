//! The planar system as a [`TaskSpace`]: [`ObjectSpace`] (task `(p_x, p_z, φ)`, `m = 3`,
//! wrenches `3k`) and its regressor and adaptation law ([`PlanarEstimator`]). Every product
//! keeps the fixed-size (`Vector3`, `Matrix3`) arithmetic of [`ObjectSpace`], so the laws
//! written over [`TaskSpace`] give the planar results bit for bit.
use super::adaptation::{Adaptation, AdaptationParams};
use super::object_space::{v3, ObjectSpace};
use super::regressor::{Regressor, RegressorKind, RegressorTerms};
use super::task_space::{Estimator, InitialEstimate, TaskSpace};
use super::{Measurement, Reference};
use crate::error::SimError;
use etcoop_model::algorithms::forward_kinematics::{forward_kinematics, update_kinematics};
use etcoop_model::algorithms::grasp_map::{
    grasp_bias, grasp_pinv_apply, grasp_pose, grasp_transpose,
};
use etcoop_model::algorithms::gravity::gravity_torque;
use etcoop_model::algorithms::inverse_kinematics::inverse_kinematics_3r;
use etcoop_model::algorithms::jacobian::tool_jacobian;
use etcoop_model::algorithms::jacobian_derivative::tool_jacobian_derivative;
use nalgebra::{DMatrix, Matrix3, Vector3};

impl TaskSpace for ObjectSpace {
    type Estimator = PlanarEstimator;

    fn dim(&self) -> usize {
        3
    }

    fn n_joints(&self) -> usize {
        self.belief.n_joints()
    }

    fn n_arms(&self) -> usize {
        self.belief.n_arms()
    }

    fn arm_dof(&self, i: usize) -> usize {
        self.belief.arms[i].dof()
    }

    fn n_wrench(&self) -> usize {
        3 * self.belief.n_arms()
    }

    fn is_angle(&self, i: usize) -> bool {
        i == 2
    }

    fn evaluate(&mut self, m: &Measurement) -> Result<(), SimError> {
        self.update(m.q, m.qd, m.xo, m.xod)
    }

    fn measured(&self, m: &Measurement, xi: &mut [f64], xi_dot: &mut [f64]) {
        xi[..3].copy_from_slice(&m.xo);
        xi_dot[..3].copy_from_slice(&m.xod);
    }

    fn task_reference(&self, r: &Reference, x: &mut [f64], v: &mut [f64], a: &mut [f64]) {
        x[..3].copy_from_slice(&r.x);
        v[..3].copy_from_slice(&r.v);
        a[..3].copy_from_slice(&r.a);
    }

    fn eta_mul(&self, v: &[f64], out: &mut [f64]) {
        ObjectSpace::eta_mul(self, sv3(v), out);
    }

    fn eta_t_pinv_mul(&mut self, v: &[f64], out: &mut [f64]) {
        ObjectSpace::eta_t_pinv_mul(self, sv3(v), out);
    }

    fn mbar_mul(&self, v: &[f64], out: &mut [f64]) {
        let w = self.rd.mbar * sv3(v);
        out[..3].copy_from_slice(w.as_slice());
    }

    fn mbar_quadratic(&self, v: &[f64]) -> f64 {
        let v = sv3(v);
        (v.transpose() * self.rd.mbar * v)[0]
    }

    fn reference_motion(
        &mut self,
        m: &Measurement,
        v: &[f64],
        a: &[f64],
        qd_r: &mut [f64],
        qdd_r: &mut [f64],
    ) {
        let mut tmp = std::mem::take(&mut self.buf2);
        ObjectSpace::reference_motion(self, sv3(v), sv3(a), m.xod, qd_r, qdd_r, &mut tmp);
        self.buf2 = tmp;
    }

    fn projector(&self) -> &DMatrix<f64> {
        &self.proj
    }

    fn internal_map(&self) -> &DMatrix<f64> {
        &self.internal_map
    }

    fn internal(&self, f: &[f64], out: &mut [f64]) {
        ObjectSpace::internal(self, f, out);
    }

    fn jt_mul(&self, v: &[f64], out: &mut [f64]) {
        ObjectSpace::jt_mul(self, v, out);
    }

    fn statics(&mut self, m: &Measurement) -> Result<(), SimError> {
        for i in 0..self.belief.n_arms() {
            self.ws.wt[i] = grasp_transpose(m.xo, &self.belief.grasps[i]);
        }
        let mut off = 0;
        for (arm, d) in self.belief.arms.iter().zip(self.ws.arms.iter_mut()) {
            let n = arm.dof();
            forward_kinematics(arm, d, &m.q[off..off + n]);
            tool_jacobian(arm, d);
            gravity_torque(arm, d, self.belief.gravity);
            off += n;
        }
        Ok(())
    }

    fn gravity_share(&mut self, out: &mut [f64]) {
        let go = self.belief.object.gravity_wrench(self.belief.gravity);
        grasp_pinv_apply(&self.ws.wt, go, out);
    }

    fn gravity_plus_jt(&self, f: &[f64], tau: &mut [f64]) {
        let mut off = 0;
        for (i, d) in self.ws.arms.iter().enumerate() {
            let n = self.belief.arms[i].dof();
            for j in 0..n {
                let mut s = d.gravity[j];
                for r in 0..3 {
                    s += d.jac[(r, j)] * f[3 * i + r];
                }
                tau[off + j] = s;
            }
            off += n;
        }
    }

    /// Closed-form inverse kinematics of each arm at the desired grasp pose:
    /// `q_d,i = IK_i(g_i(x_d))`, `q̇_d,i = J_i(q_d)⁻¹ W_iᵀ(x_d) ẋ_d`,
    /// `q̈_d,i = J_i(q_d)⁻¹(W_iᵀ ẍ_d + Ẇ_iᵀ ẋ_d − J̇_i(q_d, q̇_d) q̇_d,i)`.
    fn desired_joint_motion(
        &mut self,
        _m: &Measurement,
        x: &[f64],
        v: &[f64],
        a: &[f64],
        q_d: &mut [f64],
        qd_d: &mut [f64],
        qdd_d: &mut [f64],
    ) -> Result<(), SimError> {
        let (x, v, a) = ([x[0], x[1], x[2]], [v[0], v[1], v[2]], [a[0], a[1], a[2]]);
        let mut off = 0;
        for i in 0..self.belief.n_arms() {
            let arm = &self.belief.arms[i];
            let n = arm.dof();
            let g = &self.belief.grasps[i];
            let qi = inverse_kinematics_3r(arm, i, grasp_pose(x, g))
                .map_err(|e| SimError::Config(format!("et-smc: desired configuration: {e}")))?;
            q_d[off..off + n].copy_from_slice(&qi);
            let d = &mut self.wsd.arms[i];
            // J(q_d) (velocities zero for now), then q̇_d = J⁻¹ Wᵀ ẋ_d.
            let zero = [0.0; 3];
            update_kinematics(arm, d, &qi, &zero[..n]);
            tool_jacobian(arm, d);
            let mut jm = Matrix3::zeros();
            for rr in 0..3 {
                for c in 0..n {
                    jm[(rr, c)] = d.jac[(rr, c)];
                }
            }
            let ji = jm.try_inverse().ok_or_else(|| {
                SimError::Config(format!(
                    "et-smc: arm {} singular at the desired configuration",
                    i + 1
                ))
            })?;
            let wt = grasp_transpose(x, g);
            let mul = |m: &[[f64; 3]; 3], v: [f64; 3]| {
                Vector3::new(
                    m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
                    m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
                    m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
                )
            };
            let qdi = ji * mul(&wt, v);
            let qdi_a = [qdi[0], qdi[1], qdi[2]];
            update_kinematics(arm, d, &qi, &qdi_a[..n]);
            tool_jacobian_derivative(arm, d, &qdi_a[..n]);
            let acc = mul(&wt, a) + v3(grasp_bias(x, v, g)) - v3(d.jdot_qd);
            let qddi = ji * acc;
            for j in 0..n {
                qd_d[off + j] = qdi[j];
                qdd_d[off + j] = qddi[j];
            }
            off += n;
        }
        Ok(())
    }

    fn desired_load(&mut self, a: &[f64], out: &mut [f64]) {
        let obj = &self.belief.object;
        let go = obj.gravity_wrench(self.belief.gravity);
        let wo = [
            obj.mass * a[0] + go[0],
            obj.mass * a[1] + go[1],
            obj.inertia * a[2] + go[2],
        ];
        grasp_pinv_apply(&self.ws.wt, wo, out);
    }

    fn arm_model_torque(
        &mut self,
        i: usize,
        qd_r: &[f64],
        qdd_r: &[f64],
        f: &[f64],
        out: &mut [f64],
    ) {
        let arm = &self.belief.arms[i];
        let n = arm.dof();
        let d = &mut self.ws.arms[i];
        gravity_torque(arm, d, self.belief.gravity);
        for j in 0..n {
            let mut t = d.gravity[j] + arm.links[j].friction_torque(qd_r[j]);
            for c in 0..n {
                t += d.mass[(j, c)] * qdd_r[c] + d.coriolis[(j, c)] * qd_r[c];
            }
            for rr in 0..3 {
                t += d.jac[(rr, j)] * f[3 * i + rr];
            }
            out[j] = t;
        }
    }
}

/// A planar task vector (`m = 3`) from a slice.
fn sv3(v: &[f64]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

/// The planar system's regressor ([`super::regressor`]) and adaptation law
/// ([`super::adaptation`]).
#[derive(Clone, Debug)]
pub struct PlanarEstimator {
    /// The regressor (layout and names of Λ̂).
    pub reg: Regressor,
    /// The adaptation law.
    pub adapt: Adaptation,
    theta0: Vec<f64>,
}

impl PlanarEstimator {
    /// For the belief in `os`: the regressor of `kind` with `terms`, the law `adaptation`, and
    /// `Λ̂(0)` the belief's parameters or zero, projected onto the law's box.
    pub fn new(
        os: &ObjectSpace,
        kind: RegressorKind,
        terms: &RegressorTerms,
        adaptation: &AdaptationParams,
        initial: InitialEstimate,
    ) -> Self {
        let reg = Regressor::new(kind, terms, &os.belief);
        let belief_params = reg.parameters(&os.belief, None);
        let adapt = Adaptation::new(adaptation, &reg, &belief_params, os.belief.n_joints());
        let mut theta0 = match initial {
            InitialEstimate::Belief => belief_params,
            InitialEstimate::Zero => vec![0.0; reg.len()],
        };
        adapt.project(&mut theta0);
        PlanarEstimator { reg, adapt, theta0 }
    }
}

impl Estimator<ObjectSpace> for PlanarEstimator {
    fn theta0(&self) -> &[f64] {
        &self.theta0
    }

    fn state_len(&self) -> usize {
        self.adapt.state_len()
    }

    fn fill(
        &mut self,
        ts: &mut ObjectSpace,
        m: &Measurement,
        qd_r: &[f64],
        qdd_r: &[f64],
        a: &[f64],
    ) {
        self.reg.fill(ts, m.t, qd_r, qdd_r, sv3(a));
    }

    fn times(&self, _ts: &ObjectSpace, theta: &[f64], tau: &mut [f64]) {
        self.reg.times(theta, tau);
    }

    fn norm_squared(&self, _ts: &ObjectSpace) -> f64 {
        self.reg.norm_squared()
    }

    fn step(
        &mut self,
        ts: &ObjectSpace,
        m: &Measurement,
        w: &[f64],
        dt: f64,
        theta: &mut [f64],
        xs: &mut [f64],
    ) {
        self.adapt.step(&mut self.reg, ts, m, w, dt, theta, xs);
    }

    fn names(&self, _ts: &ObjectSpace) -> Vec<String> {
        self.reg.names().to_vec()
    }

    fn truth(&self, _ts: &ObjectSpace, plant: &crate::plant_kind::PlantKind) -> Option<Vec<f64>> {
        super::regressor::planar_truth(&self.reg, plant)
    }
}
