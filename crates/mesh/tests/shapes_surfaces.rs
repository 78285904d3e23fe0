//! The closed-form geometry of every analytic surface against finite differences.

use quadfit_mesh::shapes::{Ellipsoid, GraphSurface, Sphere, Surface, Torus};
use quadfit_mesh::Vec3;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// Fundamental forms of the local parametrization `x(u, v) = project(p + u t1 + v t2)`
/// by central differences with step `h`.
struct FiniteDifferences {
    xu: Vec3,
    xv: Vec3,
    normal: Vec3,
    g: [f64; 3],
    b: [f64; 3],
}

impl FiniteDifferences {
    fn at(surface: &dyn Surface, p: [f64; 3], h: f64) -> Self {
        let n = Vec3(surface.normal(p));
        let helper = if n.0[0].abs() < 0.6 {
            Vec3([1.0, 0.0, 0.0])
        } else {
            Vec3([0.0, 1.0, 0.0])
        };
        let t1 = (helper - n * helper.dot(n)).normalized().unwrap();
        let t2 = n.cross(t1);
        let x = |u: f64, v: f64| Vec3(surface.project((Vec3(p) + t1 * u + t2 * v).into()));
        let x0 = x(0.0, 0.0);
        let xu = (x(h, 0.0) - x(-h, 0.0)) * (0.5 / h);
        let xv = (x(0.0, h) - x(0.0, -h)) * (0.5 / h);
        let xuu = (x(h, 0.0) + x(-h, 0.0) - x0 * 2.0) * (1.0 / (h * h));
        let xvv = (x(0.0, h) + x(0.0, -h) - x0 * 2.0) * (1.0 / (h * h));
        let xuv = (x(h, h) - x(h, -h) - x(-h, h) + x(-h, -h)) * (0.25 / (h * h));
        let normal = xu.cross(xv).normalized().unwrap();
        Self {
            xu,
            xv,
            normal,
            g: [xu.dot(xu), xu.dot(xv), xv.dot(xv)],
            b: [normal.dot(xuu), normal.dot(xuv), normal.dot(xvv)],
        }
    }

    fn mean(&self) -> f64 {
        let [g11, g12, g22] = self.g;
        let [b11, b12, b22] = self.b;
        0.5 * (g22 * b11 - 2.0 * g12 * b12 + g11 * b22) / (g11 * g22 - g12 * g12)
    }

    fn gaussian(&self) -> f64 {
        let [g11, g12, g22] = self.g;
        let [b11, b12, b22] = self.b;
        (b11 * b22 - b12 * b12) / (g11 * g22 - g12 * g12)
    }

    /// Normal curvature `II(d, d)/I(d, d)` of the tangent direction `d`.
    fn normal_curvature(&self, d: Vec3) -> f64 {
        let [g11, g12, g22] = self.g;
        let [b11, b12, b22] = self.b;
        let (r1, r2) = (self.xu.dot(d), self.xv.dot(d));
        let det = g11 * g22 - g12 * g12;
        let (a, c) = ((g22 * r1 - g12 * r2) / det, (g11 * r2 - g12 * r1) / det);
        (b11 * a * a + 2.0 * b12 * a * c + b22 * c * c)
            / (g11 * a * a + 2.0 * g12 * a * c + g22 * c * c)
    }
}

/// Every closed-form quantity at the surface point `p` against finite differences (`tol`
/// absolute, curvatures of order 1) and the algebraic identities between them.
fn check_point(surface: &dyn Surface, p: [f64; 3], tol: f64) {
    let name = surface.name();
    let q = surface.project(p);
    assert!(
        (Vec3(q) - Vec3(p)).norm() < 1e-12,
        "{name}: {p:?} not fixed by projection"
    );
    let fd = FiniteDifferences::at(surface, p, 1e-4);
    let n = Vec3(surface.normal(p));
    assert!((n.norm() - 1.0).abs() < 1e-14, "{name}: normal not unit");
    assert!(
        (n - fd.normal).norm() < tol,
        "{name} at {p:?}: normal {n:?} vs {:?}",
        fd.normal
    );

    let (h, k) = (surface.mean_curvature(p), surface.gaussian_curvature(p));
    assert!(
        (h - fd.mean()).abs() < tol,
        "{name} at {p:?}: H {h} vs fd {}",
        fd.mean()
    );
    assert!(
        (k - fd.gaussian()).abs() < tol,
        "{name} at {p:?}: K {k} vs fd {}",
        fd.gaussian()
    );

    let (k1, k2) = surface.principal_curvatures(p);
    assert!(k1 >= k2, "{name}: k1 < k2");
    assert!(h * h - k >= -1e-12, "{name}: H² − K < 0");
    assert!(
        (k1 + k2 - 2.0 * h).abs() < 1e-12,
        "{name} at {p:?}: k1 + k2 ≠ 2H"
    );
    assert!((k1 * k2 - k).abs() < 1e-12, "{name} at {p:?}: k1 k2 ≠ K");

    let (d1, d2) = surface.principal_directions(p);
    let (d1, d2) = (Vec3(d1), Vec3(d2));
    for d in [d1, d2] {
        assert!((d.norm() - 1.0).abs() < 1e-12 && d.dot(n).abs() < 1e-12);
    }
    assert!((n.cross(d1) - d2).norm() < 1e-12, "{name}: d2 ≠ n × d1");
    let (kd1, kd2) = (fd.normal_curvature(d1), fd.normal_curvature(d2));
    assert!(
        (kd1 - k1).abs() < tol,
        "{name} at {p:?}: II(d1) {kd1} vs k1 {k1}"
    );
    assert!(
        (kd2 - k2).abs() < tol,
        "{name} at {p:?}: II(d2) {kd2} vs k2 {k2}"
    );
}

/// Unit vectors spread over the sphere (a Fibonacci spiral).
fn directions(count: usize) -> Vec<Vec3> {
    (0..count)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / count as f64;
            let phi = i as f64 * PI * (3.0 - 5f64.sqrt());
            let s = (1.0 - z * z).sqrt();
            Vec3([s * phi.cos(), s * phi.sin(), z])
        })
        .collect()
}

#[test]
fn sphere_matches_finite_differences_and_sign_convention() {
    let sphere = Sphere {
        center: [0.3, -0.2, 1.0],
        radius: 1.7,
    };
    for d in directions(20) {
        let p = sphere.project((Vec3(sphere.center) + d * 5.0).into());
        check_point(&sphere, p, 1e-6);
        assert!(
            (sphere.mean_curvature(p) + 1.0 / 1.7).abs() < 1e-15,
            "H = −1/r"
        );
        assert!((sphere.gaussian_curvature(p) - 1.0 / (1.7 * 1.7)).abs() < 1e-15);
        assert!(
            Vec3(sphere.normal(p)).dot(d) > 0.999_999,
            "normal must point outward"
        );
    }
}

#[test]
fn sphere_projection_is_the_closest_point() {
    let sphere = Sphere {
        center: [1.0, 2.0, 3.0],
        radius: 0.5,
    };
    let p = [1.3, 2.4, 2.0];
    let q = Vec3(sphere.project(p));
    assert!(((q - Vec3(sphere.center)).norm() - 0.5).abs() < 1e-15);
    assert!((Vec3(p) - q).cross(Vec3(sphere.normal(q.into()))).norm() < 1e-14);
}

#[test]
fn ellipsoid_matches_finite_differences() {
    let e = Ellipsoid {
        a: 1.5,
        b: 1.0,
        c: 0.6,
    };
    for d in directions(40) {
        let p = e.project(d.into());
        check_point(&e, p, 1e-6);
        let [x, y, z] = p;
        assert!(
            (x * x / 2.25 + y * y + z * z / 0.36 - 1.0).abs() < 1e-14,
            "on the ellipsoid"
        );
        let outside = Vec3(p) + Vec3(e.normal(p)) * 1e-3;
        let [x, y, z] = outside.0;
        assert!(
            x * x / 2.25 + y * y + z * z / 0.36 > 1.0,
            "normal must point outward"
        );
        assert!(
            e.mean_curvature(p) < 0.0,
            "convex: H < 0 with outward normal"
        );
    }
}

#[test]
fn ellipsoid_vertex_curvatures() {
    let e = Ellipsoid {
        a: 2.0,
        b: 1.0,
        c: 0.5,
    };
    // At (a, 0, 0) the principal curvatures are −a/b² and −a/c².
    let (k1, k2) = e.principal_curvatures([2.0, 0.0, 0.0]);
    assert!((k1 + 2.0).abs() < 1e-14 && (k2 + 8.0).abs() < 1e-14);
    let (d1, _) = e.principal_directions([2.0, 0.0, 0.0]);
    assert!((d1[1].abs() - 1.0).abs() < 1e-14, "k1 along the y axis");
}

#[test]
fn torus_matches_finite_differences_including_negative_curvature() {
    let torus = Torus {
        major: 1.0,
        minor: 0.35,
    };
    for (u, v) in [
        (0.0, 0.0),
        (0.7, PI),
        (2.0, 0.75 * PI),
        (-1.2, FRAC_PI_4),
        (3.0, 1.1 * PI),
        (0.4, FRAC_PI_2),
    ] {
        let rho = torus.major + torus.minor * f64::cos(v);
        let p = [
            rho * f64::cos(u),
            rho * f64::sin(u),
            torus.minor * f64::sin(v),
        ];
        check_point(&torus, p, 1e-6);
        let n = Vec3(torus.normal(p));
        let expected = Vec3([v.cos() * u.cos(), v.cos() * u.sin(), v.sin()]);
        assert!((n - expected).norm() < 1e-14, "outward normal");
        let k = torus.gaussian_curvature(p);
        assert!((k - v.cos() / (torus.minor * rho)).abs() < 1e-12);
    }
    let inner = [1.0 - 0.35, 0.0, 0.0];
    assert!(
        torus.gaussian_curvature(inner) < 0.0,
        "inner equator is hyperbolic"
    );
    assert!(torus.mean_curvature(inner) < 0.0);
}

#[test]
fn graph_matches_finite_differences_with_both_curvature_signs() {
    let graph = GraphSurface::default();
    let points = [
        (FRAC_PI_4, 0.0),
        (0.0, FRAC_PI_4),
        (0.3, -0.6),
        (-0.8, 0.9),
        (0.5, 0.5),
        (-0.2, 0.1),
    ];
    let mut signs = (false, false);
    for (x, y) in points {
        let p = graph.project([x, y, 7.0]);
        assert_eq!((p[0], p[1]), (x, y), "vertical projection");
        check_point(&graph, p, 1e-6);
        assert!(graph.normal(p)[2] > 0.0, "normal on the upper side");
        let k = graph.gaussian_curvature(p);
        signs = (signs.0 || k > 0.01, signs.1 || k < -0.01);
    }
    assert_eq!(signs, (true, true), "K takes both signs");
    // The bump top: f = A, f_xx = f_yy = −Aω², gradient 0.
    let top = graph.project([FRAC_PI_4, 0.0, 0.0]);
    assert!((graph.mean_curvature(top) + 1.0).abs() < 1e-12);
}
