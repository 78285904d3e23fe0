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

/// `obj` as a 2-d numpy array with 3 columns, or the error naming the argument `name` (whose
/// row count is called `rows` in the message, `N` or `M`) and `what` dtype it must have.
fn n_by_3<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    rows: &str,
    what: &str,
) -> PyResult<Bound<'py, PyUntypedArray>> {
    let array = obj.cast::<PyUntypedArray>().map_err(|_| {
        let ty = obj
            .get_type()
            .name()
            .map_or_else(|_| "?".to_string(), |n| n.to_string());
        PyTypeError::new_err(format!(
            "{name} must be a numpy.ndarray of {what} with shape ({rows}, 3); got {ty}"
        ))
    })?;
    if array.ndim() != 2 || array.shape()[1] != 3 {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape ({rows}, 3); got shape {}",
            py_shape(array.shape())
        )));
    }
    Ok(array.clone())
}

/// `f(i, row_i)` for every row of a 2-d array with 3 columns, in any memory order, collected;
/// the first error stops. A C-ordered array is read as one slice (`as_slice` alone would also
/// accept Fortran order, whose slice is column after column).
fn try_rows<T: Element + Copy, U>(
    a: &PyReadonlyArray2<'_, T>,
    mut f: impl FnMut(usize, [T; 3]) -> PyResult<U>,
) -> PyResult<Vec<U>> {
    let mut out = Vec::with_capacity(a.as_array().nrows());
    match a.as_slice().ok().filter(|_| a.is_c_contiguous()) {
        Some(flat) => {
            for (i, r) in flat.chunks_exact(3).enumerate() {
                out.push(f(i, [r[0], r[1], r[2]])?);
            }
        }
        None => {
            for (i, r) in a.as_array().rows().into_iter().enumerate() {
                out.push(f(i, [r[0], r[1], r[2]])?);
            }
        }
    }
    Ok(out)
}

/// Row `i` of `V` in float64, or the error naming its first non-finite coordinate.
fn finite_row<T: Copy + Into<f64>>(i: usize, row: [T; 3]) -> PyResult<[f64; 3]> {
    let p = row.map(Into::into);
    match p.iter().position(|x| !x.is_finite()) {
        None => Ok(p),
        Some(c) => Err(PyValueError::new_err(format!(
            "V[{i}, {c}] is {}: every coordinate must be finite",
            if p[c].is_nan() {
                "nan".to_string()
            } else {
                p[c].to_string()
            }
        ))),
    }
}

/// The positions of `V` (float64 or float32), checked finite and at least [`MIN_VERTICES`].
pub fn positions(v: &Bound<'_, PyAny>) -> PyResult<Vec<[f64; 3]>> {
    let array = n_by_3(v, "V", "N", "float64 or float32")?;
    let p = if let Ok(a) = array.cast::<PyArray2<f64>>() {
        try_rows(&a.readonly(), finite_row)?
    } else if let Ok(a) = array.cast::<PyArray2<f32>>() {
        try_rows(&a.readonly(), finite_row)?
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
    Ok(p)
}

/// The faces of `F` (any integer dtype) as indices below `vertex_count`.
fn faces_of<T>(a: &Bound<'_, PyArray2<T>>, vertex_count: usize) -> PyResult<Vec<[u32; 3]>>
where
    T: Element + Copy + Into<i128> + TryInto<u32>,
{
    let index = |m: usize, c: usize, x: T| -> PyResult<u32> {
        match x.try_into() {
            Ok(i) if (i as usize) < vertex_count => Ok(i),
            _ => {
                let x: i128 = x.into();
                Err(PyValueError::new_err(if x < 0 {
                    format!("F[{m}, {c}] = {x} is negative: faces hold vertex indices 0 … N−1")
                } else {
                    format!("F[{m}, {c}] = {x} is out of range: V has {vertex_count} vertices")
                }))
            }
        }
    };
    try_rows(&a.readonly(), |m, [x, y, z]| {
        Ok([index(m, 0, x)?, index(m, 1, y)?, index(m, 2, z)?])
    })
}

/// The faces of `F`, any integer dtype, every index in `0..vertex_count`.
pub fn faces(f: &Bound<'_, PyAny>, vertex_count: usize) -> PyResult<Vec<[u32; 3]>> {
    let array = n_by_3(f, "F", "M", "an integer dtype")?;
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

/// The fitting scheme named `name` (`"paper"`, `"adaptive"`, `"cubic"`, `"corrected"`).
pub fn scheme(name: &str) -> PyResult<Scheme> {
    choice(
        "scheme",
        name,
        &[
            ("adaptive", Scheme::Adaptive),
            ("paper", Scheme::Paper),
            ("cubic", Scheme::Cubic),
            ("corrected", Scheme::Corrected),
        ],
    )
}
