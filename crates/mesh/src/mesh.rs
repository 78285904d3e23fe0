//! The triangle mesh type: positions `V` (`N×3`, `f64`) and faces `F` (`M×3`, `u32`).

use thiserror::Error;

/// Errors that make an array pair unusable as a triangle mesh.
///
/// These are the checks [`TriMesh::new`] performs; topological problems (non-manifold edges,
/// orientation) are reported by [`crate::Connectivity::build`] and [`crate::validate()`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MeshError {
    /// A face refers to a vertex that does not exist.
    #[error("face {face} refers to vertex {index}, but the mesh has only {vertex_count} vertices")]
    IndexOutOfRange {
        /// Face index.
        face: usize,
        /// The offending vertex index.
        index: u64,
        /// Number of vertices.
        vertex_count: usize,
    },
    /// A face uses the same vertex twice (e.g. `[3, 7, 3]`).
    #[error("face {face} repeats vertex {index}")]
    RepeatedIndex {
        /// Face index.
        face: usize,
        /// The repeated vertex index.
        index: u32,
    },
    /// A coordinate is NaN or infinite.
    #[error("vertex {vertex} has a non-finite coordinate {value}")]
    NonFiniteCoordinate {
        /// Vertex index.
        vertex: usize,
        /// The offending value.
        value: f64,
    },
    /// New positions for a mesh do not match its vertex count.
    #[error("{found} positions given for a mesh of {expected} vertices")]
    VertexCountMismatch {
        /// The mesh's vertex count.
        expected: usize,
        /// The number of positions given.
        found: usize,
    },
    /// More vertices than a `u32` index can address.
    #[error("{count} vertices exceed the u32 index range")]
    TooManyVertices {
        /// Number of vertices given.
        count: usize,
    },
}

/// A triangle mesh: geometry `V` and connectivity `F`, both validated on construction.
///
/// Invariants (checked by [`TriMesh::new`], relied on everywhere else):
/// every face index is `< V.len()`, no face repeats a vertex, every coordinate is finite,
/// `V.len() <= u32::MAX`. Nothing else is assumed: the mesh may be non-manifold, have isolated
/// vertices or zero-area faces; [`crate::validate()`] lists such problems and
/// [`crate::Connectivity::build`] refuses what it cannot order.
#[derive(Debug, Clone, PartialEq)]
pub struct TriMesh {
    positions: Vec<[f64; 3]>,
    faces: Vec<[u32; 3]>,
}

impl TriMesh {
    /// Builds a mesh from positions and faces, checking the invariants listed on [`TriMesh`].
    ///
    /// ```
    /// use quadfit_mesh::{TriMesh, MeshError};
    /// let v = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    /// assert!(TriMesh::new(v.clone(), vec![[0, 1, 2]]).is_ok());
    /// assert!(matches!(
    ///     TriMesh::new(v, vec![[0, 1, 3]]),
    ///     Err(MeshError::IndexOutOfRange { face: 0, index: 3, .. })
    /// ));
    /// ```
    pub fn new(positions: Vec<[f64; 3]>, faces: Vec<[u32; 3]>) -> Result<Self, MeshError> {
        if positions.len() > u32::MAX as usize {
            return Err(MeshError::TooManyVertices {
                count: positions.len(),
            });
        }
        for (vertex, p) in positions.iter().enumerate() {
            if let Some(&value) = p.iter().find(|c| !c.is_finite()) {
                return Err(MeshError::NonFiniteCoordinate { vertex, value });
            }
        }
        let n = positions.len();
        for (face, f) in faces.iter().enumerate() {
            for &index in f {
                if index as usize >= n {
                    return Err(MeshError::IndexOutOfRange {
                        face,
                        index: index as u64,
                        vertex_count: n,
                    });
                }
            }
            if f[0] == f[1] || f[0] == f[2] {
                return Err(MeshError::RepeatedIndex { face, index: f[0] });
            }
            if f[1] == f[2] {
                return Err(MeshError::RepeatedIndex { face, index: f[1] });
            }
        }
        Ok(Self { positions, faces })
    }

    /// Vertex positions `V`.
    pub fn positions(&self) -> &[[f64; 3]] {
        &self.positions
    }

    /// Faces `F`, counter-clockwise seen from outside.
    pub fn faces(&self) -> &[[u32; 3]] {
        &self.faces
    }

    /// Number of vertices `N`.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of faces `M`.
    pub fn face_count(&self) -> usize {
        self.faces.len()
    }

    /// Position of vertex `v`.
    pub fn position(&self, v: usize) -> [f64; 3] {
        self.positions[v]
    }

    /// Replaces all positions, keeping the faces (the connectivity is unchanged).
    ///
    /// Fails, leaving the mesh untouched, if the count differs or a coordinate is not finite.
    pub fn set_positions(&mut self, positions: Vec<[f64; 3]>) -> Result<(), MeshError> {
        if positions.len() != self.positions.len() {
            return Err(MeshError::VertexCountMismatch {
                expected: self.positions.len(),
                found: positions.len(),
            });
        }
        for (vertex, p) in positions.iter().enumerate() {
            if let Some(&value) = p.iter().find(|c| !c.is_finite()) {
                return Err(MeshError::NonFiniteCoordinate { vertex, value });
            }
        }
        self.positions = positions;
        Ok(())
    }

    /// Splits the mesh into its arrays `(V, F)`.
    pub fn into_parts(self) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        (self.positions, self.faces)
    }

    /// The three corner positions of face `f`.
    pub fn face_positions(&self, f: usize) -> [[f64; 3]; 3] {
        let [a, b, c] = self.faces[f];
        [
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        ]
    }

    /// Area-weighted normal of face `f`: `(x_b − x_a) × (x_c − x_a) / 2`; its length is the area.
    pub fn face_area_vector(&self, f: usize) -> [f64; 3] {
        use crate::Vec3;
        let [a, b, c] = self.face_positions(f).map(Vec3::from);
        ((b - a).cross(c - a) * 0.5).into()
    }

    /// Total surface area `Σ_f |face_area_vector(f)|`.
    pub fn area(&self) -> f64 {
        use crate::Vec3;
        (0..self.faces.len())
            .map(|f| Vec3::from(self.face_area_vector(f)).norm())
            .sum()
    }

    /// Signed enclosed volume `Σ_f x_a · (x_b × x_c) / 6`; positive for a closed mesh with
    /// outward (counter-clockwise) faces, meaningless for an open one.
    pub fn signed_volume(&self) -> f64 {
        use crate::Vec3;
        (0..self.faces.len())
            .map(|f| {
                let [a, b, c] = self.face_positions(f).map(Vec3::from);
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    /// Every undirected edge `(min, max)` once, sorted, with the number of faces using it
    /// (2 for an interior edge of a manifold mesh, 1 on the boundary, more where non-manifold).
    ///
    /// ```
    /// use quadfit_mesh::TriMesh;
    /// let v = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
    /// let m = TriMesh::new(v, vec![[0, 1, 2], [0, 2, 3]]).unwrap();
    /// assert_eq!(m.edges_with_face_counts()[1], ((0, 2), 2));
    /// ```
    pub fn edges_with_face_counts(&self) -> Vec<((u32, u32), usize)> {
        // The runs of the sorted half-edges, as `quadfit info` and validation use them.
        crate::connectivity::edges_with_face_counts(&crate::connectivity::sorted_half_edges(
            &self.faces,
        ))
    }

    /// `true` for every vertex on a boundary edge (an undirected edge used by exactly one face).
    /// Works on non-manifold meshes too; it sorts all edges, so where a
    /// [`Connectivity`](crate::Connectivity) exists use its
    /// [`boundary_vertex_mask`](crate::Connectivity::boundary_vertex_mask).
    pub fn boundary_vertex_mask(&self) -> Vec<bool> {
        let mut on_boundary = vec![false; self.vertex_count()];
        for ((a, b), faces) in self.edges_with_face_counts() {
            if faces == 1 {
                on_boundary[a as usize] = true;
                on_boundary[b as usize] = true;
            }
        }
        on_boundary
    }

    /// Lengths of all unique undirected edges, in the order of
    /// [`TriMesh::edges_with_face_counts`].
    pub fn edge_lengths(&self) -> Vec<f64> {
        self.edges_with_face_counts()
            .into_iter()
            .map(|((a, b), _)| self.distance(a, b))
            .collect()
    }

    /// The distance between vertices `a` and `b`.
    pub fn distance(&self, a: u32, b: u32) -> f64 {
        use crate::Vec3;
        (Vec3::from(self.positions[a as usize]) - Vec3::from(self.positions[b as usize])).norm()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri() -> Vec<[f64; 3]> {
        vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
    }

    #[test]
    fn rejects_repeated_index() {
        assert_eq!(
            TriMesh::new(tri(), vec![[0, 1, 1]]),
            Err(MeshError::RepeatedIndex { face: 0, index: 1 })
        );
    }

    #[test]
    fn set_positions_checks_the_count() {
        let mut m = TriMesh::new(tri(), vec![[0, 1, 2]]).unwrap();
        assert_eq!(
            m.set_positions(vec![[0.0; 3]; 2]),
            Err(MeshError::VertexCountMismatch {
                expected: 3,
                found: 2
            })
        );
        assert_eq!(m.positions(), tri().as_slice());
    }

    #[test]
    fn boundary_mask_of_two_triangles() {
        let v = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [5.0; 3],
        ];
        let m = TriMesh::new(v, vec![[0, 1, 2], [0, 2, 3]]).unwrap();
        assert_eq!(
            m.boundary_vertex_mask(),
            vec![true, true, true, true, false]
        );
    }

    #[test]
    fn rejects_nan() {
        let mut v = tri();
        v[2][1] = f64::NAN;
        assert!(matches!(
            TriMesh::new(v, vec![[0, 1, 2]]),
            Err(MeshError::NonFiniteCoordinate { vertex: 2, .. })
        ));
    }

    #[test]
    fn area_and_volume_of_tetrahedron() {
        let m = crate::test_meshes::tetrahedron();
        assert!((m.signed_volume() - 1.0 / 6.0).abs() < 1e-15);
        let expected = 1.5 + 3f64.sqrt() / 2.0;
        assert!((m.area() - expected).abs() < 1e-14);
        assert_eq!(m.edge_lengths().len(), 6);
    }
}
