//! A graph surface `z = f(x, y)` over a rectangle (an open surface with boundary).

use super::shape_operator::{implicit_principal, Principal};
use super::Surface;
use crate::Vec3;

/// The "egg-crate" graph `z = f(x, y) = A sin(ωx) cos(ωy)` over `[x0, x1] × [y0, y1]`.
///
/// Not a quadric, and it has both curvature signs: `K > 0` at the bumps `(±π/2ω, 0)`,
/// `K < 0` at the saddles `(0, ±π/2ω)`.
///
/// With `f_x = Aω cos ωx cos ωy`, `f_y = −Aω sin ωx sin ωy`, `f_xx = f_yy = −ω² f`,
/// `f_xy = −Aω² cos ωx sin ωy` and `W = sqrt(1 + f_x² + f_y²)`:
///
/// * projection (*vertical*, not closest point): `(x, y, f(x, y))`;
/// * "outward" normal is the upper side: `n = (−f_x, −f_y, 1)/W`;
/// * `g = [[1 + f_x², f_x f_y], [f_x f_y, 1 + f_y²]]`, `b_ij = f_ij / W`, hence
///   `K = (f_xx f_yy − f_xy²)/W⁴` and
///   `H = ((1 + f_y²) f_xx − 2 f_x f_y f_xy + (1 + f_x²) f_yy) / (2 W³)`;
/// * `k1, k2` and their directions from the implicit shape operator of `F = z − f`
///   (`∇F = (−f_x, −f_y, 1)`, `S = P (∇²f) P / W` on the tangent plane).
///
/// The formulas hold on all of ℝ²; the rectangle only delimits [`super::graph_grid`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraphSurface {
    /// Amplitude `A`.
    pub amplitude: f64,
    /// Angular frequency `ω`.
    pub frequency: f64,
    /// Parameter interval `[x0, x1]`.
    pub x_range: [f64; 2],
    /// Parameter interval `[y0, y1]`.
    pub y_range: [f64; 2],
}

impl Default for GraphSurface {
    /// `A = 0.25`, `ω = 2` on `[−1, 1]²`: slopes up to `Aω = 0.5`, `|f_ij| ≤ Aω² = 1`; contains
    /// the bumps at `(±π/4, 0)` and the saddles at `(0, ±π/4)`.
    fn default() -> Self {
        Self {
            amplitude: 0.25,
            frequency: 2.0,
            x_range: [-1.0, 1.0],
            y_range: [-1.0, 1.0],
        }
    }
}

impl GraphSurface {
    /// Height `f(x, y) = A sin(ωx) cos(ωy)`.
    pub fn height(&self, x: f64, y: f64) -> f64 {
        self.amplitude * (self.frequency * x).sin() * (self.frequency * y).cos()
    }

    /// Gradient `(f_x, f_y)`.
    fn gradient(&self, x: f64, y: f64) -> (f64, f64) {
        let (sx, cx) = (self.frequency * x).sin_cos();
        let (sy, cy) = (self.frequency * y).sin_cos();
        let aw = self.amplitude * self.frequency;
        (aw * cx * cy, -aw * sx * sy)
    }

    /// Hessian `(f_xx, f_xy, f_yy)`.
    fn hessian(&self, x: f64, y: f64) -> (f64, f64, f64) {
        let w2 = self.frequency * self.frequency;
        let f = self.height(x, y);
        let fxy = -self.amplitude * w2 * (self.frequency * x).cos() * (self.frequency * y).sin();
        (-w2 * f, fxy, -w2 * f)
    }

    /// `W = sqrt(1 + f_x² + f_y²)` together with the gradient.
    fn area_factor(&self, x: f64, y: f64) -> (f64, f64, f64) {
        let (fx, fy) = self.gradient(x, y);
        ((1.0 + fx * fx + fy * fy).sqrt(), fx, fy)
    }

    fn principal(&self, p: [f64; 3]) -> Principal {
        let (fx, fy) = self.gradient(p[0], p[1]);
        let (fxx, fxy, fyy) = self.hessian(p[0], p[1]);
        let hessian = [[-fxx, -fxy, 0.0], [-fxy, -fyy, 0.0], [0.0, 0.0, 0.0]];
        implicit_principal(Vec3([-fx, -fy, 1.0]), hessian)
    }
}

impl Surface for GraphSurface {
    fn project(&self, p: [f64; 3]) -> [f64; 3] {
        [p[0], p[1], self.height(p[0], p[1])]
    }

    fn normal(&self, p: [f64; 3]) -> [f64; 3] {
        let (w, fx, fy) = self.area_factor(p[0], p[1]);
        [-fx / w, -fy / w, 1.0 / w]
    }

    fn mean_curvature(&self, p: [f64; 3]) -> f64 {
        let (w, fx, fy) = self.area_factor(p[0], p[1]);
        let (fxx, fxy, fyy) = self.hessian(p[0], p[1]);
        ((1.0 + fy * fy) * fxx - 2.0 * fx * fy * fxy + (1.0 + fx * fx) * fyy) / (2.0 * w.powi(3))
    }

    fn gaussian_curvature(&self, p: [f64; 3]) -> f64 {
        let (w, _, _) = self.area_factor(p[0], p[1]);
        let (fxx, fxy, fyy) = self.hessian(p[0], p[1]);
        (fxx * fyy - fxy * fxy) / w.powi(4)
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
        "graph"
    }
}
