//! Moving the library's vectors into numpy arrays without a copy.

use numpy::ndarray::Array2;
use numpy::{Element, PyArray2};
use pyo3::prelude::*;

/// `rows` as an `(len, 3)` C-ordered numpy array owning the vector's buffer (no copy).
pub fn rows3<T: Element>(py: Python<'_>, rows: Vec<[T; 3]>) -> Bound<'_, PyArray2<T>> {
    let n = rows.len();
    let flat = Array2::from_shape_vec((n, 3), rows.into_flattened())
        .expect("a vector of n rows of 3 has n × 3 elements");
    PyArray2::from_owned_array(py, flat)
}
