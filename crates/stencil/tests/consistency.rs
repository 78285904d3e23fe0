//! Consistency, exactness and invariance of the per-vertex fit (issue: stencil crate).
//!
//! Random one-rings on a smooth non-quadric surface; every identity below holds exactly for the
//! *fitted* surface, so the tolerances are rounding-level.

use proptest::prelude::*;
use quadfit_stencil::{fit_vertex, FitMethod, FitOptions, Neighborhood, VertexFit};

/// A smooth graph surface with both curvature signs around the origin.
fn surface(x: f64, y: f64) -> f64 {
    0.4 * x * x - 0.3 * x * y + 0.7 * y * y + 0.5 * x * x * x - 0.2 * x * y * y
        + 0.3 * (2.0 * y).sin() * x
}

/// A counter-clockwise ring of `n` points at radii `r` and perturbed angles around `(x0, y0)`.
fn ring_on_surface(x0: f64, y0: f64, radii: &[f64], jitter: &[f64]) -> ([f64; 3], Vec<[f64; 3]>) {
    let n = radii.len();
    let center = [x0, y0, surface(x0, y0)];
    let ring = (0..n)
        .map(|k| {
            let t = std::f64::consts::TAU * (k as f64 + 0.35 * jitter[k]) / n as f64;
            let (x, y) = (x0 + radii[k] * t.cos(), y0 + radii[k] * t.sin());
            [x, y, surface(x, y)]
        })
        .collect();
    (center, ring)
}

/// `Σ_k w[d][k] x_k[c]` for each component `d` of the per-component weights `w` (∇, ◇).
fn apply(w: &[Vec<f64>; 3], center: [f64; 3], ring: &[[f64; 3]], c: usize) -> [f64; 3] {
    std::array::from_fn(|d| scalar_apply(&w[d], center, ring)[c])
}

/// The 3-vector of the per-component weights `w` at stencil point `k`.
fn at_point(w: &[Vec<f64>; 3], k: usize) -> [f64; 3] {
    std::array::from_fn(|d| w[d][k])
}

fn scalar_apply(w: &[f64], center: [f64; 3], ring: &[[f64; 3]]) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (k, &wk) in w.iter().enumerate() {
        let x = if k == 0 { center } else { ring[k - 1] };
        for c in 0..3 {
            out[c] += wk * x[c];
        }
    }
    out
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

fn ring_strategy() -> impl Strategy<Value = (f64, f64, Vec<f64>, Vec<f64>, f64)> {
    (5usize..=10).prop_flat_map(|n| {
        (
            -0.5f64..0.5,
            -0.5f64..0.5,
            prop::collection::vec(0.5f64..1.0, n),
            prop::collection::vec(-1.0f64..1.0, n),
            0.01f64..0.2,
        )
    })
}

fn fit_random(
    x0: f64,
    y0: f64,
    radii: &[f64],
    jitter: &[f64],
    h: f64,
) -> (VertexFit, [f64; 3], Vec<[f64; 3]>) {
    let radii: Vec<f64> = radii.iter().map(|r| r * h).collect();
    let (c, ring) = ring_on_surface(x0, y0, &radii, jitter);
    let fit = fit_vertex(
        &Neighborhood::one_ring(c, &ring, true),
        &FitOptions::paper(),
    )
    .unwrap();
    (fit, c, ring)
}

proptest! {
    // A fixed seed keeps CI deterministic; change it locally to explore other cases.
    #![proptest_config(ProptestConfig {
        rng_seed: proptest::test_runner::RngSeed::Fixed(20_261_214),
        ..ProptestConfig::with_cases(200)
    })]

    /// Σ w^Δ_j x_j = 2Hn and Σ w^□_j x_j = 2Kn: parallel to n, tangential part < 1e-10 relative
    /// (plus the rounding floor 1e-14 Σ_j |w_j||x_j| of the sum itself, which matters when |Δx|
    /// is tiny against the weights); (3.7) agrees with the fundamental forms; H² − K ≥ 0; rows
    /// sum to zero.
    #[test]
    fn mean_and_gauss_curvature_normals_are_normal((x0, y0, radii, jitter, h) in ring_strategy()) {
        let (fit, c, ring) = fit_random(x0, y0, &radii, &jitter, h);
        let g = &fit.geometry.curvature;
        let n = g.normal;
        for (w, value) in [(&fit.weights.laplace, g.mean_curvature), (&fit.weights.gh, g.gaussian_curvature)] {
            let v = scalar_apply(w, c, &ring);
            let along = dot(v, n);
            let tangential = norm([v[0] - along * n[0], v[1] - along * n[1], v[2] - along * n[2]]);
            let floor: f64 = w
                .iter()
                .enumerate()
                .map(|(k, wk)| wk.abs() * norm(if k == 0 { c } else { ring[k - 1] }))
                .sum::<f64>()
                * 1e-14;
            prop_assert!(tangential <= 1e-10 * norm(v) + floor, "tangential {tangential} of {}", norm(v));
            prop_assert!((along - 2.0 * value).abs() <= 1e-10 * along.abs().max(1.0));
            let sum: f64 = w.iter().sum();
            let scale: f64 = w.iter().map(|x| x.abs()).sum();
            prop_assert!(sum.abs() <= 1e-13 * scale);
        }
        let ff = quadfit_stencil::FundamentalForms::new(&fit.geometry.derivatives).unwrap();
        prop_assert!((ff.mean_curvature() - g.mean_curvature).abs() <= 1e-9 * g.mean_curvature.abs().max(1.0));
        prop_assert!((ff.gaussian_curvature() - g.gaussian_curvature).abs() <= 1e-9 * g.gaussian_curvature.abs().max(1.0));
        let disc = g.mean_curvature.powi(2) - g.gaussian_curvature;
        prop_assert!(disc >= -1e-12 * g.mean_curvature.powi(2).max(1.0));
        let [k1, k2] = g.principal_curvatures;
        prop_assert!(k1 >= k2);
        prop_assert!(((k1 + k2) / 2.0 - g.mean_curvature).abs() <= 1e-12 * k1.abs().max(1.0));
    }

    /// ∇ applied to the coordinate functions is the tangent projector I − nnᵀ.
    #[test]
    fn gradient_of_coordinates_is_tangent_projector((x0, y0, radii, jitter, h) in ring_strategy()) {
        let (fit, c, ring) = fit_random(x0, y0, &radii, &jitter, h);
        let n = fit.geometry.curvature.normal;
        for col in 0..3 {
            let g = apply(&fit.weights.grad, c, &ring, col);
            for row in 0..3 {
                let expected = if row == col { 1.0 } else { 0.0 } - n[row] * n[col];
                prop_assert!((g[row] - expected).abs() < 1e-10, "({row},{col}) {} vs {expected}", g[row]);
            }
        }
    }

    /// The fast Cholesky path and the SVD path agree to 1e-10 relative.
    #[test]
    fn cholesky_path_agrees_with_svd((x0, y0, radii, jitter, h) in ring_strategy()) {
        let radii: Vec<f64> = radii.iter().map(|r| r * h).collect();
        let (c, ring) = ring_on_surface(x0, y0, &radii, &jitter);
        let nb = Neighborhood::one_ring(c, &ring, true);
        let fast = fit_vertex(&nb, &FitOptions::paper()).unwrap();
        let slow = fit_vertex(&nb, &FitOptions { force_svd: true, ..FitOptions::paper() }).unwrap();
        prop_assert_eq!(slow.geometry.curvature.status.method(), Some(FitMethod::Svd { rank: 6 }));
        for (a, b) in [(&fast.weights.laplace, &slow.weights.laplace), (&fast.weights.gh, &slow.weights.gh)] {
            let scale: f64 = b.iter().map(|x| x.abs()).fold(0.0, f64::max);
            for (x, y) in a.iter().zip(b.iter()) {
                prop_assert!((x - y).abs() <= 1e-10 * scale, "{x} vs {y}");
            }
        }
        prop_assert!((fast.mean_curvature - slow.mean_curvature).abs() <= 1e-10 * slow.mean_curvature.abs().max(1.0));
    }

    /// Choosing another first neighbour (θ₁ = 0) changes no H, K, Δ or □ weight beyond rounding.
    #[test]
    fn first_neighbour_choice_does_not_matter((x0, y0, radii, jitter, h) in ring_strategy(), shift in 1usize..5) {
        let (fit, c, ring) = fit_random(x0, y0, &radii, &jitter, h);
        let n = ring.len();
        let mut rotated = ring.clone();
        rotated.rotate_left(shift % n);
        let other = fit_vertex(&Neighborhood::one_ring(c, &rotated, true), &FitOptions::paper()).unwrap();
        prop_assert!((fit.mean_curvature - other.mean_curvature).abs() <= 1e-9 * fit.mean_curvature.abs().max(1.0));
        prop_assert!((fit.gaussian_curvature - other.gaussian_curvature).abs() <= 1e-9 * fit.gaussian_curvature.abs().max(1.0));
        let scale = fit.weights.laplace[0].abs();
        for k in 0..n {
            let j = (k + n - shift % n) % n; // rotated[j] == ring[k]
            prop_assert!((fit.weights.laplace[k + 1] - other.weights.laplace[j + 1]).abs() <= 1e-9 * scale);
            prop_assert!((fit.weights.gh[k + 1] - other.weights.gh[j + 1]).abs() <= 1e-9 * fit.weights.gh[0].abs().max(scale * 1e-3));
        }
    }

    /// Rigid motions change no weight beyond rounding; scaling by s scales Δ, □ weights by 1/s²
    /// and ∇ weights by 1/s.
    #[test]
    fn rigid_motion_and_scaling((x0, y0, radii, jitter, h) in ring_strategy(), angle in 0.0f64..6.0, s in 0.1f64..10.0) {
        let (fit, c, ring) = fit_random(x0, y0, &radii, &jitter, h);
        let (ca, sa) = (angle.cos(), angle.sin());
        // Rotation about the axis (1, 1, 1)/√3 by `angle`, then a translation.
        let axis = [1.0 / 3f64.sqrt(); 3];
        let rot = |p: [f64; 3]| {
            let d = dot(axis, p);
            let cr = [axis[1] * p[2] - axis[2] * p[1], axis[2] * p[0] - axis[0] * p[2], axis[0] * p[1] - axis[1] * p[0]];
            [0, 1, 2].map(|i| p[i] * ca + cr[i] * sa + axis[i] * d * (1.0 - ca) + [3.0, -2.0, 0.5][i])
        };
        let moved = fit_vertex(&Neighborhood::one_ring(rot(c), &ring.iter().map(|&p| rot(p)).collect::<Vec<_>>(), true), &FitOptions::paper()).unwrap();
        let scaled = fit_vertex(&Neighborhood::one_ring(c.map(|x| x * s), &ring.iter().map(|p| p.map(|x| x * s)).collect::<Vec<_>>(), true), &FitOptions::paper()).unwrap();
        let scale = fit.weights.laplace[0].abs();
        for k in 0..=ring.len() {
            prop_assert!((fit.weights.laplace[k] - moved.weights.laplace[k]).abs() <= 1e-8 * scale);
            prop_assert!((fit.weights.laplace[k] - s * s * scaled.weights.laplace[k]).abs() <= 1e-9 * scale);
            let gs = norm(at_point(&fit.weights.grad, k));
            let scaled_gs = norm(at_point(&scaled.weights.grad, k));
            prop_assert!((gs - s * scaled_gs).abs() <= 1e-9 * norm(at_point(&fit.weights.grad, 0)));
        }
        prop_assert!((fit.mean_curvature - moved.mean_curvature).abs() <= 1e-8 * fit.mean_curvature.abs().max(1.0));
        prop_assert!((fit.mean_curvature - s * scaled.mean_curvature).abs() <= 1e-9 * fit.mean_curvature.abs().max(1.0));
    }
}

/// On a planar interior one-ring, Δ of any quadratic polynomial and ∇ of any linear function
/// are exact.
#[test]
fn planar_ring_is_exact_for_quadratics() {
    let radii = [1.0, 0.7, 1.3, 0.9, 1.1, 0.8, 1.2];
    let jitter = [0.3, -0.5, 0.2, 0.9, -0.1, 0.4, -0.7];
    let c = [0.2, -0.1, 0.0];
    let ring: Vec<[f64; 3]> = (0..7)
        .map(|k| {
            let t = std::f64::consts::TAU * (k as f64 + 0.35 * jitter[k]) / 7.0;
            [
                c[0] + 0.1 * radii[k] * t.cos(),
                c[1] + 0.1 * radii[k] * t.sin(),
                0.0,
            ]
        })
        .collect();
    let fit = fit_vertex(
        &Neighborhood::one_ring(c, &ring, true),
        &FitOptions::paper(),
    )
    .unwrap();
    let (a, b, cc, d, e, f) = (0.3, -1.2, 2.0, 1.7, -0.6, 0.9);
    let poly = |p: [f64; 3]| {
        a + b * p[0] + cc * p[1] + d * p[0] * p[0] + e * p[0] * p[1] + f * p[1] * p[1]
    };
    let values: Vec<f64> = std::iter::once(c)
        .chain(ring.iter().copied())
        .map(poly)
        .collect();
    let lap: f64 = fit
        .weights
        .laplace
        .iter()
        .zip(&values)
        .map(|(w, v)| w * v)
        .sum();
    assert!((lap - 2.0 * (d + f)).abs() < 1e-9, "Δ = {lap}");
    let lin = |p: [f64; 3]| 0.5 + 2.0 * p[0] - 3.0 * p[1];
    let points: Vec<[f64; 3]> = std::iter::once(c).chain(ring.iter().copied()).collect();
    let grad: [f64; 3] = std::array::from_fn(|i| {
        let w = &fit.weights.grad[i];
        w.iter().zip(&points).map(|(w, &p)| w * lin(p)).sum()
    });
    assert!(
        (grad[0] - 2.0).abs() < 1e-11 && (grad[1] + 3.0).abs() < 1e-11 && grad[2].abs() < 1e-11,
        "{grad:?}"
    );
    assert!(fit.gaussian_curvature.abs() < 1e-12 && fit.mean_curvature.abs() < 1e-12);
}

/// The sign convention of `docs/design.md` §2: a sphere of radius r with an outward (counter-clockwise)
/// ring has H = −1/r (to fitting accuracy) and K = 1/r².
#[test]
fn sphere_sign_convention() {
    let r = 2.0;
    let h = 0.05;
    let n = 6;
    // Centre at the north pole; ring counter-clockwise seen from outside (+z).
    let ring: Vec<[f64; 3]> = (0..n)
        .map(|k| {
            let t = std::f64::consts::TAU * k as f64 / n as f64;
            let polar: f64 = h / r;
            [
                r * polar.sin() * t.cos(),
                r * polar.sin() * t.sin(),
                r * polar.cos(),
            ]
        })
        .collect();
    let fit = fit_vertex(
        &Neighborhood::one_ring([0.0, 0.0, r], &ring, true),
        &FitOptions::paper(),
    )
    .unwrap();
    assert!(fit.geometry.curvature.normal[2] > 0.999);
    assert!(
        (fit.mean_curvature + 1.0 / r).abs() < 1e-3,
        "H = {}",
        fit.mean_curvature
    );
    assert!((fit.gaussian_curvature - 1.0 / (r * r)).abs() < 1e-3);
}
