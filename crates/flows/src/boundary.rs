//! Which vertices a flow holds fixed: one boundary option for every flow.

use quadfit_mesh::{Connectivity, TriMesh};

/// Which vertices are held fixed (their positions are copied bit for bit every step).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FixBoundary {
    /// None: every vertex moves (closed meshes; on open meshes the boundary moves too).
    #[default]
    None,
    /// Boundary vertices (C0).
    C0,
    /// Boundary vertices and their neighbours (C1: blending, hole filling).
    C1,
}

/// The mask of fixed vertices: boundary vertices, plus their neighbours for C1.
pub(crate) fn fixed_vertices(
    mesh: &TriMesh,
    conn: &Connectivity,
    boundary: FixBoundary,
) -> Vec<bool> {
    let on_boundary = conn.boundary_vertex_mask();
    match boundary {
        FixBoundary::None => vec![false; mesh.vertex_count()],
        FixBoundary::C0 => on_boundary,
        FixBoundary::C1 => (0..mesh.vertex_count())
            .map(|v| {
                on_boundary[v]
                    || conn
                        .one_ring(v)
                        .neighbors()
                        .iter()
                        .any(|&j| on_boundary[j as usize])
            })
            .collect(),
    }
}
