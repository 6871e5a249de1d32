//! Conversions between corral's data and Python objects: JSON values to dicts and lists,
//! arrangements to NumPy arrays, Python pose arrays to arrangements.

use corral_core::math::Pose2;
use corral_core::scene::State;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList, PyString};
use serde_json::Value;

/// A JSON value as the Python object `json.loads` would give (dicts, lists, str, int,
/// float, bool, None).
pub fn json_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            }
        }
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| json_to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// Poses as an `(n, 3)` float64 array of `(x, y, θ)` rows.
pub fn poses_to_py<'py>(py: Python<'py>, poses: &[Pose2]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = poses.iter().flat_map(|p| [p.x, p.y, p.theta]).collect();
    // the shape always matches the data
    match Array2::from_shape_vec((poses.len(), 3), flat) {
        Ok(a) => a.into_pyarray(py),
        Err(_) => PyArray2::zeros(py, [poses.len(), 3], false),
    }
}

/// One pose as a `(3,)` float64 array.
pub fn pose_to_py<'py>(py: Python<'py>, p: &Pose2) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, &[p.x, p.y, p.theta])
}

/// An arrangement of `n` objects from a Python `(n, 3)` array-like of `(x, y, θ)` rows
/// (a NumPy array or nested sequences), every value finite.
pub fn state_from_py(obj: &Bound<'_, PyAny>, n: usize, what: &str) -> PyResult<State> {
    let rows: Vec<Vec<f64>> = if let Ok(a) = obj.cast::<PyArray2<f64>>() {
        let ro = a
            .try_readonly()
            .map_err(|e| PyValueError::new_err(format!("{what}: cannot read the array ({e})")))?;
        let shape = ro.shape().to_vec();
        let view = ro.as_array();
        if shape.len() != 2 || shape[1] != 3 {
            return Err(PyValueError::new_err(format!(
                "{what}: expected an array of shape ({n}, 3) of (x, y, theta) rows, got shape {shape:?}"
            )));
        }
        view.rows().into_iter().map(|r| r.to_vec()).collect()
    } else {
        obj.extract::<Vec<Vec<f64>>>().map_err(|_| {
            PyValueError::new_err(format!(
                "{what}: expected an array of shape ({n}, 3) of (x, y, theta) rows"
            ))
        })?
    };
    if rows.len() != n || rows.iter().any(|r| r.len() != 3) {
        return Err(PyValueError::new_err(format!(
            "{what}: expected {n} rows of (x, y, theta), one per object, got {} rows",
            rows.len()
        )));
    }
    if let Some(k) = rows.iter().position(|r| !r.iter().all(|v| v.is_finite())) {
        return Err(PyValueError::new_err(format!(
            "{what}: row {k} is not finite: {:?}",
            rows[k]
        )));
    }
    Ok(State::new(
        rows.into_iter()
            .map(|r| Pose2::new(r[0], r[1], r[2]))
            .collect(),
    ))
}

/// An RGB picture as an `(height, width, 3)` uint8 array.
pub fn rgb_to_py<'py>(
    py: Python<'py>,
    width: u32,
    height: u32,
    pixels: Vec<u8>,
) -> PyResult<Bound<'py, PyAny>> {
    let a = numpy::ndarray::Array3::from_shape_vec((height as usize, width as usize, 3), pixels)
        .map_err(|e| PyValueError::new_err(format!("picture: {e}")))?;
    Ok(a.into_pyarray(py).into_any())
}
