//! The fit roughness `σ_i` of a vertex: how far its 2-ring lies from its own weighted cubic fit
//! (`docs/design.md` 4.1, *The roughness penalty*).
//!
//! At a vertex `x_0` with a closed fan the points are the centre, the one-ring and the 2-ring in
//! traversal order — the 3-ring where the 2-ring has fewer than [`MIN_POINTS`] points — fixed
//! by the connectivity alone. With the cubic fit of [`crate::cubic`] (steps 1–4: parameters
//! `q_k` by projection onto the plane of the area-weighted fan normal, row weights
//! `W_k = 1/√(d_k² + ε)`, `ε = 0.01 · mean d²`, scaled cubic coefficients `C`, 9×3) but without
//! the backfacing cull, the residuals
//!
//! ```text
//! R_k = (x_k − x_0) − Cᵀ b(q_k)                                   (k = 1 … m)
//! σ   = (1/m) Σ_k |R_k|² / ρ⁴,        ρ² = (1/m) Σ_k |x_k − x_0|²
//! ```
//!
//! are normal to the fan's tangent plane (`u` and `v` are basis functions, so the tangential
//! parts are fitted exactly). `σ` has the dimension of `H²`: a normal oscillation of amplitude
//! `ε` at the mesh scale gives `σ ≈ (ε/ρ²)²`, the size of the curvature it hides from a fit,
//! while on a smooth surface the residuals are the quartic Taylor terms, `|R_k| = O(ρ⁴)`, so
//! `σ = O(h⁴)`: `Σ_i A_i σ_i` is a consistent penalty that vanishes at order 4 under
//! refinement. Open fans (boundary vertices) and neighbourhoods whose normal matrix is not
//! positive definite get `σ = 0` and zero derivatives.
//!
//! [`RoughnessStencils::for_each_derivative`] differentiates `σ` exactly, by the adjoint of the
//! fit's normal equations ([`crate::cubic_sensitivity`]; checked against forward dual numbers
//! through the whole fit): `∂σ_i/∂s_j` for the displacements `x_j ← x_j + s_j d_j`, and the
//! Gauss–Newton matrix `(2/(m ρ⁴)) Σ_k (∂R_k/∂s)ᵀ(∂R_k/∂s)` over the neighbourhood (the scale
//! `ρ` held). Since `R_k = r_k n` in every configuration (`n = t₁ × t₂` of the moving frame),
//!
//! ```text
//! ∂R_k/∂s_a = (∂r_k/∂s_a) n + r_k ω_a,1 t₁ − r_k ω_a,0 t₂,    ω_a = (∂t₂/∂s_a·n, −∂t₁/∂s_a·n),
//! Σ_k ∂R_k/∂s_a · ∂R_k/∂s_b = Σ_k (∂r_k/∂s_a)(∂r_k/∂s_b) + (Σ_k r_k²) ω_a·ω_b,
//! ```
//!
//! so the block is formed from the `m` normal parts of each column and the frame's tilt rates
//! (zero beyond the one-ring), a third of the products of the `3m` rows.

use crate::cubic::{radius, CubicCoefficients};
use crate::cubic_sensitivity::{frame_derivatives, CubicFitSensitivity};
use crate::dual::{dot, sub, Real};
use crate::jacobian::tangent_frame_parameters;
use crate::jacobian_cubic::{cubic_basis, cubic_coefficients, cubic_residual, row_weights};
use crate::jacobian_cubic::{curvature_adjoints, curvature_change};
use crate::mesh_pass::{k_ring, planned_ids, MeshStencils};
use quadfit_mesh::{Connectivity, TriMesh};
use rayon::prelude::*;

/// The least number of points (centre excluded) of a roughness neighbourhood: below it the
/// 3-ring replaces the 2-ring. Twelve leaves three residual degrees of freedom over the nine
/// cubic unknowns (as [`crate::FitOptions::cubic_min_points`]).
pub const MIN_POINTS: usize = 12;

/// The fixed neighbourhood of every vertex's roughness `σ_i` (module docs), `N` vertices.
#[derive(Debug, Clone, PartialEq)]
pub struct RoughnessStencils {
    /// `offsets[i]..offsets[i + 1]` are vertex `i`'s entries (`N + 1`).
    offsets: Vec<usize>,
    /// The points of each neighbourhood: centre, one-ring in fan order, then the 2- (or 3-)
    /// ring; empty for open fans.
    indices: Vec<u32>,
    /// One-ring length of each vertex (`N`).
    ring_len: Vec<usize>,
}

/// `σ_i`, `∂σ_i/∂s` and the Gauss–Newton block of one vertex (module docs), its points in the
/// order of [`RoughnessStencils::neighbourhood`] (`p` of them; all zero for open fans).
#[derive(Debug, Clone, PartialEq)]
pub struct VertexRoughness {
    /// `σ_i`.
    pub roughness: f64,
    /// `∂σ_i/∂s_k` (`p`).
    pub gradient: Vec<f64>,
    /// `(2/(m ρ⁴)) Σ_k (∂R_k/∂s_a) · (∂R_k/∂s_b)`, `p × p` row-major: symmetric positive
    /// semi-definite; empty when only the gradient was asked for
    /// ([`RoughnessParts::Gradient`]).
    pub gauss_newton: Vec<f64>,
}

/// Which derivatives of `σ_i` a pass computes: the gradient alone serves a step that reuses
/// an earlier Gauss–Newton matrix (`docs/design.md` 4.1, *Fourteenth session*).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RoughnessParts {
    /// `σ_i`, `∂σ_i/∂s` and the Gauss–Newton block.
    GradientAndGaussNewton,
    /// `σ_i` and `∂σ_i/∂s` only ([`VertexRoughness::gauss_newton`] left empty); the gradient is
    /// bit for bit that of [`RoughnessParts::GradientAndGaussNewton`].
    Gradient,
}

/// Vertices per parallel chunk of [`RoughnessStencils::for_each_derivative`]: bounds the
/// Gauss–Newton blocks alive at once (about 3 KB each on 2-rings).
const CHUNK: usize = 2048;

impl RoughnessStencils {
    /// The neighbourhoods of the mesh with connectivity `conn` (module docs).
    pub fn new(conn: &Connectivity) -> Self {
        let rows: Vec<(Vec<u32>, usize)> = (0..conn.vertex_count())
            .into_par_iter()
            .map(|v| neighbourhood(conn, v))
            .collect();
        Self::from_rows(rows)
    }

    /// The neighbourhoods of the fit `stencils` (planned on the mesh with connectivity `conn`):
    /// a vertex with a closed fan whose plan uses the 2- or 3-ring gets those points, so the
    /// Gauss–Newton blocks lie in the fit's stencil, and so in the pattern of the curvature
    /// energies' Gram matrix; other vertices (one-ring plans, open fans) get none.
    pub fn of_stencils(stencils: &MeshStencils, conn: &Connectivity) -> Self {
        let rows: Vec<(Vec<u32>, usize)> = (0..conn.vertex_count())
            .into_par_iter()
            .map(|v| {
                let one = conn.one_ring(v);
                match stencils.plan(v) {
                    Some(plan) if plan.extended() && one.is_closed() => {
                        (planned_ids(conn, v, plan), one.neighbors().len())
                    }
                    _ => (Vec::new(), 0),
                }
            })
            .collect();
        Self::from_rows(rows)
    }

    fn from_rows(rows: Vec<(Vec<u32>, usize)>) -> Self {
        let n = rows.len();
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0);
        let mut indices = Vec::with_capacity(rows.iter().map(|(ids, _)| ids.len()).sum());
        let mut ring_len = Vec::with_capacity(n);
        for (ids, ring) in rows {
            indices.extend_from_slice(&ids);
            offsets.push(indices.len());
            ring_len.push(ring);
        }
        Self {
            offsets,
            indices,
            ring_len,
        }
    }

    /// Row pointers of the neighbourhoods (`N + 1`).
    pub fn offsets(&self) -> &[usize] {
        &self.offsets
    }

    /// The neighbourhoods' vertices, centre first (module docs).
    pub fn indices(&self) -> &[u32] {
        &self.indices
    }

    /// `σ_i` of every vertex of `mesh` (`N`; the mesh these stencils were built for).
    /// Parallel over vertices, each sequential: bit-identical whatever the thread count.
    pub fn roughness(&self, mesh: &TriMesh) -> Vec<f64> {
        self.roughness_reusing(mesh, None)
    }

    /// [`RoughnessStencils::roughness`], taking `σ_i` from `fitted[i]` wherever it is finite:
    /// the fit roughness of [`MeshStencils::refresh_with_roughness`] of the fit these stencils
    /// were built for ([`RoughnessStencils::of_stencils`]) on the same `mesh`, whose
    /// neighbourhoods are these; the other vertices' are computed here.
    ///
    /// # Panics
    /// If `fitted` is given without the stencils' vertex count.
    pub fn roughness_reusing(&self, mesh: &TriMesh, fitted: Option<&[f64]>) -> Vec<f64> {
        let n = self.ring_len.len();
        if let Some(f) = fitted {
            assert_eq!(f.len(), n, "one fitted roughness per vertex");
        }
        (0..n)
            .into_par_iter()
            .map(|v| {
                if self.offsets[v] == self.offsets[v + 1] {
                    return 0.0;
                }
                match fitted.map(|f| f[v]) {
                    Some(sigma) if sigma.is_finite() => sigma,
                    _ => {
                        let x = self.points(mesh, v);
                        roughness_of(&x, self.ring_len[v], radius(&x)).unwrap_or(0.0)
                    }
                }
            })
            .collect()
    }

    /// Vertex `v`'s neighbourhood: centre, one-ring in fan order, then the further rings (empty
    /// for open fans).
    pub fn neighbourhood(&self, v: usize) -> &[u32] {
        &self.indices[self.offsets[v]..self.offsets[v + 1]]
    }

    /// Calls `visit(v, d)` for every vertex in increasing order with its [`VertexRoughness`]
    /// for the displacements `x_j ← x_j + s_j d_j`, `d = directions` (`N` 3-vectors). Chunks of
    /// vertices are computed in parallel, each vertex sequentially, and visited in order:
    /// bit-identical whatever the thread count.
    ///
    /// # Panics
    /// If `directions` or `mesh` do not have the stencils' vertex count.
    pub fn for_each_derivative(
        &self,
        mesh: &TriMesh,
        directions: &[[f64; 3]],
        visit: impl FnMut(usize, &VertexRoughness) + Send,
    ) {
        let n = self.ring_len.len();
        assert_eq!(directions.len(), n, "one direction per vertex");
        assert_eq!(mesh.vertex_count(), n, "the stencils' mesh");
        in_chunks(
            n,
            |v| {
                let parts = RoughnessParts::GradientAndGaussNewton;
                self.vertex_derivatives(mesh, v, directions, false, parts).0
            },
            visit,
        );
    }

    /// The vertex count.
    pub(crate) fn vertex_count(&self) -> usize {
        self.ring_len.len()
    }

    fn points(&self, mesh: &TriMesh, v: usize) -> Vec<[f64; 3]> {
        let p = mesh.positions();
        self.indices[self.offsets[v]..self.offsets[v + 1]]
            .iter()
            .map(|&j| p[j as usize])
            .collect()
    }

    /// [`VertexRoughness`] of vertex `v`, and with `curvature` the derivatives `(∂H/∂s_a,
    /// ∂K/∂s_a)` of the same fit's curvature (the plain cubic fit of the curvature Jacobian
    /// with nothing culled: [`crate::jacobian_cubic`]'s `cubic_curvature_derivatives`), in the
    /// neighbourhood's order (`None` without a fit); the Gauss–Newton block only if `parts`
    /// asks for it.
    pub(crate) fn vertex_derivatives(
        &self,
        mesh: &TriMesh,
        v: usize,
        directions: &[[f64; 3]],
        curvature: bool,
        parts: RoughnessParts,
    ) -> (VertexRoughness, Option<Vec<(f64, f64)>>) {
        let ids = self.neighbourhood(v);
        let p = ids.len();
        let x = self.points(mesh, v);
        let with_block = parts == RoughnessParts::GradientAndGaussNewton;
        let zero = || VertexRoughness {
            roughness: 0.0,
            gradient: vec![0.0; p],
            gauss_newton: if with_block {
                vec![0.0; p * p]
            } else {
                Vec::new()
            },
        };
        if x.is_empty() {
            return (zero(), None);
        }
        let h = radius(&x);
        let ring = self.ring_len[v];
        let m = p - 1;
        let kept: Vec<bool> = (0..p).map(|k| k > 0).collect();
        let fit = (m >= 9 && h > 0.0)
            .then(|| CubicFitSensitivity::new(&x, ring, true, &kept, 1.0 / h))
            .flatten();
        let frames = frame_derivatives(&x, ids, directions, ring, true);
        let (Some(fit), Some(frames)) = (fit, frames) else {
            return (zero(), None);
        };
        // Without a tangent plane the curvature has no derivatives (the Jacobian then takes
        // central differences), but the roughness still does.
        let adjoints = curvature
            .then(|| curvature_adjoints(&fit, 1.0 / h))
            .flatten();
        let mut curvature_row = Vec::with_capacity(if curvature { p } else { 0 });
        let mut out = VertexRoughness {
            roughness: 0.0,
            gradient: vec![0.0; p],
            gauss_newton: Vec::new(),
        };
        let r = fit.residuals();
        let mean_d2 = x[1..]
            .iter()
            .fold(0.0, |acc, &e| acc + dot(sub(e, x[0]), sub(e, x[0])))
            / m as f64;
        let factor = 1.0 / (m as f64 * mean_d2 * mean_d2);
        let sum = r[1..].iter().fold(0.0, |acc, &e| acc + dot(e, e));
        out.roughness = sum * factor;
        // The residuals are normal to the frame, R_l = r_l n, in every configuration (module
        // docs), so ∂R_l/∂s = (∂r_l/∂s) n − r_l ((n·∂t₁/∂s) t₁ + (n·∂t₂/∂s) t₂): the normal
        // parts (column a contiguous, row l − 1) and the frame's tilt rates ω carry all of
        // ∂R/∂s (module docs of `cubic_sensitivity`: δr_l = δd_l − Cᵀδb_l − δCᵀ b_l).
        let n = fit.normal();
        let normal_residuals: Vec<f64> = r[1..].iter().map(|&e| dot(e, n)).collect();
        let mut normal_changes = vec![0.0; m * p];
        let mut tilt_rates = Vec::with_capacity(p);
        let y = basis_times_inverse(&fit, m);
        for (a, &j) in ids.iter().enumerate() {
            let frame_change = frames.get(a).copied();
            let column = &mut normal_changes[a * m..(a + 1) * m];
            let change = fit.change(a, directions[j as usize], frame_change, Some(&mut *column));
            subtract_coefficient_change(column, &change.x, &y, n);
            let d_sum = dot_product(&normal_residuals, column);
            let d_factor = -2.0 * factor * (change.squared_distance_change / m as f64) / mean_d2;
            out.gradient[a] = d_factor * sum + factor * 2.0 * d_sum;
            if with_block {
                tilt_rates.push(frame_change.map_or([0.0; 2], |dt| fit.tilt_rates(dt)));
            }
            if let Some(adjoints) = &adjoints {
                curvature_row.push(curvature_change(adjoints, &change.x));
            }
        }
        if with_block {
            out.gauss_newton =
                gauss_newton_block(&normal_changes, m, &tilt_rates, sum, 2.0 * factor);
        }
        (out, adjoints.map(|_| curvature_row))
    }
}

/// Calls `visit(v, compute(v))` for `v = 0 … n − 1` in order: chunks of [`CHUNK`] vertices
/// computed in parallel (each vertex sequentially), chunk `k + 1` while chunk `k` is visited.
/// Bit-identical whatever the thread count.
pub(crate) fn in_chunks<R: Send + Sync>(
    n: usize,
    compute: impl Fn(usize) -> R + Sync,
    mut visit: impl FnMut(usize, &R) + Send,
) {
    let chunk = |first: usize| -> Vec<R> {
        (first..n.min(first + CHUNK))
            .into_par_iter()
            .map(&compute)
            .collect()
    };
    let mut current = chunk(0);
    for first in (0..n).step_by(CHUNK) {
        let next_first = first + CHUNK;
        let visited = std::mem::take(&mut current);
        let (next, ()) = rayon::join(
            || (next_first < n).then(|| chunk(next_first)),
            // The visited chunk is dropped here, beside the next one's computation, not by
            // the calling thread between chunks (its frees were serial work: 2048 vertices of
            // three vectors each).
            || {
                for (k, row) in visited.iter().enumerate() {
                    visit(first + k, row);
                }
                drop(visited);
            },
        );
        current = next.unwrap_or_default();
    }
}

/// `(B M⁻¹)ᵀ` (9 × m, row `k` contiguous), `B` the fit's basis rows `b_1 … b_m` (m × 9).
fn basis_times_inverse(fit: &CubicFitSensitivity, m: usize) -> Vec<f64> {
    let inverse = fit.inverse();
    let basis = &fit.basis()[1..];
    let mut y = vec![0.0; 9 * m];
    // Row k of Y: y_kl = Σ_c b_lc (M⁻¹)_ck, summed over c in increasing order.
    for (k, yk) in y.chunks_exact_mut(m).enumerate() {
        let column: [f64; 9] = std::array::from_fn(|c| inverse[c][k]);
        for (ykl, bl) in yk.iter_mut().zip(basis) {
            *ykl = bl.iter().zip(&column).fold(0.0, |acc, (b, i)| acc + b * i);
        }
    }
    y
}

/// Subtracts the normal part of `B δC = B M⁻¹ X` from `column` (`m` rows, row `l − 1`), which
/// holds the normal parts of the direct residual changes `δd_l − Cᵀδb_l`: the normal parts
/// `n·∂R_l/∂s_a` of one column of `∂R/∂s` result; `y = (B M⁻¹)ᵀ` ([`basis_times_inverse`]).
fn subtract_coefficient_change(column: &mut [f64], x: &[[f64; 3]; 9], y: &[f64], n: [f64; 3]) {
    let m = column.len();
    for (k, xk) in x.iter().enumerate() {
        axpy(-dot(*xk, n), &y[k * m..(k + 1) * m], column);
    }
}

/// `scale · (∂R/∂s)ᵀ(∂R/∂s)` (p × p, row-major, symmetric) from the normal parts `normal`
/// (`p` columns of `m` rows, [`subtract_coefficient_change`]) and the tilt rates `ω_a` of the frame:
/// the tangential parts `t₁·∂R_l/∂s_a = r_l ω_a,1`, `t₂·∂R_l/∂s_a = −r_l ω_a,0` add
/// `(Σ_l r_l²) ω_a·ω_b`, `squared_residuals = Σ_l r_l²`.
fn gauss_newton_block(
    normal: &[f64],
    m: usize,
    tilt_rates: &[[f64; 2]],
    squared_residuals: f64,
    scale: f64,
) -> Vec<f64> {
    let p = tilt_rates.len();
    let mut g = vec![0.0; p * p];
    for a in 0..p {
        let ca = &normal[a * m..(a + 1) * m];
        let wa = tilt_rates[a];
        for b in a..p {
            let wb = tilt_rates[b];
            let tangential = squared_residuals * (wa[0] * wb[0] + wa[1] * wb[1]);
            let value = scale * (dot_product(ca, &normal[b * m..(b + 1) * m]) + tangential);
            g[a * p + b] = value;
            g[b * p + a] = value;
        }
    }
    g
}

/// `y += s x`.
fn axpy(s: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += s * xi;
    }
}

/// `x · y` with four interleaved partial sums (a fixed order: the same bits on every run).
fn dot_product(x: &[f64], y: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (xc, yc) = (x.chunks_exact(4), y.chunks_exact(4));
    let tail: f64 = xc
        .remainder()
        .iter()
        .zip(yc.remainder())
        .map(|(a, b)| a * b)
        .sum();
    for (a, b) in xc.zip(yc) {
        for i in 0..4 {
            acc[i] += a[i] * b[i];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// Vertex `v`'s neighbourhood (module docs) and its one-ring length; empty for open fans.
fn neighbourhood(conn: &Connectivity, v: usize) -> (Vec<u32>, usize) {
    let one = conn.one_ring(v);
    if !one.is_closed() {
        return (Vec::new(), 0);
    }
    let mut seen = Vec::new();
    let mut ids = vec![v as u32];
    ids.extend_from_slice(one.neighbors());
    let base = ids.len();
    k_ring(conn, v, 2, &mut seen, &mut ids);
    if ids.len() - 1 < MIN_POINTS {
        ids.truncate(base);
        k_ring(conn, v, 3, &mut seen, &mut ids);
    }
    (ids, one.neighbors().len())
}

/// `σ` (module docs) from a cubic fit of the mesh pass ([`crate::cubic`], steps 1–4) of
/// `points` (centre first) with parameters `params` and row weights `weights` (both aligned
/// with `points`), scaled coefficients `coefficients` and basis radius `h`: the fit of `σ`
/// itself when every point but the centre has a positive weight (nothing culled or coincident),
/// which is checked here, and the solve was a Cholesky one without a refit, which the caller
/// checks; `None` otherwise, and with fewer than nine points beside the centre. Equal to
/// [`RoughnessStencils::roughness`] up to rounding (the frames differ by a turn in the plane,
/// which leaves the residuals as they are, and the solves by their arithmetic).
pub(crate) fn roughness_of_cubic_fit(
    points: &[[f64; 3]],
    params: &[[f64; 2]],
    weights: &[f64],
    coefficients: &CubicCoefficients,
    h: f64,
) -> Option<f64> {
    let m = points.len().checked_sub(1)?;
    let aligned = params.len() == points.len() && weights.len() == points.len();
    if m < 9 || !aligned || !weights[1..].iter().all(|&w| w > 0.0) {
        return None;
    }
    let inv_h = 1.0 / h;
    let coef: [[f64; 3]; 9] =
        std::array::from_fn(|a| std::array::from_fn(|c| coefficients[(a, c)]));
    let (mut squared_residuals, mut squared_distances) = (0.0, 0.0);
    for (p, &q) in points[1..].iter().zip(&params[1..]) {
        let d = sub(*p, points[0]);
        // The mesh pass's basis (its arithmetic, so the fit's own residuals).
        let b: [f64; 9] = crate::cubic::cubic_basis(q, inv_h).into();
        let r = cubic_residual(d, &b, &coef);
        squared_residuals += dot(r, r);
        squared_distances += dot(d, d);
    }
    let mean_d2 = squared_distances / m as f64;
    let sigma = squared_residuals / (m as f64 * mean_d2 * mean_d2);
    sigma.is_finite().then_some(sigma)
}

/// `σ` of the points `x` (module docs); `None` without a tangent plane or a positive definite
/// normal matrix.
fn roughness_of<T: Real>(x: &[[T; 3]], ring_len: usize, h: f64) -> Option<T> {
    let (r, factor) = residuals(x, ring_len, h)?;
    Some(r.iter().fold(T::constant(0.0), |acc, &e| acc + dot(e, e)) * factor)
}

/// The residuals `R_k` (`k = 1 … m`) of the weighted cubic fit and `1/(m ρ⁴)` (module docs).
fn residuals<T: Real>(x: &[[T; 3]], ring_len: usize, h: f64) -> Option<(Vec<[T; 3]>, T)> {
    let m = x.len() - 1;
    if m < 9 || h.is_nan() || h <= 0.0 {
        return None;
    }
    let inv_h = T::constant(1.0 / h);
    let q = tangent_frame_parameters(x, ring_len, true)?;
    let d: Vec<[T; 3]> = x.iter().map(|&p| sub(p, x[0])).collect();
    let kept: Vec<bool> = (0..x.len()).map(|k| k > 0).collect();
    let w = row_weights(&d, &kept)?;
    let coef = cubic_coefficients(&q, &d, &w, inv_h)?;
    let residuals: Vec<[T; 3]> = (1..x.len())
        .map(|k| cubic_residual(d[k], &cubic_basis(q[k], inv_h), &coef))
        .collect();
    let mean_d2 = d[1..]
        .iter()
        .fold(T::constant(0.0), |acc, &e| acc + dot(e, e))
        / T::constant(m as f64);
    let factor = T::constant(1.0) / (T::constant(m as f64) * mean_d2 * mean_d2);
    Some((residuals, factor))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dual::norm;
    use quadfit_mesh::shapes::valence_irregular_sphere;

    fn irregular_sphere() -> TriMesh {
        valence_irregular_sphere(2, 3)
    }

    /// `Σ_i A_i σ_i` on valence-irregular unit spheres, levels 2–5: order 4 in `h` (module
    /// docs), fitted by least squares over the levels.
    #[test]
    fn roughness_of_a_smooth_surface_vanishes_at_order_four() {
        let (mut lh, mut ls) = (Vec::new(), Vec::new());
        for level in 2..=5 {
            let mesh = valence_irregular_sphere(level, 3);
            let conn = Connectivity::build(&mesh).unwrap();
            let sigma = RoughnessStencils::new(&conn).roughness(&mesh);
            let mean = sigma.iter().sum::<f64>() / sigma.len() as f64;
            let h = (4.0 * std::f64::consts::PI / mesh.vertex_count() as f64).sqrt();
            lh.push(h.ln());
            ls.push(mean.ln());
        }
        let n = lh.len() as f64;
        let (mh, ms) = (lh.iter().sum::<f64>() / n, ls.iter().sum::<f64>() / n);
        let slope = lh
            .iter()
            .zip(&ls)
            .map(|(h, s)| (h - mh) * (s - ms))
            .sum::<f64>()
            / lh.iter().map(|h| (h - mh) * (h - mh)).sum::<f64>();
        assert!(slope > 3.5, "order {slope}");
    }

    #[test]
    fn a_bump_at_the_mesh_scale_raises_the_roughness_by_the_curvature_it_hides() {
        let mesh = valence_irregular_sphere(4, 3);
        let conn = Connectivity::build(&mesh).unwrap();
        let st = RoughnessStencils::new(&conn);
        let smooth: f64 = st.roughness(&mesh).iter().sum();
        let mut bumped = mesh.clone();
        let mut p = mesh.positions().to_vec();
        // ε = 0.005 at h ≈ 0.077: a hidden curvature ε/h² ≈ 0.8, so σ ≈ 0.1–0.6 at the
        // vertices whose neighbourhoods hold the bump, against ≈ 1e-6 each on the sphere.
        p[10] = p[10].map(|c| c * 1.005);
        bumped.set_positions(p).unwrap();
        let rough: f64 = st.roughness(&bumped).iter().sum();
        assert!(rough > 10.0 * smooth, "{smooth} {rough}");
    }

    /// The adjoint derivatives (`cubic_sensitivity`) equal forward dual numbers through the
    /// whole fit to rounding: gradient and Gauss–Newton block.
    #[test]
    fn adjoint_derivatives_equal_the_dual_numbers_of_the_roughness() {
        use crate::dual::DualN;
        use crate::jacobian::{seeded_points, LANES};
        let mesh = irregular_sphere();
        let conn = Connectivity::build(&mesh).unwrap();
        let st = RoughnessStencils::new(&conn);
        let dirs: Vec<[f64; 3]> = (0..mesh.vertex_count())
            .map(|i| {
                let t = i as f64 * 0.754_877_666_2;
                [(t * 3.1).sin(), (t * 1.7).cos(), (t * 2.3).sin() + 0.3]
            })
            .collect();
        let mut rows = Vec::new();
        st.for_each_derivative(&mesh, &dirs, |_, r| rows.push(r.clone()));
        for v in (0..mesh.vertex_count()).step_by(11) {
            let ids = st.neighbourhood(v);
            let (p, x) = (ids.len(), st.points(&mesh, v));
            let mut gradient = vec![0.0; p];
            let mut dr = vec![[0.0; 3]; (p - 1) * p];
            for first in (0..p).step_by(LANES) {
                let xd = seeded_points(&x, ids, &dirs, first);
                let (res, f) = residuals(&xd, st.ring_len[v], radius(&x)).unwrap();
                let s = res.iter().fold(DualN::constant(0.0), |a, &r| a + dot(r, r)) * f;
                for l in 0..LANES.min(p - first) {
                    gradient[first + l] = s.d[l];
                    for (k, r) in res.iter().enumerate() {
                        dr[k * p + first + l] = r.map(|c| c.d[l]);
                    }
                }
            }
            let scale = gradient.iter().fold(0.0f64, |m, g| m.max(g.abs()));
            for (a, g) in gradient.iter().enumerate() {
                assert!(
                    (g - rows[v].gradient[a]).abs() < 1e-10 * scale,
                    "vertex {v} point {a}"
                );
            }
            let factor = rows[v].roughness / res_sum(&x, st.ring_len[v]);
            let gn = &rows[v].gauss_newton;
            let gn_scale = gn.iter().fold(0.0f64, |m, g| m.max(g.abs()));
            for a in 0..p {
                for b in 0..p {
                    let g: f64 = (0..p - 1).map(|k| dot(dr[k * p + a], dr[k * p + b])).sum();
                    assert!((2.0 * factor * g - gn[a * p + b]).abs() < 1e-10 * gn_scale);
                }
            }
        }
    }

    /// The fit roughness that a refresh returns equals `σ` to rounding wherever it is finite,
    /// is finite at the closed cubic fits that keep every point, and is NaN where the fit is
    /// not σ's (open fans, culled points): on a bumped irregular sphere with the cubic and
    /// corrected schemes, and on an open cap.
    #[test]
    fn a_refresh_returns_the_roughness_of_its_own_fits() {
        use crate::{compute_stencils, FitOptions, Scheme};
        let sphere = irregular_sphere();
        let mut bumped = sphere.clone();
        let mut p = sphere.positions().to_vec();
        for (i, q) in p.iter_mut().enumerate() {
            let f = 1.0 + 0.02 * ((i * 7919) % 13) as f64 / 13.0;
            *q = q.map(|c| c * f);
        }
        bumped.set_positions(p).unwrap();
        // An open cap: the sphere's vertices with z > −0.3.
        let kept: Vec<bool> = sphere.positions().iter().map(|q| q[2] > -0.3).collect();
        let mut index = vec![u32::MAX; kept.len()];
        let mut positions = Vec::new();
        for (i, q) in sphere.positions().iter().enumerate() {
            if kept[i] {
                index[i] = positions.len() as u32;
                positions.push(*q);
            }
        }
        let faces: Vec<[u32; 3]> = sphere
            .faces()
            .iter()
            .filter(|f| f.iter().all(|&v| kept[v as usize]))
            .map(|f| f.map(|v| index[v as usize]))
            .collect();
        let cap = TriMesh::new(positions, faces).unwrap();
        for scheme in [Scheme::Cubic, Scheme::Corrected] {
            for mesh in [&bumped, &cap] {
                let conn = Connectivity::build(mesh).unwrap();
                let opts = FitOptions {
                    scheme,
                    ..FitOptions::default()
                };
                let mut st = compute_stencils(mesh, &conn, &opts);
                let fitted = st.refresh_with_roughness(mesh, &conn).unwrap();
                let rough = RoughnessStencils::of_stencils(&st, &conn);
                let sigma = rough.roughness(mesh);
                let scale = sigma.iter().fold(0.0f64, |m, s| m.max(s.abs()));
                assert!(scale > 0.0);
                let mut finite = 0;
                for (v, (&f, &s)) in fitted.iter().zip(&sigma).enumerate() {
                    if rough.neighbourhood(v).is_empty() {
                        assert!(f.is_nan(), "vertex {v} has no roughness neighbourhood");
                        continue;
                    }
                    if f.is_finite() {
                        finite += 1;
                        assert!((f - s).abs() <= 1e-12 * scale, "vertex {v}: {f} vs {s}");
                    }
                }
                let closed = (0..mesh.vertex_count())
                    .filter(|&v| conn.one_ring(v).is_closed())
                    .count();
                assert!(
                    finite >= closed * 9 / 10,
                    "{finite} of {closed} closed fans"
                );
                // Reusing the fitted values gives σ again.
                let reused = rough.roughness_reusing(mesh, Some(&fitted));
                for (r, s) in reused.iter().zip(&sigma) {
                    assert!((r - s).abs() <= 1e-9 * scale);
                }
            }
        }
    }

    /// `Σ_k |R_k|²` of the points `x`.
    fn res_sum(x: &[[f64; 3]], ring_len: usize) -> f64 {
        let (r, _) = residuals(x, ring_len, radius(x)).unwrap();
        r.iter().map(|&e| dot(e, e)).sum()
    }

    #[test]
    fn derivatives_match_central_differences_of_the_roughness() {
        let mesh = irregular_sphere();
        let conn = Connectivity::build(&mesh).unwrap();
        let st = RoughnessStencils::new(&conn);
        let mut p_all = mesh.positions().to_vec();
        for (i, q) in p_all.iter_mut().enumerate() {
            let f = 1.0 + 0.01 * ((i * 7919) % 13) as f64 / 13.0;
            *q = q.map(|c| c * f);
        }
        let mut m = mesh.clone();
        m.set_positions(p_all.clone()).unwrap();
        let dirs: Vec<[f64; 3]> = p_all
            .iter()
            .map(|q| {
                let l = norm(*q);
                q.map(|c| c / l)
            })
            .collect();
        let mut rows = Vec::new();
        st.for_each_derivative(&m, &dirs, |_, r| rows.push(r.clone()));
        let sigma = st.roughness(&m);
        assert!(rows.iter().zip(&sigma).all(|(r, s)| r.roughness == *s));
        let eps = 1e-6;
        let mut worst: f64 = 0.0;
        for v in [0usize, 5, 17, 40] {
            let ids = st.neighbourhood(v);
            let p = ids.len();
            for (e, &j) in ids.iter().enumerate() {
                let j = j as usize;
                let shifted = |t: f64| {
                    let mut q = p_all.clone();
                    q[j] = std::array::from_fn(|c| p_all[j][c] + t * dirs[j][c]);
                    let mut mm = m.clone();
                    mm.set_positions(q).unwrap();
                    st.roughness(&mm)[v]
                };
                let fd = (shifted(eps) - shifted(-eps)) / (2.0 * eps);
                let exact = rows[v].gradient[e];
                worst = worst.max((fd - exact).abs() / (1.0 + exact.abs()));
            }
            // The Gauss–Newton block is symmetric positive semi-definite: sᵀGs ≥ 0.
            let g = &rows[v].gauss_newton;
            for a in 0..p {
                for b in 0..p {
                    assert_eq!(g[a * p + b], g[b * p + a]);
                }
            }
            for seed in 0..5usize {
                let s: Vec<f64> = (0..p)
                    .map(|a| (((a + 3) * (seed + 7) * 7919) % 23) as f64 / 23.0 - 0.5)
                    .collect();
                let q: f64 = (0..p)
                    .flat_map(|a| (0..p).map(move |b| (a, b)))
                    .map(|(a, b)| s[a] * g[a * p + b] * s[b])
                    .sum();
                assert!(q >= -1e-12 * g.iter().map(|x| x.abs()).sum::<f64>(), "{q}");
            }
        }
        assert!(worst < 1e-5, "worst relative mismatch {worst}");
    }
}
