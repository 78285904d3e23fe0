//! Making a non-manifold mesh manifold without renumbering its vertices: every vertex whose
//! faces form several fans (around a non-manifold vertex, or on either side of an edge shared
//! by three or more faces) is split into one copy per fan. The largest fan keeps the original
//! index; the other copies are appended after the original vertices, so vertex `i < n` of the
//! result is vertex `i` of the input.
//!
//! Fans are the classes of face corners at a vertex joined across *manifold-candidate* edges
//! (undirected edges with exactly two faces, in either direction; orientation is fixed
//! afterwards). Each face has two edges at a corner, and a cut edge joins nothing, so a fan is
//! a path or a cycle of faces and at most its two end faces can share a cut edge afterwards:
//! the result has no edge with more than two faces and no vertex with more than one fan.

use crate::{MeshError, TriMesh, UnionFind};

/// The result of [`split_non_manifold`].
#[derive(Debug, Clone)]
pub struct Split {
    /// The manifold mesh: the input's vertices (same indices), then the extra copies.
    pub mesh: TriMesh,
    /// For every vertex of `mesh`, the input vertex it copies (identity for `i < n`).
    pub original: Vec<u32>,
    /// Input vertices that were split (in index order).
    pub split_vertices: Vec<u32>,
    /// Undirected edges that had three or more faces.
    pub cut_edges: usize,
}

/// Splits every vertex into one copy per fan (see the module docs). Cost `O(F log F)`.
pub fn split_non_manifold(mesh: &TriMesh) -> Result<Split, MeshError> {
    let faces = mesh.faces();
    let n = mesh.vertex_count();
    // (a, b, face, corner of a, corner of b) with a < b.
    let mut edges: Vec<(u32, u32, u32, u32, u32)> = Vec::with_capacity(3 * faces.len());
    for (f, face) in faces.iter().enumerate() {
        for k in 0..3 {
            let (i, j) = (k, (k + 1) % 3);
            let (ci, cj) = ((3 * f + i) as u32, (3 * f + j) as u32);
            let (a, b) = (face[i], face[j]);
            if a < b {
                edges.push((a, b, f as u32, ci, cj));
            } else {
                edges.push((b, a, f as u32, cj, ci));
            }
        }
    }
    edges.sort_unstable();
    let mut corner_sets = UnionFind::new(3 * faces.len());
    let mut cut_edges = 0;
    for group in edges.chunk_by(|x, y| (x.0, x.1) == (y.0, y.1)) {
        match group {
            [e, g] => {
                corner_sets.union(e.3, g.3);
                corner_sets.union(e.4, g.4);
            }
            [_] => {}
            _ => cut_edges += 1,
        }
    }
    // Fans per vertex: (vertex, root) -> corners.
    let mut corners: Vec<(u32, u32, u32)> = (0..3 * faces.len() as u32)
        .map(|c| {
            let v = faces[c as usize / 3][c as usize % 3];
            (v, corner_sets.find(c), c)
        })
        .collect();
    corners.sort_unstable();
    let mut positions = mesh.positions().to_vec();
    let mut original: Vec<u32> = (0..n as u32).collect();
    let mut new_faces = faces.to_vec();
    let mut split_vertices = Vec::new();
    for vertex_corners in corners.chunk_by(|x, y| x.0 == y.0) {
        let v = vertex_corners[0].0;
        let mut fans: Vec<&[(u32, u32, u32)]> =
            vertex_corners.chunk_by(|x, y| x.1 == y.1).collect();
        if fans.len() == 1 {
            continue;
        }
        split_vertices.push(v);
        // Largest fan first (ties: the fan of the smallest corner), keeps the index.
        fans.sort_by_key(|fan| (std::cmp::Reverse(fan.len()), fan[0].2));
        for fan in &fans[1..] {
            let copy = positions.len() as u32;
            positions.push(positions[v as usize]);
            original.push(v);
            for &(_, _, c) in *fan {
                new_faces[c as usize / 3][c as usize % 3] = copy;
            }
        }
    }
    Ok(Split {
        mesh: TriMesh::new(positions, new_faces)?,
        original,
        split_vertices,
        cut_edges,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Connectivity;

    #[test]
    fn two_tetrahedra_sharing_a_vertex_are_split() {
        let mut v = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        v.extend([[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]]);
        let f = vec![
            [0, 2, 1],
            [0, 1, 3],
            [0, 3, 2],
            [1, 2, 3],
            [0, 4, 5],
            [0, 6, 4],
            [0, 5, 6],
            [4, 6, 5],
        ];
        let mesh = TriMesh::new(v, f).unwrap();
        assert!(Connectivity::build(&mesh).is_err());
        let split = split_non_manifold(&mesh).unwrap();
        assert_eq!(split.split_vertices, vec![0]);
        assert_eq!(split.mesh.vertex_count(), 8);
        assert_eq!(split.original[7], 0);
        let conn = Connectivity::build(&split.mesh).unwrap();
        assert_eq!(conn.component_count(), 2);
        assert_eq!(conn.genus(), 0);
    }

    #[test]
    fn three_faces_on_an_edge_are_cut() {
        // A "book" of three pages on the spine (0, 1).
        let v = vec![
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 0.5],
            [-1.0, 0.0, 0.5],
            [0.0, 1.0, 0.5],
        ];
        let mesh = TriMesh::new(v, vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]]).unwrap();
        let split = split_non_manifold(&mesh).unwrap();
        assert_eq!(split.cut_edges, 1);
        assert!(Connectivity::build(&split.mesh).is_ok());
        let unchanged = split_non_manifold(&split.mesh).unwrap();
        assert!(unchanged.split_vertices.is_empty());
    }
}
