//! Conversions between Python objects and the library's values: JSON reports as dicts,
//! array-likes as fixed-size vectors, rows of samples as NumPy arrays.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde_json::Value;

use crate::errors::input_error;

/// A JSON value as the Python object `json.loads` would make of its text: objects as dicts
/// (in the same key order), arrays as lists, integers as int, other numbers as float.
pub fn json_to_py(py: Python<'_>, v: &Value) -> PyResult<Py<PyAny>> {
    Ok(match v {
        Value::Null => py.None(),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any().unbind(),
        Value::Number(n) => {
            if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any().unbind()
            } else if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any().unbind()
            } else {
                n.as_f64()
                    .unwrap_or(f64::NAN)
                    .into_pyobject(py)?
                    .into_any()
                    .unbind()
            }
        }
        Value::String(s) => s.into_pyobject(py)?.into_any().unbind(),
        Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(json_to_py(py, item)?)?;
            }
            list.into_any().unbind()
        }
        Value::Object(map) => {
            let dict = PyDict::new(py);
            for (k, item) in map {
                dict.set_item(k, json_to_py(py, item)?)?;
            }
            dict.into_any().unbind()
        }
    })
}

/// `N` finite numbers from an array-like (list, tuple, NumPy array), or an `InputError`
/// naming `field`.
pub fn finite_array<const N: usize>(
    py: Python<'_>,
    obj: &Bound<'_, PyAny>,
    field: &str,
    what: &str,
) -> PyResult<[f64; N]> {
    let bad = |msg: String| input_error(py, &safegait::InputError::field(field, msg));
    if obj.is_instance_of::<pyo3::types::PyString>() {
        return Err(bad(format!("expected {what}, got a string")));
    }
    // A float64 NumPy array: read its memory (no element objects).
    if let Ok(arr) = obj.cast::<PyArray1<f64>>()
        && let Ok(ro) = arr.try_readonly()
        && let Ok(slice) = ro.as_slice()
    {
        return checked(slice, &bad, what);
    }
    let values: Vec<f64> = match obj.extract() {
        Ok(v) => v,
        Err(_) => {
            // A NumPy array of another shape, or nested sequences: flatten through NumPy to
            // report the shape.
            let np = py.import("numpy")?;
            let arr = np
                .call_method1("asarray", (obj,))
                .map_err(|_| bad(format!("expected {what}")))?;
            let shape: Vec<usize> = arr.getattr("shape")?.extract()?;
            return Err(bad(format!(
                "expected {what}, got an array of shape {shape:?}"
            )));
        }
    };
    checked(&values, &bad, what)
}

/// `N` finite values, or the error `bad` makes.
fn checked<const N: usize>(
    values: &[f64],
    bad: &dyn Fn(String) -> PyErr,
    what: &str,
) -> PyResult<[f64; N]> {
    if values.len() != N {
        return Err(bad(format!("expected {what}, got {} values", values.len())));
    }
    if let Some(v) = values.iter().find(|v| !v.is_finite()) {
        return Err(bad(format!("values must be finite, got {v}")));
    }
    let mut out = [0.0; N];
    out.copy_from_slice(values);
    Ok(out)
}

/// A 1-D float array.
pub fn array1(py: Python<'_>, v: Vec<f64>) -> Py<PyAny> {
    PyArray1::from_vec(py, v).into_any().unbind()
}

/// An `(n, W)` float array from rows of `W`.
pub fn array2<const W: usize>(py: Python<'_>, rows: &[[f64; W]]) -> PyResult<Py<PyAny>> {
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    let a = Array2::from_shape_vec((rows.len(), W), flat)
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    let arr: Bound<'_, PyArray2<f64>> = a.into_pyarray(py);
    Ok(arr.into_any().unbind())
}

/// A 1-D array of strings (NumPy `<U` dtype) from indices into a few names.
pub fn names_array(py: Python<'_>, names: &[&str], idx: Vec<i64>) -> PyResult<Py<PyAny>> {
    let np = py.import("numpy")?;
    let names = np.call_method1("array", (names.to_vec(),))?;
    let idx = PyArray1::from_vec(py, idx);
    Ok(names.call_method1("take", (idx,))?.unbind())
}
