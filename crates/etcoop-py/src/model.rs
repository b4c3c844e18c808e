//! The mechanics of a scenario (planar or spatial) from Python: `etcoop.dynamics` (what `etcoop dynamics --json`
//! prints), `etcoop.export_urdf` (what `etcoop export-urdf` writes) and `etcoop.Model`, the
//! compiled system for repeated evaluation (e.g. inside a Python controller).
use crate::convert::{array1, array2, floats};
use crate::scenario::compiled;
use etcoop_model::algorithms::grasp_map::grasp_map;
use etcoop_model::spatial::SpatialSystem;
use etcoop_model::SystemModel;
use etcoop_scenario::inspect::{arm_dynamics, arm_urdf, ArgError, PY_ARGS};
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

fn arg_error(e: ArgError) -> PyErr {
    PyValueError::new_err(e.0)
}

/// One arm's dynamics as a dict of numpy arrays, as `etcoop dynamics --json` prints them
/// (`q`, `qd` checked as the CLI checks `--q`/`--qd`; `qd = None` is zeros).
fn dynamics_dict<'py>(
    py: Python<'py>,
    model: &SystemModel,
    spatial: Option<&SpatialSystem>,
    arm: usize,
    q: &Bound<'py, PyAny>,
    qd: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let q = floats(q, "q")?;
    let qd = match qd.filter(|o| !o.is_none()) {
        Some(o) => Some(floats(o, "qd")?),
        None => None,
    };
    let d = arm_dynamics(model, spatial, arm, &q, qd.as_deref(), PY_ARGS).map_err(arg_error)?;
    let out = PyDict::new(py);
    out.set_item("arm", d.arm)?;
    out.set_item("q", array1(py, &d.q))?;
    out.set_item("qd", array1(py, &d.qd))?;
    out.set_item("tool_pose", array1(py, &d.tool_pose))?;
    if let Some(r) = &d.tool_rotation {
        out.set_item("tool_rotation", array2(py, r))?;
    }
    out.set_item("M", array2(py, &d.mass))?;
    out.set_item("C", array2(py, &d.coriolis))?;
    out.set_item("G", array1(py, &d.gravity))?;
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
        dynamics_dict(py, &self.model, self.spatial.as_ref(), arm, q, qd)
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
    let spatial = c.spatial.as_ref().map(|s| &s.model);
    dynamics_dict(py, &c.model, spatial, arm, q, qd)
}

fn urdf_of(model: &SystemModel, spatial: Option<&SpatialSystem>, arm: usize) -> PyResult<String> {
    arm_urdf(model, spatial, arm, PY_ARGS).map_err(arg_error)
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
