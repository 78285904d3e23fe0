//! `Scheme::Cubic` and `Scheme::Corrected` (the schemes that fit cubics): consistency
//! identities, exactness for cubics and quadratics, rigid-motion and scale invariance,
//! thread-count determinism, refresh, boundary fallback and 3-ring growth; for the corrected
//! scheme also its one-ring accuracy on regular meshes and its fallback to the plain cubic fit.

use quadfit_mesh::shapes::{
    graph_grid, icosphere, jitter, torus_grid, valence_irregular, GraphSurface, IrregularOptions,
    Sphere, Surface, Torus,
};
use quadfit_mesh::{Connectivity, TriMesh};
use quadfit_stencil::{
    compute_stencils, compute_stencils_with, fit_vertex, FitMethod, FitOptions, MeshStencils,
    Neighborhood, StencilLayout, StencilStorage, VertexStatus,
};

fn jittered_torus() -> TriMesh {
    let t = Torus {
        major: 1.0,
        minor: 0.4,
    };
    jitter(&torus_grid(48, 24, 1.0, 0.4), &t, 0.3, 11)
}

fn irregular_sphere() -> TriMesh {
    let s = Sphere {
        center: [0.0; 3],
        radius: 1.0,
    };
    valence_irregular(&icosphere(4, 1.0), &s, 7, &IrregularOptions::default())
}

mod common;
use common::{assert_same, bits};

/// The options of the two schemes that fit cubics.
fn cubic_schemes() -> [FitOptions; 2] {
    [FitOptions::cubic(), FitOptions::corrected()]
}

/// `Σ_k w_k x_k` of one weight array of vertex `v`.
fn apply(mesh: &TriMesh, ids: &[u32], w: &[f64]) -> [f64; 3] {
    let c = mesh.position(ids[0] as usize);
    let mut s = [0.0; 3];
    for (&j, &wk) in ids.iter().zip(w) {
        let p = mesh.position(j as usize);
        for d in 0..3 {
            s[d] += wk * (p[d] - c[d]);
        }
    }
    s
}

/// `Δx = 2Hn`, `□x = 2Kn` (parallel to the fitted normal), `∇x = I − nnᵀ`, zero row sums, for
/// every cubic fit, in both layouts.
#[test]
fn consistency_identities_hold_for_every_cubic_fit() {
    for (mesh, opts) in [jittered_torus(), irregular_sphere()]
        .into_iter()
        .flat_map(|m| cubic_schemes().map(|o| (m.clone(), o)))
    {
        let conn = Connectivity::build(&mesh).unwrap();
        for layout in [StencilLayout::CenterFirst, StencilLayout::SortedColumns] {
            let st = compute_stencils_with(
                &mesh,
                &conn,
                &opts,
                StencilStorage {
                    layout,
                    vector_operators: true,
                    scalar_operators: true,
                },
            );
            let mut cubic = 0;
            for (v, info) in st.vertices().iter().enumerate() {
                assert!(info.status.is_fitted(), "vertex {v}: {:?}", info.status);
                if !matches!(info.status, VertexStatus::Cubic { .. }) {
                    continue;
                }
                cubic += 1;
                let s = st.stencil(v);
                let mut ids = s.indices.to_vec();
                // `apply` subtracts the first point; any reference point works since rows
                // sum to zero, so use the vertex itself.
                if layout == StencilLayout::SortedColumns {
                    let k = ids.iter().position(|&j| j == v as u32).unwrap();
                    ids.swap(0, k);
                }
                let reorder = |w: &[f64]| -> Vec<f64> {
                    let mut w = w.to_vec();
                    if layout == StencilLayout::SortedColumns {
                        let k = s.indices.iter().position(|&j| j == v as u32).unwrap();
                        w.swap(0, k);
                    }
                    w
                };
                let n = info.normal;
                let scale = s.laplace.iter().map(|w| w.abs()).sum::<f64>();
                let tol = 1e-12 * scale.max(1.0);
                for (w, value) in [
                    (s.laplace, info.mean_curvature),
                    (s.gh, info.gaussian_curvature),
                ] {
                    assert!(w.iter().sum::<f64>().abs() < tol);
                    let y = apply(&mesh, &ids, &reorder(w));
                    for d in 0..3 {
                        assert!((y[d] - 2.0 * value * n[d]).abs() < tol, "vertex {v}");
                    }
                }
                for c in 0..3 {
                    assert!(s.grad[c].iter().sum::<f64>().abs() < tol);
                    assert!(s.diamond[c].iter().sum::<f64>().abs() < tol);
                    let y = apply(&mesh, &ids, &reorder(s.grad[c]));
                    for d in 0..3 {
                        let exact = f64::from(c == d) - n[c] * n[d];
                        assert!((y[d] - exact).abs() < 1e-12 * scale.sqrt().max(1.0));
                    }
                }
            }
            assert!(cubic > mesh.vertex_count() * 9 / 10, "{cubic}");
        }
    }
}

/// A 3-fold symmetric (not point-symmetric) stencil of 6 ring and 12 extra points on `f`.
fn three_fold(f: &dyn Fn(f64, f64) -> f64) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let at = |r: f64, deg: f64| {
        let t = deg.to_radians();
        let (x, y) = (r * t.cos(), r * t.sin());
        [x, y, f(x, y)]
    };
    let mut ring = Vec::new();
    let mut extra = Vec::new();
    for k in 0..3 {
        let o = 120.0 * k as f64;
        ring.push(at(0.1, o + 10.0));
        ring.push(at(0.13, o + 75.0));
        for (r, deg) in [(0.2, 30.0), (0.23, 55.0), (0.19, 100.0), (0.26, 5.0)] {
            extra.push(at(r, o + deg));
        }
    }
    (ring, extra)
}

/// A cubic height field over the tangent plane is reproduced exactly (H, K to rounding), where
/// the quadratic fit of the same points is off by the cubic leak.
#[test]
fn cubic_height_field_is_exact() {
    let (kappa, c1, c2) = (1.3, 0.7, -0.4);
    let f = move |x: f64, y: f64| {
        0.5 * kappa * (x * x + y * y)
            + c1 * (x * x * x - 3.0 * x * y * y)
            + c2 * (3.0 * x * x * y - y * y * y)
    };
    let (ring, extra) = three_fold(&f);
    let nb = Neighborhood::one_ring([0.0; 3], &ring, true).with_extra(&extra);
    for (refit, scheme) in [false, true]
        .into_iter()
        .flat_map(|r| cubic_schemes().map(|o| (r, o)))
    {
        let opts = FitOptions {
            cubic_refit: refit,
            ..scheme
        };
        let fit = fit_vertex(&nb, &opts).unwrap();
        let status = fit.geometry.curvature.status;
        let corrected = opts.scheme == quadfit_stencil::Scheme::Corrected;
        assert!(
            matches!(status, VertexStatus::Cubic { corrected: c, .. } if c == corrected),
            "{status:?}"
        );
        assert_eq!(
            fit.geometry.curvature.status.method(),
            Some(FitMethod::Cholesky)
        );
        assert_eq!(fit.weights.laplace.len(), 19);
        assert!(
            (fit.mean_curvature - kappa).abs() < 1e-12,
            "{}",
            fit.mean_curvature
        );
        assert!((fit.gaussian_curvature - kappa * kappa).abs() < 1e-12);
        assert!((fit.geometry.curvature.normal[2] - 1.0).abs() < 1e-14);
    }
    let quadratic = fit_vertex(&nb, &FitOptions::default()).unwrap();
    assert!(!quadratic.geometry.curvature.status.is_cubic());
    assert!((quadratic.mean_curvature - kappa).abs() > 1e-3);
}

/// Quadratic height fields are exact too, on a point-symmetric irregular stencil.
#[test]
fn quadratic_height_field_is_exact() {
    let (a, b, c) = (0.8, -0.5, 0.3);
    let f = |x: f64, y: f64| a * x * x + b * x * y + c * y * y;
    let at = |r: f64, deg: f64| {
        let t = deg.to_radians();
        let (x, y) = (r * t.cos(), r * t.sin());
        [x, y, f(x, y)]
    };
    let ring: Vec<[f64; 3]> = [(0.1, 5.0), (0.12, 70.0), (0.09, 130.0)]
        .iter()
        .chain(&[(0.1, 185.0), (0.12, 250.0), (0.09, 310.0)])
        .map(|&(r, d)| at(r, d))
        .collect();
    let extra: Vec<[f64; 3]> = [
        (0.2, 30.0),
        (0.22, 95.0),
        (0.18, 150.0),
        (0.25, 10.0),
        (0.21, 60.0),
        (0.24, 120.0),
    ]
    .iter()
    .flat_map(|&(r, d)| [at(r, d), at(r, d + 180.0)])
    .collect();
    let nb = Neighborhood::one_ring([0.0; 3], &ring, true).with_extra(&extra);
    for opts in cubic_schemes() {
        let fit = fit_vertex(&nb, &opts).unwrap();
        assert!(fit.geometry.curvature.status.is_cubic());
        assert!((fit.mean_curvature - (a + c)).abs() < 1e-12);
        assert!((fit.gaussian_curvature - (4.0 * a * c - b * b)).abs() < 1e-12);
    }
}

fn transformed(mesh: &TriMesh, f: impl Fn([f64; 3]) -> [f64; 3]) -> TriMesh {
    let mut m = mesh.clone();
    m.set_positions(mesh.positions().iter().map(|&p| f(p)).collect())
        .unwrap();
    m
}

/// Rotating and translating the mesh rotates the normals and keeps H and K; scaling by `s`
/// scales H by `1/s` and K by `1/s²`.
#[test]
fn rigid_motion_and_scale_invariance() {
    let mesh = jittered_torus();
    let conn = Connectivity::build(&mesh).unwrap();
    for opts in cubic_schemes() {
        assert_rigid_motion_and_scale_invariance(&mesh, &conn, &opts);
    }
}

fn assert_rigid_motion_and_scale_invariance(
    mesh: &TriMesh,
    conn: &Connectivity,
    opts: &FitOptions,
) {
    let opts = *opts;
    let base = compute_stencils(mesh, conn, &opts);
    let (ca, sa, cb, sb) = (0.6f64.cos(), 0.6f64.sin(), 1.1f64.cos(), 1.1f64.sin());
    let rot = |p: [f64; 3]| {
        let (x, y, z) = (ca * p[0] - sa * p[1], sa * p[0] + ca * p[1], p[2]);
        [x, cb * y - sb * z, sb * y + cb * z]
    };
    let moved = transformed(mesh, |p| {
        let r = rot(p);
        [r[0] + 3.0, r[1] - 1.0, r[2] + 0.5]
    });
    let scaled = transformed(mesh, |p| p.map(|x| 2.5 * x));
    let a = compute_stencils(&moved, conn, &opts);
    let b = compute_stencils(&scaled, conn, &opts);
    assert_eq!(base.indices(), a.indices());
    assert_eq!(base.indices(), b.indices());
    for v in 0..mesh.vertex_count() {
        let (o, m, s) = (&base.vertices()[v], &a.vertices()[v], &b.vertices()[v]);
        assert_eq!(o.status, m.status);
        assert_eq!(o.status, s.status);
        let tol = 1e-9 * (1.0 + o.mean_curvature.abs());
        assert!((o.mean_curvature - m.mean_curvature).abs() < tol);
        assert!((o.gaussian_curvature - m.gaussian_curvature).abs() < 10.0 * tol);
        assert!((o.mean_curvature - 2.5 * s.mean_curvature).abs() < tol);
        assert!((o.gaussian_curvature - 6.25 * s.gaussian_curvature).abs() < 10.0 * tol);
        let rn = rot(o.normal);
        for ((r, m), (o, s)) in rn.iter().zip(m.normal).zip(o.normal.iter().zip(s.normal)) {
            assert!((r - m).abs() < 1e-10);
            assert!((o - s).abs() < 1e-10);
        }
    }
}

fn with_threads(
    mesh: &TriMesh,
    opts: &FitOptions,
    threads: usize,
    layout: StencilLayout,
) -> MeshStencils {
    let conn = Connectivity::build(mesh).unwrap();
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| {
            compute_stencils_with(
                mesh,
                &conn,
                opts,
                StencilStorage {
                    layout,
                    vector_operators: true,
                    scalar_operators: true,
                },
            )
        })
}

#[test]
fn bit_identical_for_one_two_and_four_threads() {
    let mesh = irregular_sphere();
    for opts in cubic_schemes() {
        for layout in [StencilLayout::CenterFirst, StencilLayout::SortedColumns] {
            let one = with_threads(&mesh, &opts, 1, layout);
            for threads in [2, 4] {
                assert_same(&one, &with_threads(&mesh, &opts, threads, layout));
            }
        }
    }
}

/// With the plans unchanged, refreshing on moved positions equals a fresh computation bit for
/// bit (both layouts, with and without the vector operators).
#[test]
fn refresh_equals_fresh_computation() {
    let mesh = irregular_sphere();
    let conn = Connectivity::build(&mesh).unwrap();
    let moved = transformed(&mesh, |p| {
        [
            1.1 * p[0],
            0.9 * p[1] + 0.01 * p[0],
            p[2] * (1.0 + 0.05 * p[0]),
        ]
    });
    let storages = [StencilLayout::CenterFirst, StencilLayout::SortedColumns]
        .into_iter()
        .flat_map(|layout| {
            [true, false].map(|vector_operators| StencilStorage {
                layout,
                vector_operators,
                scalar_operators: true,
            })
        });
    for (storage, opts) in storages.flat_map(|s| cubic_schemes().map(|o| (s, o))) {
        let mut refreshed = compute_stencils_with(&mesh, &conn, &opts, storage);
        refreshed.refresh(&moved, &conn).unwrap();
        let fresh = compute_stencils_with(&moved, &conn, &opts, storage);
        assert_same(&fresh, &refreshed);
    }
}

/// Boundary vertices (open fans) get exactly the adaptive scheme's fit; interior ones the cubic.
#[test]
fn boundary_vertices_fall_back_to_the_adaptive_fit() {
    let mesh = graph_grid(16, &GraphSurface::default());
    let conn = Connectivity::build(&mesh).unwrap();
    for opts in cubic_schemes() {
        assert_boundary_fits_are_adaptive(&mesh, &conn, &opts);
    }
}

fn assert_boundary_fits_are_adaptive(mesh: &TriMesh, conn: &Connectivity, opts: &FitOptions) {
    let cubic = compute_stencils(mesh, conn, opts);
    let adaptive = compute_stencils(mesh, conn, &FitOptions::default());
    let mut boundary = 0;
    for v in 0..mesh.vertex_count() {
        let (c, a) = (&cubic.vertices()[v], &adaptive.vertices()[v]);
        if cubic.is_boundary()[v] {
            boundary += 1;
            assert_eq!(c.status, a.status, "vertex {v}");
            assert_eq!(cubic.stencil(v).indices, adaptive.stencil(v).indices);
            assert_eq!(
                bits(cubic.stencil(v).laplace),
                bits(adaptive.stencil(v).laplace)
            );
            assert_eq!(c.mean_curvature.to_bits(), a.mean_curvature.to_bits());
            assert_eq!(
                c.gaussian_curvature.to_bits(),
                a.gaussian_curvature.to_bits()
            );
        } else {
            assert!(
                matches!(c.status, VertexStatus::Cubic { .. }),
                "vertex {v}: {:?}",
                c.status
            );
        }
    }
    assert!(boundary > 0);
}

/// Splits face `f` at the projection of its centroid onto the unit sphere: the new vertex (the
/// last) has valence 3.
fn split_face(mesh: &TriMesh, f: usize) -> TriMesh {
    let mut positions = mesh.positions().to_vec();
    let mut faces = mesh.faces().to_vec();
    let [a, b, c] = faces[f];
    let g = [0, 1, 2].map(|d| {
        (positions[a as usize][d] + positions[b as usize][d] + positions[c as usize][d]) / 3.0
    });
    let r = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
    let p = positions.len() as u32;
    positions.push(g.map(|x| x / r));
    faces[f] = [a, b, p];
    faces.push([b, c, p]);
    faces.push([c, a, p]);
    TriMesh::new(positions, faces).unwrap()
}

/// A valence-3 vertex whose 2-ring has fewer than 12 points grows to the 3-ring and is still
/// accurate; forcing a larger minimum grows every vertex, and an impossible one falls back to
/// the quadratic fit of the 3-ring.
#[test]
fn small_two_rings_grow_to_the_three_ring() {
    // Split a face, then one of the new faces at the new vertex: the second new vertex has
    // valence 3 and a 2-ring of 11 points.
    let once = split_face(&icosphere(3, 1.0), 0);
    let first = once.vertex_count() - 1;
    let f = once
        .faces()
        .iter()
        .position(|t| t.contains(&(first as u32)))
        .unwrap();
    let mesh = split_face(&once, f);
    let v = mesh.vertex_count() - 1;
    let conn = Connectivity::build(&mesh).unwrap();
    assert_eq!(conn.one_ring(v).neighbors().len(), 3);
    let st = compute_stencils(&mesh, &conn, &FitOptions::cubic());
    let info = st.vertices()[v];
    assert!(
        matches!(info.status, VertexStatus::Cubic { rings: 3, .. }),
        "{:?}",
        info.status
    );
    assert!(st.stencil(v).indices.len() > 20);
    assert!(
        (info.mean_curvature + 1.0).abs() < 0.05,
        "{}",
        info.mean_curvature
    );
    assert!((info.gaussian_curvature - 1.0).abs() < 0.1);
    // Every regular vertex keeps its 2-ring.
    let grown = st
        .vertices()
        .iter()
        .filter(|i| matches!(i.status, VertexStatus::Cubic { rings: 3, .. }))
        .count();
    assert!(grown < 10, "{grown}");

    let sphere = icosphere(4, 1.0);
    let conn = Connectivity::build(&sphere).unwrap();
    let all = compute_stencils(
        &sphere,
        &conn,
        &FitOptions {
            cubic_min_points: 25,
            ..FitOptions::cubic()
        },
    );
    assert!(all
        .vertices()
        .iter()
        .all(|i| matches!(i.status, VertexStatus::Cubic { rings: 3, .. })));
    let none = compute_stencils(
        &sphere,
        &conn,
        &FitOptions {
            cubic_min_points: 1000,
            ..FitOptions::cubic()
        },
    );
    for (v, i) in none.vertices().iter().enumerate() {
        assert!(
            matches!(i.status, VertexStatus::Extended { .. }),
            "{:?}",
            i.status
        );
        assert_eq!(none.stencil(v).indices.len(), all.stencil(v).indices.len());
        assert!(
            (i.mean_curvature + 1.0).abs() < 0.02,
            "{}",
            i.mean_curvature
        );
    }
}

/// The curvature Jacobian of the cubic fits (plain and corrected) is refused only with
/// `cubic_refit`, with a typed error.
#[test]
fn curvature_jacobian_is_refused_for_refitted_cubic_stencils_only() {
    let mesh = icosphere(2, 1.0);
    let conn = Connectivity::build(&mesh).unwrap();
    for opts in cubic_schemes() {
        let st = compute_stencils(&mesh, &conn, &opts);
        assert!(st
            .try_curvature_jacobian(&mesh, &conn, &st.normals())
            .is_ok());
        let refit = FitOptions {
            cubic_refit: true,
            ..opts
        };
        let st = compute_stencils(&mesh, &conn, &refit);
        assert_eq!(
            st.try_curvature_jacobian(&mesh, &conn, &st.normals()),
            Err(quadfit_stencil::JacobianError::CubicRefit)
        );
    }
}

/// RMS error of the mean curvature of `mesh`'s fitted vertices against `surface`.
fn h_rms(mesh: &TriMesh, opts: &FitOptions, surface: &dyn Surface) -> f64 {
    let conn = Connectivity::build(mesh).unwrap();
    let st = compute_stencils(mesh, &conn, opts);
    let sum: f64 = st
        .vertices()
        .iter()
        .zip(mesh.positions())
        .map(|(v, &p)| (v.mean_curvature - surface.mean_curvature(p)).powi(2))
        .sum();
    (sum / mesh.vertex_count() as f64).sqrt()
}

/// On a regular mesh the corrected scheme has the one-ring's error (the adaptive scheme's,
/// within 5%), well below the cubic scheme's wider stencil; on a jittered mesh it beats both:
/// the adaptive fit by the cubic leak it removes, the cubic fit by its smaller stencil.
#[test]
fn corrected_scheme_has_the_one_ring_accuracy_and_the_cubic_exactness() {
    let sphere = Sphere {
        center: [0.0; 3],
        radius: 1.0,
    };
    let regular = icosphere(5, 1.0);
    let [adaptive, cubic, corrected] = [
        FitOptions::default(),
        FitOptions::cubic(),
        FitOptions::corrected(),
    ]
    .map(|o| h_rms(&regular, &o, &sphere));
    assert!(
        (corrected / adaptive - 1.0).abs() < 0.05,
        "{corrected} vs {adaptive}"
    );
    assert!(corrected < 0.5 * cubic, "{corrected} vs {cubic}");

    let torus = Torus {
        major: 1.0,
        minor: 0.4,
    };
    let jittered = jitter(&torus_grid(96, 48, 1.0, 0.4), &torus, 0.3, 5);
    let [adaptive, cubic, corrected] = [
        FitOptions::default(),
        FitOptions::cubic(),
        FitOptions::corrected(),
    ]
    .map(|o| h_rms(&jittered, &o, &torus));
    assert!(corrected < 0.2 * adaptive, "{corrected} vs {adaptive}");
    assert!(corrected < 0.8 * cubic, "{corrected} vs {cubic}");
}

/// Vertices whose one-ring has fewer than five points get the plain cubic fit; with
/// `corrected_max_condition = 0` every vertex does, and the result is the cubic scheme's bit
/// for bit.
#[test]
fn corrected_scheme_falls_back_to_the_plain_cubic_fit() {
    let mesh = irregular_sphere();
    let conn = Connectivity::build(&mesh).unwrap();
    let st = compute_stencils(&mesh, &conn, &FitOptions::corrected());
    let (mut corrected, mut small) = (0, 0);
    for (v, info) in st.vertices().iter().enumerate() {
        let VertexStatus::Cubic { corrected: c, .. } = info.status else {
            panic!("vertex {v}: {:?}", info.status);
        };
        if conn.one_ring(v).neighbors().len() < 5 {
            small += 1;
            assert!(!c, "vertex {v}");
        }
        corrected += usize::from(c);
    }
    assert!(small > 0);
    assert!(corrected > mesh.vertex_count() * 3 / 4, "{corrected}");

    let plain = FitOptions {
        corrected_max_condition: 0.0,
        ..FitOptions::corrected()
    };
    assert_same(
        &compute_stencils(&mesh, &conn, &FitOptions::cubic()),
        &compute_stencils(&mesh, &conn, &plain),
    );
}

/// The torus `R = 1, r = 0.4` sampled on an `n × n/2` grid whose quads are split along
/// alternating diagonals (valences 4 and 8), the grid's `u` index shifted by `twist` per turn
/// around the tube (`twist = 0`: grid lines along the principal directions).
fn four_eight_torus(n: usize, twist: usize) -> TriMesh {
    let (nu, nv) = (n, n / 2);
    let tau = std::f64::consts::TAU;
    let mut positions = Vec::with_capacity(nu * nv);
    for i in 0..nu {
        for j in 0..nv {
            let u = tau * (i as f64 + (j * twist) as f64 / nv as f64) / nu as f64;
            let v = tau * j as f64 / nv as f64;
            let rho = 1.0 + 0.4 * v.cos();
            positions.push([rho * u.cos(), rho * u.sin(), 0.4 * v.sin()]);
        }
    }
    let index = |a: usize, b: usize| (((a + (b / nv) * twist) % nu) * nv + b % nv) as u32;
    let mut faces = Vec::with_capacity(2 * nu * nv);
    for a in 0..nu {
        for b in 0..nv {
            let (p00, p10, p11, p01) = (
                index(a, b),
                index(a + 1, b),
                index(a + 1, b + 1),
                index(a, b + 1),
            );
            if (a + b) % 2 == 0 {
                faces.extend([[p00, p10, p11], [p00, p11, p01]]);
            } else {
                faces.extend([[p00, p10, p01], [p10, p11, p01]]);
            }
        }
    }
    TriMesh::new(positions, faces).unwrap()
}

/// On the alternating-valence (4/8) torus the paper scheme's minimum-norm valence-4 fits drop
/// the `uv` term, which is zero only where the grid follows the principal directions: it is the
/// most accurate scheme on the aligned grid and does not converge at all on a twisted one. The
/// schemes that fit every term from data converge on both, the corrected one with the smallest
/// error of them (measured at 161k vertices, H RMS paper / adaptive / cubic / corrected:
/// aligned 2.6e-4 / 6.3e-4 / 5.4e-4 / 3.9e-4, twisted 0.53 / 6.1e-4 / 5.3e-4 / 3.8e-4).
#[test]
fn alternating_valence_torus_paper_scheme_needs_an_aligned_grid() {
    let torus = Torus {
        major: 1.0,
        minor: 0.4,
    };
    let levels = [48, 96, 192];
    let errors = |twist: bool, opts: FitOptions| -> Vec<f64> {
        levels
            .iter()
            .map(|&n| {
                h_rms(
                    &four_eight_torus(n, if twist { n / 4 } else { 0 }),
                    &opts,
                    &torus,
                )
            })
            .collect()
    };
    let order = |e: &[f64]| (e[0] / e[2]).log2() / 2.0;
    for twist in [false, true] {
        let corrected = errors(twist, FitOptions::corrected());
        let adaptive = errors(twist, FitOptions::default());
        assert!(order(&corrected) > 1.8, "{corrected:?}");
        assert!(order(&adaptive) > 1.8, "{adaptive:?}");
        assert!(
            corrected[2] < 0.8 * adaptive[2],
            "{corrected:?} {adaptive:?}"
        );
        let paper = errors(twist, FitOptions::paper());
        if twist {
            assert!(paper.iter().all(|&e| e > 0.1), "{paper:?}");
        } else {
            assert!(order(&paper) > 1.8 && paper[2] < corrected[2], "{paper:?}");
        }
    }
}
