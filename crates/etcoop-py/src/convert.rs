//! Conversions: TOML value trees ↔ Python objects, JSON → Python, traces → numpy columns.
use crate::errors::field_error;
use etcoop_sim::trace::Trace;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::Value as Json;
use toml::Value as Toml;

/// A TOML tree as Python objects: tables → `dict`, arrays → `list`, numbers → `float`/`int`.
pub fn toml_to_py<'py>(py: Python<'py>, v: &Toml) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Toml::String(s) => PyString::new(py, s).into_any(),
        Toml::Integer(i) => PyInt::new(py, *i).into_any(),
        Toml::Float(x) => PyFloat::new(py, *x).into_any(),
        Toml::Boolean(b) => PyBool::new(py, *b).to_owned().into_any(),
        Toml::Datetime(d) => PyString::new(py, &d.to_string()).into_any(),
        Toml::Array(a) => {
            let items = a
                .iter()
                .map(|x| toml_to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        Toml::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, toml_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

fn join(path: &str, k: &str) -> String {
    if path.is_empty() {
        k.to_string()
    } else {
        format!("{path}.{k}")
    }
}

/// A Python object as a TOML value; `path` names it in errors (a `ScenarioError` with `.field`).
/// Accepts `bool`, `int`, `float`, `str`, mappings with `str` keys, lists and tuples, numpy
/// arrays and scalars; `None` and other objects are errors (TOML has no null).
pub fn py_to_toml(obj: &Bound<'_, PyAny>, path: &str, origin: &str) -> PyResult<Toml> {
    let py = obj.py();
    let bad = |what: String| field_error(py, origin, path, &what);
    if obj.is_instance_of::<PyBool>() {
        return Ok(Toml::Boolean(obj.is_truthy()?));
    }
    if obj.is_instance_of::<PyInt>() {
        return obj
            .extract::<i64>()
            .map(Toml::Integer)
            .map_err(|_| bad(format!("integer {obj} does not fit in 64 bits")));
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(Toml::Float(obj.extract::<f64>()?));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Toml::String(s.extract::<String>()?));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut t = toml::map::Map::new();
        for (k, x) in d.iter() {
            let Ok(k) = k.cast::<PyString>() else {
                return Err(bad(format!("table keys must be str, got {}", k.repr()?)));
            };
            let k: String = k.extract()?;
            let v = py_to_toml(&x, &join(path, &k), origin)?;
            t.insert(k, v);
        }
        return Ok(Toml::Table(t));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut a = Vec::new();
        for (i, x) in obj.try_iter()?.enumerate() {
            a.push(py_to_toml(&x?, &format!("{path}[{i}]"), origin)?);
        }
        return Ok(Toml::Array(a));
    }
    if obj.is_none() {
        return Err(bad("None is not a scenario value (TOML has no null)".into()));
    }
    // numpy arrays and scalars, other mappings: through their Python equivalents.
    if obj.hasattr("tolist")? {
        let l = obj.call_method0("tolist")?;
        if !l.is(obj) {
            return py_to_toml(&l, path, origin);
        }
    }
    if obj.hasattr("items")? {
        let d = PyDict::new(py);
        for kv in obj.call_method0("items")?.try_iter()? {
            let (k, v): (Bound<PyAny>, Bound<PyAny>) = kv?.extract()?;
            d.set_item(k, v)?;
        }
        return py_to_toml(d.as_any(), path, origin);
    }
    Err(bad(format!(
        "{} of type {} is not a scenario value (use bool, int, float, str, list or dict)",
        obj.repr()?,
        obj.get_type().name()?
    )))
}

/// A JSON value (a summary) as Python objects (`null` → `None`).
pub fn json_to_py<'py>(py: Python<'py>, v: &Json) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Json::Null => py.None().into_bound(py),
        Json::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Json::Number(n) => {
            if let Some(i) = n.as_i64() {
                PyInt::new(py, i).into_any()
            } else if let Some(u) = n.as_u64() {
                PyInt::new(py, u).into_any()
            } else {
                PyFloat::new(py, n.as_f64().unwrap_or(f64::NAN)).into_any()
            }
        }
        Json::String(s) => PyString::new(py, s).into_any(),
        Json::Array(a) => {
            let items = a
                .iter()
                .map(|x| json_to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        Json::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// A trace as `{column name: 1-D float64 array}`, in the column order of `trace.csv`.
pub fn trace_to_py<'py>(py: Python<'py>, t: &Trace) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let n = t.ncols();
    let rows = t.nrows();
    for (c, name) in t.names.iter().enumerate() {
        let col: Vec<f64> = (0..rows).map(|r| t.data[r * n + c]).collect();
        d.set_item(name, PyArray1::from_vec(py, col))?;
    }
    Ok(d)
}

/// A 1-D float64 array of a slice.
pub fn array1<'py>(py: Python<'py>, x: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, x)
}

/// A 2-D float64 array of an nalgebra matrix.
pub fn array2<'py>(py: Python<'py>, m: &nalgebra::DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    let rows: Vec<Vec<f64>> = (0..m.nrows())
        .map(|r| (0..m.ncols()).map(|c| m[(r, c)]).collect())
        .collect();
    PyArray2::from_vec2(py, &rows).expect("rows of equal length")
}

/// A sequence of floats (a list, tuple or 1-D numpy array) as a vector; `what` names it in the
/// error.
pub fn floats(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    if let Ok(a) = obj.cast::<PyArray1<f64>>() {
        if a.ndim() == 1 {
            return Ok(a.to_vec()?);
        }
    }
    obj.extract::<Vec<f64>>().map_err(|e| {
        pyo3::exceptions::PyTypeError::new_err(format!(
            "{what}: expected a sequence of floats, got {} ({e})",
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))
    })
}
