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

/// A strip of 5 quads (10 triangles) whose ends are glued with a half twist: not orientable.
pub(crate) fn mobius_strip() -> TriMesh {
    let k = 5u32;
    let mut v = Vec::new();
    for i in 0..k {
        let t = std::f64::consts::TAU * f64::from(i) / f64::from(k);
        for s in [-1.0, 1.0] {
            let w = 0.3 * s;
            let (c, d) = ((t / 2.0).cos(), (t / 2.0).sin());
            v.push([(1.0 + w * c) * t.cos(), (1.0 + w * c) * t.sin(), w * d]);
        }
    }
    let mut f = Vec::new();
    for i in 0..k {
        let (a, b) = (2 * i, 2 * i + 1);
        let (c, d) = if i + 1 < k {
            (2 * i + 2, 2 * i + 3)
        } else {
            (1, 0) // the half twist
        };
        f.push([a, c, d]);
        f.push([a, d, b]);
    }
    TriMesh::new(v, f).unwrap()
}
