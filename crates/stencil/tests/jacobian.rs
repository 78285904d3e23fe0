//! `MeshStencils::curvature_jacobian` against central differences of the mesh pass itself
//! (stencils refreshed on moved positions, neighbourhoods frozen): the derivative of the H and K
//! that the flows' energies are built from.

use quadfit_mesh::shapes::{icosphere, valence_irregular_sphere as irregular_sphere};
use quadfit_mesh::{Connectivity, TriMesh};
use quadfit_stencil::{
    compute_stencils_with, FitOptions, MeshStencils, RoughnessParts, RoughnessStencils,
    StencilLayout, StencilStorage,
};

/// Pseudo-random unit directions (not the normals, so tangential parts are exercised too).
fn directions(n: usize) -> Vec<[f64; 3]> {
    (0..n)
        .map(|i| {
            let t = i as f64 * 0.7548776662;
            let d = [(t * 3.1).sin(), (t * 1.7).cos(), (t * 2.3).sin() + 0.3];
            let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            d.map(|c| c / l)
        })
        .collect()
}

/// Largest |dual − central difference| over the entries of the rows of some vertices, relative
/// to the largest entry.
fn check(mesh: &TriMesh, opts: FitOptions, layout: StencilLayout) -> (f64, usize) {
    let conn = Connectivity::build(mesh).unwrap();
    let storage = StencilStorage {
        layout,
        vector_operators: false,
        scalar_operators: true,
    };
    let st = compute_stencils_with(mesh, &conn, &opts, storage);
    let d = directions(mesh.vertex_count());
    let jac = st.curvature_jacobian(mesh, &conn, &d);
    assert_eq!(jac.mean.len(), st.indices().len());
    let h = mesh.edge_lengths().iter().sum::<f64>() / mesh.edge_lengths().len() as f64;
    let eps = 1e-6 * h;
    let (mut worst, mut scale) = (0.0f64, 0.0f64);
    let mut checked = 0;
    for j in (0..mesh.vertex_count()).step_by(7) {
        let moved = |s: f64| {
            let mut p = mesh.positions().to_vec();
            for c in 0..3 {
                p[j][c] += s * d[j][c];
            }
            let mut m = mesh.clone();
            m.set_positions(p).unwrap();
            let mut s2 = st.clone();
            s2.refresh(&m, &conn).unwrap();
            (s2.mean_curvatures(), s2.gaussian_curvatures())
        };
        let (hp, kp) = moved(eps);
        let (hm, km) = moved(-eps);
        for i in 0..mesh.vertex_count() {
            let r = st.offsets()[i]..st.offsets()[i + 1];
            let Some(pos) = st.indices()[r.clone()]
                .iter()
                .position(|&x| x as usize == j)
            else {
                continue;
            };
            let e = r.start + pos;
            let fd_h = (hp[i] - hm[i]) / (2.0 * eps);
            let fd_k = (kp[i] - km[i]) / (2.0 * eps);
            worst = worst
                .max((jac.mean[e] - fd_h).abs())
                .max((jac.gaussian[e] - fd_k).abs());
            scale = scale.max(fd_h.abs()).max(fd_k.abs());
            checked += 1;
        }
    }
    assert!(checked > 100, "{checked} entries checked");
    (worst / scale, jac.finite_difference_vertices)
}

#[test]
fn dual_jacobian_matches_central_differences_adaptive_irregular() {
    let mesh = irregular_sphere(3, 5);
    for layout in [StencilLayout::CenterFirst, StencilLayout::SortedColumns] {
        let (rel, fd) = check(&mesh, FitOptions::default(), layout);
        assert!(rel < 1e-6, "relative error {rel:e} ({layout:?})");
        assert_eq!(fd, 0, "no rank-deficient fit on this mesh");
    }
}

#[test]
fn dual_jacobian_matches_central_differences_paper_scheme() {
    // The paper scheme on an irregular mesh has valence-3/4 minimum-norm fits: those rows are
    // central differences, the others dual numbers; both must match.
    let mesh = irregular_sphere(3, 9);
    let (rel, fd) = check(&mesh, FitOptions::paper(), StencilLayout::SortedColumns);
    assert!(rel < 1e-6, "relative error {rel:e}");
    assert!(fd > 0, "the paper scheme has rank-deficient fits here");
}

#[test]
fn jacobian_of_an_open_patch_matches_central_differences() {
    let full = icosphere(3, 1.0);
    // Upper cap: faces with all vertices above z = -0.2 (an open mesh with a boundary).
    let keep: Vec<[u32; 3]> = full
        .faces()
        .iter()
        .copied()
        .filter(|f| f.iter().all(|&v| full.positions()[v as usize][2] > -0.2))
        .collect();
    let mut used = vec![u32::MAX; full.vertex_count()];
    let mut pos = Vec::new();
    for f in &keep {
        for &v in f {
            if used[v as usize] == u32::MAX {
                used[v as usize] = pos.len() as u32;
                pos.push(full.positions()[v as usize]);
            }
        }
    }
    let faces = keep.iter().map(|f| f.map(|v| used[v as usize])).collect();
    let mesh = TriMesh::new(pos, faces).unwrap();
    let (rel, _) = check(&mesh, FitOptions::default(), StencilLayout::CenterFirst);
    assert!(rel < 1e-6, "relative error {rel:e}");
}

/// The cubic fits' Jacobian (dual numbers through the frame, the row weights and both solves)
/// against central differences of the mesh pass, on a valence-irregular sphere (2- and 3-ring
/// stencils; the corrected scheme's corrected and plain cubic fits) and a jittered torus.
#[test]
fn dual_jacobian_of_the_cubic_fits_matches_central_differences() {
    let torus = quadfit_mesh::shapes::Torus {
        major: 1.0,
        minor: 0.4,
    };
    let jittered = quadfit_mesh::shapes::jitter(
        &quadfit_mesh::shapes::torus_grid(24, 12, 1.0, 0.4),
        &torus,
        0.3,
        3,
    );
    for mesh in [irregular_sphere(3, 5), jittered] {
        for opts in [FitOptions::cubic(), FitOptions::corrected()] {
            let (rel, _) = check(&mesh, opts, StencilLayout::SortedColumns);
            assert!(rel < 1e-6, "relative error {rel:e} ({:?})", opts.scheme);
        }
    }
}

/// The cubic fit's derivatives (curvature Jacobian and roughness, both by the adjoint) on a mesh
/// of more than one roughness chunk (4096 vertices): the same bits in pools of one and two
/// threads.
#[test]
fn cubic_derivatives_are_bit_identical_for_one_and_two_threads() {
    use quadfit_stencil::RoughnessStencils;
    let mesh = irregular_sphere(5, 3);
    assert!(
        mesh.vertex_count() > 2 * 4096,
        "{} vertices",
        mesh.vertex_count()
    );
    let conn = Connectivity::build(&mesh).unwrap();
    let mut opts = FitOptions::cubic();
    opts.hold_cull = true;
    let run = || {
        let st = compute_stencils_with(&mesh, &conn, &opts, StencilStorage::default());
        let d = st.normals();
        let jac = st.curvature_jacobian(&mesh, &conn, &d);
        let rough = RoughnessStencils::of_stencils(&st, &conn);
        let mut rows = Vec::new();
        rough.for_each_derivative(&mesh, &d, |v, r| rows.push((v, r.clone())));
        (jac, rows)
    };
    let results: Vec<_> = [1, 2]
        .into_iter()
        .map(|threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(run)
        })
        .collect();
    assert!(results[0].1.iter().enumerate().all(|(k, (v, _))| k == *v));
    assert!(results[0].1.iter().any(|(_, r)| r.roughness > 0.0));
    assert_eq!(results[0], results[1]);
}

/// Calls `check(mesh, conn, stencils, directions, roughness)` for the cases of the one-pass
/// tests: a sphere (every vertex shares its fit) and a grid folded by 117°, with the cubic fit's
/// stencils (cull held).
fn for_each_shared_pass_case(
    check: impl Fn(&TriMesh, &Connectivity, &MeshStencils, &[[f64; 3]], &RoughnessStencils),
) {
    let folded = quadfit_mesh::shapes::folded_grid(12, 0.65 * std::f64::consts::PI);
    for mesh in [irregular_sphere(3, 5), folded] {
        let conn = Connectivity::build(&mesh).unwrap();
        let mut opts = FitOptions::cubic();
        opts.hold_cull = true;
        let st = compute_stencils_with(&mesh, &conn, &opts, StencilStorage::default());
        let d = directions(mesh.vertex_count());
        let rough = RoughnessStencils::of_stencils(&st, &conn);
        check(&mesh, &conn, &st, &d, &rough);
    }
}

/// The one-pass Jacobian and roughness derivatives equal the two separate passes bit for bit,
/// on a sphere (every vertex shares its fit) and a grid folded by 117° (stencils across the
/// crease lose their far-side points to the held cull; those vertices are computed apart).
#[test]
fn one_pass_jacobian_and_roughness_equal_the_separate_passes() {
    for_each_shared_pass_case(|mesh, conn, st, d, rough| {
        let mut apart = Vec::new();
        rough.for_each_derivative(mesh, d, |_, r| apart.push(r.clone()));
        let mut together = Vec::new();
        let mut rows = Vec::new();
        let jac = st
            .curvature_jacobian_with_roughness(
                mesh,
                conn,
                d,
                rough,
                RoughnessParts::GradientAndGaussNewton,
                |_, r, row| {
                    together.push(r.clone());
                    rows.extend_from_slice(row);
                },
            )
            .unwrap();
        assert_eq!(jac, st.curvature_jacobian(mesh, conn, d));
        assert_eq!(together, apart);
        // The visit's rows are the Jacobian's, in its stored order.
        let (mean, gaussian): (Vec<f64>, Vec<f64>) = rows.into_iter().unzip();
        assert_eq!((mean, gaussian), (jac.mean, jac.gaussian));
    });
}

/// The gradient-only pass (a step that reuses its Gauss–Newton matrix) gives the full pass's
/// Jacobian, roughness and roughness gradient bit for bit, and no blocks.
#[test]
fn the_gradient_only_pass_equals_the_full_pass_without_the_blocks() {
    for_each_shared_pass_case(|mesh, conn, st, d, rough| {
        let pass = |parts| {
            let mut out = Vec::new();
            let jac = st
                .curvature_jacobian_with_roughness(mesh, conn, d, rough, parts, |_, r, _| {
                    out.push(r.clone());
                })
                .unwrap();
            (jac, out)
        };
        let (full_jac, full) = pass(RoughnessParts::GradientAndGaussNewton);
        let (jac, gradient_only) = pass(RoughnessParts::Gradient);
        assert_eq!(jac, full_jac);
        assert!(full
            .iter()
            .any(|r| r.gauss_newton.iter().any(|&g| g != 0.0)));
        for (a, b) in gradient_only.iter().zip(&full) {
            assert!(a.gauss_newton.is_empty());
            assert_eq!(a.roughness.to_bits(), b.roughness.to_bits());
            assert_eq!(a.gradient, b.gradient);
        }
    });
}
