//! The mechanics of a scenario from Python: `etcoop.dynamics` (what `etcoop dynamics --json`
//! prints), `etcoop.export_urdf` (what `etcoop export-urdf` writes) and `etcoop.Model`, the
//! compiled system for repeated evaluation (e.g. inside a Python controller).
use crate::convert::{array1, array2, floats};
use crate::scenario::compiled;
use etcoop_model::algorithms::{
    coriolis::coriolis_matrix, crba::mass_matrix, forward_kinematics::update_kinematics,
    grasp_map::grasp_map, gravity::gravity_torque, jacobian::tool_jacobian,
    jacobian_derivative::tool_jacobian_derivative,
};
use etcoop_model::{ArmModel, SystemModel};
use nalgebra::DMatrix;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A scenario's true system (arms, object, grasps, gravity).
#[pyclass(frozen, module = "etcoop._etcoop")]
pub struct Model {
    model: SystemModel,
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
    let n = a.dof();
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
        Ok(Model {
            model: compiled(scenario, set)?.model,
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
        arm_dynamics(py, &self.model, arm, q, qd)
    }

    /// The grasp map W (3 × 3k) at the object pose `xo`: `W F` is the wrench of the
    /// end-effector wrenches F about the object's centre of mass.
    fn grasp_map<'py>(&self, py: Python<'py>, xo: [f64; 3]) -> Bound<'py, PyArray2<f64>> {
        let k = self.model.n_arms();
        let mut w = DMatrix::zeros(3, 3 * k);
        grasp_map(xo, &self.model.grasps, &mut w);
        array2(py, &w)
    }

    /// G_o = (0, m_o g, 0): the object's weight as a wrench (`M_o ẍ_o + G_o = W F`).
    fn gravity_wrench<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.model.object.gravity_wrench(self.model.gravity))
    }

    /// The URDF of arm `arm` (1-based), as `etcoop export-urdf` writes it.
    #[pyo3(signature = (arm=1))]
    fn urdf(&self, arm: usize) -> PyResult<String> {
        Ok(etcoop_model::urdf::arm_to_urdf(arm_of(&self.model, arm)?))
    }

    /// Number of arms.
    #[getter]
    fn n_arms(&self) -> usize {
        self.model.n_arms()
    }

    /// Joints per arm.
    #[getter]
    fn dofs(&self) -> Vec<usize> {
        self.model.arms.iter().map(|a| a.dof()).collect()
    }

    /// Arm names.
    #[getter]
    fn arm_names(&self) -> Vec<String> {
        self.model.arms.iter().map(|a| a.name.clone()).collect()
    }

    /// Gravity, m/s² (along −z).
    #[getter]
    fn gravity(&self) -> f64 {
        self.model.gravity
    }

    /// Object mass, kg.
    #[getter]
    fn object_mass(&self) -> f64 {
        self.model.object.mass
    }

    /// Object inertia about its centre of mass, kg·m².
    #[getter]
    fn object_inertia(&self) -> f64 {
        self.model.object.inertia
    }

    fn __repr__(&self) -> String {
        format!(
            "Model(arms={:?}, object_mass={})",
            self.arm_names(),
            self.model.object.mass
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
    arm_dynamics(py, &c.model, arm, q, qd)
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
    Ok(etcoop_model::urdf::arm_to_urdf(arm_of(&c.model, arm)?))
}
