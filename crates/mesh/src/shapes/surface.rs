//! The [`Surface`] trait: exact smooth surfaces with closed-form differential geometry.

/// An exact smooth surface used as ground truth for convergence tests.
///
/// Conventions (`docs/design.md` §2): `n` is the *outward* unit normal; with a local parametrization
/// `x(u, v)`, `g_ij = <x_i, x_j>` and `b_ij = <n, x_ij>`, so that
///
/// * `H = ½ tr(g⁻¹ b) = (k1 + k2)/2` and `Δx = 2Hn`,
/// * `K = det b / det g = k1 k2`,
/// * `k1 ≥ k2` are the eigenvalues of the shape operator `g⁻¹ b`.
///
/// A sphere of radius `r` therefore has `H = −1/r`, `K = 1/r²`.
///
/// Every method but [`Surface::project`] expects a point *on* the surface (project first);
/// off the surface the results are those of a nearby point and not meant to be exact.
pub trait Surface: Send + Sync {
    /// A point on the surface near `p`: the closest point, or the documented radial / vertical
    /// projection of the implementation. Points already on the surface are returned unchanged
    /// up to rounding.
    fn project(&self, p: [f64; 3]) -> [f64; 3];

    /// Outward unit normal at the surface point `p`.
    fn normal(&self, p: [f64; 3]) -> [f64; 3];

    /// Mean curvature `H = (k1 + k2)/2` at `p` (negative on a sphere with outward normal).
    fn mean_curvature(&self, p: [f64; 3]) -> f64;

    /// Gaussian curvature `K = k1 k2` at `p`.
    fn gaussian_curvature(&self, p: [f64; 3]) -> f64;

    /// Principal curvatures `(k1, k2)` at `p`, `k1 ≥ k2`.
    fn principal_curvatures(&self, p: [f64; 3]) -> (f64, f64);

    /// Unit principal directions `(d1, d2)` of `k1` and `k2` at `p`, tangent to the surface,
    /// with `d2 = n × d1`. At umbilics (`k1 = k2`) any such orthonormal pair.
    fn principal_directions(&self, p: [f64; 3]) -> ([f64; 3], [f64; 3]);

    /// A short human-readable name, e.g. `"sphere"`.
    fn name(&self) -> &str;
}
