//! How far each fit's mean curvature is from a discrete divergence theorem (`docs/design.md`
//! 4.1, *What the one-ring fit did not fix*).
//!
//! ```text
//! cargo run --release --example fit_divergence
//! ```
//!
//! For a normal displacement `x_j ← x_j + s_j n_j` the first variation of `∫H dA` is
//! `∫(2H² − K) s dA` (the `½Δs` part integrates to zero on a closed surface). Its discrete
//! counterpart's fit part is `c_j = Σ_i A_i ∂H_i/∂s_j` (`A` barycentric, `∂H/∂s` the exact
//! curvature Jacobian): consistent when `c_j / A_j ≈ 2H² − K` (= 1 on the unit sphere) with no
//! `1/h²` spread. Printed: mean and standard deviation of `c_j / A_j` (the latter also in units
//! of `1/h²`, `h² = 4π/N`) for each scheme on the valence-irregular and the regular unit
//! sphere, level 4.

use quadfit::flows::observe::barycentric_areas;
use quadfit::mesh::shapes::{icosphere, valence_irregular_sphere};
use quadfit::mesh::{Connectivity, TriMesh};
use quadfit::stencil::{compute_stencils, FitOptions, Scheme};

/// `c_j / A_j` for every vertex.
fn scaled_column_sums(mesh: &TriMesh, scheme: Scheme) -> Vec<f64> {
    let conn = Connectivity::build(mesh).expect("a manifold sphere");
    let a = barycentric_areas(mesh);
    let st = compute_stencils(mesh, &conn, &FitOptions::default().with_scheme(scheme));
    let jac = st.curvature_jacobian(mesh, &conn, &st.normals());
    let mut c = vec![0.0; mesh.vertex_count()];
    for (i, &ai) in a.iter().enumerate() {
        let r = st.offsets()[i]..st.offsets()[i + 1];
        for (e, &j) in r.clone().zip(&st.indices()[r]) {
            c[j as usize] += ai * jac.mean[e];
        }
    }
    c.iter().zip(&a).map(|(c, a)| c / a).collect()
}

fn main() {
    let meshes = [
        ("valence-irregular", valence_irregular_sphere(4, 7)),
        ("icosphere", icosphere(4, 1.0)),
    ];
    println!("| sphere (level 4) | scheme | mean c_j/A_j | sd | sd · h² |");
    println!("|---|---|---|---|---|");
    for (name, mesh) in &meshes {
        let h2 = 4.0 * std::f64::consts::PI / mesh.vertex_count() as f64;
        for scheme in [
            Scheme::Paper,
            Scheme::Adaptive,
            Scheme::Corrected,
            Scheme::Cubic,
        ] {
            let e = scaled_column_sums(mesh, scheme);
            let n = e.len() as f64;
            let mean = e.iter().sum::<f64>() / n;
            let sd = (e.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
            println!(
                "| {name} | {scheme:?} | {mean:+.3} | {sd:.2} | {:.4} |",
                sd * h2
            );
        }
    }
}
