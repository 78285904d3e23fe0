//! The regular grid on a graph surface.

use super::quad_grid::split_quads;
use super::GraphSurface;
use crate::TriMesh;

/// The graph surface sampled on the regular `(n+1) × (n+1)` grid of its rectangle,
/// `x_i = x0 + i (x1 − x0)/n`, `y_j = y0 + j (y1 − y0)/n`, vertex `(i, j)` at index
/// `j (n+1) + i` and position `(x_i, y_j, f(x_i, y_j))`.
///
/// Each cell is split along the same diagonal `(i, j)–(i+1, j+1)` into
/// `[(i, j), (i+1, j), (i+1, j+1)]` and `[(i, j), (i+1, j+1), (i, j+1)]`, counter-clockwise
/// seen from above (the side of the normal). Open mesh: interior vertices have valence 6,
/// non-corner boundary vertices 4, corners 2 or 3.
///
/// # Panics
/// If `n == 0`.
pub fn graph_grid(n: usize, surface: &GraphSurface) -> TriMesh {
    assert!(n > 0, "graph_grid needs at least one cell");
    let [x0, x1] = surface.x_range;
    let [y0, y1] = surface.y_range;
    let side = n + 1;
    let mut positions = Vec::with_capacity(side * side);
    for j in 0..side {
        let y = y0 + (y1 - y0) * j as f64 / n as f64;
        for i in 0..side {
            let x = x0 + (x1 - x0) * i as f64 / n as f64;
            positions.push([x, y, surface.height(x, y)]);
        }
    }
    let index = |i: usize, j: usize| (j * side + i) as u32;
    let cells = (0..n).flat_map(|j| (0..n).map(move |i| (i, j)));
    let faces = split_quads(cells, index);
    TriMesh::new(positions, faces).expect("a graph grid is a valid mesh")
}
