//! `curvature`: per-vertex H, K, k1, k2, normals, principal directions and fit status.

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use quadfit_mesh::VertexKind;
use quadfit_stencil::{compute_curvatures, FitOptions, VertexCurvature, VertexStatus};
use rayon::prelude::*;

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

/// Vertices per parallel work item of [`Columns::of`].
const BLOCK: usize = 4096;

impl Columns {
    /// The columns of `values` (non-finite values zeroed as the CLI does) and `boundary`, in
    /// parallel blocks (the fresh pages of the ten arrays are touched by both cores).
    fn of(values: &[VertexCurvature], boundary: Vec<bool>) -> Self {
        let n = values.len();
        let mut c = Columns {
            h: vec![0.0; n],
            k: vec![0.0; n],
            k1: vec![0.0; n],
            k2: vec![0.0; n],
            normals: vec![[0.0; 3]; n],
            d1: vec![[0.0; 3]; n],
            d2: vec![[0.0; 3]; n],
            status: vec![0; n],
            rank_deficient: vec![false; n],
            boundary,
        };
        (
            values.par_chunks(BLOCK),
            c.h.par_chunks_mut(BLOCK),
            c.k.par_chunks_mut(BLOCK),
            c.k1.par_chunks_mut(BLOCK),
            c.k2.par_chunks_mut(BLOCK),
            c.normals.par_chunks_mut(BLOCK),
            c.d1.par_chunks_mut(BLOCK),
            c.d2.par_chunks_mut(BLOCK),
            c.status.par_chunks_mut(BLOCK),
            c.rank_deficient.par_chunks_mut(BLOCK),
        )
            .into_par_iter()
            .for_each(
                |(vs, h, k, k1, k2, normals, d1, d2, status, rank_deficient)| {
                    for (j, v) in vs.iter().enumerate() {
                        let mut v = *v;
                        v.zero_non_finite();
                        h[j] = v.mean_curvature;
                        k[j] = v.gaussian_curvature;
                        [k1[j], k2[j]] = v.principal_curvatures;
                        normals[j] = v.normal;
                        [d1[j], d2[j]] = v.principal_directions;
                        status[j] = status_code(&v.status);
                        rank_deficient[j] = v.status.is_rank_deficient();
                    }
                },
            );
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
        // Only the per-vertex records, no weights (`compute_curvatures`): the fits, and so
        // every value, are those of `quadfit curvature` (asserted bit for bit by
        // tests/test_cli_agreement.py).
        let boundary = conn
            .vertex_kinds()
            .iter()
            .map(|k| *k == VertexKind::Boundary)
            .collect();
        Ok(Columns::of(
            &compute_curvatures(&mesh, &conn, &options),
            boundary,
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
