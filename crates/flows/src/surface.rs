//! Exact discrete geometry the energy steps need: vertex areas and the gradients of area and
//! enclosed volume with respect to vertex positions, face orientation checks and the minimum
//! angle.
//!
//! For a face `(a, b, c)` with unit normal `n_f`, `∂|f|/∂x_a = ½ n_f × (x_c − x_b)` (cyclically),
//! and the signed volume `V = Σ_f x_a · (x_b × x_c) / 6` has `∂V/∂x_a = Σ_{f ∋ a} x_b × x_c / 6`.

use quadfit_mesh::{TriMesh, Vec3};

/// Corner gradients `∂|f|/∂x_a, ∂|f|/∂x_b, ∂|f|/∂x_c` of one face's area (zero for a
/// zero-area face).
pub(crate) fn face_area_gradient(p: [[f64; 3]; 3]) -> [Vec3; 3] {
    let [a, b, c] = p.map(Vec3::from);
    let n = (b - a).cross(c - a);
    let Some(n) = n.normalized() else {
        return [Vec3::default(); 3];
    };
    [
        n.cross(c - b) * 0.5,
        n.cross(a - c) * 0.5,
        n.cross(b - a) * 0.5,
    ]
}

/// `∂Area/∂x_j` for every vertex (`N` vectors).
pub fn area_gradient(mesh: &TriMesh) -> Vec<Vec3> {
    let mut g = vec![Vec3::default(); mesh.vertex_count()];
    for (f, face) in mesh.faces().iter().enumerate() {
        let d = face_area_gradient(mesh.face_positions(f));
        for (k, &v) in face.iter().enumerate() {
            g[v as usize] = g[v as usize] + d[k];
        }
    }
    g
}

/// `∂V/∂x_j` of the signed enclosed volume for every vertex.
pub(crate) fn volume_gradient(mesh: &TriMesh) -> Vec<Vec3> {
    volume_gradient_at(mesh.positions(), mesh.faces())
}

/// [`volume_gradient`] of the mesh with these positions and faces (`N` and `M` entries; every
/// index `< N`).
pub(crate) fn volume_gradient_at(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Vec<Vec3> {
    let mut g = vec![Vec3::default(); positions.len()];
    for face in faces {
        let p = face.map(|v| Vec3::from(positions[v as usize]));
        for k in 0..3 {
            let v = face[k] as usize;
            g[v] = g[v] + p[(k + 1) % 3].cross(p[(k + 2) % 3]) * (1.0 / 6.0);
        }
    }
    g
}

/// Unit area-weighted vertex normals `∇_jV/|∇_jV|` (zero where the volume gradient vanishes).
pub(crate) fn area_weighted_normals(mesh: &TriMesh) -> Vec<[f64; 3]> {
    area_weighted_normals_at(mesh.positions(), mesh.faces())
}

/// [`area_weighted_normals`] of the mesh with these positions and faces.
pub(crate) fn area_weighted_normals_at(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
) -> Vec<[f64; 3]> {
    volume_gradient_at(positions, faces)
        .into_iter()
        .map(|g| g.normalized().map_or([0.0; 3], Into::into))
        .collect()
}

/// Area vectors `(x_b − x_a) × (x_c − x_a)` of every face (twice the area, along the normal).
pub(crate) fn face_normals(mesh: &TriMesh) -> Vec<Vec3> {
    (0..mesh.face_count())
        .map(|f| Vec3::from(mesh.face_area_vector(f)))
        .collect()
}

/// Cosine of the smallest interior angle of the triangle `p`, the angle opposite its shortest
/// edge: `u·v / (|u| |v|)` with `u, v` the two longer edges from that corner. `1` (angle 0)
/// when an edge has zero length. Comparing these cosines orders faces by their smallest angle
/// without an `atan2` per corner (`docs/design.md` 4.5).
pub(crate) fn smallest_angle_cosine(p: [Vec3; 3]) -> f64 {
    smallest_angle_cosine_of_edges(edges(p))
}

/// The edges of a triangle, `e[k]` opposite corner `k`.
fn edges(p: [Vec3; 3]) -> [Vec3; 3] {
    [p[2] - p[1], p[0] - p[2], p[1] - p[0]]
}

/// `((p₁ − p₀) × (p₂ − p₀), `[`smallest_angle_cosine`]`(p))` from one set of edges: the area
/// vector (bit for bit the same as computed from the corners) beside the smallest angle.
pub(crate) fn area_vector_and_smallest_angle_cosine(p: [Vec3; 3]) -> (Vec3, f64) {
    let e = edges(p);
    // p₁ − p₀ = e₂ and p₂ − p₀ = −e₁ exactly (IEEE subtraction is antisymmetric).
    (e[2].cross(-e[1]), smallest_angle_cosine_of_edges(e))
}

/// [`smallest_angle_cosine`] from the edges `e[k]` opposite corner `k`.
fn smallest_angle_cosine_of_edges(e: [Vec3; 3]) -> f64 {
    let l = e.map(|x| x.dot(x));
    let k = if l[0] <= l[1] && l[0] <= l[2] {
        0
    } else if l[1] <= l[2] {
        1
    } else {
        2
    };
    let (u, v) = (e[(k + 2) % 3], e[(k + 1) % 3]);
    let cosine = -u.dot(v) / (l[(k + 2) % 3] * l[(k + 1) % 3]).sqrt();
    if cosine.is_finite() {
        cosine.clamp(-1.0, 1.0)
    } else {
        1.0
    }
}

/// [`smallest_angle_cosine`] of face `f`.
pub(crate) fn face_smallest_angle_cosine(mesh: &TriMesh, f: usize) -> f64 {
    smallest_angle_cosine(mesh.face_positions(f).map(Vec3::from))
}

/// The angle (degrees) whose cosine is `c ∈ [−1, 1]`.
pub(crate) fn degrees_from_cosine(c: f64) -> f64 {
    c.clamp(-1.0, 1.0).acos().to_degrees()
}

/// The smallest interior angle of face `f`, in degrees (`0` for a degenerate face).
pub fn face_min_angle_degrees(mesh: &TriMesh, f: usize) -> f64 {
    degrees_from_cosine(face_smallest_angle_cosine(mesh, f))
}

/// The smallest interior angle of any face, in degrees (`0` for a degenerate face or a mesh
/// without faces; never NaN).
pub fn min_angle_degrees(mesh: &TriMesh) -> f64 {
    if mesh.face_count() == 0 {
        return 0.0;
    }
    let largest = (0..mesh.face_count())
        .map(|f| face_smallest_angle_cosine(mesh, f))
        .fold(-1.0, f64::max);
    degrees_from_cosine(largest)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use quadfit_mesh::shapes::icosphere;

    #[test]
    fn gradients_match_central_differences() {
        let mesh = icosphere(2, 1.3);
        let (ga, gv) = (area_gradient(&mesh), volume_gradient(&mesh));
        let e = 1e-6;
        for v in [0usize, 17, 40] {
            for c in 0..3 {
                let moved = |s: f64| {
                    let mut p = mesh.positions().to_vec();
                    p[v][c] += s;
                    let mut m = mesh.clone();
                    m.set_positions(p).unwrap();
                    (m.area(), m.signed_volume())
                };
                let (ap, vp) = moved(e);
                let (am, vm) = moved(-e);
                assert!((ga[v].0[c] - (ap - am) / (2.0 * e)).abs() < 1e-7);
                assert!((gv[v].0[c] - (vp - vm) / (2.0 * e)).abs() < 1e-7);
            }
        }
        let angle = min_angle_degrees(&mesh);
        assert!(angle > 40.0 && angle < 60.0, "{angle}");
    }

    /// The smallest interior angle by `atan2(|u × v|, u · v)` at each corner.
    fn smallest_angle_by_atan2(p: [Vec3; 3]) -> f64 {
        (0..3)
            .map(|k| {
                let (u, v) = (p[(k + 1) % 3] - p[k], p[(k + 2) % 3] - p[k]);
                u.cross(v).norm().atan2(u.dot(v))
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// A deterministic sequence of numbers in `[−½, ½)` (a 64-bit LCG), for the tests.
    pub(crate) fn centred_uniforms(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        }
    }

    #[test]
    fn smallest_angle_cosines_give_the_smallest_angles() {
        let mut next = centred_uniforms(7);
        for _ in 0..2000 {
            let p = [(); 3].map(|_| Vec3([next(), next(), next()]));
            let exact = smallest_angle_by_atan2(p);
            let from_cosine = smallest_angle_cosine(p).acos();
            assert!((exact - from_cosine).abs() < 1e-9, "{exact} {from_cosine}");
        }
        // A sliver of angle 1e-4 rad, a collinear face and a face with a zero-length edge.
        let (o, x) = (Vec3([0.0, 0.0, 0.0]), Vec3([1.0, 0.0, 0.0]));
        let sliver = smallest_angle_cosine([o, x, Vec3([1.0, 1e-4, 0.0])]).acos();
        assert!((sliver - 1e-4f64.atan()).abs() < 1e-11, "{sliver}");
        assert_eq!(smallest_angle_cosine([o, x, Vec3([2.0, 0.0, 0.0])]), 1.0);
        assert_eq!(smallest_angle_cosine([o, o, x]), 1.0);
    }
}
