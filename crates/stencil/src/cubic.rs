//! The weighted cubic fit of [`Scheme::Cubic`](crate::Scheme::Cubic).
//!
//! At vertex `x_0` with stencil points `x_1 … x_N` (one-ring, 2-ring, where needed 3-ring):
//!
//! 1. **Frame.** `n_0` = the area-weighted fan normal, `t₁` = the first ring edge projected onto
//!    the plane `n_0^⊥`, `t₂ = n_0 × t₁`; parameters `q_k = ((x_k − x_0)·t₁, (x_k − x_0)·t₂)`
//!    (orthogonal tangent-plane projection, [`crate::Parametrization::TangentProjection`]).
//! 2. **Row weights** (Jiao–Zha 2008): `W_k = 1/√(d_k² + ε)`, `d_k = |x_k − x_0|`,
//!    `ε = 0.01 · mean_k d_k²`; `W_k = 0` for a point whose vertex normal faces away,
//!    `n_k · n_0 ≤ 0` (a 0/1 cull, so the sparsity pattern never changes), and for points
//!    coincident with the centre.
//! 3. **Basis** (centre interpolated, no constant): with `(u, v) = q/h`, `h = max_k d_k`,
//!    `b(q) = [u, v, u²/2, uv, v²/2, u³/6, u²v/2, uv²/2, v³/6]` (a 9-vector), i.e. the scaled
//!    Taylor basis `D B(q)`, `D = diag[h⁻¹, h⁻¹, h⁻², h⁻², h⁻², h⁻³, h⁻³, h⁻³, h⁻³]`.
//! 4. **Solve.** `M = Σ_k W_k b_k b_kᵀ` (9×9); the coefficients of the fit of `x_k − x_0` are
//!    `C = M⁻¹ Σ_k W_k b_k (x_k − x_0)ᵀ` (9×3), rows 0–4 = `h x_u, h x_v, h² x_uu, h² x_uv,
//!    h² x_vv`. `M` is equilibrated, `M_s = S M S` with `S = diag(M_ll^{-1/2})` (Jacobi
//!    scaling), and `M⁻¹ = S M_s⁻¹ S` by a fixed-size Cholesky when the 1-norm condition
//!    estimate of `M_s` is below [`FitOptions::max_cholesky_condition`], otherwise
//!    `S M_s⁺ S` by an SVD that drops singular values below [`FitOptions::singular_threshold`].
//! 5. **Operators** exactly as for the quadratic (module [`crate::operators`]): an operator
//!    `γ · [f_u, f_v, f_uu, f_uv, f_vv]` of the fitted surface (eqs. (2.1)–(2.5)) has the
//!    weights `w_k = W_k (ω · b_k)` (`k ≥ 1`), `ω = M⁻¹ D γ̃`, `γ̃ = [γ, 0, 0, 0, 0]`, and
//!    `w_0 = −Σ_{k≥1} w_k`. Since `x` itself is fitted by the same linear map, `Σ w^Δ_k x_k =
//!    Δx = 2Hn`, `Σ w^□_k x_k = 2Kn`, `Σ w^∇_k x_kᵀ = I − nnᵀ` hold for the fitted surface
//!    whatever the weights and the frame.
//!
//! Because the tangential coordinates `u, v` of `x_k − x_0` lie in the span of the basis, the
//! fit is the height-function fit of `(x_k − x_0)·n_0` over the tangent plane, exact for every
//! cubic height function over the plane `n_0^⊥`: the curvature error is `O(h²)` on any mesh
//! (Cazals–Pouget 2005), against `O(h)` for a quadratic fit of an asymmetric neighbourhood.
//!
//! With [`FitOptions::cubic_refit`] the fit is repeated once in the frame of the fitted normal.

use crate::fit::{cholesky_inverse, norm1, FitMethod, MomentSum, NormalSum};
use crate::geometry::{Derivatives, FundamentalForms};
use crate::operators::Forms;
use crate::parametrization::{tangent_projection_params, COINCIDENT_RELATIVE};
use crate::vertex::WeightSlices;
use crate::FitOptions;
use nalgebra::{SMatrix, SVector};
use quadfit_mesh::Vec3;

/// Number of basis functions of the cubic fit.
pub(crate) const CUBIC_COLUMNS: usize = 9;

pub(crate) type Vector9 = SVector<f64, CUBIC_COLUMNS>;
pub(crate) type Matrix9 = SMatrix<f64, CUBIC_COLUMNS, CUBIC_COLUMNS>;

/// Scaled cubic basis row `b = [u, v, u²/2, uv, v²/2, u³/6, u²v/2, uv²/2, v³/6]`, `(u, v) = q/h`.
pub(crate) fn cubic_basis(q: [f64; 2], inv_h: f64) -> Vector9 {
    let (u, v) = (q[0] * inv_h, q[1] * inv_h);
    let (uu, uv, vv) = (u * u, u * v, v * v);
    Vector9::from([
        u,
        v,
        0.5 * uu,
        uv,
        0.5 * vv,
        uu * u / 6.0,
        0.5 * uu * v,
        0.5 * u * vv,
        vv * v / 6.0,
    ])
}

/// Row weights `W_k` of the stencil `points` (`points[0]` the centre, which gets `W_0 = 0`)
/// into `out` (cleared), aligned with `points`; `normals[k − 1]` is the vertex normal of
/// `points[k]` (empty: no backfacing cull). Returns the number of points with `W_k > 0`.
pub(crate) fn row_weights(
    points: &[[f64; 3]],
    normals: &[[f64; 3]],
    n0: Vec3,
    h: f64,
    out: &mut Vec<f64>,
) -> usize {
    let c = Vec3::from(points[0]);
    out.clear();
    out.push(0.0);
    let (mut sum, mut kept) = (0.0, 0usize);
    for (k, &p) in points.iter().enumerate().skip(1) {
        let d = Vec3::from(p) - c;
        let d2 = d.dot(d);
        let facing = normals
            .get(k - 1)
            .is_none_or(|&nk| Vec3::from(nk).dot(n0) > 0.0);
        if facing && d2.sqrt() > COINCIDENT_RELATIVE * h {
            out.push(d2);
            sum += d2;
            kept += 1;
        } else {
            out.push(-1.0);
        }
    }
    let eps = if kept > 0 {
        0.01 * sum / kept as f64
    } else {
        0.0
    };
    for w in &mut out[1..] {
        *w = if *w >= 0.0 {
            1.0 / (*w + eps).sqrt()
        } else {
            0.0
        };
    }
    kept
}

/// `M = Σ_k W_k b_k b_kᵀ` (centre excluded: `q_0 = 0` gives `b_0 = 0`). The lower triangle is
/// accumulated as nalgebra's `ger` would (`m_ij += (W b_j) b_i`) and mirrored: half the work.
fn cubic_normal_matrix(params: &[[f64; 2]], weights: &[f64], inv_h: f64) -> Matrix9 {
    let mut m = NormalSum::new();
    for (&q, &w) in params.iter().zip(weights).skip(1) {
        if w > 0.0 {
            m.add(&cubic_basis(q, inv_h).into(), w);
        }
    }
    m.matrix()
}

/// `M⁻¹` (or the equilibrated pseudo-inverse `S M_s⁺ S`), how it was obtained, and the
/// condition estimate of the equilibrated matrix `M_s` (`‖M_s‖₁‖M_s⁻¹‖₁` on the Cholesky path,
/// `σ_max/σ_min` on the SVD path, infinite when singular).
#[derive(Debug, Clone, Copy)]
pub(crate) struct CubicInverse {
    pub inverse: Matrix9,
    pub method: FitMethod,
    pub condition: f64,
}

/// Inverts the cubic normal matrix after Jacobi equilibration (see the module docs).
pub(crate) fn equilibrated_inverse(m: &Matrix9, opts: &FitOptions) -> CubicInverse {
    let s = Vector9::from_fn(|i, _| {
        let d = m[(i, i)];
        if d > 0.0 && d.is_finite() {
            1.0 / d.sqrt()
        } else {
            1.0
        }
    });
    let ms = Matrix9::from_fn(|i, j| s[i] * m[(i, j)] * s[j]);
    let unscale = |a: Matrix9| Matrix9::from_fn(|i, j| s[i] * a[(i, j)] * s[j]);
    if !opts.force_svd {
        if let Some(inv) = cholesky_inverse(&ms) {
            let condition = norm1(&ms) * norm1(&inv);
            if condition.is_finite() && condition < opts.max_cholesky_condition {
                return CubicInverse {
                    inverse: unscale(inv),
                    method: FitMethod::Cholesky,
                    condition,
                };
            }
        }
    }
    let svd = ms.svd(true, true);
    let (Some(u), Some(vt)) = (svd.u, svd.v_t) else {
        return CubicInverse {
            inverse: Matrix9::zeros(),
            method: FitMethod::Svd { rank: 0 },
            condition: f64::INFINITY,
        };
    };
    let sv = svd.singular_values;
    let mut inv = Matrix9::zeros();
    let mut rank = 0u8;
    for i in 0..CUBIC_COLUMNS {
        if sv[i] >= opts.singular_threshold && sv[i].is_finite() {
            rank += 1;
            inv += vt.row(i).transpose() * (u.column(i).transpose() / sv[i]);
        }
    }
    let (smax, smin) = (sv.max(), sv.min());
    CubicInverse {
        inverse: unscale(inv),
        method: FitMethod::Svd { rank },
        condition: if smin > 0.0 {
            smax / smin
        } else {
            f64::INFINITY
        },
    }
}

/// Whether the cubic fit of `points` (centre first) is well posed: at least
/// [`FitOptions::cubic_min_points`] points with positive weight and an equilibrated normal
/// matrix of full rank with condition at most [`FitOptions::cubic_max_condition`]. Returns that
/// matrix's inverse when it is (the fit's own first solve would compute it again, bit for bit:
/// [`CubicStencil::planned`]). `params` and `weights` are scratch buffers.
pub(crate) fn cubic_well_posed(
    points: &[[f64; 3]],
    normals: &[[f64; 3]],
    n0: Vec3,
    first: [f64; 3],
    opts: &FitOptions,
    params: &mut Vec<[f64; 2]>,
    weights: &mut Vec<f64>,
) -> Option<CubicInverse> {
    let h = radius(points);
    if !(h > 0.0 && h.is_finite()) {
        return None;
    }
    let kept = row_weights(points, normals, n0, h, weights);
    if kept < opts.cubic_min_points {
        return None;
    }
    params.clear();
    params.push([0.0, 0.0]);
    tangent_projection_params(points[0], n0, first, &points[1..], params);
    let p = equilibrated_inverse(&cubic_normal_matrix(params, weights, 1.0 / h), opts);
    (p.method.has_full_rank(CUBIC_COLUMNS as u8) && p.condition <= opts.cubic_max_condition)
        .then_some(p)
}

/// `h = max_k |x_k − x_0|` of a stencil, centre first.
pub(crate) fn radius(points: &[[f64; 3]]) -> f64 {
    let c = Vec3::from(points[0]);
    points
        .iter()
        .map(|&p| (Vec3::from(p) - c).norm())
        .fold(0.0, f64::max)
}

/// The scaled coefficients `C` (9×3, rows as in the module docs, step 4) of the fit of the
/// positions `x_k − x_0`.
pub(crate) type CubicCoefficients = SMatrix<f64, CUBIC_COLUMNS, 3>;

/// One solve of the cubic fit in the frame of `n`: fills `params` and returns the inverse (or
/// takes `known`, that inverse computed before with the parameters already in `params`) and
/// the scaled coefficients `C = M⁻¹ Σ_k W_k b_k (x_k − x_0)ᵀ`.
#[allow(clippy::too_many_arguments)]
fn solve_in_frame(
    points: &[[f64; 3]],
    weights: &[f64],
    n: Vec3,
    first: [f64; 3],
    inv_h: f64,
    opts: &FitOptions,
    params: &mut Vec<[f64; 2]>,
    known: Option<&CubicInverse>,
) -> (CubicInverse, CubicCoefficients) {
    let pinv = match known {
        Some(p) => *p,
        None => {
            params.clear();
            params.push([0.0, 0.0]);
            tangent_projection_params(points[0], n, first, &points[1..], params);
            equilibrated_inverse(&cubic_normal_matrix(params, weights, inv_h), opts)
        }
    };
    let c = Vec3::from(points[0]);
    // `Σ_k (W_k b_k)(x_k − x_0)ᵀ`.
    let mut r = MomentSum::new();
    for ((&q, &w), &p) in params.iter().zip(weights).zip(points).skip(1) {
        if w > 0.0 {
            r.add(&(cubic_basis(q, inv_h) * w).into(), (Vec3::from(p) - c).0);
        }
    }
    let x = pinv.inverse * r.matrix();
    (pinv, x)
}

/// The derivatives of the cubic fit's coefficients `x` (rows 0–4).
fn cubic_derivatives(x: &CubicCoefficients, inv_h: f64) -> Derivatives {
    Derivatives::from_scaled_rows(|i| [x[(i, 0)], x[(i, 1)], x[(i, 2)]], inv_h)
}

/// Result of [`fit_cubic`] (and of the corrected fit, [`crate::corrected`]): the fitted
/// derivatives, fundamental forms, how the cubic solve went.
pub(crate) struct CubicFit {
    pub derivatives: Derivatives,
    pub forms: FundamentalForms,
    pub method: FitMethod,
    pub condition: f64,
    /// Whether the quadratic part comes from the corrected one-ring fit.
    pub corrected: bool,
    /// The cubic solve's scaled coefficients `C` (step 4, in the final frame).
    pub coefficients: CubicCoefficients,
}

/// The solved cubic fit (steps 1–4 of the module docs) before its weights are written.
pub(crate) struct CubicSolution {
    pub inverse: CubicInverse,
    pub coefficients: CubicCoefficients,
    pub derivatives: Derivatives,
    pub forms: FundamentalForms,
}

/// The points of one cubic fit and what fixes its frame.
#[derive(Clone, Copy)]
pub(crate) struct CubicStencil<'a> {
    /// The stencil, centre first.
    pub points: &'a [[f64; 3]],
    /// Vertex normals of `points[1..]` for the backfacing cull (empty: no cull).
    pub normals: &'a [[f64; 3]],
    /// The area-weighted fan normal of the centre.
    pub n0: Vec3,
    /// The first ring point (the direction of `t₁`).
    pub first: [f64; 3],
    /// The stencil radius ([`radius`]).
    pub h: f64,
    /// The inverse of the normal matrix in the frame of `n0`, when the plan already computed it
    /// for these very points ([`cubic_well_posed`]), which also left their row weights and
    /// parameters in the buffers passed to [`solve_cubic`]; `None`: all computed here.
    pub planned: Option<&'a CubicInverse>,
}

/// Steps 1–4 in the frame of `n0`, refitted once in the fitted normal's frame with
/// [`FitOptions::cubic_refit`]. Leaves the row weights in `weights` and the parameters of the
/// final frame in `params`. `None` when the fit has no tangent plane.
pub(crate) fn solve_cubic(
    st: &CubicStencil,
    opts: &FitOptions,
    params: &mut Vec<[f64; 2]>,
    weights: &mut Vec<f64>,
) -> Option<CubicSolution> {
    let CubicStencil {
        points,
        normals,
        n0,
        first,
        h,
        planned,
    } = *st;
    let inv_h = 1.0 / h;
    let planned = planned.filter(|_| params.len() == points.len() && weights.len() == points.len());
    if planned.is_none() {
        row_weights(points, normals, n0, h, weights);
    }
    let (mut inverse, mut x) =
        solve_in_frame(points, weights, n0, first, inv_h, opts, params, planned);
    let mut d = cubic_derivatives(&x, inv_h);
    let mut ff = FundamentalForms::new(&d)?;
    if opts.cubic_refit {
        let n1 = Vec3::from(ff.normal);
        (inverse, x) = solve_in_frame(points, weights, n1, first, inv_h, opts, params, None);
        d = cubic_derivatives(&x, inv_h);
        ff = FundamentalForms::new(&d)?;
    }
    Some(CubicSolution {
        inverse,
        coefficients: x,
        derivatives: d,
        forms: ff,
    })
}

/// The cubic fit ([`solve_cubic`]); writes the weights of all four operators into `out` (the
/// vector operators when `out` stores them). `None` when the fit has no tangent plane.
pub(crate) fn fit_cubic(
    st: &CubicStencil,
    opts: &FitOptions,
    params: &mut Vec<[f64; 2]>,
    weights: &mut Vec<f64>,
    out: &mut WeightSlices,
) -> Option<CubicFit> {
    let inv_h = 1.0 / st.h;
    let sol = solve_cubic(st, opts, params, weights)?;
    let (d, ff) = (sol.derivatives, sol.forms);
    write_cubic_weights(&sol.inverse.inverse, inv_h, &d, &ff, params, weights, out);
    Some(sol.into_fit(false))
}

impl CubicSolution {
    /// The fit's record, with `corrected` telling whether the quadratic part was corrected.
    pub(crate) fn into_fit(self, corrected: bool) -> CubicFit {
        CubicFit {
            derivatives: self.derivatives,
            forms: self.forms,
            method: self.inverse.method,
            condition: self.inverse.condition,
            corrected,
            coefficients: self.coefficients,
        }
    }
}

/// `ω = M⁻¹ D γ̃` for the operator coefficients `c = [c_u, c_v, c_uu, c_uv, c_vv]`.
fn omega(inv: &Matrix9, inv_h: f64, c: [f64; 5]) -> Vector9 {
    let h2 = inv_h * inv_h;
    inv * Vector9::from([
        c[0] * inv_h,
        c[1] * inv_h,
        c[2] * h2,
        c[3] * h2,
        c[4] * h2,
        0.0,
        0.0,
        0.0,
        0.0,
    ])
}

/// `w_k = W_k (ω · b_k)` for Δ, □ (and ∇, ◇ per component when `out` stores them), and
/// `w_0 = −Σ_{k≥1} w_k`.
pub(crate) fn write_cubic_weights(
    inv: &Matrix9,
    inv_h: f64,
    d: &Derivatives,
    ff: &FundamentalForms,
    params: &[[f64; 2]],
    weights: &[f64],
    out: &mut WeightSlices,
) {
    let forms = Forms::new(d, ff, out.has_vector(), |c| omega(inv, inv_h, c));
    out.write_points(params.len(), |k| {
        let w = weights[k];
        if w == 0.0 {
            return forms.point_weights(|_| 0.0);
        }
        let b = cubic_basis(params[k], inv_h) * w;
        forms.point_weights(|omega| omega.dot(&b))
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 3-fold symmetric (not point-symmetric) set of 18 points.
    fn stencil(f: impl Fn(f64, f64) -> f64) -> Vec<[f64; 3]> {
        let mut pts = vec![[0.0, 0.0, f(0.0, 0.0)]];
        let base = [
            (0.1, 0.0),
            (0.07, 0.05),
            (0.2, 0.03),
            (0.15, 0.12),
            (0.05, 0.17),
            (0.22, -0.08),
        ];
        for r in 0..3 {
            let t = std::f64::consts::TAU * r as f64 / 3.0;
            let (c, s) = (t.cos(), t.sin());
            for &(x, y) in &base {
                let (u, v) = (c * x - s * y, s * x + c * y);
                pts.push([u, v, f(u, v)]);
            }
        }
        pts
    }

    #[test]
    fn equilibrated_cholesky_and_svd_agree() {
        let pts = stencil(|x, y| 0.5 * (x * x + y * y) + x * x * x - 3.0 * x * y * y);
        let mut w = Vec::new();
        let n0 = Vec3([0.0, 0.0, 1.0]);
        let h = radius(&pts);
        row_weights(&pts, &[], n0, h, &mut w);
        let mut q = vec![[0.0, 0.0]];
        tangent_projection_params(pts[0], n0, pts[1], &pts[1..], &mut q);
        let m = cubic_normal_matrix(&q, &w, 1.0 / h);
        let fast = equilibrated_inverse(&m, &FitOptions::default());
        let slow = equilibrated_inverse(
            &m,
            &FitOptions {
                force_svd: true,
                ..FitOptions::default()
            },
        );
        assert_eq!(fast.method, FitMethod::Cholesky);
        assert_eq!(slow.method, FitMethod::Svd { rank: 9 });
        let rel = (fast.inverse - slow.inverse).norm() / slow.inverse.norm();
        assert!(rel < 1e-10, "{rel}");
        assert!((m * fast.inverse - Matrix9::identity()).norm() < 1e-9);
    }

    /// The packed accumulation is `Σ_k (W_k b_kj) b_ki` in point order, entry by entry: the
    /// bits of the plain sum over the matrix (zero-weight points skipped).
    #[test]
    fn the_normal_matrix_is_the_plain_weighted_sum_bit_for_bit() {
        let pts = stencil(|x, y| x * x - 0.3 * y * y * y);
        let (n0, h) = (Vec3([0.0, 0.0, 1.0]), radius(&pts));
        let mut w = Vec::new();
        row_weights(&pts, &[], n0, h, &mut w);
        w[4] = 0.0;
        let mut q = vec![[0.0, 0.0]];
        tangent_projection_params(pts[0], n0, pts[1], &pts[1..], &mut q);
        let mut plain = Matrix9::zeros();
        for (&p, &wk) in q.iter().zip(&w).skip(1) {
            if wk > 0.0 {
                let b = cubic_basis(p, 1.0 / h);
                for j in 0..CUBIC_COLUMNS {
                    for i in 0..CUBIC_COLUMNS {
                        plain[(i, j)] += (wk * b[i.min(j)]) * b[i.max(j)];
                    }
                }
            }
        }
        let packed = cubic_normal_matrix(&q, &w, 1.0 / h);
        let bits = |m: &Matrix9| m.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&packed), bits(&plain));
    }

    #[test]
    fn backfacing_and_coincident_points_get_zero_weight() {
        let pts = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]];
        let normals = [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [0.0, 0.0, 1.0]];
        let mut w = Vec::new();
        let kept = row_weights(&pts, &normals, Vec3([0.0, 0.0, 1.0]), 1.0, &mut w);
        assert_eq!(kept, 1);
        assert_eq!(w[2], 0.0);
        assert_eq!(w[3], 0.0);
        // ε = 0.01 · mean d² = 0.01 over the one kept point.
        assert!((w[1] - 1.0 / 1.01f64.sqrt()).abs() < 1e-15);
    }
}
