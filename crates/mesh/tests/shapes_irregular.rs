//! `valence_irregular`: valence range, surface fidelity, topology, edge-length control.

use std::collections::HashMap;

use quadfit_mesh::shapes::{
    edge_length_stats, ellipsoid_mesh, graph_grid, icosphere, torus_grid, valence_irregular,
    vertex_valences, Ellipsoid, GraphSurface, IrregularOptions, Sphere, Surface, Torus,
};
use quadfit_mesh::{TriMesh, Vec3};

const SEED: u64 = 2024;
const UNIT_SPHERE: Sphere = Sphere {
    center: [0.0; 3],
    radius: 1.0,
};
const ELLIPSOID: Ellipsoid = Ellipsoid {
    a: 1.5,
    b: 1.0,
    c: 0.7,
};
const TORUS: Torus = Torus {
    major: 1.0,
    minor: 0.4,
};
/// Documented bound on `max/mean` edge length of the irregular meshes (measured ≤ 2.2).
const MAX_OVER_MEAN: f64 = 2.4;

fn irregular(mesh: &TriMesh, surface: &dyn Surface) -> TriMesh {
    valence_irregular(mesh, surface, SEED, &IrregularOptions::default())
}

/// On the surface, faces outward, closed oriented manifold, valences 3 ≤ k with min ≤ 3 and
/// max ≥ 9; returns `(mean edge, max/mean edge)`.
fn check_irregular(mesh: &TriMesh, surface: &dyn Surface) -> (f64, f64) {
    let name = surface.name();
    for &p in mesh.positions() {
        assert!(
            (Vec3(surface.project(p)) - Vec3(p)).norm() < 1e-12,
            "{name}: off surface"
        );
    }
    for f in 0..mesh.face_count() {
        let [a, b, c] = mesh.face_positions(f).map(Vec3);
        let n = Vec3(surface.normal(surface.project(((a + b + c) * (1.0 / 3.0)).into())));
        assert!(
            Vec3(mesh.face_area_vector(f)).dot(n) > 0.0,
            "{name}: face {f} flipped"
        );
    }
    let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
    for &[a, b, c] in mesh.faces() {
        for e in [(a, b), (b, c), (c, a)] {
            *directed.entry(e).or_default() += 1;
        }
    }
    for (&(a, b), &count) in &directed {
        assert!(
            count == 1 && directed.get(&(b, a)) == Some(&1),
            "{name}: bad edge ({a}, {b})"
        );
    }
    let valences = vertex_valences(mesh);
    let (min, max) = (
        valences.iter().min().unwrap(),
        valences.iter().max().unwrap(),
    );
    assert_eq!(*min, 3, "{name}: valences must reach exactly down to 3");
    assert!(*max >= 9, "{name}: max valence {max} < 9");
    let (_, mean, longest) = edge_length_stats(mesh);
    let ratio = longest / mean;
    assert!(ratio < MAX_OVER_MEAN, "{name}: max/mean edge {ratio}");
    (mean, ratio)
}

/// Successive levels halve the mean edge (within 10 %) and keep max/mean bounded.
fn check_refinement(levels: &[(f64, f64)]) {
    for pair in levels.windows(2) {
        let shrink = pair[0].0 / pair[1].0;
        assert!((1.8..2.2).contains(&shrink), "mean edge shrank by {shrink}");
    }
}

#[test]
fn icosphere_levels_two_to_five() {
    let stats: Vec<_> = (2..=5)
        .map(|level| {
            check_irregular(
                &irregular(&icosphere(level, 1.0), &UNIT_SPHERE),
                &UNIT_SPHERE,
            )
        })
        .collect();
    check_refinement(&stats);
}

#[test]
fn ellipsoid_levels_two_to_four() {
    let stats: Vec<_> = (2..=4)
        .map(|level| {
            let mesh = ellipsoid_mesh(level, ELLIPSOID.a, ELLIPSOID.b, ELLIPSOID.c);
            check_irregular(&irregular(&mesh, &ELLIPSOID), &ELLIPSOID)
        })
        .collect();
    check_refinement(&stats);
}

#[test]
fn torus_grids() {
    let stats: Vec<_> = [16, 32, 64]
        .iter()
        .map(|&n| {
            let mesh = torus_grid(2 * n, n, TORUS.major, TORUS.minor);
            check_irregular(&irregular(&mesh, &TORUS), &TORUS)
        })
        .collect();
    check_refinement(&stats);
}

#[test]
fn open_graph_mesh_keeps_its_boundary() {
    let graph = GraphSurface::default();
    let mesh = graph_grid(24, &graph);
    let result = irregular(&mesh, &graph);
    let valences = vertex_valences(&result);
    assert!(valences.iter().any(|&k| k >= 9) && valences.iter().all(|&k| k >= 2));
    let boundary = |m: &TriMesh| {
        let mut count: HashMap<(u32, u32), usize> = HashMap::new();
        for &[a, b, c] in m.faces() {
            for (i, j) in [(a, b), (b, c), (c, a)] {
                *count.entry((i.min(j), i.max(j))).or_default() += 1;
            }
        }
        let mut edges: Vec<_> = count
            .into_iter()
            .filter(|&(_, k)| k == 1)
            .map(|(e, _)| e)
            .collect();
        edges.sort_unstable();
        edges
    };
    assert_eq!(boundary(&result), boundary(&mesh));
    for (p, q) in mesh.positions().iter().zip(result.positions()) {
        if p[0].abs() == 1.0 || p[1].abs() == 1.0 {
            assert_eq!(p, q, "boundary vertex moved");
        }
    }
}

#[test]
fn deterministic_per_seed() {
    let mesh = icosphere(3, 1.0);
    let options = IrregularOptions::default();
    let a = valence_irregular(&mesh, &UNIT_SPHERE, 5, &options);
    assert_eq!(a, valence_irregular(&mesh, &UNIT_SPHERE, 5, &options));
    let b = valence_irregular(&mesh, &UNIT_SPHERE, 6, &options);
    assert_ne!(a.faces(), b.faces());
    assert_ne!(a.positions(), b.positions());
}

#[test]
fn flips_respect_the_minimum_angle() {
    // Without jitter and with an angle bound above every angle a flip of the icosphere could
    // create (a flip there makes angles of about 30°), no face may change.
    let mesh = icosphere(2, 1.0);
    let options = IrregularOptions {
        jitter_fraction: 0.0,
        min_angle_degrees: 50.0,
        ..IrregularOptions::default()
    };
    let result = valence_irregular(&mesh, &UNIT_SPHERE, 1, &options);
    assert!(
        result.faces() == mesh.faces(),
        "a flip violated the angle bound"
    );
    let loose = IrregularOptions {
        min_angle_degrees: 25.0,
        ..options
    };
    let flipped = valence_irregular(&mesh, &UNIT_SPHERE, 1, &loose);
    assert!(
        flipped.faces() != mesh.faces(),
        "a looser bound must allow flips"
    );
}
