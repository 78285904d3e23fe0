//! Operator coefficients (2.1)–(2.5) of the fitted surface and the linear-form weights
//! (3.3)–(3.6) built from them.
//!
//! Each operator is a linear functional of the fitted derivatives `f_u, f_v, f_uu, f_uv, f_vv`
//! of the data `f`, i.e. `γ · d` with `d = D M⁺ Σ_k b_k f_k` (see [`crate::fit`]). Hence
//! `Op f(x_i) ≈ Σ_k w_k f_k` with `w_k = ω · b_k` and `ω = M⁺ D γ` (`M⁺` is symmetric): one
//! 6-vector ω per scalar operator (three for the vector-valued ∇ and ◇) gives all weights
//! ([`Forms`]; the cubic and corrected fits build theirs the same way).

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

/// The ω vectors of Δ, □ and (when asked for) ∇, ◇ per component at one vertex (see the module
/// docs), each from `omega_of(γ)` for the operator coefficients `γ = [c_u, c_v, c_uu, c_uv,
/// c_vv]` of the fitted surface (eqs. (2.1)–(2.5)). `W` is whatever the fit turns into a weight
/// per point: a 6-vector for the quadratic fit (`ω · b_k`), a 9-vector for the cubic one, a pair
/// for the corrected one.
pub(crate) struct Forms<W> {
    pub laplace: W,
    pub gh: W,
    pub vector: Option<([W; 3], [W; 3])>,
}

/// Weights `(w^∇, w^◇)` of one stencil point.
pub(crate) type VectorWeights = ([f64; 3], [f64; 3]);

/// Weights `(w^Δ, w^□)` of one stencil point and, where ∇ and ◇ are computed, theirs.
pub(crate) type PointWeights = (f64, f64, Option<VectorWeights>);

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

impl<W> Forms<W> {
    /// Builds the forms of all operators (∇ and ◇ only with `vector`) for a fitted surface with
    /// derivatives `d` and fundamental forms `ff`.
    pub(crate) fn new(
        d: &Derivatives,
        ff: &FundamentalForms,
        vector: bool,
        omega_of: impl Fn([f64; 5]) -> W,
    ) -> Self {
        let first_order = |p: [f64; 3]| {
            let [gu, gv] = first_order_coefficients(p, d, ff.det_g);
            [0, 1, 2].map(|c| omega_of([gu[c], gv[c], 0.0, 0.0, 0.0]))
        };
        Self {
            laplace: omega_of(second_order_coefficients(ff.g, ff)),
            gh: omega_of(second_order_coefficients(ff.b, ff)),
            vector: vector.then(|| (first_order(ff.g), first_order(ff.b))),
        }
    }

    /// The weights of one point, `weight(form)` being one operator's weight there.
    pub(crate) fn point_weights(&self, weight: impl Fn(&W) -> f64) -> PointWeights {
        let vector = self
            .vector
            .as_ref()
            .map(|(g, dia)| (g.each_ref().map(&weight), dia.each_ref().map(&weight)));
        (weight(&self.laplace), weight(&self.gh), vector)
    }
}
