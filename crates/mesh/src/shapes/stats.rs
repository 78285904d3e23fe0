//! Mesh statistics used to describe the test families: valences, edge lengths, boundary.

use crate::TriMesh;

/// Valence of every vertex: the number of *distinct* neighbours, i.e. of distinct undirected
/// edges `{i, j}` appearing in some face (isolated vertices have valence 0).
///
/// ```
/// use quadfit_mesh::shapes::{icosphere, vertex_valences};
/// let v = vertex_valences(&icosphere(1, 1.0));
/// assert_eq!(v.iter().filter(|&&k| k == 5).count(), 12);
/// assert!(v.iter().all(|&k| k == 5 || k == 6));
/// ```
pub fn vertex_valences(mesh: &TriMesh) -> Vec<usize> {
    valences_from_edges(mesh.vertex_count(), &mesh.edges_with_face_counts())
}

/// [`vertex_valences`] of `n` vertices from the edges [`TriMesh::edges_with_face_counts`]
/// returns (for a caller that needs those edges anyway).
pub fn valences_from_edges(n: usize, edges: &[((u32, u32), usize)]) -> Vec<usize> {
    let mut valence = vec![0; n];
    for &((a, b), _) in edges {
        valence[a as usize] += 1;
        valence[b as usize] += 1;
    }
    valence
}

/// `(min, mean, max)` of the lengths of the distinct undirected edges; all `NaN` for a mesh
/// without faces.
pub fn edge_length_stats(mesh: &TriMesh) -> (f64, f64, f64) {
    let lengths = mesh.edge_lengths();
    if lengths.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let min = lengths.iter().copied().fold(f64::INFINITY, f64::min);
    let max = lengths.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mean = lengths.iter().sum::<f64>() / lengths.len() as f64;
    (min, mean, max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_triangle() {
        let v = vec![[0.0, 0.0, 0.0], [3.0, 0.0, 0.0], [0.0, 4.0, 0.0]];
        let mesh = TriMesh::new(v, vec![[0, 1, 2]]).unwrap();
        assert_eq!(vertex_valences(&mesh), vec![2, 2, 2]);
        assert_eq!(edge_length_stats(&mesh), (3.0, 4.0, 5.0));
        assert_eq!(mesh.boundary_vertex_mask(), vec![true; 3]);
    }

    #[test]
    fn empty_mesh_has_nan_stats() {
        let mesh = TriMesh::new(vec![[0.0; 3]], vec![]).unwrap();
        assert!(edge_length_stats(&mesh).1.is_nan());
        assert_eq!(vertex_valences(&mesh), vec![0]);
    }
}
