//! A known failure of the curvature energies (`docs/design.md` 4.1, *Which fit the energy
//! sees*), kept as an ignored test so that it can be run and seen to fail:
//! `cargo test --release -p quadfit-flows --test willmore_unseen_roughness -- --ignored`.

use quadfit_assembly::cotan::{cotan_mean_curvature, mixed_voronoi_areas};
use quadfit_flows::{Flow, FlowKind, FlowOptions};
use quadfit_mesh::shapes::valence_irregular_sphere;
use quadfit_mesh::TriMesh;

/// `Σ_i A_i H_i²` with the cotangent mean curvature and mixed Voronoi areas: a W that shares no
/// fit with the flow.
fn cotangent_willmore(mesh: &TriMesh) -> f64 {
    let h = cotan_mean_curvature(mesh);
    let a = mixed_voronoi_areas(mesh);
    a.iter().zip(&h).map(|(a, h)| a * h * h).sum()
}

/// Willmore flow from the valence-irregular unit sphere (level 4, 2562 vertices, valences 3–9),
/// 60 energy steps at τ = 1e-4 with the default fit (the paper's one-ring). The sphere is the
/// minimiser, `W = 4π`, so neither the flow's own energy nor an independent W should fall below
/// or rise far above it. Measured (2026-12-17): `E_h` 12.57 → 6.50 — below `4π`, which no closed
/// surface has — and the cotangent W 13.9 → 30.5 (barycentric areas: 15.2 → 27.6); with the
/// adaptive fit, the default until then, `E_h` → 0.37 and the barycentric cotangent W → 529.
/// The flow roughens the mesh in directions the fits do not see and the quadrature
/// `Σ A_i f(H_i)` rewards; a 30%-jittered icosphere (valences 5 and 6 only) shows it too.
#[test]
#[ignore = "known failure (issue 11): the fitted Willmore energy has unseen modes on valence-irregular meshes"]
fn willmore_flow_keeps_the_irregular_sphere_a_sphere() {
    let mesh = valence_irregular_sphere(4, 7);
    let cot0 = cotangent_willmore(&mesh);
    let mut flow = Flow::new(mesh, FlowOptions::new(FlowKind::Willmore, 1e-4)).unwrap();
    for _ in 0..60 {
        flow.step().unwrap();
    }
    let energy = flow.observe().willmore_energy;
    let cot1 = cotangent_willmore(flow.mesh());
    let four_pi = 4.0 * std::f64::consts::PI;
    println!("E_h {energy}, cotangent W {cot0} -> {cot1}");
    assert!(energy > 0.95 * four_pi, "E_h {energy} below 4π");
    assert!(cot1 < 1.2 * cot0, "cotangent W {cot0} -> {cot1}");
}
