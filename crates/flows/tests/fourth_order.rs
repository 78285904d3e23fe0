//! Surface diffusion and Willmore flow on perturbed spheres, and C1 fairing of an open patch.

use quadfit_flows::{FixBoundary, FourthOrderFlow, FourthOrderKind};
use quadfit_mesh::shapes::{edge_length_stats, graph_grid, icosphere, GraphSurface, SplitMix64};
use quadfit_mesh::TriMesh;
use quadfit_stencil::FitOptions;

/// The unit icosphere with the smooth radial perturbation r = 1 + ε (x² − y²) z (an l = 3 mode).
fn perturbed_sphere(level: u32, eps: f64) -> TriMesh {
    let mut m = icosphere(level, 1.0);
    let p: Vec<[f64; 3]> = m
        .positions()
        .iter()
        .map(|p| {
            let r = 1.0 + eps * (p[0] * p[0] - p[1] * p[1] + p[0] * p[1]) + 0.5 * eps * p[2] * p[0];
            p.map(|c| c * r)
        })
        .collect();
    m.set_positions(p).unwrap();
    m
}

/// `(min, max)` distance of the vertices from their centroid.
fn radius_range(mesh: &TriMesh) -> (f64, f64) {
    let n = mesh.vertex_count() as f64;
    let c = [0, 1, 2].map(|k| mesh.positions().iter().map(|p| p[k]).sum::<f64>() / n);
    mesh.positions()
        .iter()
        .map(|p| ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2)).sqrt())
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), d| {
            (lo.min(d), hi.max(d))
        })
}

/// Surface diffusion: enclosed volume conserved within 0.5%, area non-increasing, and the
/// perturbed sphere becomes round (radius spread < 1%; measured 29% → 0.04% by t = 0.6).
#[test]
fn surface_diffusion_rounds_a_perturbed_sphere_at_constant_volume() {
    let mesh = perturbed_sphere(3, 0.15);
    let (lo, hi) = radius_range(&mesh);
    assert!((hi - lo) / hi > 0.1, "the start is not round");
    let mut flow = FourthOrderFlow::new(
        mesh,
        FourthOrderKind::SurfaceDiffusion,
        2e-3,
        FixBoundary::None,
        &FitOptions::default(),
    )
    .unwrap();
    let start = flow.observe();
    let v0 = start.volume.unwrap();
    let mut area = start.area;
    for _ in 0..300 {
        flow.step().unwrap();
        let o = flow.observe();
        assert!(
            o.area <= area * (1.0 + 1e-9),
            "step {}: area {} > {}",
            o.step,
            o.area,
            area
        );
        area = o.area;
        let dv = (o.volume.unwrap() - v0).abs() / v0;
        assert!(dv < 0.005, "step {}: volume drift {dv}", o.step);
    }
    let (lo, hi) = radius_range(flow.mesh());
    assert!((hi - lo) / hi < 0.01, "radius spread {}", (hi - lo) / hi);
}

/// Willmore flow: ∫H² dA non-increasing step to step and within 1% of 4π at the end
/// (measured 13.27 → 12.651 = 4π · 1.0067 after 150 steps; the remaining 0.7% is the
/// discretization of W on a level-3 icosphere).
#[test]
fn willmore_flow_decreases_the_energy_to_four_pi() {
    let mesh = perturbed_sphere(3, 0.15);
    let mut flow = FourthOrderFlow::new(
        mesh,
        FourthOrderKind::Willmore,
        2e-3,
        FixBoundary::None,
        &FitOptions::default(),
    )
    .unwrap();
    let mut w = flow.observe().willmore_energy;
    assert!(w > 1.05 * 4.0 * std::f64::consts::PI, "start energy {w}");
    for _ in 0..150 {
        flow.step().unwrap();
        let o = flow.observe();
        assert!(
            o.willmore_energy <= w * (1.0 + 1e-9),
            "step {}: W {} > {}",
            o.step,
            o.willmore_energy,
            w
        );
        w = o.willmore_energy;
    }
    let four_pi = 4.0 * std::f64::consts::PI;
    assert!((w - four_pi).abs() < 0.01 * four_pi, "final W = {w}");
}

/// A round sphere is stationary under Willmore flow (H² − K = 0, ΔH = 0 up to discretization).
#[test]
fn round_sphere_stays_round_under_willmore_flow() {
    let mesh = icosphere(3, 1.0);
    let mut flow = FourthOrderFlow::new(
        mesh.clone(),
        FourthOrderKind::Willmore,
        1e-2,
        FixBoundary::None,
        &FitOptions::default(),
    )
    .unwrap();
    for _ in 0..20 {
        flow.step().unwrap();
    }
    let (lo, hi) = radius_range(flow.mesh());
    assert!(
        hi - lo < 1e-3 && (hi - 1.0).abs() < 1e-3,
        "radius range {lo}..{hi}"
    );
}

/// A noisy open graph patch under C1 Willmore flow: boundary and first ring bit-identical,
/// noise (against the clean patch run through the same flow) reduced.
#[test]
fn c1_willmore_fairing_keeps_boundary_and_ring() {
    let surface = GraphSurface::default();
    let clean = graph_grid(20, &surface);
    let h = edge_length_stats(&clean).1;
    let mut rng = SplitMix64::new(3);
    let mut noisy = clean.clone();
    let flow0 = FourthOrderFlow::new(
        clean.clone(),
        FourthOrderKind::Willmore,
        1.0,
        FixBoundary::C1,
        &FitOptions::default(),
    )
    .unwrap();
    let fixed = flow0.fixed_vertices().to_vec();
    assert!(fixed.iter().filter(|&&f| f).count() > 4 * 20);
    let p: Vec<[f64; 3]> = clean
        .positions()
        .iter()
        .zip(&fixed)
        .map(|(p, &f)| {
            if f {
                *p
            } else {
                [p[0], p[1], p[2] + 0.2 * h * (2.0 * rng.next_f64() - 1.0)]
            }
        })
        .collect();
    noisy.set_positions(p).unwrap();
    let tau = 0.05 * h.powi(4);
    let run = |m: &TriMesh| {
        let mut f = FourthOrderFlow::new(
            m.clone(),
            FourthOrderKind::Willmore,
            tau,
            FixBoundary::C1,
            &FitOptions::default(),
        )
        .unwrap();
        for _ in 0..20 {
            f.step().unwrap();
        }
        f
    };
    let flow = run(&noisy);
    let reference = run(&clean);
    for (v, &f) in fixed.iter().enumerate() {
        if f {
            assert_eq!(
                flow.mesh().position(v).map(f64::to_bits),
                noisy.position(v).map(f64::to_bits)
            );
        }
    }
    let rms = |a: &TriMesh, b: &TriMesh| {
        let sq: f64 = a
            .positions()
            .iter()
            .zip(b.positions())
            .map(|(p, q)| (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>())
            .sum();
        (sq / a.vertex_count() as f64).sqrt()
    };
    let (before, after) = (rms(&noisy, &clean), rms(flow.mesh(), reference.mesh()));
    assert!(after < 0.5 * before, "noise {before} -> {after}");
}
