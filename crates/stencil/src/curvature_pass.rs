//! Curvatures only: every vertex's fit, its weights not kept.
//!
//! [`compute_curvatures`] plans and fits each vertex exactly as [`crate::compute_stencils`]
//! does (the same functions, so the records are bit-identical to
//! [`crate::MeshStencils::vertices`]), but in one sweep, with the weights written into a
//! per-thread buffer that is reused: no stencil arrays (for the cubic schemes about 19 entries a
//! row, 20 bytes each for Δ, □ and the index), no stored plans. What the `curvature` command and
//! the Python package's `curvature` need.

use crate::mesh_pass::{cull_normals, fit_gathered, plan_vertex, PassScratch};
use crate::vertex::WeightSlices;
use crate::vertex_curvature::{VertexCurvature, VertexStatus};
use crate::FitOptions;
use quadfit_mesh::{Connectivity, TriMesh};
use rayon::prelude::*;

/// Per-thread buffers: the mesh pass's, and one vertex's Δ and □ weights.
#[derive(Default)]
struct CurvatureScratch {
    pass: PassScratch,
    laplace: Vec<f64>,
    gh: Vec<f64>,
}

/// The fitted normal, `H`, `K`, principal curvatures and directions, and the status of every
/// vertex of `mesh` (length `mesh.vertex_count()`), equal bit for bit to
/// [`crate::MeshStencils::vertices`] of [`crate::compute_stencils`] with the same options.
/// Parallel over vertices, each computed by the same sequential code: bit-identical whatever
/// the number of threads. Never fails and never produces NaN (see
/// [`crate::compute_stencils`]).
pub fn compute_curvatures(
    mesh: &TriMesh,
    conn: &Connectivity,
    opts: &FitOptions,
) -> Vec<VertexCurvature> {
    let normals = cull_normals(mesh, conn, opts);
    (0..mesh.vertex_count())
        .into_par_iter()
        .map_init(CurvatureScratch::default, |s, v| {
            vertex_curvature(mesh, conn, v, opts, &normals, s)
        })
        .collect()
}

/// Plans and fits vertex `v` (the plan's gathered points are the fit's).
fn vertex_curvature(
    mesh: &TriMesh,
    conn: &Connectivity,
    v: usize,
    opts: &FitOptions,
    normals: &[[f64; 3]],
    s: &mut CurvatureScratch,
) -> VertexCurvature {
    let Some(plan) = plan_vertex(mesh, conn, v, opts, normals, &mut s.pass) else {
        return VertexCurvature::unfitted([0.0; 3], VertexStatus::Isolated);
    };
    s.laplace.clear();
    s.laplace.resize(plan.len, 0.0);
    s.gh.clear();
    s.gh.resize(plan.len, 0.0);
    let mut slices = WeightSlices {
        laplace: &mut s.laplace,
        gh: &mut s.gh,
        grad: [&mut [], &mut [], &mut []],
        diamond: [&mut [], &mut [], &mut []],
    };
    fit_gathered(mesh, conn, v, opts, &plan, &mut s.pass, &mut slices)
}
