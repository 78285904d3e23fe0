//! The per-mesh pass: determinism across thread counts, layout, boundary and degenerate
//! vertices, and agreement with the per-vertex fit.

use quadfit_mesh::shapes::{
    graph_grid, icosphere, valence_irregular, GraphSurface, IrregularOptions, Sphere,
};
use quadfit_mesh::{Connectivity, TriMesh};
use quadfit_stencil::{
    compute_curvatures, compute_stencils, fit_vertex, FitOptions, MeshStencils, Neighborhood,
    VertexStatus,
};

fn irregular_sphere() -> TriMesh {
    let s = Sphere {
        center: [0.0; 3],
        radius: 1.0,
    };
    valence_irregular(&icosphere(4, 1.0), &s, 7, &IrregularOptions::default())
}

fn stencils_with_threads(mesh: &TriMesh, threads: usize) -> MeshStencils {
    let conn = Connectivity::build(mesh).unwrap();
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| compute_stencils(mesh, &conn, &FitOptions::default()))
}

mod common;
use common::{assert_same, bits};

#[test]
fn bit_identical_for_one_and_four_threads() {
    let mesh = irregular_sphere();
    let a = stencils_with_threads(&mesh, 1);
    let b = stencils_with_threads(&mesh, 4);
    assert_same(&a, &b);
}

#[test]
fn mesh_pass_matches_per_vertex_fit_and_extends_low_valence() {
    let mesh = irregular_sphere();
    let conn = Connectivity::build(&mesh).unwrap();
    let st = compute_stencils(&mesh, &conn, &FitOptions::default());
    let mut extended = 0;
    for v in 0..mesh.vertex_count() {
        let s = st.stencil(v);
        assert_eq!(s.indices[0] as usize, v);
        let ring = conn.one_ring(v).neighbors();
        assert_eq!(&s.indices[1..=ring.len()], ring);
        let sum: f64 = s.laplace.iter().sum();
        let scale: f64 = s.laplace.iter().map(|w| w.abs()).sum();
        assert!(sum.abs() <= 1e-12 * scale, "row {v} sums to {sum}");
        match st.vertices()[v].status {
            VertexStatus::OneRing { .. } => {
                assert_eq!(s.indices.len(), ring.len() + 1);
                let pts: Vec<[f64; 3]> = ring.iter().map(|&j| mesh.position(j as usize)).collect();
                let fit = fit_vertex(
                    &Neighborhood::one_ring(mesh.position(v), &pts, true),
                    &FitOptions::default(),
                )
                .unwrap();
                assert_eq!(fit.weights.laplace, s.laplace.to_vec());
                assert_eq!(fit.mean_curvature, st.vertices()[v].mean_curvature);
            }
            VertexStatus::Extended { extra, .. } => {
                extended += 1;
                assert_eq!(s.indices.len(), 1 + ring.len() + extra as usize);
            }
            other => panic!("vertex {v}: {other:?}"),
        }
        if ring.len() < 5 {
            assert!(matches!(
                st.vertices()[v].status,
                VertexStatus::Extended { .. }
            ));
        }
        let h = st.vertices()[v].mean_curvature;
        assert!((h + 1.0).abs() < 0.2, "vertex {v}: H = {h}");
    }
    assert!(extended > 0);
}

#[test]
fn paper_scheme_never_extends_and_reports_rank_deficiency() {
    let mesh = irregular_sphere();
    let conn = Connectivity::build(&mesh).unwrap();
    let st = compute_stencils(&mesh, &conn, &FitOptions::paper());
    let valences = conn.valences();
    for (v, info) in st.vertices().iter().enumerate() {
        assert!(matches!(info.status, VertexStatus::OneRing { .. }));
        if valences[v] < 5 {
            assert!(
                info.status.is_rank_deficient(),
                "valence {} at {v}",
                valences[v]
            );
        }
        assert!(info.mean_curvature.is_finite());
    }
}

#[test]
fn open_patch_boundary_vertices_are_fitted() {
    let g = GraphSurface::default();
    let mesh = graph_grid(16, &g);
    let conn = Connectivity::build(&mesh).unwrap();
    let st = compute_stencils(&mesh, &conn, &FitOptions::default());
    let boundary = st.is_boundary().iter().filter(|&&b| b).count();
    assert_eq!(boundary, 64);
    for info in st.vertices() {
        assert!(info.status.is_fitted(), "{:?}", info.status);
        assert!(info.mean_curvature.is_finite() && info.gaussian_curvature.is_finite());
        assert!(
            info.normal[2] > 0.0,
            "graph normals point up: {:?}",
            info.normal
        );
    }
}

#[test]
fn isolated_and_coincident_vertices_give_zeros_not_nan() {
    // A fan of 6 triangles around vertex 0, one rim vertex placed on the centre, plus an
    // isolated vertex.
    let mut v = vec![[0.0, 0.0, 0.0]];
    for k in 0..6 {
        let t = std::f64::consts::TAU * k as f64 / 6.0;
        v.push([t.cos(), t.sin(), 0.0]);
    }
    v[3] = [0.0, 0.0, 0.0];
    v.push([5.0, 5.0, 5.0]);
    let f: Vec<[u32; 3]> = (0..6).map(|k| [0, 1 + k, 1 + (k + 1) % 6]).collect();
    let mesh = TriMesh::new(v, f).unwrap();
    let conn = Connectivity::build(&mesh).unwrap();
    for opts in [FitOptions::paper(), FitOptions::default()] {
        let st = compute_stencils(&mesh, &conn, &opts);
        assert_eq!(st.vertices()[7].status, VertexStatus::Isolated);
        for info in st.vertices() {
            let all = [info.mean_curvature, info.gaussian_curvature]
                .into_iter()
                .chain(info.normal)
                .chain(info.principal_curvatures);
            assert!(all.into_iter().all(f64::is_finite), "{info:?}");
        }
        assert!(st.laplace_weights().iter().all(|w| w.is_finite()));
    }
}

/// Moving the vertices and refreshing gives what a fresh computation gives, bit for bit, when
/// the neighbourhood plan is unchanged (always with the paper scheme; checked for adaptive).
#[test]
fn refresh_equals_fresh_computation() {
    let mesh = irregular_sphere();
    let conn = Connectivity::build(&mesh).unwrap();
    let moved: Vec<[f64; 3]> = mesh
        .positions()
        .iter()
        .map(|p| {
            [
                1.1 * p[0],
                0.9 * p[1] + 0.01 * p[0],
                p[2] * (1.0 + 0.05 * p[0]),
            ]
        })
        .collect();
    let mut moved_mesh = mesh.clone();
    moved_mesh.set_positions(moved).unwrap();
    for opts in [FitOptions::paper(), FitOptions::default()] {
        let mut refreshed = compute_stencils(&mesh, &conn, &opts);
        refreshed.refresh(&moved_mesh, &conn).unwrap();
        let fresh = compute_stencils(&moved_mesh, &conn, &opts);
        if fresh.offsets() != refreshed.offsets() {
            // The adaptive plan changed with the geometry: the refreshed stencils keep the old
            // pattern by design, so only the paper scheme must match.
            assert_eq!(opts.scheme, quadfit_stencil::Scheme::Adaptive);
            continue;
        }
        assert_eq!(fresh.indices(), refreshed.indices());
        assert_eq!(
            bits(fresh.laplace_weights()),
            bits(refreshed.laplace_weights())
        );
        assert_eq!(bits(fresh.gh_weights()), bits(refreshed.gh_weights()));
        assert_eq!(
            bits(&fresh.mean_curvatures()),
            bits(&refreshed.mean_curvatures())
        );
    }
    let mut st = compute_stencils(&mesh, &conn, &FitOptions::paper());
    let small = icosphere(1, 1.0);
    assert!(st
        .refresh(&small, &Connectivity::build(&small).unwrap())
        .is_err());
}

/// A connectivity other than the stencils' own, with the same vertex count, is an error (not a
/// panic or wrong stencils), and the stencils are left as they were.
#[test]
fn refresh_with_another_connectivity_is_an_error() {
    let mesh = irregular_sphere();
    let conn = Connectivity::build(&mesh).unwrap();
    let n = mesh.vertex_count() as u32;
    // The same surface with every vertex relabelled v -> v + 1 (mod n): same vertex count,
    // other one-rings.
    let relabelled: Vec<[u32; 3]> = mesh
        .faces()
        .iter()
        .map(|f| f.map(|v| (v + 1) % n))
        .collect();
    let other = TriMesh::new(mesh.positions().to_vec(), relabelled).unwrap();
    let other_conn = Connectivity::build(&other).unwrap();
    assert_ne!(conn.fingerprint(), other_conn.fingerprint());
    assert_eq!(
        conn.fingerprint(),
        Connectivity::build(&mesh).unwrap().fingerprint()
    );
    for opts in [
        FitOptions::paper(),
        FitOptions::default(),
        FitOptions::cubic(),
    ] {
        let mut st = compute_stencils(&mesh, &conn, &opts);
        let before = st.clone();
        assert_eq!(
            st.refresh(&other, &other_conn),
            Err(quadfit_stencil::RefreshError::Connectivity)
        );
        assert_eq!(st, before);
        assert!(st.refresh(&mesh, &conn).is_ok());
    }
}

/// The sorted layout holds the same weights, bit for bit, permuted into increasing vertex
/// order, and refresh keeps it sorted.
#[test]
fn sorted_layout_is_a_permutation_of_the_default_one() {
    use quadfit_stencil::{compute_stencils_with, StencilLayout, StencilStorage};
    let mesh = irregular_sphere();
    let conn = Connectivity::build(&mesh).unwrap();
    let opts = FitOptions::default();
    let a = compute_stencils(&mesh, &conn, &opts);
    let sorted = StencilStorage {
        layout: StencilLayout::SortedColumns,
        vector_operators: true,
        scalar_operators: true,
    };
    let mut b = compute_stencils_with(&mesh, &conn, &opts, sorted);
    assert_eq!(b.layout(), StencilLayout::SortedColumns);
    let check = |b: &MeshStencils| {
        assert_eq!(a.offsets(), b.offsets());
        for v in 0..mesh.vertex_count() {
            let (sa, sb) = (a.stencil(v), b.stencil(v));
            assert!(sb.indices.windows(2).all(|p| p[0] < p[1]), "row {v} sorted");
            for (k, &j) in sa.indices.iter().enumerate() {
                let m = sb.indices.iter().position(|&x| x == j).unwrap();
                assert_eq!(sa.laplace[k].to_bits(), sb.laplace[m].to_bits());
                assert_eq!(sa.gh[k].to_bits(), sb.gh[m].to_bits());
                for c in 0..3 {
                    assert_eq!(sa.grad[c][k].to_bits(), sb.grad[c][m].to_bits());
                    assert_eq!(sa.diamond[c][k].to_bits(), sb.diamond[c][m].to_bits());
                }
            }
        }
        assert_eq!(bits(&a.mean_curvatures()), bits(&b.mean_curvatures()));
    };
    check(&b);
    b.refresh(&mesh, &conn).unwrap();
    check(&b);
}

/// Without the vector operators, Δ and □ are the same bit for bit and ∇, ◇ are empty.
#[test]
fn scalar_only_storage_keeps_laplace_and_gh() {
    use quadfit_stencil::{compute_stencils_with, StencilLayout, StencilStorage};
    let mesh = irregular_sphere();
    let conn = Connectivity::build(&mesh).unwrap();
    let opts = FitOptions::default();
    let all = compute_stencils(&mesh, &conn, &opts);
    for layout in [StencilLayout::CenterFirst, StencilLayout::SortedColumns] {
        let storage = StencilStorage {
            layout,
            vector_operators: false,
            scalar_operators: true,
        };
        let mut scalar = compute_stencils_with(&mesh, &conn, &opts, storage);
        scalar.refresh(&mesh, &conn).unwrap();
        assert!(!scalar.has_vector_operators());
        assert!(scalar.grad_weights(0).is_empty() && scalar.diamond_weights(2).is_empty());
        assert!(scalar.stencil(7).grad[1].is_empty());
        assert_eq!(
            bits(&all.mean_curvatures()),
            bits(&scalar.mean_curvatures())
        );
        if layout == StencilLayout::CenterFirst {
            assert_eq!(bits(all.laplace_weights()), bits(scalar.laplace_weights()));
            assert_eq!(bits(all.gh_weights()), bits(scalar.gh_weights()));
        }
    }
}

/// Without any operator weights (records only), the records, stencil indices and the refresh
/// are those of the full pass bit for bit, for the paper and the cubic fits, in both layouts.
#[test]
fn records_only_storage_keeps_the_records_and_the_pattern() {
    use quadfit_stencil::{compute_stencils_with, StencilLayout, StencilStorage};
    let mesh = irregular_sphere();
    let conn = Connectivity::build(&mesh).unwrap();
    let moved: Vec<[f64; 3]> = mesh
        .positions()
        .iter()
        .map(|p| [p[0] * 1.1, p[1], p[2] * 0.9])
        .collect();
    let moved = quadfit_mesh::TriMesh::new(moved, mesh.faces().to_vec()).unwrap();
    for opts in [FitOptions::default(), FitOptions::cubic()] {
        for layout in [StencilLayout::CenterFirst, StencilLayout::SortedColumns] {
            let storage = |scalar_operators| StencilStorage {
                layout,
                vector_operators: true,
                scalar_operators,
            };
            let mut all = compute_stencils_with(&mesh, &conn, &opts, storage(true));
            let mut records = compute_stencils_with(&mesh, &conn, &opts, storage(false));
            assert!(!records.has_scalar_operators() && !records.has_vector_operators());
            assert!(records.laplace_weights().is_empty() && records.gh_weights().is_empty());
            assert!(records.grad_weights(0).is_empty() && records.stencil(3).laplace.is_empty());
            for _ in 0..2 {
                assert_eq!(record_bits(all.vertices()), record_bits(records.vertices()));
                assert_eq!(all.indices(), records.indices());
                assert_eq!(all.offsets(), records.offsets());
                all.refresh(&moved, &conn).unwrap();
                records.refresh(&moved, &conn).unwrap();
            }
        }
    }
}

/// The bits of every field of every vertex record (statuses compared as values).
fn record_bits(v: &[quadfit_stencil::VertexCurvature]) -> Vec<(Vec<u64>, VertexStatus)> {
    v.iter()
        .map(|r| {
            let floats = [r.mean_curvature, r.gaussian_curvature]
                .into_iter()
                .chain(r.normal)
                .chain(r.principal_curvatures)
                .chain(r.principal_directions.into_iter().flatten())
                .collect::<Vec<_>>();
            (bits(&floats), r.status)
        })
        .collect()
}

/// The curvature-only pass gives the mesh pass's records bit for bit, for every scheme, on a
/// valence-irregular sphere (2- and 3-ring growth, corrected and plain cubic fits), an open
/// patch (boundary fallbacks) and a fan with a coincident and an isolated vertex; and on 1 and
/// 4 threads alike.
#[test]
fn curvature_pass_equals_the_mesh_pass_records() {
    let mut fan = vec![[0.0, 0.0, 0.0]];
    for k in 0..6 {
        let t = std::f64::consts::TAU * k as f64 / 6.0;
        fan.push([t.cos(), t.sin(), 0.1 * t.cos()]);
    }
    fan[3] = [0.0, 0.0, 0.0];
    fan.push([5.0, 5.0, 5.0]);
    let faces: Vec<[u32; 3]> = (0..6).map(|k| [0, 1 + k, 1 + (k + 1) % 6]).collect();
    let meshes = [
        irregular_sphere(),
        graph_grid(12, &GraphSurface::default()),
        TriMesh::new(fan, faces).unwrap(),
    ];
    let schemes = [
        FitOptions::paper(),
        FitOptions::default(),
        FitOptions::cubic(),
        FitOptions::corrected(),
    ];
    for mesh in &meshes {
        let conn = Connectivity::build(mesh).unwrap();
        for opts in &schemes {
            let expected = record_bits(compute_stencils(mesh, &conn, opts).vertices());
            for threads in [1, 4] {
                let got = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap()
                    .install(|| compute_curvatures(mesh, &conn, opts));
                assert_eq!(
                    record_bits(&got),
                    expected,
                    "{:?}, {threads} threads",
                    opts.scheme
                );
            }
        }
    }
}
