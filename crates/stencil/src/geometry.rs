//! Differential geometry of the fitted surface at the origin of the parameter plane (section 2).

use quadfit_mesh::Vec3;

/// First and second partial derivatives of the fitted surface `x(u, v)` at `(0, 0)` (eq. (3.2)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Derivatives {
    /// `x_u`.
    pub xu: [f64; 3],
    /// `x_v`.
    pub xv: [f64; 3],
    /// `x_uu`.
    pub xuu: [f64; 3],
    /// `x_uv`.
    pub xuv: [f64; 3],
    /// `x_vv`.
    pub xvv: [f64; 3],
}

impl Derivatives {
    /// The derivatives from the scaled coefficient rows `[h x_u, h x_v, h² x_uu, h² x_uv,
    /// h² x_vv]` of a fit (Remark 3.1's column scaling), `row(i)` being row `i`.
    pub(crate) fn from_scaled_rows(row: impl Fn(usize) -> [f64; 3], inv_h: f64) -> Self {
        let scaled = |i: usize, s: f64| row(i).map(|x| x * s);
        let h2 = inv_h * inv_h;
        Self {
            xu: scaled(0, inv_h),
            xv: scaled(1, inv_h),
            xuu: scaled(2, h2),
            xuv: scaled(3, h2),
            xvv: scaled(4, h2),
        }
    }
}

/// Fundamental forms of the fitted surface at the origin and the quantities built from them.
///
/// `g_αβ = ⟨x_α, x_β⟩`, `g = det[g_αβ]`, `b_αβ = ⟨n, x_αβ⟩` with `n = x_u × x_v / |x_u × x_v|`, and the
/// Christoffel-type products `g_αβδ = ⟨x_α, x_βδ⟩` that enter the first-order parts of Δ and □
/// (section 2; the paper prints `x_{u u^β u^δ}` where the second derivative `x_{u^β u^δ}` is meant).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FundamentalForms {
    /// `[g11, g12, g22]`.
    pub g: [f64; 3],
    /// `det[g_αβ] = g11 g22 − g12²`.
    pub det_g: f64,
    /// `[b11, b12, b22]`.
    pub b: [f64; 3],
    /// Unit normal `x_u × x_v / |x_u × x_v|`.
    pub normal: [f64; 3],
    /// `[g111, g112, g122, g211, g212, g222]` with `g_αβδ = ⟨x_α, x_βδ⟩`.
    pub christoffel: [f64; 6],
}

impl FundamentalForms {
    /// The fundamental forms of `d`, or `None` when `x_u × x_v` vanishes (no tangent plane).
    pub fn new(d: &Derivatives) -> Option<Self> {
        let [xu, xv, xuu, xuv, xvv] = [d.xu, d.xv, d.xuu, d.xuv, d.xvv].map(Vec3::from);
        let n = xu.cross(xv).normalized()?;
        let g = [xu.dot(xu), xu.dot(xv), xv.dot(xv)];
        let det_g = g[0] * g[2] - g[1] * g[1];
        if !(det_g > 0.0 && det_g.is_finite()) {
            return None;
        }
        Some(Self {
            g,
            det_g,
            b: [n.dot(xuu), n.dot(xuv), n.dot(xvv)],
            normal: n.into(),
            christoffel: [
                xu.dot(xuu),
                xu.dot(xuv),
                xu.dot(xvv),
                xv.dot(xuu),
                xv.dot(xuv),
                xv.dot(xvv),
            ],
        })
    }

    /// `H = (b11 g22 − 2 b12 g12 + b22 g11) / (2g)` (section 2).
    pub fn mean_curvature(&self) -> f64 {
        let ([g11, g12, g22], [b11, b12, b22]) = (self.g, self.b);
        (b11 * g22 - 2.0 * b12 * g12 + b22 * g11) / (2.0 * self.det_g)
    }

    /// `K = (b11 b22 − b12²) / g` (section 2).
    pub fn gaussian_curvature(&self) -> f64 {
        let [b11, b12, b22] = self.b;
        (b11 * b22 - b12 * b12) / self.det_g
    }
}

/// Principal curvatures `k1 ≥ k2` from `H` and `K`: `k1,2 = H ± sqrt(H² − K)`, the discriminant
/// clamped at zero (it is `((k1 − k2)/2)² ≥ 0` for one fitted surface; only rounding makes it
/// negative).
pub(crate) fn principal_curvatures(h: f64, k: f64) -> (f64, f64) {
    let s = (h * h - k).max(0.0).sqrt();
    (h + s, h - s)
}

/// Unit principal directions `(d1, d2)` of `k1` and `k2`: `d1 = a₁ x_u + a₂ x_v` with
/// `(b − k1 g) a = 0`, `d2 = n × d1`. At an umbilic any tangent frame is principal; `d1` is
/// then `x_u / |x_u|`.
pub(crate) fn principal_directions(
    d: &Derivatives,
    ff: &FundamentalForms,
    k1: f64,
) -> ([f64; 3], [f64; 3]) {
    let ([g11, g12, g22], [b11, b12, b22]) = (ff.g, ff.b);
    let (m11, m12, m22) = (b11 - k1 * g11, b12 - k1 * g12, b22 - k1 * g22);
    // Null vector of the singular symmetric 2×2 matrix [[m11, m12], [m12, m22]] from its larger row.
    let (r1, r2) = (m11.abs() + m12.abs(), m12.abs() + m22.abs());
    let (a1, a2) = if r1 >= r2 { (m12, -m11) } else { (m22, -m12) };
    let scale = b11.abs() + b12.abs() + b22.abs() + k1.abs() * (g11 + g12.abs() + g22);
    let (xu, xv, n) = (Vec3::from(d.xu), Vec3::from(d.xv), Vec3::from(ff.normal));
    let umbilic = r1.max(r2) <= 1e-10 * scale;
    let d1 = (!umbilic)
        .then(|| (xu * a1 + xv * a2).normalized())
        .flatten()
        .or_else(|| xu.normalized())
        .unwrap_or(Vec3([1.0, 0.0, 0.0]));
    (d1.into(), n.cross(d1).into())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paraboloid x(u, v) = (u, v, (a u² + b v²)/2) at the origin: k = a, b along u, v.
    fn paraboloid(a: f64, b: f64) -> Derivatives {
        Derivatives {
            xu: [1.0, 0.0, 0.0],
            xv: [0.0, 1.0, 0.0],
            xuu: [0.0, 0.0, a],
            xuv: [0.0; 3],
            xvv: [0.0, 0.0, b],
        }
    }

    #[test]
    fn paraboloid_curvatures_and_directions() {
        let d = paraboloid(0.5, 2.0);
        let ff = FundamentalForms::new(&d).unwrap();
        assert!((ff.mean_curvature() - 1.25).abs() < 1e-15);
        assert!((ff.gaussian_curvature() - 1.0).abs() < 1e-15);
        let (k1, k2) = principal_curvatures(1.25, 1.0);
        assert!((k1 - 2.0).abs() < 1e-15 && (k2 - 0.5).abs() < 1e-15);
        let (d1, d2) = principal_directions(&d, &ff, k1);
        assert!(
            (d1[1].abs() - 1.0).abs() < 1e-15,
            "k1 = 2 is along v: {d1:?}"
        );
        assert!((d2[0].abs() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn umbilic_gets_an_orthonormal_frame() {
        let d = paraboloid(1.0, 1.0);
        let ff = FundamentalForms::new(&d).unwrap();
        let (d1, d2) = principal_directions(&d, &ff, 1.0);
        let (d1, d2) = (Vec3::from(d1), Vec3::from(d2));
        assert!((d1.norm() - 1.0).abs() < 1e-15 && d1.dot(d2).abs() < 1e-15);
    }

    #[test]
    fn degenerate_tangent_plane_is_none() {
        let mut d = paraboloid(1.0, 1.0);
        d.xv = d.xu;
        assert!(FundamentalForms::new(&d).is_none());
    }
}
