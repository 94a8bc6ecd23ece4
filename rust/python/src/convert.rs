//! numpy <-> nalgebra conversions with errors that name the argument.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use numpy::ndarray::Array2;
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLike1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A 1-D float vector argument (lists and integer arrays are converted).
pub fn vector(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    // Name the shape of a numpy array of the wrong rank (the extraction error
    // alone says only "'ndarray' object cannot be cast as 'ndarray'").
    if let Ok(ndim) = obj.getattr("ndim").and_then(|n| n.extract::<usize>()) {
        if ndim != 1 {
            let shape = obj.getattr("shape").map(|s| s.to_string()).unwrap_or_else(|_| "?".into());
            return Err(PyValueError::new_err(format!("{name} must be a 1-D array, got shape {shape}")));
        }
    }
    let arr: PyArrayLike1<f64, AllowTypeChange> = obj
        .extract()
        .map_err(|e| PyValueError::new_err(format!("{name} must be a 1-D array of floats ({e})")))?;
    Ok(arr.as_array().iter().copied().collect())
}


pub fn vec_to_py<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

pub fn dvec_to_py<'py>(py: Python<'py>, v: &DVector<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v.as_slice())
}

pub fn v3_to_py<'py>(py: Python<'py>, v: &Vector3<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v.as_slice())
}

pub fn mat_to_py<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]).into_pyarray(py)
}

pub fn m3_to_py<'py>(py: Python<'py>, m: &Matrix3<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((3, 3), |(i, j)| m[(i, j)]).into_pyarray(py)
}


/// A 3-vector argument.
pub fn vector3(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vector3<f64>> {
    let v = vector(obj, name)?;
    if v.len() != 3 {
        return Err(PyValueError::new_err(format!("{name} must have 3 entries, got {}", v.len())));
    }
    Ok(Vector3::new(v[0], v[1], v[2]))
}

/// A 3x3 matrix argument.
pub fn matrix3(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Matrix3<f64>> {
    let arr: numpy::PyArrayLike2<f64, AllowTypeChange> = obj
        .extract()
        .map_err(|e| PyValueError::new_err(format!("{name} must be a 3x3 matrix or roll-pitch-yaw ({e})")))?;
    let a = arr.as_array();
    if a.dim() != (3, 3) {
        return Err(PyValueError::new_err(format!("{name} must be 3x3, got {:?}", a.dim())));
    }
    Ok(Matrix3::from_fn(|i, j| a[(i, j)]))
}
