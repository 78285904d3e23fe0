//! Checking and copying the array arguments: `V` (float64 or float32, shape (N, 3), any
//! memory order) and `F` (any integer dtype, shape (M, 3)), and the string choices.
//!
//! Errors name the argument: `TypeError` for the wrong kind of object or dtype, `ValueError`
//! for the wrong shape, a non-finite coordinate, a negative or out-of-range index, a face that
//! repeats a vertex, or fewer than [`MIN_VERTICES`] vertices.

use numpy::{
    Element, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use quadfit_mesh::{repair_for_connectivity, Connectivity, MeshError, TriMesh};
use quadfit_stencil::Scheme;

/// The fewest vertices a mesh argument may have (one triangle).
pub const MIN_VERTICES: usize = 3;

/// `shape` as Python prints a tuple: `(126,)`, `(42, 2)`.
fn py_shape(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => {
            let parts: Vec<String> = shape.iter().map(ToString::to_string).collect();
            format!("({})", parts.join(", "))
        }
    }
}

/// `obj` as a 2-d numpy array with 3 columns, or the error naming `name` and `what` it must be.
fn n_by_3<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    what: &str,
) -> PyResult<Bound<'py, PyUntypedArray>> {
    let array = obj.cast::<PyUntypedArray>().map_err(|_| {
        let ty = obj
            .get_type()
            .name()
            .map_or_else(|_| "?".to_string(), |n| n.to_string());
        PyTypeError::new_err(format!(
            "{name} must be a numpy.ndarray of {what} with shape ({}, 3); got {ty}",
            if name == "V" { "N" } else { "M" }
        ))
    })?;
    if array.ndim() != 2 || array.shape()[1] != 3 {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape ({}, 3); got shape {}",
            if name == "V" { "N" } else { "M" },
            py_shape(array.shape())
        )));
    }
    Ok(array.clone())
}

/// The rows of a 2-d array with 3 columns, converted by `f`, in any memory order (a C-ordered
/// array is read as one slice; `as_slice` alone would also accept Fortran order, whose slice
/// is column after column).
fn rows<T: Element + Copy, U>(a: &PyReadonlyArray2<'_, T>, f: impl Fn(T) -> U) -> Vec<[U; 3]> {
    match a.as_slice().ok().filter(|_| a.is_c_contiguous()) {
        Some(flat) => flat
            .chunks_exact(3)
            .map(|r| [f(r[0]), f(r[1]), f(r[2])])
            .collect(),
        None => a
            .as_array()
            .rows()
            .into_iter()
            .map(|r| [f(r[0]), f(r[1]), f(r[2])])
            .collect(),
    }
}

/// The positions of `V` (float64 or float32), checked finite and at least [`MIN_VERTICES`].
pub fn positions(v: &Bound<'_, PyAny>) -> PyResult<Vec<[f64; 3]>> {
    let array = n_by_3(v, "V", "float64 or float32")?;
    let p = if let Ok(a) = array.cast::<PyArray2<f64>>() {
        rows(&a.readonly(), |x| x)
    } else if let Ok(a) = array.cast::<PyArray2<f32>>() {
        rows(&a.readonly(), f64::from)
    } else {
        return Err(PyTypeError::new_err(format!(
            "V must have dtype float64 or float32 (native byte order); got {}",
            array.dtype().str()?
        )));
    };
    if p.len() < MIN_VERTICES {
        return Err(PyValueError::new_err(format!(
            "V has {} vertices; a mesh needs at least {MIN_VERTICES}",
            p.len()
        )));
    }
    for (i, row) in p.iter().enumerate() {
        if let Some(c) = row.iter().position(|x| !x.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "V[{i}, {c}] is {}: every coordinate must be finite",
                if row[c].is_nan() {
                    "nan".to_string()
                } else {
                    row[c].to_string()
                }
            )));
        }
    }
    Ok(p)
}

/// The faces of `F` (any integer dtype) as indices below `vertex_count`.
fn faces_of<T>(a: &Bound<'_, PyArray2<T>>, vertex_count: usize) -> PyResult<Vec<[u32; 3]>>
where
    T: Element + Copy + Into<i128>,
{
    let raw = rows(&a.readonly(), |x| x.into());
    let mut faces = Vec::with_capacity(raw.len());
    for (m, row) in raw.iter().enumerate() {
        let mut face = [0u32; 3];
        for (c, &x) in row.iter().enumerate() {
            if x < 0 {
                return Err(PyValueError::new_err(format!(
                    "F[{m}, {c}] = {x} is negative: faces hold vertex indices 0 … N−1"
                )));
            }
            if x >= vertex_count as i128 {
                return Err(PyValueError::new_err(format!(
                    "F[{m}, {c}] = {x} is out of range: V has {vertex_count} vertices"
                )));
            }
            face[c] = x as u32;
        }
        faces.push(face);
    }
    Ok(faces)
}

/// The faces of `F`, any integer dtype, every index in `0..vertex_count`.
pub fn faces(f: &Bound<'_, PyAny>, vertex_count: usize) -> PyResult<Vec<[u32; 3]>> {
    let array = n_by_3(f, "F", "an integer dtype")?;
    macro_rules! try_dtypes {
        ($($t:ty),*) => {
            $(if let Ok(a) = array.cast::<PyArray2<$t>>() {
                return faces_of(a, vertex_count);
            })*
        };
    }
    try_dtypes!(i64, i32, u32, u64, i16, u16, i8, u8);
    Err(PyTypeError::new_err(format!(
        "F must have an integer dtype (native byte order); got {}",
        array.dtype().str()?
    )))
}

/// The mesh of `V` and `F` (see the module docs for what is checked).
pub fn mesh(v: &Bound<'_, PyAny>, f: &Bound<'_, PyAny>) -> PyResult<TriMesh> {
    let positions = positions(v)?;
    let faces = faces(f, positions.len())?;
    TriMesh::new(positions, faces).map_err(|e| match e {
        MeshError::RepeatedIndex { face, index } => PyValueError::new_err(format!(
            "F[{face}] = {} repeats vertex {index}: a triangle needs three different vertices",
            f.get_item(face)
                .map_or_else(|_| "?".to_string(), |r| r.to_string())
        )),
        other => PyValueError::new_err(format!("V, F: {other}")),
    })
}

/// The ordered one-rings of `mesh`, or a `ValueError` saying why they cannot be built and
/// what `quadfit curvature --repair` would change (computed on this error path only).
pub fn connectivity(mesh: &TriMesh) -> PyResult<Connectivity> {
    Connectivity::build(mesh).map_err(|e| {
        let hint = match repair_for_connectivity(mesh) {
            Ok(r) => format!(
                "`quadfit curvature --repair` would: {}",
                r.changes.phrases().join(", ")
            ),
            Err(e) => format!("no repair can fix it: {e}"),
        };
        PyValueError::new_err(format!(
            "V, F: cannot build connectivity (an oriented manifold is needed): {e}; {hint}"
        ))
    })
}

/// The value of `choices` named `value`, or a `ValueError` naming `arg` and the choices.
pub fn choice<T: Copy>(arg: &str, value: &str, choices: &[(&str, T)]) -> PyResult<T> {
    choices
        .iter()
        .find(|(name, _)| *name == value)
        .map(|&(_, t)| t)
        .ok_or_else(|| {
            let names: Vec<String> = choices.iter().map(|(n, _)| format!("{n:?}")).collect();
            PyValueError::new_err(format!(
                "{arg} must be one of {}; got {value:?}",
                names.join(", ")
            ))
        })
}

/// The fitting scheme named `name` (`"paper"`, `"adaptive"`, `"cubic"`).
pub fn scheme(name: &str) -> PyResult<Scheme> {
    choice(
        "scheme",
        name,
        &[
            ("adaptive", Scheme::Adaptive),
            ("paper", Scheme::Paper),
            ("cubic", Scheme::Cubic),
        ],
    )
}
