//! Operator coefficients (2.1)–(2.5) of the fitted surface and the linear-form weights
//! (3.3)–(3.6) built from them.
//!
//! Each operator is a linear functional of the fitted derivatives `f_u, f_v, f_uu, f_uv, f_vv`
//! of the data `f`, i.e. `γ · d` with `d = D M⁺ Σ_k b_k f_k` (see [`crate::fit`]). Hence
//! `Op f(x_i) ≈ Σ_k w_k f_k` with `w_k = ω · b_k` and `ω = M⁺ D γ` (`M⁺` is symmetric): one
//! 6-vector ω per scalar operator (three for the vector-valued ∇ and ◇) gives all weights.

use crate::fit::scaled_basis;
use crate::geometry::{Derivatives, FundamentalForms};
use nalgebra::{Matrix6, Vector6};

/// Coefficients `[c_u, c_v, c_uu, c_uv, c_vv]` of a second-order operator
/// `c_u f_u + c_v f_v + c_uu f_uu + c_uv f_uv + c_vv f_vv`, from its "outer" coefficients
/// `p = [p11, p12, p22]`: `p = [g11, g12, g22]` gives Δ (eq. (2.3)), `p = [b11, b12, b22]` gives □
/// (eq. (2.5)):
///
/// ```text
/// c_u  = −[p11(g22 g122 − g12 g222) + 2 p12 (g12 g212 − g22 g112) + p22 (g22 g111 − g12 g211)] / g²
/// c_v  = −[p11(g11 g222 − g12 g122) + 2 p12 (g12 g112 − g11 g212) + p22 (g11 g211 − g12 g111)] / g²
/// c_uu = p22 / g,   c_uv = −2 p12 / g,   c_vv = p11 / g
/// ```
pub(crate) fn second_order_coefficients(p: [f64; 3], ff: &FundamentalForms) -> [f64; 5] {
    let [p11, p12, p22] = p;
    let [g11, g12, g22] = ff.g;
    let [g111, g112, g122, g211, g212, g222] = ff.christoffel;
    let g = ff.det_g;
    let g2 = g * g;
    let cu = -(p11 * (g22 * g122 - g12 * g222)
        + 2.0 * p12 * (g12 * g212 - g22 * g112)
        + p22 * (g22 * g111 - g12 * g211))
        / g2;
    let cv = -(p11 * (g11 * g222 - g12 * g122)
        + 2.0 * p12 * (g12 * g112 - g11 * g212)
        + p22 * (g11 * g211 - g12 * g111))
        / g2;
    [cu, cv, p22 / g, -2.0 * p12 / g, p11 / g]
}

/// Vector coefficients `(g_u, g_v)` of a first-order operator `g_u f_u + g_v f_v` from outer
/// coefficients `p`: `p = [g11, g12, g22]` gives ∇ (eq. (2.1)), `p = [b11, b12, b22]` gives ◇
/// (eq. (2.2)): `g_u = (p22 x_u − p12 x_v)/g`, `g_v = (p11 x_v − p12 x_u)/g`.
pub(crate) fn first_order_coefficients(p: [f64; 3], d: &Derivatives, g: f64) -> [[f64; 3]; 2] {
    let [p11, p12, p22] = p;
    let mut gu = [0.0; 3];
    let mut gv = [0.0; 3];
    for c in 0..3 {
        gu[c] = (p22 * d.xu[c] - p12 * d.xv[c]) / g;
        gv[c] = (p11 * d.xv[c] - p12 * d.xu[c]) / g;
    }
    [gu, gv]
}

/// The ω vectors of the operators at one vertex (see the module docs); ∇ and ◇ only when
/// asked for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct OperatorForms {
    inv_h: f64,
    laplace: Vector6<f64>,
    gh: Vector6<f64>,
    vector: Option<VectorForms>,
}

/// Weights `(w^∇, w^◇)` of one stencil point.
pub(crate) type VectorWeights = ([f64; 3], [f64; 3]);

/// Weights `(w^Δ, w^□)` of one stencil point and, where ∇ and ◇ are computed, theirs.
pub(crate) type PointWeights = (f64, f64, Option<VectorWeights>);

/// The ω vectors of ∇ and ◇, one per component.
#[derive(Debug, Clone, Copy, PartialEq)]
struct VectorForms {
    grad: [Vector6<f64>; 3],
    diamond: [Vector6<f64>; 3],
}

/// `ω = M⁺ D γ` for `γ = [0, c_u, c_v, c_uu, c_uv, c_vv]`.
pub(crate) fn omega(pinv: &Matrix6<f64>, inv_h: f64, c: [f64; 5]) -> Vector6<f64> {
    let h2 = inv_h * inv_h;
    pinv * Vector6::new(
        0.0,
        c[0] * inv_h,
        c[1] * inv_h,
        c[2] * h2,
        c[3] * h2,
        c[4] * h2,
    )
}

impl OperatorForms {
    /// Builds the ω vectors of Δ, □ and (with `vector`) ∇, ◇ from the pseudo-inverse and the
    /// fitted geometry.
    pub(crate) fn new(
        pinv: &Matrix6<f64>,
        inv_h: f64,
        d: &Derivatives,
        ff: &FundamentalForms,
        vector: bool,
    ) -> Self {
        let first_order = |p: [f64; 3]| {
            let [gu, gv] = first_order_coefficients(p, d, ff.det_g);
            [0, 1, 2].map(|c| omega(pinv, inv_h, [gu[c], gv[c], 0.0, 0.0, 0.0]))
        };
        Self {
            inv_h,
            laplace: omega(pinv, inv_h, second_order_coefficients(ff.g, ff)),
            gh: omega(pinv, inv_h, second_order_coefficients(ff.b, ff)),
            vector: vector.then(|| VectorForms {
                grad: first_order(ff.g),
                diamond: first_order(ff.b),
            }),
        }
    }

    /// Weights `(w^Δ, w^□)` and, when built with `vector`, `(w^∇, w^◇)` of the stencil point with
    /// parameter `q`.
    pub(crate) fn weights_at(&self, q: [f64; 2]) -> PointWeights {
        let b = scaled_basis(q, self.inv_h);
        let vector = self
            .vector
            .map(|v| (v.grad.map(|w| w.dot(&b)), v.diamond.map(|w| w.dot(&b))));
        (self.laplace.dot(&b), self.gh.dot(&b), vector)
    }
}
