//! The icosphere mapped onto an axis-aligned ellipsoid.

use super::icosphere::unit_icosphere;
use crate::TriMesh;

/// The unit [`super::icosphere`] of the given `level`, mapped by `(x, y, z) ↦ (a x, b y, c z)`
/// onto the ellipsoid `x²/a² + y²/b² + z²/c² = 1` (see [`super::Ellipsoid`]).
///
/// The map is linear with positive determinant, so faces stay counter-clockwise seen from
/// outside; connectivity and vertex count are those of the icosphere. Edge lengths are stretched
/// by factors between `min(a, b, c)` and `max(a, b, c)`.
///
/// ```
/// use quadfit_mesh::shapes::{ellipsoid_mesh, Ellipsoid, Surface};
/// let e = Ellipsoid { a: 2.0, b: 1.0, c: 0.5 };
/// let mesh = ellipsoid_mesh(1, e.a, e.b, e.c);
/// let p = mesh.position(7);
/// let q = e.project(p);
/// assert!((0..3).all(|i| (p[i] - q[i]).abs() < 1e-12));
/// ```
pub fn ellipsoid_mesh(level: u32, a: f64, b: f64, c: f64) -> TriMesh {
    let (positions, faces) = unit_icosphere(level);
    let positions = positions
        .into_iter()
        .map(|p| [a * p.0[0], b * p.0[1], c * p.0[2]])
        .collect();
    TriMesh::new(positions, faces).expect("a mapped icosphere is a valid mesh")
}
