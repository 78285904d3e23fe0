//! First-order sensitivity of the weighted cubic fit to its points, by the adjoint of its normal
//! equations (`docs/design.md` 4.1, *What the cubic fit costs in time*): the derivatives that
//! the cubic scheme's curvature Jacobian ([`crate::jacobian`]) and the fit roughness
//! ([`crate::roughness`]) need, without carrying every direction through the 9×9 solve.
//!
//! The fit of [`crate::jacobian_cubic`] with its plan and kept set held: with `d_l = x_l − x_0`,
//! the frame `t₁, t₂` of the centre and the one-ring ([`crate::jacobian`]'s `tangent_frame`),
//! `q_l = (d_l·t₁, d_l·t₂)`, `b_l = b(q_l)` the scaled cubic basis,
//! `W_l = (|d_l|² + ε)^{−1/2}` and `ε = 0.01 Σ_kept |d_l|² / n_kept` (kept points only),
//!
//! ```text
//! M = Σ_l W_l b_l b_lᵀ   (9×9),    C = M⁻¹ Σ_l W_l b_l d_lᵀ   (9×3),    r_l = d_l − Cᵀ b_l.
//! ```
//!
//! A perturbation that changes row `l` by `δd_l`, `δq_l` (so `δb_l = (∂b/∂q)(q_l) δq_l`) changes
//! the coefficients by `δC = M⁻¹ X` (differentiate `M C = Σ_l W_l b_l d_lᵀ`), with
//!
//! ```text
//! X  = Σ_l [ b_l ⊗ (W_l (δd_l − Cᵀ δb_l) + δW_l r_l) + W_l δb_l ⊗ r_l ],
//! δW_l = −½ W_l³ (2 d_l·δd_l + δε),      δε = 0.01 Σ_kept 2 d_l·δd_l / n_kept.
//! ```
//!
//! Moving point `a` along `n` (`x_a ← x_a + s n`) gives `δd_a = n` for `a ≥ 1` and
//! `δd_l = −n` for every `l` when `a = 0` (the centre), and
//! `δq_l = (δd_l·t₁ + d_l·δt₁, δd_l·t₂ + d_l·δt₂)`. The frame moves only with the centre and
//! the one-ring; its derivatives `δt` come from forward dual numbers of the frame alone
//! ([`frame_derivatives`]). So a point beyond the one-ring changes one row and `ε`: `O(1)` work,
//! where the forward lanes of [`crate::dual`] redo the whole fit for it. A scalar `g(C)` then
//! has `δg = ⟨∂g/∂C, M⁻¹X⟩ = ⟨Λ, X⟩` with `Λ = M⁻¹ ∂g/∂C` (`M` symmetric): one solve per scalar,
//! the adjoint. The residuals change by `δr_l = δd_l − Cᵀδb_l − δCᵀ b_l`.

use crate::dual::{cross, dot, sub, DualN};
use crate::jacobian::{frame_parameters, seeded_points, tangent_frame, LANES};
use crate::jacobian_cubic::EquilibratedCholesky;
use crate::jacobian_cubic::{cubic_basis, cubic_normal_equations, cubic_residual, row_weights};

/// A 9×3 matrix, rows = the cubic basis, columns = the coordinates.
pub(crate) type Coefficients = [[f64; 3]; 9];

/// The real-valued weighted cubic fit of one neighbourhood with what its sensitivities need
/// (module docs); points in fit order, `x[0]` the centre.
pub(crate) struct CubicFitSensitivity {
    inv_h: f64,
    frame: [[f64; 3]; 2],
    d: Vec<[f64; 3]>,
    q: Vec<[f64; 2]>,
    b: Vec<[f64; 9]>,
    /// `W_l`, zero for the points not kept (and the centre).
    w: Vec<f64>,
    kept_count: usize,
    coef: Coefficients,
    residuals: Vec<[f64; 3]>,
    /// `M⁻¹`, from the equilibrated Cholesky factor
    /// ([`EquilibratedCholesky::inverse`]): every solve with `M` is a product with it.
    inverse: [[f64; 9]; 9],
    /// `∂X/∂ε = Σ_kept −½ W_l³ b_l ⊗ r_l`.
    eps_change: Coefficients,
    /// `n = t₁ × t₂`.
    normal: [f64; 3],
    /// The changes under unit tilts about `t₁` and `t₂` ([`CubicFitSensitivity::tilt`]).
    tilts: [Tilt; 2],
}

/// `X` and the normal parts of the direct residual changes (rows `1 … m`, row `l` at `l − 1`)
/// of a tilt of the frame.
#[derive(Default)]
struct Tilt {
    x: Coefficients,
    normal_direct: Vec<f64>,
}

/// What one point's motion does to the fit (module docs).
pub(crate) struct FitChange {
    /// `X`, so that `δC = M⁻¹ X`.
    pub x: Coefficients,
    /// `Σ_kept 2 d_l·δd_l`.
    pub squared_distance_change: f64,
}

impl CubicFitSensitivity {
    /// The fit of the points `x` (centre, `ring_len` one-ring points in fan order, the others),
    /// the fan closed or open, keeping the points `kept` (index 0 unused), with basis scale
    /// `1/inv_h`; `None` without a tangent frame, kept points or a positive definite `M`.
    pub(crate) fn new(
        x: &[[f64; 3]],
        ring_len: usize,
        closed: bool,
        kept: &[bool],
        inv_h: f64,
    ) -> Option<Self> {
        let frame = tangent_frame(x, ring_len, closed)?;
        let d: Vec<[f64; 3]> = x.iter().map(|&p| sub(p, x[0])).collect();
        let q = frame_parameters(&frame, x);
        let weights = row_weights(&d, kept)?;
        let (m, r) = cubic_normal_equations(&q, &d, &weights, inv_h);
        let factor = EquilibratedCholesky::new(&m)?;
        // The coefficients by substitution, as the fits of `jacobian_cubic` and `roughness`
        // (the same bits); the adjoint solves by products with the inverse.
        let coef = factor.solve(&r);
        let inverse = factor.inverse();
        let b: Vec<[f64; 9]> = q.iter().map(|&ql| cubic_basis(ql, inv_h)).collect();
        let residuals: Vec<[f64; 3]> = d
            .iter()
            .zip(&b)
            .map(|(&dl, bl)| cubic_residual(dl, bl, &coef))
            .collect();
        let w: Vec<f64> = weights.iter().map(|x| x.unwrap_or(0.0)).collect();
        let mut eps_change = [[0.0; 3]; 9];
        for l in 1..d.len() {
            if w[l] > 0.0 {
                add_outer(&mut eps_change, &b[l], residuals[l], -0.5 * w[l].powi(3));
            }
        }
        let mut fit = Self {
            inv_h,
            normal: cross(frame[0], frame[1]),
            tilts: Default::default(),
            frame,
            kept_count: w.iter().filter(|&&x| x > 0.0).count(),
            d,
            q,
            b,
            w,
            coef,
            residuals,
            inverse,
            eps_change,
        };
        fit.tilts = [fit.tilt(0), fit.tilt(1)];
        Some(fit)
    }

    /// The coefficients `C`.
    pub(crate) fn coefficients(&self) -> &Coefficients {
        &self.coef
    }

    /// The residuals `r_l` (`r_0 = 0`).
    pub(crate) fn residuals(&self) -> &[[f64; 3]] {
        &self.residuals
    }

    /// The basis rows `b_l`.
    pub(crate) fn basis(&self) -> &[[f64; 9]] {
        &self.b
    }

    /// `M⁻¹ R`.
    pub(crate) fn solve(&self, r: &Coefficients) -> Coefficients {
        multiply(&self.inverse, r)
    }

    /// `M⁻¹` (9×9, symmetric).
    pub(crate) fn inverse(&self) -> &[[f64; 9]; 9] {
        &self.inverse
    }

    /// The change of moving point `a` along `n`, the frame changing by `frame_change` (for the
    /// centre and the one-ring; `None` beyond it). With `normal_direct` (`m` entries, row
    /// `l − 1`) the normal parts `n_f·(δd_l − Cᵀδb_l)` of the direct residual changes, `n_f` the
    /// frame's normal, are added to it for every row the motion touches.
    pub(crate) fn change(
        &self,
        a: usize,
        n: [f64; 3],
        frame_change: Option<[[f64; 3]; 2]>,
        mut normal_direct: Option<&mut [f64]>,
    ) -> FitChange {
        let mut out = FitChange {
            x: [[0.0; 3]; 9],
            squared_distance_change: 0.0,
        };
        let rows = if a == 0 { 1..self.d.len() } else { a..a + 1 };
        for l in rows {
            let dd = if a == 0 { n.map(|c| -c) } else { n };
            let dq = [0, 1].map(|t| dot(dd, self.frame[t]));
            let row = self.add_row_change(&mut out, l, dd, dq);
            if let Some(column) = normal_direct.as_deref_mut() {
                column[l - 1] += dot(row, self.normal);
            }
        }
        let d_eps = 0.01 * out.squared_distance_change / self.kept_count as f64;
        for (row, e) in out.x.iter_mut().zip(&self.eps_change) {
            for c in 0..3 {
                row[c] += d_eps * e[c];
            }
        }
        if let Some(dt) = frame_change {
            // δt = ω × t (the frame stays orthonormal): ω·t₁ = δt₂·n, ω·t₂ = −δt₁·n; the
            // part along n turns the plane in itself, which leaves the fitted surface, its H and
            // K and the residuals as they are (the cubic basis spans a rotation-invariant
            // space), so only the two tilts count.
            let omega = self.tilt_rates(dt);
            for (t, &w) in omega.iter().enumerate() {
                let tilt = &self.tilts[t];
                for (row, e) in out.x.iter_mut().zip(&tilt.x) {
                    for c in 0..3 {
                        row[c] += w * e[c];
                    }
                }
                if let Some(column) = normal_direct.as_deref_mut() {
                    for (c, e) in column.iter_mut().zip(&tilt.normal_direct) {
                        *c += w * e;
                    }
                }
            }
        }
        out
    }

    /// The frame's normal `n = t₁ × t₂`.
    pub(crate) fn normal(&self) -> [f64; 3] {
        self.normal
    }

    /// The tilt rates `ω = (δt₂·n, −δt₁·n)` of the frame change `[δt₁, δt₂]` (`δt = ω × t` up to
    /// a turn in the plane; [`CubicFitSensitivity::change`]).
    pub(crate) fn tilt_rates(&self, frame_change: [[f64; 3]; 2]) -> [f64; 2] {
        [
            dot(frame_change[1], self.normal),
            -dot(frame_change[0], self.normal),
        ]
    }

    /// Adds row `l`'s change under `δd_l = dd`, `δq_l = dq` to `out` (`ε` held) and returns
    /// its direct residual change `δd_l − Cᵀδb_l`.
    fn add_row_change(
        &self,
        out: &mut FitChange,
        l: usize,
        dd: [f64; 3],
        dq: [f64; 2],
    ) -> [f64; 3] {
        let db = basis_change(self.q[l], self.inv_h, dq);
        let mut row = dd;
        for (ck, &dbk) in self.coef.iter().zip(&db) {
            for c in 0..3 {
                row[c] -= ck[c] * dbk;
            }
        }
        let wl = self.w[l];
        if wl > 0.0 {
            let dd2 = 2.0 * dot(self.d[l], dd);
            out.squared_distance_change += dd2;
            let dw = -0.5 * wl.powi(3) * dd2;
            let v: [f64; 3] = std::array::from_fn(|c| wl * row[c] + dw * self.residuals[l][c]);
            // X += b_l ⊗ v + W_l δb_l ⊗ r_l, the two terms added in this order to each entry.
            let r = self.residuals[l];
            for ((xk, &bk), &dbk) in out.x.iter_mut().zip(&self.b[l]).zip(&db) {
                let wdb = wl * dbk;
                for c in 0..3 {
                    xk[c] += bk * v[c];
                    xk[c] += wdb * r[c];
                }
            }
        }
        row
    }

    /// The change under a unit tilt of the frame about `t₁` (`δt₂ = n`) or `t₂` (`δt₁ = −n`),
    /// no point moving: `δq_l = (0, d_l·n)` or `(−d_l·n, 0)`.
    fn tilt(&self, about: usize) -> Tilt {
        let mut out = FitChange {
            x: [[0.0; 3]; 9],
            squared_distance_change: 0.0,
        };
        let normal_direct = (1..self.d.len())
            .map(|l| {
                let h = dot(self.d[l], self.normal);
                let dq = if about == 0 { [0.0, h] } else { [-h, 0.0] };
                dot(self.add_row_change(&mut out, l, [0.0; 3], dq), self.normal)
            })
            .collect();
        Tilt {
            x: out.x,
            normal_direct,
        }
    }
}

/// `A R` (9×9 times 9×3).
fn multiply(a: &[[f64; 9]; 9], r: &Coefficients) -> Coefficients {
    std::array::from_fn(|i| {
        let mut row = [0.0; 3];
        for (aik, rk) in a[i].iter().zip(r) {
            for c in 0..3 {
                row[c] += aik * rk[c];
            }
        }
        row
    })
}

/// `x += s · b ⊗ v`.
fn add_outer(x: &mut Coefficients, b: &[f64; 9], v: [f64; 3], s: f64) {
    for (row, &bk) in x.iter_mut().zip(b) {
        for c in 0..3 {
            row[c] += s * bk * v[c];
        }
    }
}

/// `δb = (∂b/∂q)(q) δq` for the scaled basis `b = [u, v, u²/2, uv, v²/2, u³/6, u²v/2, uv²/2,
/// v³/6]`, `(u, v) = q · inv_h`.
fn basis_change(q: [f64; 2], inv_h: f64, dq: [f64; 2]) -> [f64; 9] {
    let (u, v) = (q[0] * inv_h, q[1] * inv_h);
    let (du, dv) = (dq[0] * inv_h, dq[1] * inv_h);
    [
        du,
        dv,
        u * du,
        du * v + u * dv,
        v * dv,
        0.5 * u * u * du,
        u * v * du + 0.5 * u * u * dv,
        0.5 * v * v * du + u * v * dv,
        0.5 * v * v * dv,
    ]
}

/// `⟨A, B⟩ = Σ A_kc B_kc`.
pub(crate) fn inner(a: &Coefficients, b: &Coefficients) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| x[0] * y[0] + x[1] * y[1] + x[2] * y[2])
        .sum()
}

/// `[δt₁, δt₂]` of the tangent frame for each of the points `0..=ring_len` (centre and one-ring)
/// moved along its direction `directions[ids[k]]`, by dual numbers of the frame alone; `None`
/// without a frame.
pub(crate) fn frame_derivatives(
    x: &[[f64; 3]],
    ids: &[u32],
    directions: &[[f64; 3]],
    ring_len: usize,
    closed: bool,
) -> Option<Vec<[[f64; 3]; 2]>> {
    let inner_points = &x[..=ring_len];
    let mut out = Vec::with_capacity(ring_len + 1);
    for first in (0..=ring_len).step_by(LANES) {
        let xd = seeded_points(inner_points, &ids[..=ring_len], directions, first);
        let frame: [[DualN<LANES>; 3]; 2] = tangent_frame(&xd, ring_len, closed)?;
        let count = LANES.min(ring_len + 1 - first);
        out.extend((0..count).map(|l| frame.map(|t| t.map(|c| c.d[l]))));
    }
    Some(out)
}
