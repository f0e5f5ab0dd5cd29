//! numpy ⇄ nalgebra: float64 arrays in any memory order in, C-ordered float64 arrays out.

use nalgebra::DMatrix;
use numpy::ndarray::{Array1, Array2};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArrayDescrMethods, PyArrayMethods, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// `obj` as an aligned float64 ndarray: an ndarray must already be float64 (no silent
/// conversion of integer, complex or object arrays); anything else goes through
/// `numpy.asarray(obj, dtype=float64)`. An unaligned float64 array (a view at an odd byte
/// offset, e.g. one unpickled from out-of-band buffers by Dask) is copied into an aligned one:
/// the Rust views need aligned elements.
fn as_f64_array<'py>(name: &str, obj: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyUntypedArray>> {
    let py = obj.py();
    if let Ok(a) = obj.cast::<PyUntypedArray>() {
        let dt = a.dtype();
        if !dt.is_equiv_to(&numpy::dtype::<f64>(py)) {
            return Err(PyValueError::new_err(format!(
                "`{name}` must be a float64 array, got dtype {}",
                dt.str()?
            )));
        }
        if !a.is_aligned() {
            let copy = py.import("numpy")?.getattr("array")?.call1((a,))?;
            return Ok(copy.cast::<PyUntypedArray>()?.clone());
        }
        return Ok(a.clone());
    }
    let np = py.import("numpy")?;
    let arr = np
        .getattr("asarray")?
        .call1((obj, "float64"))
        .map_err(|e| {
            PyValueError::new_err(format!(
                "`{name}` must be a float64 array or a nested list of numbers: {e}"
            ))
        })?;
    Ok(arr.cast::<PyUntypedArray>()?.clone())
}

/// `(3,)` / `(2, 3)`: an array's shape as numpy prints it.
pub(crate) fn shape_text(a: &Bound<'_, PyUntypedArray>) -> String {
    let s: Vec<String> = a.shape().iter().map(usize::to_string).collect();
    if s.len() == 1 {
        format!("({},)", s[0])
    } else {
        format!("({})", s.join(", "))
    }
}

/// A 2-D float64 array (C, Fortran or strided) as a matrix; `ValueError` naming `name` for
/// another dtype or number of dimensions.
pub(crate) fn matrix(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<DMatrix<f64>> {
    let a = as_f64_array(name, obj)?;
    if a.ndim() != 2 {
        return Err(PyValueError::new_err(format!(
            "`{name}` must be a 2-D array, got shape {}",
            shape_text(&a)
        )));
    }
    let arr = a.cast::<PyArray2<f64>>()?.readonly();
    let (r, c) = (a.shape()[0], a.shape()[1]);
    let f_order = a.is_fortran_contiguous();
    let c_order = a.is_contiguous() && !f_order;
    Ok(match arr.as_slice() {
        Ok(s) if f_order => DMatrix::from_column_slice(r, c, s),
        Ok(s) if c_order => DMatrix::from_row_slice(r, c, s),
        _ => {
            let v = arr.as_array();
            DMatrix::from_fn(r, c, |i, j| v[(i, j)])
        }
    })
}

/// An optional matrix (`None` → `None`).
pub(crate) fn opt_matrix(
    name: &str,
    obj: Option<&Bound<'_, PyAny>>,
) -> PyResult<Option<DMatrix<f64>>> {
    match obj {
        Some(o) if !o.is_none() => Ok(Some(matrix(name, o)?)),
        _ => Ok(None),
    }
}

/// A 1-D float64 array (or list) as a vector; `ValueError` naming `name` otherwise.
pub(crate) fn vector(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let a = as_f64_array(name, obj)?;
    if a.ndim() != 1 {
        return Err(PyValueError::new_err(format!(
            "`{name}` must be a 1-D array, got shape {}",
            shape_text(&a)
        )));
    }
    let arr = a.cast::<PyArray1<f64>>()?.readonly();
    Ok(arr.as_array().iter().copied().collect())
}

/// A matrix as a new C-ordered float64 array.
pub(crate) fn to_py2<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]).into_pyarray(py)
}

/// A vector as a new float64 array.
pub(crate) fn to_py1<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    Array1::from_vec(v.to_vec()).into_pyarray(py)
}

/// Rows of equal length as a 2-D float64 array.
pub(crate) fn rows_to_py2<'py>(
    py: Python<'py>,
    rows: &[Vec<f64>],
    ncols: usize,
) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((rows.len(), ncols), |(i, j)| rows[i][j]).into_pyarray(py)
}
