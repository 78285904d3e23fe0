//! Tiny meshes shared by the unit tests of this crate.

use crate::TriMesh;

/// Corners of the unit tetrahedron.
pub(crate) const TETRAHEDRON_POSITIONS: [[f64; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
];

/// Its faces, counter-clockwise seen from outside.
pub(crate) const TETRAHEDRON_FACES: [[u32; 3]; 4] = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];

/// The unit tetrahedron, outward oriented.
pub(crate) fn tetrahedron() -> TriMesh {
    TriMesh::new(TETRAHEDRON_POSITIONS.to_vec(), TETRAHEDRON_FACES.to_vec()).unwrap()
}

/// Two triangles sharing only vertex 0 (a non-manifold "bowtie" vertex).
pub(crate) fn bowtie() -> TriMesh {
    let v = vec![
        [0.0; 3],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [-1.0, 0.0, 0.0],
        [-1.0, -1.0, 0.0],
    ];
    TriMesh::new(v, vec![[0, 1, 2], [0, 3, 4]]).unwrap()
}
