//! The subdivided icosahedron.

use std::collections::HashMap;

use crate::{TriMesh, Vec3};

/// The icosphere of radius `radius` centred at the origin: the regular icosahedron, `level`
/// times 1-to-4 subdivided, every new edge midpoint projected radially onto the sphere.
///
/// Level `L` has `10·4^L + 2` vertices, `20·4^L` faces and `30·4^L` edges; faces are
/// counter-clockwise seen from outside; the 12 original vertices have valence 5, all others 6.
/// Edge lengths are nearly uniform: `max/min < 1.2` at every level (1.178 at level 2, 1.195 at
/// level 5).
/// Edge midpoints are shared through a hash map keyed by the vertex pair, so a level costs
/// `O(faces)`; indices are assigned in order of first use, hence deterministic.
/// Practical levels are `≤ 10` (about 10⁷ vertices).
///
/// ```
/// use quadfit_mesh::shapes::icosphere;
/// let mesh = icosphere(2, 1.0);
/// assert_eq!(mesh.vertex_count(), 162);
/// assert_eq!(mesh.face_count(), 320);
/// ```
pub fn icosphere(level: u32, radius: f64) -> TriMesh {
    let (positions, faces) = unit_icosphere(level);
    let positions = positions.into_iter().map(|p| (p * radius).into()).collect();
    TriMesh::new(positions, faces).expect("an icosphere is a valid mesh")
}

/// Positions (on the unit sphere) and faces of [`icosphere`] with radius 1.
pub(crate) fn unit_icosphere(level: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let (mut positions, mut faces) = icosahedron();
    for _ in 0..level {
        faces = subdivide(&mut positions, &faces);
    }
    (positions, faces)
}

/// The regular icosahedron inscribed in the unit sphere: the 12 cyclic permutations of
/// `(0, ±1, ±φ)`, `φ = (1 + √5)/2`, normalized; 20 faces counter-clockwise seen from outside.
fn icosahedron() -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let t = 0.5 * (1.0 + 5f64.sqrt());
    let raw = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ];
    let positions = raw
        .iter()
        .map(|&p| Vec3(p).normalized().expect("nonzero"))
        .collect();
    let faces = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    (positions, faces)
}

/// One 1-to-4 subdivision: face `[a, b, c]` with edge midpoints `m_ab, m_bc, m_ca` (normalized
/// onto the unit sphere, appended to `positions`) becomes `[a, m_ab, m_ca]`,
/// `[m_ab, b, m_bc]`, `[m_ca, m_bc, c]`, `[m_ab, m_bc, m_ca]`, all keeping the orientation.
fn subdivide(positions: &mut Vec<Vec3>, faces: &[[u32; 3]]) -> Vec<[u32; 3]> {
    let mut midpoints: HashMap<(u32, u32), u32> = HashMap::with_capacity(faces.len() * 3 / 2);
    let mut midpoint = |a: u32, b: u32, positions: &mut Vec<Vec3>| -> u32 {
        *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
            let m = (positions[a as usize] + positions[b as usize])
                .normalized()
                .expect("antipodal edge endpoints never occur");
            positions.push(m);
            (positions.len() - 1) as u32
        })
    };
    let mut refined = Vec::with_capacity(faces.len() * 4);
    for &[a, b, c] in faces {
        let ab = midpoint(a, b, positions);
        let bc = midpoint(b, c, positions);
        let ca = midpoint(c, a, positions);
        refined.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
    }
    refined
}
