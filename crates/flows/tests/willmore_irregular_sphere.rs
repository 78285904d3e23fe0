//! Willmore flow from spheres whose meshes are irregular: the sphere is W's minimiser, so the
//! flow must leave it a sphere (`docs/design.md` 4.1, *What the fit alone does not fix*).

use quadfit_assembly::cotan::{cotan_mean_curvature, mixed_voronoi_areas};
use quadfit_flows::{Flow, FlowKind, FlowOptions};
use quadfit_mesh::shapes::{icosphere, jitter, valence_irregular_sphere, Sphere};
use quadfit_mesh::TriMesh;
use quadfit_stencil::FitOptions;

/// `Σ_i A_i H_i²` with the cotangent mean curvature and mixed Voronoi areas: a W that shares no
/// fit with the flow.
fn cotangent_willmore(mesh: &TriMesh) -> f64 {
    let h = cotan_mean_curvature(mesh);
    let a = mixed_voronoi_areas(mesh);
    a.iter().zip(&h).map(|(a, h)| a * h * h).sum()
}

/// 30 Willmore energy steps at τ = 1e-4 with `options`: the fitted W (the observer's
/// `willmore_energy`) and the cotangent W before and after.
fn run(mesh: TriMesh, options: FlowOptions) -> (f64, f64, f64) {
    let cot0 = cotangent_willmore(&mesh);
    let mut flow = Flow::new(mesh, options).unwrap();
    for _ in 0..30 {
        flow.step().unwrap();
    }
    (
        flow.observe().willmore_energy,
        cot0,
        cotangent_willmore(flow.mesh()),
    )
}

fn irregular_spheres() -> [(&'static str, TriMesh); 2] {
    let sphere = Sphere {
        center: [0.0; 3],
        radius: 1.0,
    };
    [
        // Level 4, 2562 vertices, valences 3–9.
        ("valence-irregular", valence_irregular_sphere(4, 7)),
        // Level 4 jittered by 30% of the edge length: valences 5 and 6 only.
        ("jittered", jitter(&icosphere(4, 1.0), &sphere, 0.3, 11)),
    ]
}

/// With the defaults (cubic fit, cull held, roughness penalty β = 30) the fitted W stays within
/// 1% of `4π` — which bounds W from below on every closed surface — and the cotangent W rises by
/// less than 2%. Measured (2026-12-17): valence-irregular, fitted W 12.69 → 12.61, cotangent W
/// 13.95 → 13.08; jittered, 12.66 → 12.53 and 12.60 → 12.76.
#[test]
fn willmore_flow_keeps_irregular_spheres_spheres() {
    let four_pi = 4.0 * std::f64::consts::PI;
    for (name, mesh) in irregular_spheres() {
        let (w, cot0, cot1) = run(mesh, FlowOptions::new(FlowKind::Willmore, 1e-4));
        println!("{name}: fitted W {w}, cotangent W {cot0} -> {cot1}");
        assert!((w / four_pi - 1.0).abs() < 0.01, "{name}: fitted W {w}");
        assert!(cot1 < 1.02 * cot0, "{name}: cotangent W {cot0} -> {cot1}");
    }
}

/// What the defaults fix: the paper's one-ring fit without the penalty lowers its W far below
/// `4π` on the valence-irregular sphere while the cotangent W doubles (measured: 12.57 → 6.52
/// and 13.9 → 30.2), and the cubic fit without the penalty raises the cotangent W by half
/// (13.9 → 22.2) while its own W barely moves.
#[test]
fn without_the_penalty_or_with_the_one_ring_fit_the_flow_roughens_the_sphere() {
    let [(_, mesh), _] = irregular_spheres();
    let mut paper = FlowOptions::new(FlowKind::Willmore, 1e-4);
    paper.fit = FitOptions {
        hold_cull: true,
        ..FitOptions::paper()
    };
    paper.roughness_penalty = 0.0;
    let (w, cot0, cot1) = run(mesh.clone(), paper);
    println!("paper, no penalty: fitted W {w}, cotangent W {cot0} -> {cot1}");
    assert!(w < 0.7 * 4.0 * std::f64::consts::PI && cot1 > 1.5 * cot0);
    let mut cubic = FlowOptions::new(FlowKind::Willmore, 1e-4);
    cubic.roughness_penalty = 0.0;
    let (w, cot0, cot1) = run(mesh, cubic);
    println!("cubic, no penalty: fitted W {w}, cotangent W {cot0} -> {cot1}");
    assert!(cot1 > 1.3 * cot0, "{cot0} -> {cot1}");
}
