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

use crate::dual::{dot, sub, Real};
use crate::jacobian::{
    cholesky_solve, curvature_of_scaled_rows, quadratic_fit, tangent_parameters, OrderedStencil,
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

/// `M C = R` (9×9) after Jacobi equilibration with the scales of `M`'s values.
fn equilibrated_solve<T: Real>(m: &[[T; 9]; 9], r: &[[T; 3]; 9]) -> Option<[[T; 3]; 9]> {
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
    let rs: [[T; 3]; 9] = std::array::from_fn(|a| r[a].map(|x| x * T::constant(s[a])));
    let y = cholesky_solve(&ms, &rs)?;
    Some(std::array::from_fn(|a| y[a].map(|x| x * T::constant(s[a]))))
}

/// The scaled cubic coefficients `C` (9×3) of the weighted fit of `x_k − x_0`.
pub(crate) fn cubic_coefficients<T: Real>(
    q: &[[T; 2]],
    d: &[[T; 3]],
    w: &[Option<T>],
    inv_h: T,
) -> Option<[[T; 3]; 9]> {
    let zero = T::constant(0.0);
    let mut m = [[zero; 9]; 9];
    let mut r = [[zero; 3]; 9];
    for k in 1..d.len() {
        let Some(wk) = w[k] else { continue };
        let b = cubic_basis(q[k], inv_h);
        for a in 0..9 {
            let wb = wk * b[a];
            for c in 0..9 {
                m[a][c] = m[a][c] + wb * b[c];
            }
            for c in 0..3 {
                r[a][c] = r[a][c] + wb * d[k][c];
            }
        }
    }
    equilibrated_solve(&m, &r)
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
