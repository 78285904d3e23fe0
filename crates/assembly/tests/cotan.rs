//! The classical baselines of `quadfit_assembly::cotan`: algebraic properties of the cotangent
//! Laplacian and mixed areas, sign conventions, Gauss–Bonnet, degenerate input, and the
//! comparison that motivates the project: on jittered and valence-irregular meshes the cotangent
//! mean curvature does not converge pointwise, quadfit's fitted `H` does.
//!
//! Run with `cargo test --release -p quadfit-assembly --test cotan -- --nocapture` for the tables.

use quadfit_assembly::cotan::{
    angle_deficit_gaussian_curvature, cotan_mean_curvature, cotangent_laplacian,
    mixed_voronoi_areas, COT_CLAMP,
};
use quadfit_assembly::CsrView;
use quadfit_mesh::shapes::{
    edge_length_stats, ellipsoid_mesh, graph_grid, icosphere, jitter, torus_grid,
    valence_irregular, Ellipsoid, GraphSurface, IrregularOptions, Sphere, SplitMix64, Surface,
    Torus,
};
use quadfit_mesh::{Connectivity, TriMesh, VertexKind};
use quadfit_stencil::{compute_stencils, FitOptions};
use std::f64::consts::{PI, TAU};

// ---------------------------------------------------------------------------------------------
// Meshes

/// An `n × n`-cell grid on the plane `z = 0.3 x − 0.2 y` (tilted, so all three coordinates vary),
/// interior vertices moved by up to `0.45` cell in a random direction (many obtuse triangles).
/// Returns the mesh and the interior mask.
fn jittered_plane(n: usize, seed: u64) -> (TriMesh, Vec<bool>) {
    let mut rng = SplitMix64::new(seed);
    let h = 1.0 / n as f64;
    let mut positions = Vec::new();
    let mut interior = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let (mut x, mut y) = (i as f64 * h, j as f64 * h);
            let inside = i > 0 && j > 0 && i < n && j < n;
            if inside {
                let t = TAU * rng.next_f64();
                let r = 0.45 * h * rng.next_f64();
                x += r * t.cos();
                y += r * t.sin();
            }
            positions.push([x, y, 0.3 * x - 0.2 * y]);
            interior.push(inside);
        }
    }
    let idx = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    let mut faces = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (a, b, c, d) = (idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1));
            // Alternate diagonals so that valences vary (4 and 8 as well as 6).
            if (i + j) % 2 == 0 {
                faces.extend([[a, b, c], [a, c, d]]);
            } else {
                faces.extend([[a, b, d], [b, c, d]]);
            }
        }
    }
    (TriMesh::new(positions, faces).unwrap(), interior)
}

fn sphere() -> Sphere {
    Sphere {
        center: [0.0; 3],
        radius: 1.0,
    }
}
fn ellipsoid() -> Ellipsoid {
    Ellipsoid {
        a: 1.0,
        b: 0.8,
        c: 0.6,
    }
}
fn torus() -> Torus {
    Torus {
        major: 1.0,
        minor: 0.4,
    }
}

/// The jittered torus of the convergence study: grid `(2m, m)`, `m = 8·2^level`, jitter 0.3.
fn jittered_torus(level: u32) -> TriMesh {
    let m = 8usize << level;
    jitter(
        &torus_grid(2 * m, m, 1.0, 0.4),
        &torus(),
        0.3,
        1000 + level as u64,
    )
}

/// The valence-irregular unit sphere of the convergence study (icosphere `level`).
fn irregular_sphere(level: u32) -> TriMesh {
    valence_irregular(
        &icosphere(level, 1.0),
        &sphere(),
        1000 + level as u64,
        &IrregularOptions::default(),
    )
}

/// The jittered ellipsoid (1, 0.8, 0.6) of the convergence study.
fn jittered_ellipsoid(level: u32) -> TriMesh {
    jitter(
        &ellipsoid_mesh(level, 1.0, 0.8, 0.6),
        &ellipsoid(),
        0.3,
        1000 + level as u64,
    )
}

// ---------------------------------------------------------------------------------------------
// Helpers

/// Least-squares slope of `log(err)` against `log(h)`.
fn slope(h: &[f64], err: &[f64]) -> f64 {
    let pts: Vec<(f64, f64)> = h
        .iter()
        .zip(err)
        .map(|(&h, &e)| (h.ln(), e.max(f64::MIN_POSITIVE).ln()))
        .collect();
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

fn max_rms(err: &[f64]) -> (f64, f64) {
    let max = err.iter().copied().fold(0.0, f64::max);
    let rms = (err.iter().map(|e| e * e).sum::<f64>() / err.len().max(1) as f64).sqrt();
    (max, rms)
}

fn dense_row_sums(l: &CsrView) -> Vec<f64> {
    l.mul_vec(&vec![1.0; l.nrows()])
}

fn is_closed(mesh: &TriMesh) -> bool {
    mesh.edges_with_face_counts().iter().all(|&(_, c)| c == 2)
}

// ---------------------------------------------------------------------------------------------
// Algebraic properties

#[test]
fn laplacian_rows_sum_to_zero_and_it_is_symmetric_with_sorted_rows() {
    let meshes = [
        jittered_plane(12, 7).0,
        jittered_torus(1),
        irregular_sphere(3),
    ];
    for mesh in &meshes {
        let l = cotangent_laplacian(mesh);
        let l = l.view();
        assert_eq!(l.nrows(), mesh.vertex_count());
        assert_eq!(l.row_ptr().len(), mesh.vertex_count() + 1);
        assert_eq!(*l.row_ptr().last().unwrap(), l.nnz());
        assert_eq!(l.col_idx().len(), l.nnz());
        let scale = l.values().iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (i, s) in dense_row_sums(&l).iter().enumerate() {
            assert!(s.abs() <= 1e-13 * scale, "row {i} sums to {s}");
        }
        for i in 0..l.nrows() {
            let cols = &l.col_idx()[l.row_ptr()[i]..l.row_ptr()[i + 1]];
            assert!(cols.windows(2).all(|w| w[0] < w[1]), "row {i} not sorted");
            assert!(cols.contains(&i), "row {i} lacks its diagonal");
            for k in l.row_ptr()[i]..l.row_ptr()[i + 1] {
                let j = l.col_idx()[k];
                assert_eq!(l.values()[k], l.get(j, i), "L[{i},{j}] != L[{j},{i}]");
            }
        }
        // Negative semi-definite: −fᵀLf is the Dirichlet energy of the piecewise-linear
        // interpolant of f (obtuse triangles and negative weights included).
        let mut rng = SplitMix64::new(42);
        for _ in 0..5 {
            let f: Vec<f64> = (0..l.nrows()).map(|_| rng.next_f64() - 0.5).collect();
            let q: f64 = f.iter().zip(&l.mul_vec(&f)).map(|(a, b)| a * b).sum();
            assert!(q <= 1e-12, "fᵀLf = {q} > 0");
        }
    }
}

#[test]
fn laplacian_annihilates_linear_functions_on_a_jittered_plane() {
    let (mesh, interior) = jittered_plane(16, 3);
    // The jitter must actually produce obtuse triangles (exercises the mixed-area branch).
    let obtuse = (0..mesh.face_count())
        .filter(|&f| {
            let p = mesh.face_positions(f);
            (0..3).any(|k| {
                let (a, b, c) = (p[k], p[(k + 1) % 3], p[(k + 2) % 3]);
                let d: f64 = (0..3).map(|i| (b[i] - a[i]) * (c[i] - a[i])).sum();
                d < 0.0
            })
        })
        .count();
    assert!(obtuse > 20, "only {obtuse} obtuse triangles");
    let l = cotangent_laplacian(&mesh);
    let l = l.view();
    let f: Vec<f64> = mesh
        .positions()
        .iter()
        .map(|p| 1.5 - 2.0 * p[0] + 0.7 * p[1] + 3.0 * p[2])
        .collect();
    let lf = l.mul_vec(&f);
    let mut checked = 0;
    for (i, &inside) in interior.iter().enumerate() {
        if inside {
            let scale: f64 = l.values()[l.row_ptr()[i]..l.row_ptr()[i + 1]]
                .iter()
                .map(|v| v.abs())
                .sum();
            assert!(
                lf[i].abs() <= 1e-12 * scale.max(1.0),
                "(Lf)_{i} = {}",
                lf[i]
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 15 * 15);
    // At boundary vertices it does not vanish (the conormal term): the test can tell.
    assert!(interior
        .iter()
        .zip(&lf)
        .any(|(&inside, v)| !inside && v.abs() > 1e-3));
    // Cotan H is exactly 0 at interior vertices of a plane, K too.
    let h = cotan_mean_curvature(&mesh);
    let k = angle_deficit_gaussian_curvature(&mesh);
    for i in (0..mesh.vertex_count()).filter(|&i| interior[i]) {
        assert!(h[i].abs() < 1e-9, "H_{i} = {}", h[i]);
        assert!(k[i].abs() < 1e-9, "K_{i} = {}", k[i]);
    }
}

#[test]
fn mean_curvature_matches_the_assembled_matrix() {
    // H_i = ½ n_i · (M⁻¹ L x)_i with L from the CSR matrix and n_i the area-weighted normal.
    let mesh = irregular_sphere(3);
    let l = cotangent_laplacian(&mesh);
    let l = l.view();
    let a = mixed_voronoi_areas(&mesh);
    let lx: Vec<Vec<f64>> = (0..3)
        .map(|c| l.mul_vec(&mesh.positions().iter().map(|p| p[c]).collect::<Vec<_>>()))
        .collect();
    let mut normal = vec![[0.0; 3]; mesh.vertex_count()];
    for f in 0..mesh.face_count() {
        let n = mesh.face_area_vector(f);
        for &v in &mesh.faces()[f] {
            for c in 0..3 {
                normal[v as usize][c] += n[c];
            }
        }
    }
    let h = cotan_mean_curvature(&mesh);
    for v in 0..mesh.vertex_count() {
        let n = normal[v];
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        let expected = 0.5 * (0..3).map(|c| n[c] / len * lx[c][v]).sum::<f64>() / a[v];
        assert!(
            (h[v] - expected).abs() < 1e-10,
            "{v}: {} vs {expected}",
            h[v]
        );
    }
}

#[test]
fn mixed_areas_sum_to_the_total_area_on_closed_and_open_meshes() {
    let cases: Vec<(&str, TriMesh)> = vec![
        ("icosphere 3", icosphere(3, 1.0)),
        ("irregular sphere 3", irregular_sphere(3)),
        ("jittered torus 1", jittered_torus(1)),
        ("jittered plane (open)", jittered_plane(16, 5).0),
        (
            "egg-crate graph (open)",
            graph_grid(20, &GraphSurface::default()),
        ),
    ];
    for (name, mesh) in &cases {
        let a = mixed_voronoi_areas(mesh);
        assert!(a.iter().all(|&v| v > 0.0), "{name}: a non-positive area");
        let total: f64 = a.iter().sum();
        let exact = mesh.area();
        assert!(
            (total - exact).abs() <= 1e-12 * exact,
            "{name}: Σ A_i = {total}, area = {exact}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Sign convention and Gauss–Bonnet

#[test]
fn sphere_of_radius_two_has_h_minus_half_and_k_quarter() {
    let mesh = icosphere(5, 2.0);
    let h = cotan_mean_curvature(&mesh);
    let k = angle_deficit_gaussian_curvature(&mesh);
    let h_dev = h.iter().map(|h| (h + 0.5).abs() / 0.5).fold(0.0, f64::max);
    let k_dev = k
        .iter()
        .map(|k| (k - 0.25).abs() / 0.25)
        .fold(0.0, f64::max);
    println!("icosphere(5, 2): max |H + 0.5|/0.5 = {h_dev:.2e}, max |K − 0.25|/0.25 = {k_dev:.2e}");
    assert!(h_dev < 0.01, "cotan H off by {h_dev}");
    assert!(k_dev < 0.01, "angle-deficit K off by {k_dev}");
}

#[test]
fn gauss_bonnet_holds_to_rounding() {
    let cases: Vec<(&str, TriMesh)> = vec![
        ("icosphere 4", icosphere(4, 2.0)),
        ("irregular sphere 4", irregular_sphere(4)),
        ("jittered ellipsoid 3", jittered_ellipsoid(3)),
        ("jittered torus 2", jittered_torus(2)),
        ("torus grid 24x12", torus_grid(24, 12, 1.0, 0.4)),
        ("jittered plane (open)", jittered_plane(10, 11).0),
        (
            "egg-crate graph (open)",
            graph_grid(16, &GraphSurface::default()),
        ),
    ];
    for (name, mesh) in &cases {
        let chi = Connectivity::build(mesh).unwrap().euler_characteristic() as f64;
        let k = angle_deficit_gaussian_curvature(mesh);
        let a = mixed_voronoi_areas(mesh);
        let total: f64 = k.iter().zip(&a).map(|(k, a)| k * a).sum();
        println!(
            "{name:24} closed={} Σ K_i A_i = {total:+.15}, 2πχ = {:+.15}",
            is_closed(mesh),
            TAU * chi
        );
        assert!(
            (total - TAU * chi).abs() < 1e-10,
            "{name}: {total} vs {}",
            TAU * chi
        );
    }
}

#[test]
fn boundary_vertices_of_a_flat_grid_use_pi() {
    let (mesh, interior) = jittered_plane(8, 2);
    let k = angle_deficit_gaussian_curvature(&mesh);
    let a = mixed_voronoi_areas(&mesh);
    let n = 8;
    // The grid's corners are not jittered; on the tilted plane their angles are those of a
    // parallelogram, φ at (0, 0) and (1, 1), π − φ at the other two.
    let angle = |a: usize, b: usize, c: usize| {
        let (p, q, r) = (mesh.position(a), mesh.position(b), mesh.position(c));
        let e = [0, 1, 2].map(|i| q[i] - p[i]);
        let f = [0, 1, 2].map(|i| r[i] - p[i]);
        let dot: f64 = (0..3).map(|i| e[i] * f[i]).sum();
        let ne = e.iter().map(|x| x * x).sum::<f64>().sqrt();
        let nf = f.iter().map(|x| x * x).sum::<f64>().sqrt();
        (dot / (ne * nf)).acos()
    };
    let row = n + 1;
    let corners = [
        (0, angle(0, 1, row)),
        (n, angle(n, n - 1, n + row)),
        (n * row, angle(n * row, n * row + 1, (n - 1) * row)),
        (
            row * row - 1,
            angle(row * row - 1, row * row - 2, row * row - 1 - row),
        ),
    ];
    assert!(
        (corners[0].1 - PI / 2.0).abs() > 0.01,
        "the plane should be tilted"
    );
    for v in 0..mesh.vertex_count() {
        let expected = corners
            .iter()
            .find(|c| c.0 == v)
            .map_or(0.0, |&(_, phi)| (PI - phi) / a[v]);
        assert!(
            (k[v] - expected).abs() < 1e-9 * expected.abs().max(1.0),
            "vertex {v} (interior: {}): K = {}, expected {expected}",
            interior[v],
            k[v]
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Degenerate input

#[test]
fn degenerate_faces_and_isolated_vertices_give_finite_output() {
    let v = vec![
        [0.0, 0.0, 0.0],   // 0
        [1.0, 0.0, 0.0],   // 1
        [0.0, 1.0, 0.0],   // 2
        [2.0, 0.0, 0.0],   // 3: collinear with 0, 1 -> zero-area face [0, 1, 3]
        [7.0, 7.0, 7.0],   // 4: isolated
        [0.0, 0.0, 1.0],   // 5
        [0.0, 0.0, 1.0],   // 6: coincides with 5 -> zero-area face [5, 6, 2]
        [0.5, 1e-12, 0.0], // 7: sliver [0, 1, 7] (angle at 7 within 1e-11 of π)
        [9.0, 9.0, 9.0],   // 8: only on the all-coincident face below
        [9.0, 9.0, 9.0],   // 9
        [9.0, 9.0, 9.0],   // 10
    ];
    let f = vec![
        [0, 1, 2],
        [0, 3, 1],
        [0, 2, 5],
        [5, 6, 2],
        [1, 0, 7],
        [8, 9, 10],
    ];
    let mesh = TriMesh::new(v, f).unwrap();
    let l = cotangent_laplacian(&mesh);
    let l = l.view();
    let a = mixed_voronoi_areas(&mesh);
    let h = cotan_mean_curvature(&mesh);
    let k = angle_deficit_gaussian_curvature(&mesh);
    assert!(l.values().iter().all(|x| x.is_finite()));
    assert!(a.iter().chain(&h).chain(&k).all(|x| x.is_finite()));
    // Clamp: |L_ij| ≤ ½ · 2 · COT_CLAMP and the sliver hits the clamp.
    assert!(l
        .values()
        .iter()
        .enumerate()
        .filter(|&(k, _)| {
            let row = l.row_ptr().partition_point(|&p| p <= k) - 1;
            l.col_idx()[k] != row
        })
        .all(|(_, v)| v.abs() <= COT_CLAMP));
    // Edge 0–1: cot 45° = 1 in face [0, 1, 2], the clamped −COT_CLAMP in the sliver.
    assert!((l.get(0, 1) - 0.5 * (1.0 - COT_CLAMP)).abs() < 1e-6);
    // Isolated vertex: diagonal-only zero row, zero area, H = K = 0.
    assert_eq!(&l.col_idx()[l.row_ptr()[4]..l.row_ptr()[5]], &[4]);
    assert_eq!(l.get(4, 4), 0.0);
    assert_eq!((a[4], h[4], k[4]), (0.0, 0.0, 0.0));
    // Vertices only on zero-area faces: zero area, H = K = 0.
    assert_eq!((a[3], h[3], k[3]), (0.0, 0.0, 0.0));
    assert_eq!((a[6], h[6], k[6]), (0.0, 0.0, 0.0));
    for v in 8..=10 {
        assert_eq!((a[v], h[v], k[v]), (0.0, 0.0, 0.0));
    }
    // Rows still sum to zero.
    for s in dense_row_sums(&l) {
        assert!(s.abs() < 1e-9);
    }
    // An empty mesh and a mesh of isolated vertices.
    for mesh in [
        TriMesh::new(vec![], vec![]).unwrap(),
        TriMesh::new(vec![[1.0, 2.0, 3.0]; 3], vec![]).unwrap(),
    ] {
        let n = mesh.vertex_count();
        let l = cotangent_laplacian(&mesh);
        let l = l.view();
        assert_eq!((l.nrows(), l.nnz()), (n, n));
        assert_eq!(mixed_voronoi_areas(&mesh), vec![0.0; n]);
        assert_eq!(cotan_mean_curvature(&mesh), vec![0.0; n]);
        assert_eq!(angle_deficit_gaussian_curvature(&mesh), vec![0.0; n]);
    }
}

// ---------------------------------------------------------------------------------------------
// Convergence: cotan vs quadfit

struct Level {
    vertices: usize,
    h: f64,
    cot_h: (f64, f64),
    cot_k: (f64, f64),
    fit_h: (f64, f64),
    fit_k: (f64, f64),
}

struct Orders {
    cot_h: (f64, f64),
    cot_k: (f64, f64),
    fit_h: (f64, f64),
    fit_k: (f64, f64),
}

fn study(name: &str, surface: &dyn Surface, meshes: impl Iterator<Item = TriMesh>) -> Orders {
    let levels: Vec<Level> = meshes
        .map(|mesh| {
            let conn = Connectivity::build(&mesh).unwrap();
            assert!(conn
                .vertex_kinds()
                .iter()
                .all(|k| *k == VertexKind::Interior));
            let st = compute_stencils(&mesh, &conn, &FitOptions::default());
            let ch = cotan_mean_curvature(&mesh);
            let ck = angle_deficit_gaussian_curvature(&mesh);
            let (mut e_ch, mut e_ck, mut e_fh, mut e_fk) = (vec![], vec![], vec![], vec![]);
            for (v, info) in st.vertices().iter().enumerate() {
                let p = mesh.position(v);
                let (h, k) = (surface.mean_curvature(p), surface.gaussian_curvature(p));
                e_ch.push((ch[v] - h).abs());
                e_ck.push((ck[v] - k).abs());
                e_fh.push((info.mean_curvature - h).abs());
                e_fk.push((info.gaussian_curvature - k).abs());
            }
            Level {
                vertices: mesh.vertex_count(),
                h: edge_length_stats(&mesh).2,
                cot_h: max_rms(&e_ch),
                cot_k: max_rms(&e_ck),
                fit_h: max_rms(&e_fh),
                fit_k: max_rms(&e_fk),
            }
        })
        .collect();
    let h: Vec<f64> = levels.iter().map(|l| l.h).collect();
    let order = |f: &dyn Fn(&Level) -> (f64, f64)| {
        let max: Vec<f64> = levels.iter().map(|l| f(l).0).collect();
        let rms: Vec<f64> = levels.iter().map(|l| f(l).1).collect();
        (slope(&h, &max), slope(&h, &rms))
    };
    let orders = Orders {
        cot_h: order(&|l| l.cot_h),
        cot_k: order(&|l| l.cot_k),
        fit_h: order(&|l| l.fit_h),
        fit_k: order(&|l| l.fit_k),
    };
    println!("\n{name}: errors |H − H_exact|, |K − K_exact| at all vertices (max / RMS)");
    println!(
        "{:>8} {:>9} | {:>19} | {:>19} | {:>19} | {:>19}",
        "V", "h_max", "cotan H", "quadfit H", "angle-deficit K", "quadfit K"
    );
    for l in &levels {
        println!(
            "{:>8} {:>9.5} | {:>9.3e} {:>9.3e} | {:>9.3e} {:>9.3e} | {:>9.3e} {:>9.3e} | {:>9.3e} {:>9.3e}",
            l.vertices, l.h, l.cot_h.0, l.cot_h.1, l.fit_h.0, l.fit_h.1, l.cot_k.0, l.cot_k.1,
            l.fit_k.0, l.fit_k.1
        );
    }
    let o = &orders;
    println!(
        "{:>18} | {:>9.2} {:>9.2} | {:>9.2} {:>9.2} | {:>9.2} {:>9.2} | {:>9.2} {:>9.2}",
        "order",
        o.cot_h.0,
        o.cot_h.1,
        o.fit_h.0,
        o.fit_h.1,
        o.cot_k.0,
        o.cot_k.1,
        o.fit_k.0,
        o.fit_k.1
    );
    orders
}

#[test]
fn jittered_torus_cotan_h_stalls_quadfit_h_converges() {
    let o = study(
        "jittered torus (2m x m, m = 16..128)",
        &torus(),
        (1..=4).map(jittered_torus),
    );
    assert!(
        o.cot_h.0 < 0.3 && o.cot_h.1 < 0.3,
        "cotan H orders {:?}",
        o.cot_h
    );
    assert!(o.fit_h.1 >= 0.9, "quadfit H RMS order {}", o.fit_h.1);
    assert!(
        o.cot_k.0 < 0.3 && o.cot_k.1 < 0.3,
        "angle-deficit K orders {:?}",
        o.cot_k
    );
    assert!(o.fit_k.1 >= 0.9, "quadfit K RMS order {}", o.fit_k.1);
}

#[test]
fn irregular_sphere_cotan_h_stalls_quadfit_h_converges() {
    let o = study(
        "valence-irregular sphere (icosphere 3..6)",
        &sphere(),
        (3..=6).map(irregular_sphere),
    );
    assert!(
        o.cot_h.0 < 0.3 && o.cot_h.1 < 0.3,
        "cotan H orders {:?}",
        o.cot_h
    );
    assert!(o.fit_h.1 >= 0.9, "quadfit H RMS order {}", o.fit_h.1);
    assert!(
        o.cot_k.0 < 0.3 && o.cot_k.1 < 0.3,
        "angle-deficit K orders {:?}",
        o.cot_k
    );
    assert!(o.fit_k.1 >= 0.9, "quadfit K RMS order {}", o.fit_k.1);
}

#[test]
fn jittered_ellipsoid_cotan_vs_quadfit() {
    let o = study(
        "jittered ellipsoid (1, 0.8, 0.6), levels 3..6",
        &ellipsoid(),
        (3..=6).map(jittered_ellipsoid),
    );
    assert!(
        o.cot_h.0 < 0.3 && o.cot_h.1 < 0.3,
        "cotan H orders {:?}",
        o.cot_h
    );
    assert!(o.fit_h.1 >= 0.9, "quadfit H RMS order {}", o.fit_h.1);
    assert!(
        o.cot_k.0 < 0.3 && o.cot_k.1 < 0.3,
        "angle-deficit K orders {:?}",
        o.cot_k
    );
    assert!(o.fit_k.1 >= 0.9, "quadfit K RMS order {}", o.fit_k.1);
}

/// Control for the stall assertions above: on the regular (valence-6) torus grid the same
/// measurement does see cotan H converge, so "order < 0.3" is a property of the irregular families.
#[test]
fn regular_torus_control_cotan_h_converges() {
    let o = study(
        "regular torus grid (2m x m, m = 16..128)",
        &torus(),
        (1..=4).map(|l| {
            let m = 8usize << l;
            torus_grid(2 * m, m, 1.0, 0.4)
        }),
    );
    assert!(
        o.cot_h.0 >= 0.9 && o.cot_h.1 >= 0.9,
        "cotan H orders {:?}",
        o.cot_h
    );
    assert!(
        o.cot_k.0 >= 0.9 && o.cot_k.1 >= 0.9,
        "angle-deficit K orders {:?}",
        o.cot_k
    );
}
