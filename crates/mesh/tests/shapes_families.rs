//! Mesh families: counts, vertices on the surface, orientation, topology, valences, edge ratios.

use std::collections::HashMap;

use quadfit_mesh::shapes::{
    edge_length_stats, ellipsoid_mesh, graph_grid, icosphere, jitter, torus_grid, vertex_valences,
    Ellipsoid, GraphSurface, Sphere, Surface, Torus,
};
use quadfit_mesh::{TriMesh, Vec3};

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

fn assert_on_surface(mesh: &TriMesh, surface: &dyn Surface) {
    for &p in mesh.positions() {
        let q = surface.project(p);
        let gap = (Vec3(q) - Vec3(p)).norm();
        assert!(
            gap < 1e-12,
            "{}: vertex {p:?} is {gap} off the surface",
            surface.name()
        );
    }
}

/// Every face normal has a positive dot product with the surface normal at the projection of
/// its centroid.
fn assert_outward(mesh: &TriMesh, surface: &dyn Surface) {
    for f in 0..mesh.face_count() {
        let [a, b, c] = mesh.face_positions(f).map(Vec3);
        let centroid = surface.project(((a + b + c) * (1.0 / 3.0)).into());
        let dot = Vec3(mesh.face_area_vector(f)).dot(Vec3(surface.normal(centroid)));
        assert!(dot > 0.0, "{}: face {f} is flipped", surface.name());
    }
}

/// Every directed edge appears once and its reverse once: closed, manifold, oriented.
fn assert_closed_oriented_manifold(mesh: &TriMesh) {
    let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
    for &[a, b, c] in mesh.faces() {
        for e in [(a, b), (b, c), (c, a)] {
            *directed.entry(e).or_default() += 1;
        }
    }
    for (&(a, b), &count) in &directed {
        assert_eq!(count, 1, "directed edge ({a}, {b}) used {count} times");
        assert_eq!(
            directed.get(&(b, a)),
            Some(&1),
            "edge ({a}, {b}) has no opposite"
        );
    }
}

fn euler_characteristic(mesh: &TriMesh) -> i64 {
    let edges = mesh.edge_lengths().len() as i64;
    mesh.vertex_count() as i64 - edges + mesh.face_count() as i64
}

fn max_over_min_edge(mesh: &TriMesh) -> f64 {
    let (min, _, max) = edge_length_stats(mesh);
    max / min
}

#[test]
fn icosphere_counts_topology_and_geometry() {
    for level in 0..=4 {
        let mesh = icosphere(level, 2.5);
        let sphere = Sphere {
            center: [0.0; 3],
            radius: 2.5,
        };
        assert_eq!(mesh.vertex_count(), 10 * 4usize.pow(level) + 2);
        assert_eq!(mesh.face_count(), 20 * 4usize.pow(level));
        assert_on_surface(&mesh, &sphere);
        assert_outward(&mesh, &sphere);
        assert_closed_oriented_manifold(&mesh);
        assert_eq!(euler_characteristic(&mesh), 2);
        let valences = vertex_valences(&mesh);
        assert_eq!(valences.iter().filter(|&&k| k == 5).count(), 12);
        assert!(valences.iter().all(|&k| k == 5 || k == 6));
        let ratio = max_over_min_edge(&mesh);
        assert!(
            ratio < 1.2,
            "level {level}: max/min edge {ratio} (documented < 1.2)"
        );
    }
    let fine = icosphere(4, 1.0);
    let exact = 4.0 / 3.0 * std::f64::consts::PI;
    assert!((fine.signed_volume() - exact).abs() < 0.01 * exact);
}

#[test]
fn icosphere_is_deterministic() {
    assert_eq!(icosphere(3, 1.0), icosphere(3, 1.0));
}

#[test]
fn ellipsoid_mesh_lies_on_the_ellipsoid() {
    for level in 0..=3 {
        let mesh = ellipsoid_mesh(level, ELLIPSOID.a, ELLIPSOID.b, ELLIPSOID.c);
        assert_eq!(mesh.vertex_count(), 10 * 4usize.pow(level) + 2);
        assert_on_surface(&mesh, &ELLIPSOID);
        assert_outward(&mesh, &ELLIPSOID);
        assert_closed_oriented_manifold(&mesh);
        let ratio = max_over_min_edge(&mesh);
        assert!(
            ratio < 1.2 * 1.5 / 0.7,
            "level {level}: max/min edge {ratio}"
        );
    }
}

#[test]
fn torus_grid_is_a_closed_valence_six_mesh() {
    for (n_major, n_minor) in [(3, 3), (12, 6), (40, 20)] {
        let mesh = torus_grid(n_major, n_minor, TORUS.major, TORUS.minor);
        assert_eq!(mesh.vertex_count(), n_major * n_minor);
        assert_eq!(mesh.face_count(), 2 * n_major * n_minor);
        assert_on_surface(&mesh, &TORUS);
        if n_minor > 3 {
            // The 3×3 grid is too coarse for a face normal to follow the surface normal.
            assert_outward(&mesh, &TORUS);
        }
        assert_closed_oriented_manifold(&mesh);
        assert_eq!(euler_characteristic(&mesh), 0);
        assert!(vertex_valences(&mesh).iter().all(|&k| k == 6));
    }
    // Parallels have lengths ∝ R ± r, so max/min edge ≈ (R + r)/(R − r) · (diagonal factor).
    let ratio = max_over_min_edge(&torus_grid(64, 32, TORUS.major, TORUS.minor));
    assert!(ratio < 2.8, "torus max/min edge {ratio}");
}

#[test]
fn graph_grid_is_an_open_upward_grid() {
    let graph = GraphSurface::default();
    let n = 12;
    let mesh = graph_grid(n, &graph);
    assert_eq!(mesh.vertex_count(), (n + 1) * (n + 1));
    assert_eq!(mesh.face_count(), 2 * n * n);
    assert_on_surface(&mesh, &graph);
    assert_outward(&mesh, &graph);
    assert_eq!(euler_characteristic(&mesh), 1, "a disk");
    let valences = vertex_valences(&mesh);
    let side = n + 1;
    for (v, &k) in valences.iter().enumerate() {
        let (i, j) = (v % side, v / side);
        let on_boundary = i == 0 || j == 0 || i == n || j == n;
        let corner = (i == 0 || i == n) && (j == 0 || j == n);
        let expected = if corner {
            k
        } else if on_boundary {
            4
        } else {
            6
        };
        assert_eq!(k, expected, "vertex ({i}, {j})");
    }
    assert!(max_over_min_edge(&mesh) < 2.0);
}

/// The families jittered: each with its surface.
fn jittered_cases(fraction: f64, seed: u64) -> Vec<(TriMesh, TriMesh, Box<dyn Surface>)> {
    let graph = GraphSurface::default();
    let cases: Vec<(TriMesh, Box<dyn Surface>)> = vec![
        (icosphere(3, 1.0), Box::new(UNIT_SPHERE)),
        (
            ellipsoid_mesh(3, ELLIPSOID.a, ELLIPSOID.b, ELLIPSOID.c),
            Box::new(ELLIPSOID),
        ),
        (
            torus_grid(48, 24, TORUS.major, TORUS.minor),
            Box::new(TORUS),
        ),
        (
            torus_grid(24, 24, TORUS.major, TORUS.minor),
            Box::new(TORUS),
        ),
        (graph_grid(20, &graph), Box::new(graph)),
    ];
    cases
        .into_iter()
        .map(|(mesh, surface)| {
            let moved = jitter(&mesh, surface.as_ref(), fraction, seed);
            (mesh, moved, surface)
        })
        .collect()
}

#[test]
fn jitter_keeps_vertices_on_the_surface_and_faces_unflipped() {
    for seed in [1, 2, 3] {
        for (original, moved, surface) in jittered_cases(0.3, seed) {
            assert_eq!(moved.faces(), original.faces());
            assert_on_surface(&moved, surface.as_ref());
            assert_outward(&moved, surface.as_ref());
            let (min_before, _, _) = edge_length_stats(&original);
            let (min_after, _, _) = edge_length_stats(&moved);
            assert!(
                min_after > 0.2 * min_before,
                "{}: edge collapsed",
                surface.name()
            );
        }
    }
}

#[test]
fn jitter_moves_interior_vertices_by_the_fraction_and_fixes_the_boundary() {
    let graph = GraphSurface::default();
    let n = 10;
    let mesh = graph_grid(n, &graph);
    let moved = jitter(&mesh, &graph, 0.25, 9);
    let cell = 2.0 / n as f64;
    for (v, (p, q)) in mesh.positions().iter().zip(moved.positions()).enumerate() {
        let (i, j) = (v % (n + 1), v / (n + 1));
        let step = (Vec3(*p) - Vec3(*q)).norm();
        if i == 0 || j == 0 || i == n || j == n {
            assert_eq!(p, q, "boundary vertex ({i}, {j}) moved");
        } else {
            assert!(
                step > 0.0 && step < 0.25 * cell * 1.6,
                "vertex ({i}, {j}) moved {step}"
            );
        }
    }
    let sphere_mesh = icosphere(2, 1.0);
    let (min_edge, _, max_edge) = edge_length_stats(&sphere_mesh);
    let moved = jitter(&sphere_mesh, &UNIT_SPHERE, 0.3, 4);
    for (p, q) in sphere_mesh.positions().iter().zip(moved.positions()) {
        let step = (Vec3(*p) - Vec3(*q)).norm();
        assert!(
            step > 0.29 * min_edge && step < 0.3 * max_edge,
            "step {step}"
        );
    }
}

#[test]
fn jitter_is_deterministic_per_seed() {
    let mesh = torus_grid(20, 10, TORUS.major, TORUS.minor);
    let a = jitter(&mesh, &TORUS, 0.2, 42);
    assert_eq!(a, jitter(&mesh, &TORUS, 0.2, 42));
    assert_ne!(a, jitter(&mesh, &TORUS, 0.2, 43));
}
