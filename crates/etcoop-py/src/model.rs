//! The mechanics of a scenario (planar or spatial) from Python: `etcoop.dynamics` (what `etcoop dynamics --json`
//! prints), `etcoop.export_urdf` (what `etcoop export-urdf` writes) and `etcoop.Model`, the
//! compiled system for repeated evaluation (e.g. inside a Python controller).
use crate::convert::{array1, array2, floats};
use crate::scenario::compiled;
use etcoop_model::algorithms::{
    coriolis::coriolis_matrix, crba::mass_matrix, forward_kinematics::update_kinematics,
    grasp_map::grasp_map, gravity::gravity_torque, jacobian::tool_jacobian,
    jacobian_derivative::tool_jacobian_derivative,
};
use etcoop_model::spatial::{SpatialArm, SpatialSystem};
use etcoop_model::{ArmModel, SystemModel};
use nalgebra::DMatrix;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A scenario's true system (arms, object, grasps, gravity); planar or spatial.
#[pyclass(frozen, module = "etcoop._etcoop")]
pub struct Model {
    model: SystemModel,
    spatial: Option<SpatialSystem>,
}

fn spatial_arm_of(model: &SpatialSystem, arm: usize) -> PyResult<&SpatialArm> {
    if arm == 0 || arm > model.n_arms() {
        return Err(PyValueError::new_err(format!(
            "arm {arm}: the scenario has arms 1..={}",
            model.n_arms()
        )));
    }
    Ok(&model.arms[arm - 1])
}

/// `(q, qd)` of `n` joints from Python, checked as the CLI checks `--q`/`--qd`.
fn joints(
    arm: usize,
    n: usize,
    q: &Bound<'_, PyAny>,
    qd: Option<&Bound<'_, PyAny>>,
) -> PyResult<(Vec<f64>, Vec<f64>)> {
    let q = floats(q, "q")?;
    if q.len() != n {
        return Err(PyValueError::new_err(format!(
            "q: arm {arm} has {n} joints, got {} values",
            q.len()
        )));
    }
    let qd = match qd.filter(|o| !o.is_none()) {
        Some(o) => floats(o, "qd")?,
        None => vec![0.0; n],
    };
    if qd.len() != n {
        return Err(PyValueError::new_err(format!(
            "qd: arm {arm} has {n} joints, got {} values",
            qd.len()
        )));
    }
    if let Some(v) = q.iter().chain(&qd).find(|v| !v.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "q/qd: values must be finite, got {v}"
        )));
    }
    Ok((q, qd))
}

/// A spatial arm's dynamics, as `etcoop dynamics --json` prints them: M, C, G, the 6 × n tool
/// Jacobian (rows v_x, v_y, v_z, ω_x, ω_y, ω_z), J̇q̇, the tool pose (position, then the unit
/// quaternion (w, x, y, z)) and its rotation matrix.
fn spatial_dynamics<'py>(
    py: Python<'py>,
    model: &SpatialSystem,
    arm: usize,
    q: &Bound<'py, PyAny>,
    qd: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    use etcoop_model::spatial::algorithms as sa;
    let a = spatial_arm_of(model, arm)?;
    let (q, qd) = joints(arm, a.dof(), q, qd)?;
    let mut d = a.data();
    sa::forward_kinematics::update_kinematics(a, &mut d, &q, &qd);
    sa::jacobian::tool_jacobian(a, &mut d);
    sa::jacobian_derivative::tool_jacobian_derivative(a, &mut d, &qd);
    sa::crba::mass_matrix(a, &mut d);
    sa::coriolis::coriolis_matrix(a, &mut d);
    sa::gravity::gravity_torque(a, &mut d, model.gravity);
    let t = d.tool_pose.translation;
    let quat = etcoop_model::spatial::se3::rotation_to_quat(&d.tool_pose.rotation);
    let pose: Vec<f64> = [t.x, t.y, t.z].iter().chain(quat.iter()).copied().collect();
    let r = d.tool_pose.rotation;
    let rot = DMatrix::from_fn(3, 3, |i, j| r[(i, j)]);
    let out = PyDict::new(py);
    out.set_item("arm", arm)?;
    out.set_item("q", array1(py, &q))?;
    out.set_item("qd", array1(py, &qd))?;
    out.set_item("tool_pose", array1(py, &pose))?;
    out.set_item("tool_rotation", array2(py, &rot))?;
    out.set_item("M", array2(py, &d.mass))?;
    out.set_item("C", array2(py, &d.coriolis))?;
    out.set_item("G", array1(py, d.gravity.as_slice()))?;
    out.set_item("J", array2(py, &d.jac))?;
    out.set_item("Jdot_qd", array1(py, &d.jdot_qd))?;
    Ok(out)
}

impl Model {
    fn planar(&self, what: &str) -> PyResult<&SystemModel> {
        if self.spatial.is_some() {
            return Err(PyValueError::new_err(format!(
                "Model.{what}: planar scenarios only (this one is spatial)"
            )));
        }
        Ok(&self.model)
    }
}

fn arm_of(model: &SystemModel, arm: usize) -> PyResult<&ArmModel> {
    if arm == 0 || arm > model.n_arms() {
        return Err(PyValueError::new_err(format!(
            "arm {arm}: the scenario has arms 1..={}",
            model.n_arms()
        )));
    }
    Ok(&model.arms[arm - 1])
}

fn arm_dynamics<'py>(
    py: Python<'py>,
    model: &SystemModel,
    arm: usize,
    q: &Bound<'py, PyAny>,
    qd: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let a = arm_of(model, arm)?;
    let (q, qd) = joints(arm, a.dof(), q, qd)?;
    // The same evaluation as `etcoop dynamics`.
    let mut d = a.data();
    update_kinematics(a, &mut d, &q, &qd);
    tool_jacobian(a, &mut d);
    tool_jacobian_derivative(a, &mut d, &qd);
    mass_matrix(a, &mut d);
    coriolis_matrix(a, &mut d);
    gravity_torque(a, &mut d, model.gravity);
    let out = PyDict::new(py);
    out.set_item("arm", arm)?;
    out.set_item("q", array1(py, &q))?;
    out.set_item("qd", array1(py, &qd))?;
    out.set_item("tool_pose", array1(py, &d.tool_pose))?;
    out.set_item("M", array2(py, &d.mass))?;
    out.set_item("C", array2(py, &d.coriolis))?;
    out.set_item("G", array1(py, d.gravity.as_slice()))?;
    out.set_item("J", array2(py, &d.jac))?;
    out.set_item("Jdot_qd", array1(py, &d.jdot_qd))?;
    Ok(out)
}

#[pymethods]
impl Model {
    /// `Model(scenario, set=None)`: the system of a built-in, a file or a scenario dict.
    #[new]
    #[pyo3(signature = (scenario, set=None))]
    fn new(scenario: &Bound<'_, PyAny>, set: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let c = compiled(scenario, set)?;
        Ok(Model {
            model: c.model,
            spatial: c.spatial.map(|s| s.model),
        })
    }

    /// One arm's dynamics at `(q, qd)`: `{arm, q, qd, tool_pose, M, C, G, J, Jdot_qd}` as
    /// numpy arrays, as `etcoop dynamics --json` prints them. `arm` is 1-based.
    #[pyo3(signature = (arm, q, qd=None))]
    fn dynamics<'py>(
        &self,
        py: Python<'py>,
        arm: usize,
        q: &Bound<'py, PyAny>,
        qd: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        match &self.spatial {
            Some(sp) => spatial_dynamics(py, sp, arm, q, qd),
            None => arm_dynamics(py, &self.model, arm, q, qd),
        }
    }

    /// The grasp map W (3 × 3k) at the object pose `xo`: `W F` is the wrench of the
    /// end-effector wrenches F about the object's centre of mass.
    fn grasp_map<'py>(&self, py: Python<'py>, xo: [f64; 3]) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let m = self.planar("grasp_map")?;
        let mut w = DMatrix::zeros(3, 3 * m.n_arms());
        grasp_map(xo, &m.grasps, &mut w);
        Ok(array2(py, &w))
    }

    /// G_o = (0, m_o g, 0): the object's weight as a wrench (`M_o ẍ_o + G_o = W F`).
    fn gravity_wrench<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let m = self.planar("gravity_wrench")?;
        Ok(array1(py, &m.object.gravity_wrench(m.gravity)))
    }

    /// The URDF of arm `arm` (1-based), as `etcoop export-urdf` writes it.
    #[pyo3(signature = (arm=1))]
    fn urdf(&self, arm: usize) -> PyResult<String> {
        urdf_of(&self.model, self.spatial.as_ref(), arm)
    }

    /// Number of arms.
    #[getter]
    fn n_arms(&self) -> usize {
        match &self.spatial {
            Some(s) => s.n_arms(),
            None => self.model.n_arms(),
        }
    }

    /// The scenario is spatial (6-D grasps, 3-D object).
    #[getter]
    fn spatial(&self) -> bool {
        self.spatial.is_some()
    }

    /// Joints per arm.
    #[getter]
    fn dofs(&self) -> Vec<usize> {
        match &self.spatial {
            Some(s) => s.arms.iter().map(|a| a.dof()).collect(),
            None => self.model.arms.iter().map(|a| a.dof()).collect(),
        }
    }

    /// Arm names.
    #[getter]
    fn arm_names(&self) -> Vec<String> {
        match &self.spatial {
            Some(s) => s.arms.iter().map(|a| a.name.clone()).collect(),
            None => self.model.arms.iter().map(|a| a.name.clone()).collect(),
        }
    }

    /// Gravity, m/s² (along −z).
    #[getter]
    fn gravity(&self) -> f64 {
        match &self.spatial {
            Some(s) => s.gravity,
            None => self.model.gravity,
        }
    }

    /// Object mass, kg (planar scenarios).
    #[getter]
    fn object_mass(&self) -> PyResult<f64> {
        Ok(self.planar("object_mass")?.object.mass)
    }

    /// Object inertia about its centre of mass, kg·m² (planar scenarios).
    #[getter]
    fn object_inertia(&self) -> PyResult<f64> {
        Ok(self.planar("object_inertia")?.object.inertia)
    }

    fn __repr__(&self) -> String {
        format!(
            "Model(arms={:?}, spatial={})",
            self.arm_names(),
            if self.spatial.is_some() {
                "True"
            } else {
                "False"
            }
        )
    }
}

/// `etcoop dynamics SCENARIO --arm ARM --q Q --qd QD --json` as a dict of numpy arrays.
#[pyfunction]
#[pyo3(signature = (scenario, arm=1, q=None, qd=None, set=None))]
pub fn dynamics<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    arm: usize,
    q: Option<&Bound<'py, PyAny>>,
    qd: Option<&Bound<'py, PyAny>>,
    set: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let c = compiled(scenario, set)?;
    let Some(q) = q else {
        return Err(PyValueError::new_err("q: the joint positions are needed"));
    };
    match &c.spatial {
        Some(sp) => spatial_dynamics(py, &sp.model, arm, q, qd),
        None => arm_dynamics(py, &c.model, arm, q, qd),
    }
}

fn urdf_of(model: &SystemModel, spatial: Option<&SpatialSystem>, arm: usize) -> PyResult<String> {
    Ok(match spatial {
        Some(s) => etcoop_model::spatial::urdf::spatial_arm_to_urdf(spatial_arm_of(s, arm)?),
        None => etcoop_model::urdf::arm_to_urdf(arm_of(model, arm)?),
    })
}

/// `etcoop export-urdf SCENARIO --arm ARM`: the arm's URDF text.
#[pyfunction]
#[pyo3(signature = (scenario, arm=1, set=None))]
pub fn export_urdf(
    scenario: &Bound<'_, PyAny>,
    arm: usize,
    set: Option<&Bound<'_, PyAny>>,
) -> PyResult<String> {
    let c = compiled(scenario, set)?;
    urdf_of(&c.model, c.spatial.as_ref().map(|s| &s.model), arm)
}
