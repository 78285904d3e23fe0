//! The cubic and corrected fits ([`crate::cubic`], [`crate::corrected`]) as functions of the
//! stencil points, for the dual-number curvature Jacobian ([`crate::jacobian`]).
//!
//! With the plan frozen, the fit depends on the points through the frame (the fan normal `n_0`
//! and `t₁`), the parameters `q_k`, the row weights `W_k = 1/√(d_k² + ε)` with
//! `ε = 0.01 · mean d²` over the kept points, and the solves. Which points are kept — the
//! backfacing cull `n_k · n_0 > 0` and the coincident-point rule — is a 0/1 decision, held at
//! the mesh pass's like the plan (zero derivative almost everywhere), as is the corrected
//! scheme's choice between the corrected and the plain cubic fit. The Jacobi equilibration of the
//! 9×9 normal matrix uses the scales of its values: it changes the rounding, not the solution.
//! `H` and `K` then follow from the fitted derivatives as for the quadratic fit.

use crate::cubic_sensitivity::{frame_derivatives, inner, Coefficients, CubicFitSensitivity};
use crate::dual::{dot, sub, DualN, Real};
use crate::jacobian::{
    cholesky_factor, cholesky_substitute, curvature_of_scaled_rows, quadratic_fit,
    tangent_parameters, OrderedStencil,
};

/// The scaled cubic basis `[u, v, u²/2, uv, v²/2, u³/6, u²v/2, uv²/2, v³/6]`, `(u, v) = q/h`
/// (as [`crate::cubic`]'s `cubic_basis`).
pub(crate) fn cubic_basis<T: Real>(q: [T; 2], inv_h: T) -> [T; 9] {
    let (u, v) = (q[0] * inv_h, q[1] * inv_h);
    let (half, sixth) = (T::constant(0.5), T::constant(1.0 / 6.0));
    let (uu, uv, vv) = (u * u, u * v, v * v);
    [
        u,
        v,
        half * uu,
        uv,
        half * vv,
        uu * u * sixth,
        half * uu * v,
        half * u * vv,
        vv * v * sixth,
    ]
}

/// The row weights `W_k` of the kept points (`None` for the centre and the others).
pub(crate) fn row_weights<T: Real>(d: &[[T; 3]], kept: &[bool]) -> Option<Vec<Option<T>>> {
    let count = (1..d.len()).filter(|&k| kept[k]).count();
    if count == 0 {
        return None;
    }
    let d2: Vec<T> = d.iter().map(|&e| dot(e, e)).collect();
    let sum = (1..d.len())
        .filter(|&k| kept[k])
        .fold(T::constant(0.0), |s, k| s + d2[k]);
    let eps = T::constant(0.01) * sum / T::constant(count as f64);
    Some(
        (0..d.len())
            .map(|k| (k > 0 && kept[k]).then(|| T::constant(1.0) / (d2[k] + eps).sqrt()))
            .collect(),
    )
}

/// The Cholesky factor of the 9×9 normal matrix `M` after Jacobi equilibration with the scales
/// of its values, `M_s = S M S`, `S = diag(M_aa^{-1/2})`: `M⁻¹ = S M_s⁻¹ S`.
pub(crate) struct EquilibratedCholesky<T> {
    factor: [[T; 9]; 9],
    scales: [f64; 9],
}

impl<T: Real> EquilibratedCholesky<T> {
    /// The factor of `m`; `None` when `M_s` is not positive definite.
    pub(crate) fn new(m: &[[T; 9]; 9]) -> Option<Self> {
        let s: [f64; 9] = std::array::from_fn(|a| {
            let d = m[a][a].value();
            if d > 0.0 && d.is_finite() {
                1.0 / d.sqrt()
            } else {
                1.0
            }
        });
        let ms: [[T; 9]; 9] =
            std::array::from_fn(|a| std::array::from_fn(|c| m[a][c] * T::constant(s[a] * s[c])));
        Some(Self {
            factor: cholesky_factor(&ms)?,
            scales: s,
        })
    }

    /// `M⁻¹ R` (three right-hand sides).
    pub(crate) fn solve(&self, r: &[[T; 3]; 9]) -> [[T; 3]; 9] {
        let s = &self.scales;
        let rs: [[T; 3]; 9] = std::array::from_fn(|a| r[a].map(|x| x * T::constant(s[a])));
        let y = cholesky_substitute(&self.factor, &rs);
        std::array::from_fn(|a| y[a].map(|x| x * T::constant(s[a])))
    }
}

impl EquilibratedCholesky<f64> {
    /// `M⁻¹ = S M_s⁻¹ S` (9×9, symmetric), `M_s⁻¹ = L⁻ᵀ L⁻¹` from the factor `L` of `M_s`.
    pub(crate) fn inverse(&self) -> [[f64; 9]; 9] {
        let l = &self.factor;
        // L⁻¹ (lower triangular) by forward substitution of the unit columns.
        let mut li = [[0.0; 9]; 9];
        for j in 0..9 {
            li[j][j] = 1.0 / l[j][j];
            for i in j + 1..9 {
                let s = (j..i).fold(0.0, |s, k| s - l[i][k] * li[k][j]);
                li[i][j] = s / l[i][i];
            }
        }
        let s = &self.scales;
        let mut inverse = [[0.0; 9]; 9];
        for a in 0..9 {
            for b in 0..=a {
                // (L⁻ᵀ L⁻¹)_ab = Σ_k L⁻¹_ka L⁻¹_kb over k ≥ max(a, b).
                let v = (a..9).fold(0.0, |acc, k| acc + li[k][a] * li[k][b]) * s[a] * s[b];
                inverse[a][b] = v;
                inverse[b][a] = v;
            }
        }
        inverse
    }
}

/// The residual `d − Cᵀ b` of one point of the cubic fit (`d = x_k − x_0`, `b` its basis row).
pub(crate) fn cubic_residual<T: Real>(d: [T; 3], b: &[T; 9], coef: &[[T; 3]; 9]) -> [T; 3] {
    std::array::from_fn(|c| (0..9).fold(d[c], |acc, a| acc - b[a] * coef[a][c]))
}

/// The weighted normal equations `M = Σ_k W_k b_k b_kᵀ` (9×9), `R = Σ_k W_k b_k (x_k − x_0)ᵀ`
/// (9×3) of the cubic fit, `d_k = x_k − x_0`.
pub(crate) fn cubic_normal_equations<T: Real>(
    q: &[[T; 2]],
    d: &[[T; 3]],
    w: &[Option<T>],
    inv_h: T,
) -> ([[T; 9]; 9], [[T; 3]; 9]) {
    let zero = T::constant(0.0);
    let mut m = [[zero; 9]; 9];
    let mut r = [[zero; 3]; 9];
    for k in 1..d.len() {
        let Some(wk) = w[k] else { continue };
        let b = cubic_basis(q[k], inv_h);
        for a in 0..9 {
            let wb = wk * b[a];
            // The lower triangle (all that the Cholesky factor reads), mirrored below.
            for c in 0..=a {
                m[a][c] = m[a][c] + wb * b[c];
            }
            for c in 0..3 {
                r[a][c] = r[a][c] + wb * d[k][c];
            }
        }
    }
    let m = std::array::from_fn(|a| std::array::from_fn(|c| m[a.max(c)][a.min(c)]));
    (m, r)
}

/// The scaled cubic coefficients `C` (9×3) of the weighted fit of `x_k − x_0`.
pub(crate) fn cubic_coefficients<T: Real>(
    q: &[[T; 2]],
    d: &[[T; 3]],
    w: &[Option<T>],
    inv_h: T,
) -> Option<[[T; 3]; 9]> {
    let (m, r) = cubic_normal_equations(q, d, w, inv_h);
    Some(EquilibratedCholesky::new(&m)?.solve(&r))
}

/// The corrected scheme's quadratic part: the scaled rows `h x_u … h² x_vv` of the one-ring's
/// unweighted quadratic fit (centre included) of the residuals `(x_k − x_0) − C₃ᵀ c(q_k)`.
fn corrected_rows<T: Real>(
    q: &[[T; 2]],
    d: &[[T; 3]],
    coef: &[[T; 3]; 9],
    ring_len: usize,
    inv_h: T,
) -> Option<[[T; 3]; 5]> {
    let residual = |k: usize| {
        let cubic = cubic_basis(q[k], inv_h);
        std::array::from_fn(|c| (0..4).fold(d[k][c], |acc, l| acc - cubic[5 + l] * coef[5 + l][c]))
    };
    let a = quadratic_fit(&q[..=ring_len], residual, inv_h)?;
    Some(std::array::from_fn(|i| a[i + 1]))
}

/// `H` and `K` of the cubic fit of the stencil (the corrected fit's with `corrected`) at the
/// centre `x[0]`; `kept` marks the points with positive row weight in the mesh pass (index 0,
/// the centre, unused). `None` when a solve is not positive definite or there is no tangent
/// plane.
pub(crate) fn cubic_curvature<T: Real>(
    s: &OrderedStencil,
    x: &[[T; 3]],
    kept: &[bool],
    corrected: bool,
) -> Option<(T, T)> {
    let h = s.radius();
    let inv_h = T::constant(1.0 / h);
    let q = tangent_parameters(s, x)?;
    let d: Vec<[T; 3]> = x.iter().map(|&p| sub(p, x[0])).collect();
    let w = row_weights(&d, kept)?;
    let coef = cubic_coefficients(&q, &d, &w, inv_h)?;
    let rows = if corrected {
        corrected_rows(&q, &d, &coef, s.ring_len, inv_h)?
    } else {
        std::array::from_fn(|i| coef[i])
    };
    curvature_of_scaled_rows(rows, inv_h)
}

/// `(∂H/∂s_k, ∂K/∂s_k)` of the plain cubic fit for every stencil point `k` (fit order), moved
/// along `directions[ids[k]]`, by the adjoint of the normal equations
/// ([`crate::cubic_sensitivity`]): `δH = ⟨M⁻¹ ∂H/∂C, X_k⟩`; `kept` as for [`cubic_curvature`].
/// `None` where [`cubic_curvature`] has no value.
pub(crate) fn cubic_curvature_derivatives(
    s: &OrderedStencil,
    directions: &[[f64; 3]],
    kept: &[bool],
) -> Option<Vec<(f64, f64)>> {
    let inv_h = 1.0 / s.radius();
    let fit = CubicFitSensitivity::new(&s.points, s.ring_len, s.closed, kept, inv_h)?;
    let adjoints = curvature_adjoints(&fit, inv_h)?;
    let frames = frame_derivatives(&s.points, &s.ids, directions, s.ring_len, s.closed)?;
    Some(
        s.ids
            .iter()
            .enumerate()
            .map(|(k, &j)| {
                let change = fit.change(k, directions[j as usize], frames.get(k).copied(), None);
                curvature_change(&adjoints, &change.x)
            })
            .collect(),
    )
}

/// `[M⁻¹ ∂H/∂C, M⁻¹ ∂K/∂C]` of the fit (`1/inv_h` its basis scale): `δH = ⟨Λ_H, X⟩`,
/// `δK = ⟨Λ_K, X⟩` ([`curvature_change`]); `None` without a tangent plane.
pub(crate) fn curvature_adjoints(
    fit: &CubicFitSensitivity,
    inv_h: f64,
) -> Option<[Coefficients; 2]> {
    let [mean, gauss] = curvature_row_gradients(fit.coefficients(), inv_h)?;
    Some([fit.solve(&mean), fit.solve(&gauss)])
}

/// `(δH, δK)` of a change `X` of the fit, by its [`curvature_adjoints`].
pub(crate) fn curvature_change(adjoints: &[Coefficients; 2], x: &Coefficients) -> (f64, f64) {
    (inner(&adjoints[0], x), inner(&adjoints[1], x))
}

/// `∂H/∂C` and `∂K/∂C` (9×3 each; rows 5–8 zero) of [`curvature_of_scaled_rows`] of the first
/// five rows of `coef`, by one 15-lane dual evaluation; `None` without a tangent plane.
fn curvature_row_gradients(coef: &Coefficients, inv_h: f64) -> Option<[Coefficients; 2]> {
    type D = DualN<15>;
    let rows: [[D; 3]; 5] = std::array::from_fn(|a| {
        std::array::from_fn(|c| {
            let mut v = D::constant(coef[a][c]);
            v.d[3 * a + c] = 1.0;
            v
        })
    });
    let (mean, gauss) = curvature_of_scaled_rows(rows, D::constant(inv_h))?;
    Some([mean, gauss].map(|g| {
        std::array::from_fn(|a| std::array::from_fn(|c| if a < 5 { g.d[3 * a + c] } else { 0.0 }))
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::jacobian::dual_derivatives;

    /// The explicit inverse of the equilibrated factor times `M` is the identity, on a normal
    /// matrix whose diagonal spans eight orders of magnitude, and it solves as the substitution.
    #[test]
    fn the_inverse_of_the_equilibrated_factor_inverts_the_matrix() {
        // M = D (A Aᵀ + I) D with a fixed A and D = diag(10^(−k/2)).
        let a: [[f64; 9]; 9] = std::array::from_fn(|i| {
            std::array::from_fn(|j| (((i * 7 + j * 3) % 11) as f64 - 5.0) / 5.0)
        });
        let d: [f64; 9] = std::array::from_fn(|k| 10f64.powf(-(k as f64) / 2.0));
        let m: [[f64; 9]; 9] = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                let aat: f64 = (0..9).map(|k| a[i][k] * a[j][k]).sum();
                d[i] * (aat + f64::from(i == j)) * d[j]
            })
        });
        let factor = EquilibratedCholesky::new(&m).unwrap();
        let inverse = factor.inverse();
        for i in 0..9 {
            for j in 0..9 {
                // (M⁻¹ M)_ij, scaled by the equilibration so that every entry is O(1).
                let e: f64 = (0..9).map(|k| inverse[i][k] * m[k][j]).sum::<f64>() * d[i] / d[j];
                assert!((e - f64::from(i == j)).abs() < 1e-10, "{i} {j}: {e}");
                assert_eq!(inverse[i][j], inverse[j][i]);
            }
        }
        let r: [[f64; 3]; 9] = std::array::from_fn(|k| [1.0, k as f64, -(k as f64).sqrt()]);
        let solved = factor.solve(&r);
        for i in 0..9 {
            for c in 0..3 {
                let product: f64 = (0..9).map(|k| inverse[i][k] * r[k][c]).sum();
                assert!((product - solved[i][c]).abs() < 1e-9 * solved[i][c].abs().max(1.0));
            }
        }
    }

    /// A 2-ring-like neighbourhood on a bumpy height field: centre, `ring` one-ring points,
    /// `2 ring` further ones, unevenly spaced.
    fn neighbourhood(ring: usize) -> Vec<[f64; 3]> {
        let height =
            |x: f64, y: f64| 0.3 * x * x - 0.2 * x * y + 0.1 * y * y * y + 0.05 * x.powi(4);
        let mut p = vec![[0.0, 0.0, height(0.0, 0.0)]];
        for (count, radius) in [(ring, 0.5), (2 * ring, 1.0)] {
            for k in 0..count {
                let t = std::f64::consts::TAU * (k as f64 + 0.3 * (k as f64 * 1.7).sin())
                    / count as f64;
                let r = radius * (1.0 + 0.2 * (k as f64 * 2.3).cos());
                let (x, y) = (r * t.cos(), r * t.sin());
                p.push([x, y, height(x, y)]);
            }
        }
        p
    }

    fn directions(n: usize) -> Vec<[f64; 3]> {
        (0..n)
            .map(|i| {
                let t = i as f64 * 0.754_877_666_2;
                [(t * 3.1).sin(), (t * 1.7).cos(), (t * 2.3).sin() + 0.3]
            })
            .collect()
    }

    /// The adjoint derivatives equal the forward dual numbers through the whole fit (frame,
    /// weights, ε, solve) to rounding: closed and open fans, valence 5 to 9 (one and two lanes
    /// of frame derivatives), a point dropped from the fit.
    #[test]
    fn adjoint_derivatives_equal_the_dual_numbers_of_the_fit() {
        for ring in 5..=9 {
            for closed in [true, false] {
                let points = neighbourhood(ring);
                let n = points.len();
                let s = OrderedStencil::of_points(points, ring, closed);
                let d = directions(n);
                let mut kept: Vec<bool> = (0..n).map(|k| k > 0).collect();
                kept[ring + 3] = false;
                let dual =
                    dual_derivatives(&s, &d, |x| cubic_curvature(&s, x, &kept, false)).unwrap();
                let adjoint = cubic_curvature_derivatives(&s, &d, &kept).unwrap();
                let scale = dual
                    .iter()
                    .map(|e| e.0.abs().max(e.1.abs()))
                    .fold(0.0, f64::max);
                for (k, (a, b)) in dual.iter().zip(&adjoint).enumerate() {
                    let err = (a.0 - b.0).abs().max((a.1 - b.1).abs());
                    assert!(err < 1e-12 * scale, "point {k}: {a:?} {b:?} (ring {ring})");
                }
                assert_eq!(
                    adjoint[ring + 3],
                    (0.0, 0.0),
                    "a dropped point does not count"
                );
            }
        }
    }
}
