//! Convergence orders of the quadratic-fitting operators (Corollary 4.2, Remark 4.2), fitted as
//! the slope of log(error) against log(h) over four refinement levels, for max and RMS errors.
//!
//! Default levels: five per series, icospheres with 642–163842 vertices and tori from 32×16 to
//! 512×256 (a few seconds in release mode); `cargo test --release --test convergence --
//! --ignored` runs one level finer. Bounds are the paper's orders with the margin measured here
//! (see each test); the max error of second-order quantities converges more slowly than the RMS
//! error on random meshes, where finer levels keep producing worse-shaped one-rings.

use quadfit::convergence::{Family, Series, Shape, QUANTITIES};
use quadfit::stencil::FitOptions;

const NORMAL: usize = 0;
const GRAD: usize = 1;
const LAPLACE: usize = 2;
const GH: usize = 3;
const H: usize = 4;
const K: usize = 5;

/// Errors that are rounding-level at every level (e.g. the normal on an exact sphere) have no
/// meaningful order; they pass as exact.
fn exact(series: &Series, q: usize) -> bool {
    series.levels.iter().all(|l| l.errors[q].max < 1e-12)
}

fn assert_orders(series: &Series, q: usize, min_max: f64, min_rms: f64) {
    if exact(series, q) {
        return;
    }
    let (max, rms) = series.order(q);
    let name = format!(
        "{} {} {}",
        series.shape.name(),
        series.family.name(),
        QUANTITIES[q]
    );
    assert!(
        max >= min_max,
        "{name}: max-error order {max:.2} < {min_max}"
    );
    assert!(
        rms >= min_rms,
        "{name}: RMS-error order {rms:.2} < {min_rms}"
    );
}

fn run(shape: Shape, family: Family, opts: &FitOptions, finer: bool) -> Series {
    Series::run(shape, family, &shape.study_levels(finer), opts)
}

fn jittered(finer: bool) {
    for shape in Shape::ALL {
        let s = run(shape, Family::Jittered, &FitOptions::default(), finer);
        for q in [NORMAL, GRAD] {
            assert_orders(&s, q, 1.8, 1.8);
        }
        // Second-order quantities: order 1. Measured: max 0.85–0.95, RMS 1.03–1.08 (H and K
        // on the sphere: 2, every quadric fit of a sphere is O(h²)).
        for q in [LAPLACE, GH, H, K] {
            assert_orders(&s, q, 0.8, 0.95);
        }
    }
}

#[test]
fn jittered_meshes_first_order_quadratic_second_order_linear() {
    jittered(false);
}

#[test]
#[ignore = "finer levels: cargo test --release --test convergence -- --ignored"]
fn jittered_meshes_finer_levels() {
    jittered(true);
}

/// Remark 4.2: on the symmetric valence-6 torus grid H and K super-converge (order 2).
#[test]
fn regular_torus_grid_super_converges() {
    let s = run(Shape::Torus, Family::Regular, &FitOptions::default(), false);
    for q in [NORMAL, GRAD, LAPLACE, GH, H, K] {
        assert_orders(&s, q, 1.8, 1.8);
    }
    // The adaptive scheme keeps the paper's one-ring fit on regular grids.
    assert!(s.levels.iter().all(|l| l.extended == 0));
}

fn irregular(finer: bool) {
    for shape in Shape::ALL {
        let s = run(shape, Family::Irregular, &FitOptions::default(), finer);
        for q in [NORMAL, GRAD] {
            assert_orders(&s, q, 1.7, 1.8);
        }
        // Measured: max 0.85–2.0, RMS 1.06–2.1 (default and finer levels).
        for q in [H, K] {
            assert_orders(&s, q, 0.8, 0.95);
        }
    }
}

/// Valence-irregular meshes (valences 3–9+): with the default adaptive scheme H and K converge
/// at order 1 in max and RMS error.
#[test]
fn irregular_meshes_converge_with_the_default_scheme() {
    irregular(false);
}

#[test]
#[ignore = "finer levels: cargo test --release --test convergence -- --ignored"]
fn irregular_meshes_finer_levels() {
    irregular(true);
}

/// The paper's one-ring scheme stalls on valence-irregular meshes (valence-3/4 fits are
/// underdetermined): its H error does not converge, which is why the default is adaptive.
#[test]
fn paper_scheme_stalls_on_irregular_meshes() {
    for shape in Shape::ALL {
        let paper = run(shape, Family::Irregular, &FitOptions::paper(), false);
        let adaptive = run(shape, Family::Irregular, &FitOptions::default(), false);
        let (pmax, prms) = paper.order(H);
        assert!(
            pmax < 0.5 && prms < 0.5,
            "{}: paper order {pmax:.2}/{prms:.2}",
            shape.name()
        );
        let (last_p, last_a) = (
            paper.levels.last().unwrap(),
            adaptive.levels.last().unwrap(),
        );
        assert!(last_a.errors[H].rms * 3.0 < last_p.errors[H].rms);
        assert!(last_a.errors[H].max * 3.0 < last_p.errors[H].max);
    }
}

/// Principal curvatures and directions against the exact ones on the jittered torus (no
/// umbilics: k2 = −1/r = −2.5 while k1 ∈ [−0.71, 1.67]). Directions are compared up to sign
/// by `|d_fit × d_exact|` (the sine of the angle). Measured: k1, k2 max-error order 0.89;
/// direction order 0.94 (max), 1.05 (RMS); worst direction error 0.020 at 512×256.
#[test]
fn principal_curvatures_and_directions_converge_on_the_torus() {
    use quadfit::convergence::{fitted_order, study_mesh};
    use quadfit::mesh::Connectivity;
    use quadfit::stencil::compute_stencils;
    let shape = Shape::Torus;
    let surface = shape.surface();
    let (mut h, mut k_err, mut d_err) = (Vec::new(), Vec::new(), Vec::new());
    for level in shape.study_levels(false) {
        let mesh = study_mesh(shape, Family::Jittered, level, 1000 + level as u64);
        let conn = Connectivity::build(&mesh).unwrap();
        let st = compute_stencils(&mesh, &conn, &FitOptions::default());
        let (mut kmax, mut dmax, mut dsum) = (0.0f64, 0.0f64, 0.0);
        for (v, info) in st.vertices().iter().enumerate() {
            let p = mesh.position(v);
            let (k1, k2) = surface.principal_curvatures(p);
            let [f1, f2] = info.principal_curvatures;
            kmax = kmax.max((f1 - k1).abs()).max((f2 - k2).abs());
            let (e1, _) = surface.principal_directions(p);
            let d = info.principal_directions[0];
            let cross = [
                d[1] * e1[2] - d[2] * e1[1],
                d[2] * e1[0] - d[0] * e1[2],
                d[0] * e1[1] - d[1] * e1[0],
            ];
            let sine = (cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2]).sqrt();
            dmax = dmax.max(sine);
            dsum += sine * sine;
        }
        h.push(quadfit::mesh::shapes::edge_length_stats(&mesh).2);
        k_err.push(kmax);
        d_err.push((dmax, (dsum / mesh.vertex_count() as f64).sqrt()));
    }
    let k_order = fitted_order(&h, &k_err);
    let d_max_order = fitted_order(&h, &d_err.iter().map(|e| e.0).collect::<Vec<_>>());
    let d_rms_order = fitted_order(&h, &d_err.iter().map(|e| e.1).collect::<Vec<_>>());
    assert!(k_order >= 0.8, "k1/k2 max-error order {k_order:.2}");
    assert!(
        d_max_order >= 0.8,
        "direction max-error order {d_max_order:.2}"
    );
    assert!(
        d_rms_order >= 0.95,
        "direction RMS-error order {d_rms_order:.2}"
    );
    assert!(
        d_err.last().unwrap().0 < 0.2,
        "worst direction error {:?}",
        d_err.last()
    );
}

/// The point of the project: where quadfit's H and K converge, the cotangent mean curvature and
/// the angle-deficit Gaussian curvature do not (order < 0.3), on the jittered torus and the
/// valence-irregular sphere (and ellipsoid). On the regular torus grid they do converge, so the
/// check can fail.
#[test]
fn cotangent_and_angle_deficit_do_not_converge_on_irregular_meshes() {
    const COTAN_H: usize = 6;
    const DEFICIT_K: usize = 7;
    for (shape, family) in [
        (Shape::Torus, Family::Jittered),
        (Shape::Sphere, Family::Irregular),
        (Shape::Ellipsoid, Family::Irregular),
    ] {
        let s = run(shape, family, &FitOptions::default(), false);
        for q in [COTAN_H, DEFICIT_K] {
            let (max, rms) = s.order(q);
            assert!(
                max < 0.3 && rms < 0.3,
                "{} {} {}: {max:.2}/{rms:.2}",
                shape.name(),
                family.name(),
                QUANTITIES[q]
            );
        }
        for q in [H, K] {
            assert!(s.order(q).1 >= 0.95);
        }
    }
    let regular = run(Shape::Torus, Family::Regular, &FitOptions::default(), false);
    assert!(regular.order(COTAN_H).1 >= 0.9 && regular.order(DEFICIT_K).1 >= 0.9);
}

/// The cubic scheme (`Scheme::Cubic`): second order for H and K on every family, including the
/// jittered and valence-irregular ones where the quadratic schemes are first order. Measured
/// (default levels): H, K max 1.96–2.08, RMS 2.00–2.11; the normal and ∇f 2.88–4.0 (max and RMS);
/// Δf 1.93–2.12. About 16 s in release mode on 2 cores.
#[test]
fn cubic_scheme_is_second_order_on_every_family() {
    for shape in Shape::ALL {
        for family in Family::ALL {
            let s = run(shape, family, &FitOptions::cubic(), false);
            for q in [H, K] {
                assert_orders(&s, q, 1.5, 1.8);
            }
            for q in [LAPLACE, GH] {
                assert_orders(&s, q, 1.5, 1.8);
            }
            for q in [NORMAL, GRAD] {
                assert_orders(&s, q, 2.5, 2.5);
            }
            // Only the valence-irregular meshes have vertices whose 2-ring is too small.
            let grown: usize = s.levels.iter().map(|l| l.three_ring).sum();
            assert_eq!(grown > 0, family == Family::Irregular, "{grown}");
        }
    }
}

/// The corrected scheme (`Scheme::Corrected`): second order for H and K on every family like
/// the cubic scheme, with a smaller error (second-finest level) than the cubic scheme on every
/// family, and than the adaptive scheme everywhere but the regular torus grid, whose symmetric
/// one-ring already cancels the cubic leak and where the normalized-angle parameters of the
/// adaptive scheme's one-ring fit do better than tangent projection. Measured (default levels):
/// H, K max 1.76–2.05, RMS 2.00–2.18; Δf, □f max 1.51–2.03; the normal and ∇f 2.60–4.06.
/// H RMS at the finest level (`cargo run --release --example convergence`) over the cubic
/// scheme's: 0.29–0.44; over the adaptive's: 0.99 on
/// the regular sphere (the same one-ring fit but for the parameters), 0.03–0.64 elsewhere,
/// regular torus 1.5.
#[test]
fn corrected_scheme_is_second_order_and_below_both_others() {
    for shape in Shape::ALL {
        for family in Family::ALL {
            let s = run(shape, family, &FitOptions::corrected(), false);
            for q in [H, K] {
                assert_orders(&s, q, 1.5, 1.8);
            }
            for q in [LAPLACE, GH] {
                assert_orders(&s, q, 1.4, 1.8);
            }
            for q in [NORMAL, GRAD] {
                assert_orders(&s, q, 2.5, 2.5);
            }
            // The comparison at the second-finest level (about 41k vertices) keeps the test's
            // time down: the other schemes are fitted there only.
            let level = shape.study_levels(false)[3];
            let h_rms = |s: &Series| s.levels[0].errors[H].rms;
            let other = |o: FitOptions| h_rms(&Series::run(shape, family, &[level], &o));
            let (cubic, adaptive) = (other(FitOptions::cubic()), other(FitOptions::default()));
            let corrected = s.levels[3].errors[H].rms;
            let name = format!("{} {}", shape.name(), family.name());
            assert!(
                corrected < 0.7 * cubic,
                "{name}: {corrected} vs cubic {cubic}"
            );
            let bound = match (shape, family) {
                (Shape::Torus, Family::Regular) => 1.7,
                (_, Family::Regular) => 1.0,
                _ => 0.8,
            };
            assert!(
                corrected < bound * adaptive,
                "{name}: {corrected} vs adaptive {adaptive}"
            );
        }
    }
}
