//! Triangulation of a grid of quads, shared by the regular grid families.

/// Splits each grid cell `(i, j)` — in the order `cells` yields them — into the triangles
/// `[a, b, c]` and `[a, c, d]` of its quad `a = index(i, j)`, `b = index(i+1, j)`,
/// `c = index(i+1, j+1)`, `d = index(i, j+1)`: every quad along the same diagonal, so interior
/// vertices have valence 6, and counter-clockwise when `(i, j)` is.
pub(crate) fn split_quads(
    cells: impl Iterator<Item = (usize, usize)>,
    index: impl Fn(usize, usize) -> u32,
) -> Vec<[u32; 3]> {
    cells
        .flat_map(|(i, j)| {
            let (a, b, c, d) = (
                index(i, j),
                index(i + 1, j),
                index(i + 1, j + 1),
                index(i, j + 1),
            );
            [[a, b, c], [a, c, d]]
        })
        .collect()
}
