//! The energy steps (`quadfit_flows::minimizing`): every accepted step lowers its energy, and
//! the flows reach what their energies predict — Willmore → round sphere with `W → 4π`,
//! Helfrich with `C = −1/r₀` → the sphere of radius `r₀`, total curvature = Willmore at `4τ`,
//! surface diffusion keeps the volume, mean curvature flow follows `r² = r₀² − 4t`.

use quadfit_flows::minimizing::ModelPreconditioner;
use quadfit_flows::{Flow, FlowKind, FlowOptions};
use quadfit_mesh::shapes::{
    ellipsoid_mesh, icosphere, valence_irregular_sphere as irregular_sphere,
};
use quadfit_mesh::TriMesh;

/// `mesh` with a smooth radial bump of relative size `amplitude`.
fn bumpy(mesh: &TriMesh, amplitude: f64) -> TriMesh {
    let p = mesh
        .positions()
        .iter()
        .map(|p| p.map(|c| c * (1.0 + amplitude * (2.0 * p[0]).sin() * p[1])))
        .collect();
    TriMesh::new(p, mesh.faces().to_vec()).unwrap()
}

/// Mean and relative spread `(max − min)/mean` of the distances from the centroid.
fn radius_stats(mesh: &TriMesh) -> (f64, f64) {
    let n = mesh.vertex_count() as f64;
    let c: [f64; 3] =
        std::array::from_fn(|k| mesh.positions().iter().map(|p| p[k]).sum::<f64>() / n);
    let r: Vec<f64> = mesh
        .positions()
        .iter()
        .map(|p| ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2)).sqrt())
        .collect();
    let mean = r.iter().sum::<f64>() / n;
    let (lo, hi) = r
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
    (mean, (hi - lo) / mean)
}

/// Runs `steps` steps, asserting that the flow's energy never rises; returns the energies.
fn run(flow: &mut Flow, steps: usize) -> Vec<f64> {
    let mut e = vec![flow.energy()];
    for _ in 0..steps {
        flow.step().unwrap();
        let now = flow.energy();
        assert!(
            now <= *e.last().unwrap(),
            "energy rose from {} to {now} at step {}",
            e.last().unwrap(),
            e.len()
        );
        assert!(flow
            .mesh()
            .positions()
            .iter()
            .flatten()
            .all(|c| c.is_finite()));
        e.push(now);
    }
    e
}

/// The flow's energy (`E_h + P`) of the round sphere with `mesh`'s connectivity, its vertices
/// projected onto the unit sphere: the discrete minimiser the flows approach. With the cubic fit
/// it lies above `4π` by its discretisation error (level 3: 13.00, 3.5 %; level 4: 12.67).
fn round_sphere_energy(mesh: &TriMesh) -> f64 {
    let p = mesh
        .positions()
        .iter()
        .map(|p| {
            let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
            p.map(|c| c / r)
        })
        .collect();
    let round = TriMesh::new(p, mesh.faces().to_vec()).unwrap();
    Flow::new(round, FlowOptions::new(FlowKind::Willmore, 1e-3))
        .unwrap()
        .energy()
}

#[test]
fn willmore_energy_steps_round_an_ellipsoid_to_four_pi() {
    let mesh = ellipsoid_mesh(3, 1.0, 0.8, 0.6);
    let target = round_sphere_energy(&mesh);
    let mut flow = Flow::new(mesh, FlowOptions::new(FlowKind::Willmore, 5e-3)).unwrap();
    let e = run(&mut flow, 40);
    let four_pi = 4.0 * std::f64::consts::PI;
    assert!((target - four_pi).abs() < 0.05 * four_pi, "round: {target}");
    assert!(
        e[0] > 1.1 * four_pi,
        "starts away from the sphere: {}",
        e[0]
    );
    assert!(
        (e[40] - target).abs() < 0.01 * four_pi,
        "E = {} after 40 steps, round sphere {target}",
        e[40]
    );
    let (_, spread) = radius_stats(flow.mesh());
    assert!(spread < 0.05, "radius spread {spread}");
}

#[test]
fn willmore_energy_steps_run_on_a_valence_irregular_bumpy_sphere() {
    // The semi-implicit scheme's operators are not dissipative here; the energy step only needs
    // the exact gradient. 30 steps close 70 % of the gap to the round sphere's energy.
    let sphere = irregular_sphere(3, 11);
    let target = round_sphere_energy(&sphere);
    let mesh = bumpy(&sphere, 0.15);
    let mut flow = Flow::new(mesh, FlowOptions::new(FlowKind::Willmore, 1e-3)).unwrap();
    let e = run(&mut flow, 30);
    assert!(e[0] > target + 0.3, "{} vs {target}", e[0]);
    assert!(
        e[30] - target < 0.3 * (e[0] - target),
        "E {} -> {}, round sphere {target}",
        e[0],
        e[30]
    );
}

#[test]
fn helfrich_takes_a_bumpy_sphere_to_the_preferred_radius() {
    let r0 = 1.5;
    let mesh = bumpy(&icosphere(3, 1.0), 0.1);
    let kind = FlowKind::Helfrich {
        spontaneous_curvature: -1.0 / r0,
    };
    let mut flow = Flow::new(mesh, FlowOptions::new(kind, 0.05)).unwrap();
    run(&mut flow, 150);
    let (mean, spread) = radius_stats(flow.mesh());
    assert!(
        (mean - r0).abs() < 0.01 * r0,
        "mean radius {mean}, wanted {r0}"
    );
    assert!(spread < 0.02, "radius spread {spread}");
}

#[test]
fn total_curvature_follows_willmore_at_four_times_the_step() {
    // ∫K dA is topological on a closed surface, so ∫(4H² − 2K) has Willmore's gradient times 4;
    // the discrete Σ A_i K_i is not exactly topological, which is the measured difference.
    let mesh = ellipsoid_mesh(3, 1.0, 0.8, 0.6);
    let tau = 1e-3;
    let mut total = Flow::new(
        mesh.clone(),
        FlowOptions::new(FlowKind::TotalCurvature, tau),
    )
    .unwrap();
    let mut willmore = Flow::new(mesh, FlowOptions::new(FlowKind::Willmore, 4.0 * tau)).unwrap();
    run(&mut total, 10);
    run(&mut willmore, 10);
    let h = 0.1; // about the edge length of level 3
    let worst = total
        .mesh()
        .positions()
        .iter()
        .zip(willmore.mesh().positions())
        .map(|(p, q)| {
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
        })
        .fold(0.0f64, f64::max);
    let moved = willmore
        .mesh()
        .positions()
        .iter()
        .zip(ellipsoid_mesh(3, 1.0, 0.8, 0.6).positions())
        .map(|(p, q)| {
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
        })
        .fold(0.0f64, f64::max);
    eprintln!("total curvature vs Willmore at 4τ: max distance {worst:e} (h ≈ {h}), largest motion {moved:e}");
    assert!(moved > 0.05, "the flows moved: {moved}");
    assert!(
        worst < 0.05 * moved,
        "max distance {worst} vs motion {moved}"
    );
}

#[test]
fn surface_diffusion_keeps_the_volume_and_lowers_the_area() {
    let mesh = ellipsoid_mesh(3, 1.0, 0.8, 0.6);
    let v0 = mesh.signed_volume();
    let (_, spread0) = radius_stats(&mesh);
    let mut flow = Flow::new(mesh, FlowOptions::new(FlowKind::SurfaceDiffusion, 1e-2)).unwrap();
    let areas = run(&mut flow, 30);
    let v = flow.mesh().signed_volume();
    assert!((v - v0).abs() < 1e-9 * v0, "volume {v0} -> {v}");
    assert!(areas[30] < areas[0]);
    let (_, spread) = radius_stats(flow.mesh());
    assert!(
        spread < 0.2 * spread0,
        "rounder: radius spread {spread0} -> {spread}"
    );
}

/// The part of `mesh` with `z > z0` (faces whose corners all lie above), vertices kept.
fn cap(mesh: &TriMesh, z0: f64) -> TriMesh {
    let p = mesh.positions();
    let faces = mesh
        .faces()
        .iter()
        .copied()
        .filter(|f| f.iter().all(|&v| p[v as usize][2] > z0))
        .collect();
    TriMesh::new(p.to_vec(), faces).unwrap()
}

/// `Σ_f x_a · (x_b × x_c) / 6` over the faces `keep` selects, with the origin at `o`.
fn cone_volume(mesh: &TriMesh, o: [f64; 3], keep: impl Fn(&[u32; 3]) -> bool) -> f64 {
    let p = |v: u32| {
        let x = mesh.positions()[v as usize];
        [x[0] - o[0], x[1] - o[1], x[2] - o[2]]
    };
    mesh.faces()
        .iter()
        .filter(|f| keep(f))
        .map(|f| {
            let [a, b, c] = f.map(p);
            let bc = [
                b[1] * c[2] - b[2] * c[1],
                b[2] * c[0] - b[0] * c[2],
                b[0] * c[1] - b[1] * c[0],
            ];
            (a[0] * bc[0] + a[1] * bc[1] + a[2] * bc[2]) / 6.0
        })
        .sum()
}

#[test]
fn surface_diffusion_keeps_the_volume_an_open_mesh_sweeps_against_its_held_boundary() {
    // A bumpy cap (boundary at z = 0.3) held at its boundary: no material crosses it, so the
    // volume between the surface and any fixed point is kept, whatever the point.
    let mesh = cap(&bumpy(&icosphere(3, 1.0), 0.15), 0.3);
    let origins = [[0.0; 3], [2.0, -1.0, 0.5]];
    let all = |_: &[u32; 3]| true;
    let before = origins.map(|o| cone_volume(&mesh, o, all));
    let options = |kind| {
        let mut o = FlowOptions::new(kind, 2e-3);
        o.fix_boundary = quadfit_flows::FixBoundary::C0;
        o
    };
    let mut sd = Flow::new(mesh.clone(), options(FlowKind::SurfaceDiffusion)).unwrap();
    let areas = run(&mut sd, 10);
    assert!(areas[10] < areas[0], "area {} -> {}", areas[0], areas[10]);
    for (o, v0) in origins.iter().zip(before) {
        let v = cone_volume(sd.mesh(), *o, all);
        assert!(
            (v - v0).abs() <= 1e-9 * v0.abs(),
            "origin {o:?}: {v0} -> {v}"
        );
    }
    // Mean curvature flow, the same area without the constraint, does change it: the check
    // above is not vacuous.
    let mut mcf = Flow::new(mesh, options(FlowKind::MeanCurvature)).unwrap();
    run(&mut mcf, 10);
    let v = cone_volume(mcf.mesh(), [0.0; 3], all);
    assert!(
        (v - before[0]).abs() > 1e-3 * before[0].abs(),
        "{} -> {v}",
        before[0]
    );
}

#[test]
fn surface_diffusion_keeps_every_component_s_own_volume() {
    // A small and a large ellipsoid in one mesh: each keeps its own volume (no material moves
    // from one to the other), not just their total.
    let small = ellipsoid_mesh(2, 0.5, 0.4, 0.3);
    let large = ellipsoid_mesh(2, 1.0, 0.8, 0.6);
    let n = small.vertex_count() as u32;
    let mut positions: Vec<[f64; 3]> = small
        .positions()
        .iter()
        .map(|p| [p[0] + 3.0, p[1], p[2]])
        .collect();
    positions.extend_from_slice(large.positions());
    let mut faces = small.faces().to_vec();
    faces.extend(large.faces().iter().map(|f| f.map(|v| v + n)));
    let mesh = TriMesh::new(positions, faces).unwrap();
    let first = |f: &[u32; 3]| f[0] < n;
    let second = |f: &[u32; 3]| f[0] >= n;
    let v0 = [
        cone_volume(&mesh, [0.0; 3], first),
        cone_volume(&mesh, [0.0; 3], second),
    ];
    let mut flow = Flow::new(mesh, FlowOptions::new(FlowKind::SurfaceDiffusion, 1e-2)).unwrap();
    run(&mut flow, 10);
    let v = [
        cone_volume(flow.mesh(), [0.0; 3], first),
        cone_volume(flow.mesh(), [0.0; 3], second),
    ];
    for (v, v0) in v.iter().zip(v0) {
        assert!((v - v0).abs() <= 1e-9 * v0, "{v0} -> {v}");
    }
}

#[test]
fn mean_curvature_energy_steps_follow_the_sphere_radius_law() {
    let r0: f64 = 1.0;
    let tau = 2e-3;
    let mut flow = Flow::new(
        icosphere(4, r0),
        FlowOptions::new(FlowKind::MeanCurvature, tau),
    )
    .unwrap();
    run(&mut flow, 25);
    let t = flow.time();
    let (mean, _) = radius_stats(flow.mesh());
    let exact = (r0 * r0 - 4.0 * t).sqrt();
    assert!(
        (mean - exact).abs() < 0.01 * exact,
        "r({t}) = {mean}, law gives {exact}"
    );
}

/// Every number of the step is computed in a fixed order: the same run in pools of one and two
/// threads gives the same bits.
#[test]
fn energy_steps_are_bit_identical_for_one_and_two_threads() {
    let mesh = bumpy(&irregular_sphere(4, 2), 0.1);
    let mut results = Vec::new();
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let m = mesh.clone();
        results.push(pool.install(|| {
            let mut out = Vec::new();
            for kind in [
                FlowKind::Willmore,
                FlowKind::SurfaceDiffusion,
                FlowKind::MeanCurvature,
            ] {
                let mut flow = Flow::new(m.clone(), FlowOptions::new(kind, 1e-3)).unwrap();
                for _ in 0..3 {
                    flow.step().unwrap();
                }
                out.push(flow.mesh().positions().to_vec());
            }
            // Willmore with the cotangent preconditioner (the default above 200k vertices).
            let options = FlowOptions {
                model_preconditioner: ModelPreconditioner::Cotangent,
                ..FlowOptions::new(FlowKind::Willmore, 1e-3)
            };
            let mut flow = Flow::new(m.clone(), options).unwrap();
            for _ in 0..3 {
                flow.step().unwrap();
            }
            out.push(flow.mesh().positions().to_vec());
            // Willmore reusing its Gauss–Newton matrix (the gradient-only pass).
            let options = FlowOptions {
                model_refresh: 2,
                ..FlowOptions::new(FlowKind::Willmore, 1e-3)
            };
            let mut flow = Flow::new(m.clone(), options).unwrap();
            for _ in 0..3 {
                flow.step().unwrap();
            }
            out.push(flow.mesh().positions().to_vec());
            out
        }));
    }
    assert_eq!(results[0], results[1]);
    // The reusing run took another path than the default Willmore run.
    assert_ne!(results[0][4], results[0][0]);
}
