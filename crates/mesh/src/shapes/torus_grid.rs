//! The regular valence-6 grid on the torus.

use std::f64::consts::TAU;

use super::quad_grid::split_quads;
use crate::TriMesh;

/// The torus `((R + r cos v) cos u, (R + r cos v) sin u, r sin v)` (see [`super::Torus`])
/// sampled at `u_i = 2πi/n_major`, `v_j = 2πj/n_minor`, each grid quad
/// `(i, j), (i+1, j), (i+1, j+1), (i, j+1)` split along the same diagonal
/// `(i, j)–(i+1, j+1)` into `[(i, j), (i+1, j), (i+1, j+1)]` and `[(i, j), (i+1, j+1), (i, j+1)]`
/// (indices modulo the grid size; vertex `(i, j)` has index `i·n_minor + j`).
///
/// Counter-clockwise seen from outside (`x_u × x_v` is outward), closed, every vertex of
/// valence 6 (neighbours `±(1,0), ±(0,1), ±(1,1)`): the symmetric case of the paper's
/// super-convergence remark. Edge lengths: `2π(R ± r)/n_major` along parallels, about
/// `2πr/n_minor` along meridians, and the diagonals in between (`max/min ≈ 2.69` for
/// `R = 1`, `r = 0.4`, `n_major = 2 n_minor`).
///
/// # Panics
/// If `n_major < 3` or `n_minor < 3` (the grid would have repeated edges).
pub fn torus_grid(n_major: usize, n_minor: usize, major: f64, minor: f64) -> TriMesh {
    assert!(
        n_major >= 3 && n_minor >= 3,
        "torus_grid needs at least 3×3 vertices"
    );
    let mut positions = Vec::with_capacity(n_major * n_minor);
    for i in 0..n_major {
        let (su, cu) = (TAU * i as f64 / n_major as f64).sin_cos();
        for j in 0..n_minor {
            let (sv, cv) = (TAU * j as f64 / n_minor as f64).sin_cos();
            let rho = major + minor * cv;
            positions.push([rho * cu, rho * su, minor * sv]);
        }
    }
    let index = |i: usize, j: usize| ((i % n_major) * n_minor + j % n_minor) as u32;
    let cells = (0..n_major).flat_map(|i| (0..n_minor).map(move |j| (i, j)));
    let faces = split_quads(cells, index);
    TriMesh::new(positions, faces).expect("a torus grid is a valid mesh")
}
