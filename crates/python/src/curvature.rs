//! `curvature`: per-vertex H, K, k1, k2, normals, principal directions and fit status.

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use quadfit_stencil::{
    compute_stencils_with, FitOptions, StencilLayout, StencilStorage, VertexCurvature, VertexStatus,
};

use crate::arrays::rows3;
use crate::guard::detached;
use crate::input;

/// Status codes of the `status` array, in the order of `quadfit.STATUS_NAMES`.
fn status_code(s: &VertexStatus) -> u8 {
    match s {
        VertexStatus::OneRing { .. } => 0,
        VertexStatus::Extended { .. } => 1,
        VertexStatus::Cubic { .. } => 2,
        VertexStatus::Unfittable { .. } => 3,
        VertexStatus::Isolated => 4,
    }
}

/// The per-vertex arrays, column by column.
struct Columns {
    h: Vec<f64>,
    k: Vec<f64>,
    k1: Vec<f64>,
    k2: Vec<f64>,
    normals: Vec<[f64; 3]>,
    d1: Vec<[f64; 3]>,
    d2: Vec<[f64; 3]>,
    status: Vec<u8>,
    rank_deficient: Vec<bool>,
    boundary: Vec<bool>,
}

impl Columns {
    /// The columns of `values` (non-finite values zeroed as the CLI does) and `boundary`.
    fn of(values: &[VertexCurvature], boundary: Vec<bool>) -> Self {
        let n = values.len();
        let mut c = Columns {
            h: Vec::with_capacity(n),
            k: Vec::with_capacity(n),
            k1: Vec::with_capacity(n),
            k2: Vec::with_capacity(n),
            normals: Vec::with_capacity(n),
            d1: Vec::with_capacity(n),
            d2: Vec::with_capacity(n),
            status: Vec::with_capacity(n),
            rank_deficient: Vec::with_capacity(n),
            boundary,
        };
        for v in values {
            let mut v = *v;
            v.zero_non_finite();
            c.h.push(v.mean_curvature);
            c.k.push(v.gaussian_curvature);
            c.k1.push(v.principal_curvatures[0]);
            c.k2.push(v.principal_curvatures[1]);
            c.normals.push(v.normal);
            c.d1.push(v.principal_directions[0]);
            c.d2.push(v.principal_directions[1]);
            c.status.push(status_code(&v.status));
            c.rank_deficient.push(v.status.is_rank_deficient());
        }
        c
    }
}

/// The arrays of `quadfit.Curvature`, in its field order.
type CurvatureArrays<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<u8>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
);

/// `(H, K, k1, k2, normals, d1, d2, status, rank_deficient, boundary)` of the mesh `V`, `F`
/// fitted with `scheme` (what `quadfit curvature` writes).
#[pyfunction]
pub fn curvature<'py>(
    py: Python<'py>,
    v: &Bound<'py, PyAny>,
    f: &Bound<'py, PyAny>,
    scheme: &str,
) -> PyResult<CurvatureArrays<'py>> {
    let options = FitOptions::default().with_scheme(input::scheme(scheme)?);
    let mesh = input::mesh(v, f)?;
    let c = detached(py, move || {
        let conn = input::connectivity(&mesh)?;
        // Without the vector operators ∇ and ◇, which the curvatures do not need (six of the
        // eight weight arrays); the fits, and so every value, are those of `quadfit curvature`
        // (asserted bit for bit by tests/test_cli_agreement.py).
        let storage = StencilStorage {
            layout: StencilLayout::CenterFirst,
            vector_operators: false,
        };
        let stencils = compute_stencils_with(&mesh, &conn, &options, storage);
        Ok(Columns::of(
            stencils.vertices(),
            stencils.is_boundary().to_vec(),
        ))
    })?;
    Ok((
        PyArray1::from_vec(py, c.h),
        PyArray1::from_vec(py, c.k),
        PyArray1::from_vec(py, c.k1),
        PyArray1::from_vec(py, c.k2),
        rows3(py, c.normals),
        rows3(py, c.d1),
        rows3(py, c.d2),
        PyArray1::from_vec(py, c.status),
        PyArray1::from_vec(py, c.rank_deficient),
        PyArray1::from_vec(py, c.boundary),
    ))
}
