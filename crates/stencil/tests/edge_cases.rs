//! Numerical edge cases of the mesh pass: low valence, needle and cap triangles, nearly
//! coincident neighbours, flat regions and single-face boundary corners. Every case must give
//! finite weights and curvatures; the documented accuracy of each case is asserted.
//!
//! Most cases are a *fan patch* on the quadric `z = (a x² + b y²)/2` (at the origin
//! `H = (a + b)/2`, `K = ab` with the upward normal): a centre vertex at the origin, a ring of
//! neighbours at given angles and radii, and an outer ring at twice the radius joined to it by
//! a strip of triangles, so that the centre has a 2-ring for the adaptive scheme's fallback.

use quadfit_mesh::{Connectivity, TriMesh};
use quadfit_stencil::{
    compute_stencils, fit_vertex, FitOptions, MeshStencils, Neighborhood, VertexStatus,
};

const H: f64 = 0.1;

fn height(a: f64, b: f64, x: f64, y: f64) -> f64 {
    0.5 * (a * x * x + b * y * y)
}

/// Centre 0, ring `1..=m` at `(angle°, radius·H)` (angles increasing), outer ring `m+1..=2m`
/// at twice the radius and the mid-angles (so that the 2-ring's points lie on other rays).
fn fan_patch(ring: &[(f64, f64)], a: f64, b: f64) -> TriMesh {
    let m = ring.len() as u32;
    let lift = |x: f64, y: f64| [x, y, height(a, b, x, y)];
    let mut v = vec![lift(0.0, 0.0)];
    for &(deg, r) in ring {
        let t = deg.to_radians();
        v.push(lift(r * H * t.cos(), r * H * t.sin()));
    }
    for (k, &(deg, r)) in ring.iter().enumerate() {
        let (next, _) = ring[(k + 1) % ring.len()];
        let next = if next <= deg { next + 360.0 } else { next };
        let t = (0.5 * (deg + next)).to_radians();
        v.push(lift(2.0 * r * H * t.cos(), 2.0 * r * H * t.sin()));
    }
    let mut f = Vec::new();
    for k in 0..m {
        let (r0, r1) = (1 + k, 1 + (k + 1) % m);
        let (o0, o1) = (r0 + m, r1 + m);
        f.push([0, r0, r1]);
        f.push([r0, o0, r1]);
        f.push([r1, o0, o1]);
    }
    TriMesh::new(v, f).expect("valid fan patch")
}

fn regular_ring(m: usize) -> Vec<(f64, f64)> {
    (0..m).map(|k| (360.0 * k as f64 / m as f64, 1.0)).collect()
}

fn stencils(mesh: &TriMesh, opts: &FitOptions) -> MeshStencils {
    let conn = Connectivity::build(mesh).expect("manifold");
    compute_stencils(mesh, &conn, opts)
}

/// Every weight, normal and curvature of the pass is finite; normals are unit or zero.
fn assert_all_finite(st: &MeshStencils) {
    assert!(st.laplace_weights().iter().all(|w| w.is_finite()));
    assert!(st.gh_weights().iter().all(|w| w.is_finite()));
    for c in 0..3 {
        assert!(st.grad_weights(c).iter().all(|w| w.is_finite()));
        assert!(st.diamond_weights(c).iter().all(|w| w.is_finite()));
    }
    for (i, v) in st.vertices().iter().enumerate() {
        let values = [v.mean_curvature, v.gaussian_curvature]
            .into_iter()
            .chain(v.principal_curvatures)
            .chain(v.normal)
            .chain(v.principal_directions.into_iter().flatten());
        assert!(values.into_iter().all(f64::is_finite), "vertex {i}: {v:?}");
        let n2: f64 = v.normal.iter().map(|x| x * x).sum();
        assert!(
            (n2 - 1.0).abs() < 1e-12 || n2 == 0.0,
            "vertex {i}: |n|² = {n2}"
        );
    }
}

/// `(H·n_z, K)` at the centre vertex (H's sign follows the normal).
fn centre(st: &MeshStencils) -> (f64, f64, VertexStatus) {
    let c = st.vertices()[0];
    (
        c.mean_curvature * c.normal[2].signum(),
        c.gaussian_curvature,
        c.status,
    )
}

/// Valence 3 and 4: the one-ring has fewer than six points. The paper scheme returns the
/// minimum-norm fit (finite, flagged rank deficient, not accurate); the adaptive scheme adds the
/// 2-ring, whose tangent-projection fit reproduces a quadric exactly where the face normal is
/// the true normal (symmetric rings): H and K to rounding.
#[test]
fn valence_three_and_four_are_finite_and_adaptive_is_exact() {
    for (m, a, b) in [(3, 0.8, 0.8), (4, 0.8, -0.3)] {
        let mesh = fan_patch(&regular_ring(m), a, b);
        let paper = stencils(&mesh, &FitOptions::paper());
        assert_all_finite(&paper);
        let (_, _, status) = centre(&paper);
        assert!(status.is_rank_deficient(), "valence {m}: {status:?}");

        let adaptive = stencils(&mesh, &FitOptions::default());
        assert_all_finite(&adaptive);
        let (h, k, status) = centre(&adaptive);
        assert!(
            matches!(status, VertexStatus::Extended { extra, .. } if extra == m as u32),
            "valence {m}: {status:?}"
        );
        assert!(!status.is_rank_deficient());
        assert!((h - (a + b) / 2.0).abs() < 1e-9, "valence {m}: H = {h}");
        assert!((k - a * b).abs() < 1e-9, "valence {m}: K = {k}");
    }
}

/// Needle triangles (an angle below 0.1° at the centre) and cap triangles (an angle above
/// 179.9° at the centre, along the flat direction of `z = a x²/2` so that it is one in 3D too):
/// finite everywhere, and the adaptive centre H and K stay within 0.5% of the curvature scale
/// `a` (the adaptive scheme's condition test extends such rings to the 2-ring).
#[test]
fn needle_and_cap_triangles_stay_finite_and_accurate() {
    let mut needle = regular_ring(6);
    needle.insert(2, (60.02, 1.0));
    let cap = vec![(30.0, 1.0), (90.0, 1.0), (269.95, 1.0), (330.0, 1.0)];
    for (name, ring, a, b) in [("needle", needle, 0.8, 0.4), ("cap", cap, 0.8, 0.0)] {
        let mesh = fan_patch(&ring, a, b);
        let angles = min_max_angles(&mesh);
        match name {
            "needle" => assert!(angles.0 < 0.1, "{name}: {angles:?}"),
            _ => assert!(angles.1 > 179.9, "{name}: {angles:?}"),
        }
        for opts in [FitOptions::paper(), FitOptions::default()] {
            assert_all_finite(&stencils(&mesh, &opts));
        }
        let (h, k, _) = centre(&stencils(&mesh, &FitOptions::default()));
        assert!((h - (a + b) / 2.0).abs() < 0.005 * a, "{name}: H = {h}");
        assert!((k - a * b).abs() < 0.005 * a * a, "{name}: K = {k}");
    }
}

/// Two neighbours 1e-9 h apart (a sliver of area ~1e-11 h²): finite, and the adaptive centre
/// H and K within 0.5%.
#[test]
fn nearly_coincident_neighbours_stay_finite() {
    let (a, b) = (0.8, 0.4);
    let mut ring = regular_ring(6);
    ring.insert(2, (60.0 + 1e-9_f64.to_degrees(), 1.0));
    let mesh = fan_patch(&ring, a, b);
    for opts in [FitOptions::paper(), FitOptions::default()] {
        assert_all_finite(&stencils(&mesh, &opts));
    }
    let (h, k, _) = centre(&stencils(&mesh, &FitOptions::default()));
    assert!((h - (a + b) / 2.0).abs() < 0.005 * (a + b) / 2.0, "H = {h}");
    assert!((k - a * b).abs() < 0.005 * a * b, "K = {k}");
}

/// A planar region, however irregular: `H = K = 0` exactly (every height is exactly zero in
/// the plane `z = 0`, and every second-derivative coefficient is a weighted sum of heights),
/// for interior and boundary vertices and both schemes; a tilted plane gives rounding only.
#[test]
fn flat_regions_have_exactly_zero_curvature() {
    let ring = [
        (0.0, 1.0),
        (50.0, 0.7),
        (101.0, 1.3),
        (170.0, 0.9),
        (200.0, 1.1),
        (260.0, 0.6),
        (320.0, 1.2),
    ];
    let flat = fan_patch(&ring, 0.0, 0.0);
    let (s, c) = (0.3_f64.sin(), 0.3_f64.cos());
    let tilted = TriMesh::new(
        flat.positions()
            .iter()
            .map(|p| [p[0], c * p[1] - s * p[2], s * p[1] + c * p[2]])
            .collect(),
        flat.faces().to_vec(),
    )
    .unwrap();
    for opts in [FitOptions::paper(), FitOptions::default()] {
        let st = stencils(&flat, &opts);
        assert_all_finite(&st);
        for v in st.vertices() {
            assert_eq!(v.mean_curvature, 0.0, "{v:?}");
            assert_eq!(v.gaussian_curvature, 0.0, "{v:?}");
            assert_eq!(v.principal_curvatures, [0.0, 0.0], "{v:?}");
        }
        let st = stencils(&tilted, &opts);
        assert_all_finite(&st);
        for v in st.vertices() {
            assert!(v.mean_curvature.abs() < 1e-10, "{v:?}");
            assert!(v.gaussian_curvature.abs() < 1e-10, "{v:?}");
        }
    }
}

/// A boundary corner that belongs to a single face (the corners of a grid patch whose diagonal
/// avoids them, and the vertices of a lone triangle): finite, with the face normal (up to the
/// fit's tilt) as normal.
#[test]
fn single_face_corners_are_finite() {
    let (a, b) = (0.8, 0.4);
    let n = 6;
    let idx = |i: usize, j: usize| (i * (n + 1) + j) as u32;
    let mut v = Vec::new();
    for i in 0..=n {
        for j in 0..=n {
            let (x, y) = (i as f64 * H, j as f64 * H);
            v.push([x, y, height(a, b, x, y)]);
        }
    }
    let mut f = Vec::new();
    for i in 0..n {
        for j in 0..n {
            f.push([idx(i, j), idx(i + 1, j), idx(i + 1, j + 1)]);
            f.push([idx(i, j), idx(i + 1, j + 1), idx(i, j + 1)]);
        }
    }
    let grid = TriMesh::new(v, f).unwrap();
    let single_face_corners = [idx(n, 0), idx(0, n)];
    let lone = TriMesh::new(
        vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        vec![[0, 1, 2]],
    )
    .unwrap();
    for opts in [FitOptions::paper(), FitOptions::default()] {
        let st = stencils(&grid, &opts);
        assert_all_finite(&st);
        for c in single_face_corners {
            let v = st.vertices()[c as usize];
            assert!(v.status.is_fitted(), "{v:?}");
            assert!(v.normal[2] > 0.9, "corner {c}: {v:?}");
        }
        let st = stencils(&lone, &opts);
        assert_all_finite(&st);
        for v in st.vertices() {
            assert!(v.normal[2].abs() > 1.0 - 1e-15, "{v:?}");
            assert_eq!(v.mean_curvature, 0.0);
            assert_eq!(v.gaussian_curvature, 0.0);
        }
    }
}

/// Smallest and largest interior angle of the mesh, in degrees.
fn min_max_angles(mesh: &TriMesh) -> (f64, f64) {
    let p = mesh.positions();
    let mut lo = f64::INFINITY;
    let mut hi = 0.0_f64;
    for f in mesh.faces() {
        for k in 0..3 {
            let o = p[f[k] as usize];
            let u = p[f[(k + 1) % 3] as usize];
            let w = p[f[(k + 2) % 3] as usize];
            let d1 = [0, 1, 2].map(|c| u[c] - o[c]);
            let d2 = [0, 1, 2].map(|c| w[c] - o[c]);
            let dot: f64 = (0..3).map(|c| d1[c] * d2[c]).sum();
            let n1 = d1.iter().map(|x| x * x).sum::<f64>().sqrt();
            let n2 = d2.iter().map(|x| x * x).sum::<f64>().sqrt();
            let angle = (dot / (n1 * n2)).clamp(-1.0, 1.0).acos().to_degrees();
            lo = lo.min(angle);
            hi = hi.max(angle);
        }
    }
    (lo, hi)
}

/// One result type for one vertex: `fit_vertex` on the centre's one-ring (in the mesh pass's
/// ring order) gives, as its `geometry.curvature`, exactly the mesh pass's record of the
/// centre (normal, curvatures, directions and status), for a full-rank and a rank-deficient
/// one-ring.
#[test]
fn a_single_fit_gives_the_mesh_pass_s_record_of_the_vertex() {
    for m in [6, 4] {
        let mesh = fan_patch(&regular_ring(m), 0.8, -0.3);
        let conn = Connectivity::build(&mesh).unwrap();
        let p = mesh.positions();
        let ring: Vec<[f64; 3]> = conn
            .one_ring(0)
            .neighbors()
            .iter()
            .map(|&j| p[j as usize])
            .collect();
        let nb = Neighborhood::one_ring(p[0], &ring, conn.one_ring(0).is_closed());
        let opts = FitOptions::paper();
        let single = fit_vertex(&nb, &opts).unwrap().geometry.curvature;
        let pass = stencils(&mesh, &opts).vertices()[0];
        assert_eq!(single, pass, "valence {m}");
        let VertexStatus::OneRing { method } = single.status else {
            panic!("valence {m}: {:?}", single.status);
        };
        assert_eq!(method.is_full_rank(), m == 6, "valence {m}: {method:?}");
    }
}
