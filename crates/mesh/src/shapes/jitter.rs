//! Random tangential perturbation of a mesh lying on a surface.

use super::rng::SplitMix64;
use super::shape_operator::tangent_frame;
use super::Surface;
use crate::{TriMesh, Vec3};

/// Moves every interior vertex `x_i` tangentially and projects it back onto `surface`:
///
/// `x_i ← project(x_i + fraction · ℓ_i · (cos θ_i e1 + sin θ_i e2))`,
///
/// where `ℓ_i` is the length of the *shortest* edge incident to `i` (in the input mesh),
/// `(e1, e2)` an orthonormal tangent frame at `x_i` (from `surface.normal`) and `θ_i` uniform in
/// `[0, 2π)`, drawn from a SplitMix64 stream seeded with `seed`, one draw per vertex in index
/// order. The step length is exactly `fraction · ℓ_i` before projection.
///
/// Vertices on the boundary of an open mesh (on an edge with a single face) stay fixed, so the
/// boundary curve is unchanged. Connectivity is kept. Because no vertex moves more than
/// `fraction` times any incident edge, no face of a reasonably shaped mesh flips for
/// `fraction ≤ 0.3` (a height of a triangle drops by at most `2·fraction` times its shorter
/// edges); the tests check this for every family.
pub fn jitter(mesh: &TriMesh, surface: &dyn Surface, fraction: f64, seed: u64) -> TriMesh {
    let mut rng = SplitMix64::new(seed);
    let shortest = shortest_incident_edges(mesh);
    let fixed = mesh.boundary_vertex_mask();
    let positions = mesh
        .positions()
        .iter()
        .enumerate()
        .map(|(i, &p)| {
            let theta = std::f64::consts::TAU * rng.next_f64();
            if fixed[i] || !shortest[i].is_finite() {
                return p;
            }
            let (e1, e2) = tangent_frame(Vec3(surface.normal(p)));
            let step = (e1 * theta.cos() + e2 * theta.sin()) * (fraction * shortest[i]);
            surface.project((Vec3(p) + step).into())
        })
        .collect();
    TriMesh::new(positions, mesh.faces().to_vec()).expect("jitter keeps a valid mesh")
}

/// Length of the shortest edge incident to each vertex (`∞` for isolated vertices).
fn shortest_incident_edges(mesh: &TriMesh) -> Vec<f64> {
    let mut shortest = vec![f64::INFINITY; mesh.vertex_count()];
    for &[a, b, c] in mesh.faces() {
        for (i, j) in [(a, b), (b, c), (c, a)] {
            let (i, j) = (i as usize, j as usize);
            let length = (Vec3(mesh.position(i)) - Vec3(mesh.position(j))).norm();
            shortest[i] = shortest[i].min(length);
            shortest[j] = shortest[j].min(length);
        }
    }
    shortest
}
