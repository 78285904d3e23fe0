//! Mean curvature flow: the sphere's radius law, semi-implicit stability, fixed boundaries.

use quadfit_flows::{FixBoundary, MeanCurvatureFlow};
use quadfit_mesh::shapes::{edge_length_stats, graph_grid, icosphere, GraphSurface, SplitMix64};
use quadfit_mesh::TriMesh;
use quadfit_stencil::FitOptions;

/// Mean squared distance from the centroid: r² of a sphere.
fn mean_radius_squared(mesh: &TriMesh) -> f64 {
    let n = mesh.vertex_count() as f64;
    let c = [0, 1, 2].map(|k| mesh.positions().iter().map(|p| p[k]).sum::<f64>() / n);
    mesh.positions()
        .iter()
        .map(|p| (0..3).map(|k| (p[k] - c[k]).powi(2)).sum::<f64>())
        .sum::<f64>()
        / n
}

/// A sphere of radius r0 obeys r(t)² = r0² − 4t; checked within 1% up to t = 0.2 r0² on a
/// level-4 icosphere. The linearly implicit step maps a sphere of radius r to one of radius
/// r/(1 + 2τ/r²), so r² gains about 12τ²/r² per step: an O(τ) drift of about 24τ relative at
/// t = 0.2 (1.8% measured at τ = 1e-3), hence τ = 2e-4 here.
#[test]
fn sphere_radius_follows_r_squared_minus_four_t() {
    let r0 = 1.0;
    let tau = 2e-4;
    let mut flow = MeanCurvatureFlow::new(
        icosphere(4, r0),
        tau,
        FixBoundary::None,
        &FitOptions::default(),
    )
    .unwrap();
    let mut worst = 0.0f64;
    while flow.time() < 0.2 * r0 * r0 - 1e-12 {
        let report = flow.step().unwrap();
        assert!(report.residual < 1e-10);
        let exact = r0 * r0 - 4.0 * flow.time();
        let rel = (mean_radius_squared(flow.mesh()) - exact).abs() / exact;
        worst = worst.max(rel);
    }
    assert!(worst < 0.01, "worst relative error of r² = {worst}");
    let o = flow.observe();
    assert_eq!(o.step, 1000);
    assert!((o.willmore_energy - 4.0 * std::f64::consts::PI).abs() < 0.02 * o.willmore_energy);
    assert!(o.volume.unwrap() > 0.0);
}

/// τ = 10 h²: the semi-implicit step stays stable, explicit Euler with the same τ blows up.
/// Both start from the sphere with 0.1% radial noise (on an exact icosphere the unstable
/// high-frequency modes would start at rounding level).
#[test]
fn semi_implicit_is_stable_where_explicit_euler_diverges() {
    let r0 = 2.0;
    let mut rng = SplitMix64::new(4);
    let mut mesh = icosphere(4, r0);
    let noisy: Vec<[f64; 3]> = mesh
        .positions()
        .iter()
        .map(|p| p.map(|c| c * (1.0 + 1e-3 * (2.0 * rng.next_f64() - 1.0))))
        .collect();
    mesh.set_positions(noisy).unwrap();
    let h = edge_length_stats(&mesh).2;
    let tau = 10.0 * h * h;
    let steps = 3;
    let mut flow =
        MeanCurvatureFlow::new(mesh.clone(), tau, FixBoundary::None, &FitOptions::default())
            .unwrap();
    for _ in 0..steps {
        flow.step().unwrap();
    }
    // Stable and consistent: the mesh stays a sphere whose radius follows the scheme's own
    // recursion r ← r/(1 + 2τ/r²) (large τ trades accuracy for stability, not blow-up).
    let mut r = r0;
    for _ in 0..steps {
        r /= 1.0 + 2.0 * tau / (r * r);
    }
    let r2 = mean_radius_squared(flow.mesh());
    assert!(
        (r2 - r * r).abs() < 0.02 * r * r,
        "r² = {r2}, the scheme predicts {}",
        r * r
    );
    let (lo, hi) = flow
        .mesh()
        .positions()
        .iter()
        .map(|p| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt())
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), d| {
            (lo.min(d), hi.max(d))
        });
    assert!(hi - lo < 0.01 * r, "radius spread {lo}..{hi}");

    // Explicit Euler x ← x + τ Δx with the same τ, operators reassembled every step.
    let conn = quadfit_mesh::Connectivity::build(&mesh).unwrap();
    let mut x = mesh.clone();
    let mut diverged = false;
    for _ in 0..steps {
        let ops = quadfit_assembly::Operators::assemble_scalar(&x, &conn, &FitOptions::default());
        let lap: Vec<Vec<f64>> = (0..3)
            .map(|c| {
                ops.laplace()
                    .mul_vec(&x.positions().iter().map(|p| p[c]).collect::<Vec<_>>())
            })
            .collect();
        let next: Vec<[f64; 3]> = x
            .positions()
            .iter()
            .enumerate()
            .map(|(i, p)| [0, 1, 2].map(|c| p[c] + tau * lap[c][i]))
            .collect();
        let size = next.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        if !size.is_finite() || size > 10.0 * r0 || x.set_positions(next).is_err() {
            diverged = true;
            break;
        }
        if mean_radius_squared(&x) > 4.0 * r0 * r0 {
            diverged = true;
            break;
        }
    }
    // The explicit step's amplification of the highest mode ≈ 1 + τ·λ_max with λ_max ~ 8/h²,
    // i.e. ≈ 80 per step: it must have left the sphere far behind.
    assert!(
        diverged || mean_radius_squared(&x) > 2.0 * r0 * r0,
        "explicit Euler did not diverge"
    );
}

/// A noisy open graph patch under C0 MCF: boundary vertices stay bit-identical and the noise
/// shrinks. Noise is measured against the clean patch run through the same flow (MCF also
/// moves a clean curved patch towards the minimal surface of its boundary).
#[test]
fn fixed_boundary_mcf_smooths_a_noisy_patch() {
    let surface = GraphSurface::default();
    let clean = graph_grid(24, &surface);
    let boundary = clean.boundary_vertex_mask();
    let mut rng = SplitMix64::new(9);
    let h = edge_length_stats(&clean).1;
    let noisy_positions: Vec<[f64; 3]> = clean
        .positions()
        .iter()
        .zip(&boundary)
        .map(|(p, &b)| {
            if b {
                *p
            } else {
                [p[0], p[1], p[2] + 0.2 * h * (2.0 * rng.next_f64() - 1.0)]
            }
        })
        .collect();
    let mut noisy = clean.clone();
    noisy.set_positions(noisy_positions).unwrap();
    let rms = |a: &TriMesh, b: &TriMesh| {
        let sq: f64 = a
            .positions()
            .iter()
            .zip(b.positions())
            .map(|(p, q)| (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>())
            .sum();
        (sq / a.vertex_count() as f64).sqrt()
    };
    let before = rms(&noisy, &clean);
    let run = |m: &TriMesh| {
        let mut flow = MeanCurvatureFlow::new(
            m.clone(),
            0.2 * h * h,
            FixBoundary::C0,
            &FitOptions::default(),
        )
        .unwrap();
        for _ in 0..10 {
            flow.step().unwrap();
        }
        flow
    };
    let flow = run(&noisy);
    let reference = run(&clean);
    for (v, &b) in boundary.iter().enumerate() {
        if b {
            assert_eq!(
                flow.mesh().position(v).map(f64::to_bits),
                noisy.position(v).map(f64::to_bits)
            );
        }
    }
    assert_eq!(flow.fixed_vertices(), &boundary[..]);
    let after = rms(flow.mesh(), reference.mesh());
    assert!(after < 0.5 * before, "noise {before} -> {after}");
    assert!(flow.observe().volume.is_none());
}

#[test]
fn bad_time_step_is_an_error() {
    for tau in [0.0, -1.0, f64::NAN] {
        assert!(MeanCurvatureFlow::new(
            icosphere(1, 1.0),
            tau,
            FixBoundary::None,
            &FitOptions::default()
        )
        .is_err());
    }
}
