//! numpy ↔ matrices at the boundary.
//!
//! Arrays are read through their strides (`as_array`), so C- and Fortran-ordered inputs and
//! non-contiguous views are all read correctly; the Python layer converts dtypes beforehand.

use faer::{Mat, MatRef};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;

/// Copies a 2-D float64 array into a matrix.
pub fn to_mat(a: &PyReadonlyArray2<'_, f64>) -> Mat<f64> {
    let v = a.as_array();
    match v.as_slice() {
        // C order, the usual case: one transposing copy.
        Some(s) => MatRef::from_row_major_slice(s, v.nrows(), v.ncols()).to_owned(),
        None => Mat::from_fn(v.nrows(), v.ncols(), |i, j| v[[i, j]]),
    }
}

/// Copies a matrix into a new C-ordered float64 array.
pub fn to_numpy<'py>(py: Python<'py>, m: &Mat<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]).into_pyarray(py)
}
