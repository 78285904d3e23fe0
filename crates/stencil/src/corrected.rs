//! The one-ring quadratic fit corrected for the surface's cubic terms
//! ([`Scheme::Corrected`](crate::Scheme::Corrected)).
//!
//! A quadratic least-squares fit of an asymmetric one-ring takes the height function's cubic
//! Taylor terms into its second derivatives, in proportion to the ring's odd moments: `O(h)`
//! curvature errors on jittered meshes. The cubic fit of the 2-ring ([`crate::cubic`]) is exact
//! for cubics, but on regular meshes its wider stencil gives a 3–4× larger `O(h²)` constant than
//! the one-ring. This fit keeps the one-ring for the quadratic part and takes the cubic part from
//! the cubic fit, at vertex `x_0` with one-ring `x_1 … x_m`:
//!
//! 1. **Cubic part.** The cubic fit of the 2-ring (3-ring where planned) exactly as in
//!    [`crate::cubic`], steps 1–4: parameters `q_k` about `n_0`, row weights `W_k`, inverse
//!    `M⁻¹` (9×9), scaled coefficients `C` (9×3); `C₃` = its rows 5–8, the coefficients of
//!    `c(q) = [u³/6, u²v/2, uv²/2, v³/6]`, `(u, v) = q/h`.
//! 2. **Quadratic part.** The unweighted quadratic fit of the centre and the one-ring (basis
//!    `b̂(q) = [1, u, v, u²/2, uv, v²/2]`, module [`crate::fit`]) in the same parameters, of the
//!    residuals after the cubic part:
//!    `Â = P (Σ_{k=1}^m b̂_k (x_k − x_0)ᵀ − N C₃)`, `P = (Σ_{k=0}^m b̂_k b̂_kᵀ)⁻¹` (6×6),
//!    `N = Σ_{k=1}^m b̂_k c(q_k)ᵀ` (6×4). Rows 1–5 of `Â` are `h x_u, h x_v, h² x_uu, h² x_uv,
//!    h² x_vv` of the fitted surface.
//! 3. **Operators.** An operator `γ · [f_u, f_v, f_uu, f_uv, f_vv]` of that surface
//!    (eqs. (2.1)–(2.5)) applies the same linear map to `f`, so its weights are
//!    `w_k = [1 ≤ k ≤ m] (α · b̂_k) + W_k (ω · b_k)` with `α = P D̂ γ̂` (as in
//!    [`crate::operators`]) and `ω = −M⁻¹ [0₅; Nᵀα]`, and `w_0 = −Σ_{k≥1} w_k`.
//!
//! The map is exact for every cubic height function over `n_0^⊥` (the cubic fit recovers `C₃`,
//! the residual is quadratic and the one-ring fits it exactly), so `H` and `K` are `O(h²)` on
//! any mesh; since `x` itself is fitted by the map, `Δx = 2Hn`, `□x = 2Kn`, `∇x = I − nnᵀ` and
//! zero row sums hold as for the other schemes. Where the ring's odd moments vanish (regular
//! meshes) the correction leaves the second derivatives alone and the curvatures are those of
//! the one-ring fit.
//!
//! Where the one-ring cannot carry the quadratic part — fewer than five ring points, or a
//! scaled normal matrix `P⁻¹` that is rank deficient or has condition estimate above
//! [`FitOptions::corrected_max_condition`] — the vertex gets the plain cubic fit.

use crate::cubic::{
    cubic_basis, solve_cubic, write_cubic_weights, CubicCoefficients, CubicFit, CubicSolution,
    CubicStencil, Matrix9, Vector9,
};
use crate::fit::{pseudo_inverse, scaled_basis, scaled_moments, scaled_normal_matrix};
use crate::geometry::{Derivatives, FundamentalForms};
use crate::operators::{omega as quadratic_omega, Forms};
use crate::vertex::WeightSlices;
use crate::FitOptions;
use nalgebra::{Matrix6, Matrix6x3, SMatrix, Vector4, Vector6};

/// `N = Σ_{k=1}^m b̂_k c(q_k)ᵀ` (6×4).
type OddMoments = SMatrix<f64, 6, 4>;

/// The cubic part `c(q) = [u³/6, u²v/2, uv²/2, v³/6]` of the scaled basis (its entries 5–8).
fn cubic_part(q: [f64; 2], inv_h: f64) -> Vector4<f64> {
    let b = cubic_basis(q, inv_h);
    Vector4::new(b[5], b[6], b[7], b[8])
}

/// The quadratic part: `P` and `Â` of step 2; `None` when the one-ring cannot carry it (fewer
/// than five ring points, or a scaled normal matrix that is rank deficient or has condition
/// estimate above [`FitOptions::corrected_max_condition`]).
fn corrected_quadratic(
    points: &[[f64; 3]],
    ring_params: &[[f64; 2]],
    c3: &SMatrix<f64, 4, 3>,
    inv_h: f64,
    opts: &FitOptions,
) -> Option<(Matrix6<f64>, OddMoments, Matrix6x3<f64>)> {
    if ring_params.len() < 6 {
        return None;
    }
    let pinv = pseudo_inverse(&scaled_normal_matrix(ring_params, inv_h), opts);
    if !pinv.method.is_full_rank() || pinv.condition > opts.corrected_max_condition {
        return None;
    }
    let r = scaled_moments(ring_params, points, inv_h);
    let mut n = OddMoments::zeros();
    for &q in &ring_params[1..] {
        n += scaled_basis(q, inv_h) * cubic_part(q, inv_h).transpose();
    }
    let a = pinv.inverse * (r - n * c3);
    Some((pinv.inverse, n, a))
}

/// One operator's forms `(α, ω)` of step 3 for the operator coefficients `γ`.
fn corrected_omega(
    p: &Matrix6<f64>,
    n: &OddMoments,
    inv_m: &Matrix9,
    inv_h: f64,
    c: [f64; 5],
) -> (Vector6<f64>, Vector9) {
    let alpha = quadratic_omega(p, inv_h, c);
    let beta = n.transpose() * alpha;
    let omega =
        -(inv_m * Vector9::from([0.0, 0.0, 0.0, 0.0, 0.0, beta[0], beta[1], beta[2], beta[3]]));
    (alpha, omega)
}

/// The corrected fit of `st` (its points: the centre, the `ring_len` one-ring points, then the
/// rest of the planned rings): writes the weights of all four operators into `out` (the vector
/// operators when `out` stores them).
/// Gives the plain cubic fit where the one-ring cannot carry the quadratic part (see the module
/// docs; [`CubicFit::corrected`] says which). `None` when the fit has no tangent plane.
pub(crate) fn fit_corrected(
    st: &CubicStencil,
    ring_len: usize,
    opts: &FitOptions,
    params: &mut Vec<[f64; 2]>,
    weights: &mut Vec<f64>,
    out: &mut WeightSlices,
) -> Option<CubicFit> {
    let (points, inv_h) = (st.points, 1.0 / st.h);
    let sol = solve_cubic(st, opts, params, weights)?;
    let ring_params = &params[..=ring_len];
    let quadratic =
        corrected_quadratic(points, ring_params, &c3_of(&sol.coefficients), inv_h, opts);
    let Some((p, n, a)) = quadratic else {
        let (d, ff) = (sol.derivatives, sol.forms);
        write_cubic_weights(&sol.inverse.inverse, inv_h, &d, &ff, params, weights, out);
        return Some(sol.into_fit(false));
    };
    let d = Derivatives::from_scaled_rows(|i| [a[(i + 1, 0)], a[(i + 1, 1)], a[(i + 1, 2)]], inv_h);
    let ff = FundamentalForms::new(&d)?;
    let inv_m = sol.inverse.inverse;
    let forms = Forms::new(&d, &ff, out.has_vector(), |c| {
        corrected_omega(&p, &n, &inv_m, inv_h, c)
    });
    out.write_points(params.len(), |k| {
        let in_ring = k <= ring_len;
        let (bq, w) = (scaled_basis(params[k], inv_h), weights[k]);
        let bc = (w > 0.0).then(|| cubic_basis(params[k], inv_h) * w);
        forms.point_weights(|(alpha, omega)| {
            let quadratic = if in_ring { alpha.dot(&bq) } else { 0.0 };
            quadratic + bc.as_ref().map_or(0.0, |b| omega.dot(b))
        })
    });
    Some(
        CubicSolution {
            derivatives: d,
            forms: ff,
            ..sol
        }
        .into_fit(true),
    )
}

/// Rows 5–8 of the cubic coefficients: `C₃`.
fn c3_of(x: &CubicCoefficients) -> SMatrix<f64, 4, 3> {
    x.fixed_view::<4, 3>(5, 0).into_owned()
}
