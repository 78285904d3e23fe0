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
    let mut g = vec![Vec3::default(); mesh.vertex_count()];
    for face in mesh.faces() {
        let p = face.map(|v| Vec3::from(mesh.position(v as usize)));
        for k in 0..3 {
            let v = face[k] as usize;
            g[v] = g[v] + p[(k + 1) % 3].cross(p[(k + 2) % 3]) * (1.0 / 6.0);
        }
    }
    g
}

/// Unit area-weighted vertex normals `∇_jV/|∇_jV|` (zero where the volume gradient vanishes).
pub(crate) fn area_weighted_normals(mesh: &TriMesh) -> Vec<[f64; 3]> {
    volume_gradient(mesh)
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

/// The smallest interior angle of face `f`, in degrees (`0` for a degenerate face).
pub fn face_min_angle_degrees(mesh: &TriMesh, f: usize) -> f64 {
    let p = mesh.face_positions(f).map(Vec3::from);
    (0..3)
        .map(|k| {
            let (u, v) = (p[(k + 1) % 3] - p[k], p[(k + 2) % 3] - p[k]);
            let a = u.cross(v).norm().atan2(u.dot(v)).to_degrees();
            if a.is_finite() {
                a
            } else {
                0.0
            }
        })
        .fold(180.0, f64::min)
}

/// The smallest interior angle of any face, in degrees (`0` for a degenerate face or a mesh
/// without faces; never NaN).
pub fn min_angle_degrees(mesh: &TriMesh) -> f64 {
    if mesh.face_count() == 0 {
        return 0.0;
    }
    (0..mesh.face_count())
        .map(|f| face_min_angle_degrees(mesh, f))
        .fold(180.0, f64::min)
}

#[cfg(test)]
mod tests {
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
}
