//! The axis-aligned ellipsoid.

use super::shape_operator::{implicit_principal, Principal};
use super::Surface;
use crate::Vec3;

/// The centred, axis-aligned ellipsoid `F(x) = x²/a² + y²/b² + z²/c² = 1`.
///
/// * projection (*radial*, not closest point): `p / sqrt(F(p))`, the point of the surface on
///   the ray from the centre through `p` (the centre itself goes to `(0, 0, c)`);
/// * outward normal `n = ∇F/|∇F| ∝ (x/a², y/b², z/c²)`;
/// * with `q = x²/a⁴ + y²/b⁴ + z²/c⁴`:
///   `K = 1 / (a² b² c² q²)`,
///   `H = (x² + y² + z² − a² − b² − c²) / (2 a² b² c² q^{3/2})` (negative: outward normal);
/// * `k1, k2` and their directions from the implicit shape operator
///   `S = −P (∇²F) P / |∇F|` restricted to the tangent plane, `∇²F = 2 diag(1/a², 1/b², 1/c²)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipsoid {
    /// Semi-axis along x.
    pub a: f64,
    /// Semi-axis along y.
    pub b: f64,
    /// Semi-axis along z.
    pub c: f64,
}

impl Ellipsoid {
    /// `(1/a², 1/b², 1/c²)`, the diagonal of `½ ∇²F`.
    fn inverse_squares(&self) -> [f64; 3] {
        [self.a, self.b, self.c].map(|s| 1.0 / (s * s))
    }

    /// `½ ∇F = (x/a², y/b², z/c²)`.
    fn half_gradient(&self, p: [f64; 3]) -> Vec3 {
        let d = self.inverse_squares();
        Vec3([p[0] * d[0], p[1] * d[1], p[2] * d[2]])
    }

    /// `q = x²/a⁴ + y²/b⁴ + z²/c⁴ = |½ ∇F|²`.
    fn q(&self, p: [f64; 3]) -> f64 {
        let g = self.half_gradient(p);
        g.dot(g)
    }

    /// `a² b² c²`.
    fn axes_product_squared(&self) -> f64 {
        (self.a * self.b * self.c).powi(2)
    }

    fn principal(&self, p: [f64; 3]) -> Principal {
        let d = self.inverse_squares();
        let hessian = [
            [2.0 * d[0], 0.0, 0.0],
            [0.0, 2.0 * d[1], 0.0],
            [0.0, 0.0, 2.0 * d[2]],
        ];
        implicit_principal(self.half_gradient(p) * 2.0, hessian)
    }
}

impl Surface for Ellipsoid {
    fn project(&self, p: [f64; 3]) -> [f64; 3] {
        let level = Vec3(p).dot(self.half_gradient(p)).sqrt();
        if level > 0.0 {
            (Vec3(p) * (1.0 / level)).into()
        } else {
            [0.0, 0.0, self.c]
        }
    }

    fn normal(&self, p: [f64; 3]) -> [f64; 3] {
        self.half_gradient(p)
            .normalized()
            .unwrap_or(Vec3([0.0, 0.0, 1.0]))
            .into()
    }

    fn mean_curvature(&self, p: [f64; 3]) -> f64 {
        let r2 = Vec3(p).dot(Vec3(p));
        let axes2 = self.a * self.a + self.b * self.b + self.c * self.c;
        (r2 - axes2) / (2.0 * self.axes_product_squared() * self.q(p).powf(1.5))
    }

    fn gaussian_curvature(&self, p: [f64; 3]) -> f64 {
        1.0 / (self.axes_product_squared() * self.q(p).powi(2))
    }

    fn principal_curvatures(&self, p: [f64; 3]) -> (f64, f64) {
        let k = self.principal(p);
        (k.k1, k.k2)
    }

    fn principal_directions(&self, p: [f64; 3]) -> ([f64; 3], [f64; 3]) {
        let k = self.principal(p);
        (k.d1.into(), k.d2.into())
    }

    fn name(&self) -> &str {
        "ellipsoid"
    }
}
