//! A flat grid folded along a line: a crease of a chosen angle, for the cull and crease tests.

use super::{graph_grid, GraphSurface};
use crate::TriMesh;

/// The flat `n × n`-cell grid on `[−1, 1]²` ([`graph_grid`] of the zero height) folded along
/// `x = 0`: the half `x > 0` turned by `angle` (radians) about the `y` axis,
/// `(x, y, 0) ↦ (x cos θ, y, x sin θ)`; the half `x ≤ 0` stays in the plane `z = 0`. So the two
/// halves' normals make the angle `θ`; `θ = 0` is the flat grid.
///
/// # Panics
/// If `n == 0`.
pub fn folded_grid(n: usize, angle: f64) -> TriMesh {
    let mut mesh = graph_grid(
        n,
        &GraphSurface {
            amplitude: 0.0,
            ..GraphSurface::default()
        },
    );
    let (c, s) = (angle.cos(), angle.sin());
    let positions = mesh
        .positions()
        .iter()
        .map(|&[x, y, _]| {
            if x > 0.0 {
                [x * c, y, x * s]
            } else {
                [x, y, 0.0]
            }
        })
        .collect();
    mesh.set_positions(positions)
        .expect("the same vertex count, finite positions");
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_halves_meet_at_the_fold_angle() {
        let angle = 1.1;
        let mesh = folded_grid(4, angle);
        let normals: Vec<[f64; 3]> = (0..mesh.face_count())
            .map(|f| {
                let [a, b, c] = mesh.face_positions(f);
                let (u, v) = (
                    [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
                    [c[0] - a[0], c[1] - a[1], c[2] - a[2]],
                );
                let n = [
                    u[1] * v[2] - u[2] * v[1],
                    u[2] * v[0] - u[0] * v[2],
                    u[0] * v[1] - u[1] * v[0],
                ];
                let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
                n.map(|x| x / l)
            })
            .collect();
        let flat = normals
            .iter()
            .filter(|n| (n[2] - 1.0).abs() < 1e-12)
            .count();
        let turned = normals
            .iter()
            .filter(|n| (n[2] - angle.cos()).abs() < 1e-12 && (n[0] + angle.sin()).abs() < 1e-12)
            .count();
        assert_eq!(flat + turned, normals.len());
        assert_eq!(flat, turned);
    }
}
