//! Exact derivatives of the fitted curvatures with respect to the stencil points.
//!
//! At vertex `i` the fit of Algorithm 3.1 is a smooth function of its stencil points as long as
//! the neighbourhood plan (which points, which parametrization) stays fixed: the parameters
//! `q_k(x)` (normalized angles (Algorithm 3.1 step 1) or tangent projection), the normal matrix
//! `M(q) = Σ_k b_k b_kᵀ`, the derivatives `X = M⁻¹ Σ_k b_k (x_k − x_i)ᵀ` (3.2) and from them the
//! fundamental forms,
//!
//! ```text
//! H = (b11 g22 − 2 b12 g12 + b22 g11) / (2 det g),     K = (b11 b22 − b12²) / det g,
//! ```
//!
//! which equal `½ nᵀ Σ_j w^Δ_j x_j` and `½ nᵀ Σ_j w^□_j x_j` (3.7): Δ and □ of the fitted surface
//! applied to its own coordinates give `2Hn` and `2Kn`. [`MeshStencils::curvature_jacobian`]
//! differentiates this function by forward-mode dual numbers ([`crate::dual`]): seeding stencil
//! point `j` of vertex `i` with `x_j + ε d_j` gives `∂H_i/∂s_j` and `∂K_i/∂s_j` (eight points per
//! evaluation, one derivative lane each)
//! for the displacement `x_j ← x_j + s_j d_j` (the flows use `d_j` = the normal of `j`).
//! The scale `h` only scales the basis (Remark 3.1), which leaves a full-rank fit unchanged, so it
//! is held constant.
//!
//! The cubic fits of [`crate::Scheme::Cubic`] and [`crate::Scheme::Corrected`] are
//! differentiated with their 0/1 choices (which points the backfacing cull keeps, corrected or
//! plain cubic) held at the mesh pass's like the plan: the corrected fit by the same dual
//! numbers ([`crate::jacobian_cubic`]), the plain cubic fit by the adjoint of its normal
//! equations ([`crate::cubic_sensitivity`]; the same derivatives to rounding, at a fraction of
//! the cost);
//! with [`crate::FitOptions::cubic_refit`] on they give [`JacobianError::CubicRefit`]
//! ([`MeshStencils::try_curvature_jacobian`]).
//!
//! Rank-deficient fits (the minimum-norm solution of Remark 3.1, rank < 6) are not smooth in
//! this sense; there the derivative is a central difference of the fit (step `1e-6 h`), and the
//! count of such vertices is reported. Unfitted vertices have `H = K = 0` and zero derivatives.

use crate::cubic::row_weights;
use crate::dual::{cross, dot, norm, scale, sub, DualN, Real};
use crate::jacobian_cubic::{cubic_curvature, cubic_curvature_derivatives};
use crate::mesh_pass::{apply_held_cull, cull_normals, planned_ids, MeshStencils};
use crate::parametrization::COINCIDENT_RELATIVE;
use crate::vertex::{fan_normal, fit_planned, FitPlan, FitScratch, Neighborhood, WeightSlices};
use crate::vertex_curvature::VertexStatus;
use crate::StencilLayout;
use quadfit_mesh::{Connectivity, TriMesh};
use rayon::prelude::*;

/// `∂H_i/∂s_j` and `∂K_i/∂s_j` for every stencil entry, aligned with
/// [`MeshStencils::indices`] (the same pattern as Δ and □).
#[derive(Debug, Clone, PartialEq)]
pub struct CurvatureJacobian {
    /// `∂H_i/∂s_j`, one value per stencil entry.
    pub mean: Vec<f64>,
    /// `∂K_i/∂s_j`, one value per stencil entry.
    pub gaussian: Vec<f64>,
    /// Vertices whose derivative is a central difference (rank-deficient fits).
    pub finite_difference_vertices: usize,
}

impl CurvatureJacobian {
    /// An empty Jacobian with room for `entries` stencil entries.
    pub(crate) fn with_capacity(entries: usize) -> Self {
        Self {
            mean: Vec::with_capacity(entries),
            gaussian: Vec::with_capacity(entries),
            finite_difference_vertices: 0,
        }
    }

    /// Appends the next vertex's row (stored order), a central difference when `fd`.
    pub(crate) fn push_row(&mut self, row: &[(f64, f64)], fd: bool) {
        self.finite_difference_vertices += usize::from(fd);
        self.mean.extend(row.iter().map(|e| e.0));
        self.gaussian.extend(row.iter().map(|e| e.1));
    }
}

/// Why [`MeshStencils::try_curvature_jacobian`] cannot differentiate the fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum JacobianError {
    /// The stencils were computed with [`crate::FitOptions::cubic_refit`] on for a scheme that
    /// fits cubics: the refit's frame is not differentiated (see
    /// [`crate::FitOptions::has_curvature_jacobian`]).
    #[error("the curvature Jacobian is not implemented for the cubic fits with cubic_refit (turn it off)")]
    CubicRefit,
}

/// The stencil points of one vertex in fit order: centre, one-ring, used 2-ring (cubic plans:
/// 2- or 3-ring), and for cubic plans the vertex normals of the backfacing cull.
pub(crate) struct OrderedStencil {
    pub(crate) ids: Vec<u32>,
    pub(crate) points: Vec<[f64; 3]>,
    pub(crate) ring_len: usize,
    pub(crate) closed: bool,
    extended: bool,
    normals: Vec<[f64; 3]>,
}

impl OrderedStencil {
    fn gather(
        mesh: &TriMesh,
        conn: &Connectivity,
        v: usize,
        plan: FitPlan,
        cull_normals: &[[f64; 3]],
    ) -> Self {
        let ring = conn.one_ring(v).neighbors();
        let ids = planned_ids(conn, v, plan);
        let p = mesh.positions();
        let normals = if cull_normals.is_empty() {
            Vec::new()
        } else {
            ids[1..].iter().map(|&j| cull_normals[j as usize]).collect()
        };
        Self {
            points: ids.iter().map(|&j| p[j as usize]).collect(),
            ids,
            ring_len: ring.len(),
            closed: conn.one_ring(v).is_closed(),
            extended: plan.extended(),
            normals,
        }
    }

    /// Which points the mesh pass's cubic fit keeps (positive row weight; index 0, the centre,
    /// `false`), by the mesh pass's own rule ([`crate::cubic`]'s `row_weights`).
    fn kept(&self) -> Option<Vec<bool>> {
        let ring = &self.points[1..=self.ring_len];
        let n0 = fan_normal(&Neighborhood::one_ring(self.points[0], ring, self.closed))?;
        let mut w = Vec::new();
        row_weights(&self.points, &self.normals, n0, self.radius(), &mut w);
        Some(w.iter().map(|&x| x > 0.0).collect())
    }

    /// A stencil of the points `points` (vertex ids `0..`), no cull normals: for tests.
    #[cfg(test)]
    pub(crate) fn of_points(points: Vec<[f64; 3]>, ring_len: usize, closed: bool) -> Self {
        Self {
            ids: (0..points.len() as u32).collect(),
            points,
            ring_len,
            closed,
            extended: true,
            normals: Vec::new(),
        }
    }

    /// `h = max_k |x_k − x_0|` ([`crate::cubic`]'s `radius`).
    pub(crate) fn radius(&self) -> f64 {
        crate::cubic::radius(&self.points)
    }
}

/// Parameters `q_k` of the stencil points (`q_0 = 0`), as in `fit_planned`.
fn parameters<T: Real>(s: &OrderedStencil, x: &[[T; 3]], h: f64) -> Option<Vec<[T; 2]>> {
    if s.extended {
        tangent_parameters(s, x)
    } else {
        Some(angle_parameters(s, x, h))
    }
}

/// Algorithm 3.1 step 1 (see `parametrization::normalized_angle_params`).
fn angle_parameters<T: Real>(s: &OrderedStencil, x: &[[T; 3]], h: f64) -> Vec<[T; 2]> {
    let zero = T::constant(0.0);
    let c = x[0];
    let d: Vec<[T; 3]> = x[1..=s.ring_len].iter().map(|&p| sub(p, c)).collect();
    let usable: Vec<usize> = (0..d.len())
        .filter(|&k| norm(d[k]).value() > COINCIDENT_RELATIVE * h)
        .collect();
    let angle = |a: [T; 3], b: [T; 3]| norm(cross(a, b)).atan2(dot(a, b));
    let mut alpha = vec![None; d.len()];
    let mut total = zero;
    for w in usable.windows(2) {
        let a = angle(d[w[0]], d[w[1]]);
        alpha[w[0]] = Some(a);
        total = total + a;
    }
    if let (true, Some(&first), Some(&last)) = (s.closed, usable.first(), usable.last()) {
        let a = angle(d[last], d[first]);
        alpha[last] = Some(a);
        total = total + a;
    }
    let factor = if s.closed && total.value() > 0.0 {
        T::constant(std::f64::consts::TAU) / total
    } else {
        T::constant(1.0)
    };
    let mut q = vec![[zero, zero]; x.len()];
    let mut theta = zero;
    for &k in &usable {
        let r = norm(d[k]);
        q[k + 1] = [r * theta.cos(), r * theta.sin()];
        if let Some(a) = alpha[k] {
            theta = theta + factor * a;
        }
    }
    q
}

/// Tangent projection onto the plane of the area-weighted fan normal (the adaptive scheme's
/// extended neighbourhoods; see `vertex::fan_normal` and `tangent_projection_params`).
pub(crate) fn tangent_parameters<T: Real>(s: &OrderedStencil, x: &[[T; 3]]) -> Option<Vec<[T; 2]>> {
    tangent_frame_parameters(x, s.ring_len, s.closed)
}

/// [`tangent_parameters`] of the points `x` (centre, `ring_len` one-ring points in fan order,
/// then any others), the fan closed or open.
pub(crate) fn tangent_frame_parameters<T: Real>(
    x: &[[T; 3]],
    ring_len: usize,
    closed: bool,
) -> Option<Vec<[T; 2]>> {
    Some(frame_parameters(&tangent_frame(x, ring_len, closed)?, x))
}

/// `q_k = ((x_k − x_0)·t₁, (x_k − x_0)·t₂)` in the frame `[t₁, t₂]` (`q_0 = 0`).
pub(crate) fn frame_parameters<T: Real>(frame: &[[T; 3]; 2], x: &[[T; 3]]) -> Vec<[T; 2]> {
    let c = x[0];
    let zero = T::constant(0.0);
    let mut q = vec![[zero, zero]];
    q.extend(x[1..].iter().map(|&p| {
        let d = sub(p, c);
        [dot(d, frame[0]), dot(d, frame[1])]
    }));
    q
}

/// The tangent frame `[t₁, t₂]` of [`tangent_frame_parameters`]: `n` the area-weighted fan
/// normal of the centre `x[0]` and the one-ring `x[1..=ring_len]`, `t₁` the first ring edge
/// projected onto `n^⊥` (a coordinate axis where that vanishes), `t₂ = n × t₁`. It depends on
/// the centre and the one-ring only.
pub(crate) fn tangent_frame<T: Real>(
    x: &[[T; 3]],
    ring_len: usize,
    closed: bool,
) -> Option<[[T; 3]; 2]> {
    let zero = T::constant(0.0);
    let c = x[0];
    let ring = &x[1..=ring_len];
    let pairs = if closed {
        ring.len()
    } else {
        ring.len().saturating_sub(1)
    };
    let mut sum = [zero; 3];
    for k in 0..pairs {
        let f = cross(sub(ring[k], c), sub(ring[(k + 1) % ring.len()], c));
        sum = [sum[0] + f[0], sum[1] + f[1], sum[2] + f[2]];
    }
    let n = normalized(sum)?;
    let e = sub(ring[0], c);
    let projected = sub(e, scale(n, dot(e, n)));
    let t1 = normalized(projected).unwrap_or_else(|| {
        let nv = n.map(T::value);
        let axis = if nv[0].abs() < 0.9 {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, 1.0, 0.0]
        };
        let a = axis.map(T::constant);
        normalized(sub(a, scale(n, dot(a, n)))).unwrap_or([zero, zero, T::constant(1.0)])
    });
    Some([t1, cross(n, t1)])
}

fn normalized<T: Real>(a: [T; 3]) -> Option<[T; 3]> {
    let l = norm(a);
    (l.value() > 0.0 && l.value().is_finite()).then(|| scale(a, T::constant(1.0) / l))
}

/// Solves `M X = R` (`N×N` SPD, three right-hand sides) by Cholesky; `None` when a pivot is
/// not positive.
pub(crate) fn cholesky_solve<T: Real, const N: usize>(
    m: &[[T; N]; N],
    r: &[[T; 3]; N],
) -> Option<[[T; 3]; N]> {
    Some(cholesky_substitute(&cholesky_factor(m)?, r))
}

/// The lower Cholesky factor `L` of `M = L Lᵀ` (`N×N` SPD); `None` when a pivot is not positive.
pub(crate) fn cholesky_factor<T: Real, const N: usize>(m: &[[T; N]; N]) -> Option<[[T; N]; N]> {
    let zero = T::constant(0.0);
    let mut l = [[zero; N]; N];
    for j in 0..N {
        let d = l[j][..j].iter().fold(m[j][j], |d, &x| d - x * x);
        if !(d.value() > 0.0 && d.value().is_finite()) {
            return None;
        }
        let ljj = d.sqrt();
        l[j][j] = ljj;
        for i in j + 1..N {
            let s = (0..j).fold(m[i][j], |s, k| s - l[i][k] * l[j][k]);
            l[i][j] = s / ljj;
        }
    }
    Some(l)
}

/// `X = (L Lᵀ)⁻¹ R` by forward and back substitution with the factor `L` of
/// [`cholesky_factor`].
pub(crate) fn cholesky_substitute<T: Real, const N: usize>(
    l: &[[T; N]; N],
    r: &[[T; 3]; N],
) -> [[T; 3]; N] {
    let zero = T::constant(0.0);
    let mut y = [[zero; 3]; N];
    for i in 0..N {
        for c in 0..3 {
            let mut s = r[i][c];
            for k in 0..i {
                s = s - l[i][k] * y[k][c];
            }
            y[i][c] = s / l[i][i];
        }
    }
    let mut x = [[zero; 3]; N];
    for i in (0..N).rev() {
        for c in 0..3 {
            let mut s = y[i][c];
            for k in i + 1..N {
                s = s - l[k][i] * x[k][c];
            }
            x[i][c] = s / l[i][i];
        }
    }
    x
}

/// `H` and `K` of the fitted surface at the centre `x[0]` (module docs), or `None` when the
/// normal matrix is not positive definite or the fit has no tangent plane.
fn fitted_curvature<T: Real>(s: &OrderedStencil, x: &[[T; 3]], h: f64) -> Option<(T, T)> {
    let q = parameters(s, x, h)?;
    let inv_h = T::constant(1.0 / h);
    let coef = quadratic_fit(&q, |k| sub(x[k], x[0]), inv_h)?;
    curvature_of_scaled_rows(std::array::from_fn(|i| coef[i + 1]), inv_h)
}

/// The scaled coefficients (6×3, rows `1, h x_u, h x_v, h² x_uu, h² x_uv, h² x_vv`) of the
/// unweighted quadratic fit (module [`crate::fit`]) of `data(k)` at the parameters `q_k`,
/// `k ≥ 1`, with the centre `q_0` in the normal matrix; `None` when that is not positive
/// definite.
pub(crate) fn quadratic_fit<T: Real>(
    q: &[[T; 2]],
    data: impl Fn(usize) -> [T; 3],
    inv_h: T,
) -> Option<[[T; 3]; 6]> {
    let half = T::constant(0.5);
    let zero = T::constant(0.0);
    let mut m = [[zero; 6]; 6];
    let mut r = [[zero; 3]; 6];
    for (k, qk) in q.iter().enumerate() {
        let (u, v) = (qk[0] * inv_h, qk[1] * inv_h);
        let b = [T::constant(1.0), u, v, half * u * u, u * v, half * v * v];
        for a in 0..6 {
            for c in 0..6 {
                m[a][c] = m[a][c] + b[a] * b[c];
            }
        }
        if k > 0 {
            let d = data(k);
            for a in 0..6 {
                for c in 0..3 {
                    r[a][c] = r[a][c] + b[a] * d[c];
                }
            }
        }
    }
    cholesky_solve(&m, &r)
}

/// `H` and `K` from the scaled rows `h x_u, h x_v, h² x_uu, h² x_uv, h² x_vv` of a fit.
pub(crate) fn curvature_of_scaled_rows<T: Real>(rows: [[T; 3]; 5], inv_h: T) -> Option<(T, T)> {
    let inv_h2 = inv_h * inv_h;
    let row = |i: usize, f: T| rows[i].map(|x| x * f);
    curvature_of_derivatives(
        row(0, inv_h),
        row(1, inv_h),
        row(2, inv_h2),
        row(3, inv_h2),
        row(4, inv_h2),
    )
}

/// `H` and `K` (module docs) of a fitted surface with derivatives `x_u, x_v, x_uu, x_uv, x_vv`
/// at the centre; `None` without a tangent plane.
fn curvature_of_derivatives<T: Real>(
    xu: [T; 3],
    xv: [T; 3],
    xuu: [T; 3],
    xuv: [T; 3],
    xvv: [T; 3],
) -> Option<(T, T)> {
    let n = normalized(cross(xu, xv))?;
    let (g11, g12, g22) = (dot(xu, xu), dot(xu, xv), dot(xv, xv));
    let det = g11 * g22 - g12 * g12;
    if det.value().partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    let (b11, b12, b22) = (dot(n, xuu), dot(n, xuv), dot(n, xvv));
    let mean = (b11 * g22 - T::constant(2.0) * b12 * g12 + b22 * g11) / (T::constant(2.0) * det);
    let gauss = (b11 * b22 - b12 * b12) / det;
    Some((mean, gauss))
}

/// Directions per evaluation of the fit (lanes of [`DualN`]).
pub(crate) const LANES: usize = 8;

/// The stencil `points` (vertex ids `ids`) as dual numbers, point `first + l` seeded with its
/// direction `directions[ids[first + l]]` in lane `l` (`l < LANES`), the others constant.
pub(crate) fn seeded_points(
    points: &[[f64; 3]],
    ids: &[u32],
    directions: &[[f64; 3]],
    first: usize,
) -> Vec<[DualN<LANES>; 3]> {
    points
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let lane = k.wrapping_sub(first);
            let d = directions[ids[k] as usize];
            std::array::from_fn(|c| {
                let mut v = DualN::constant(p[c]);
                if lane < LANES {
                    v.d[lane] = d[c];
                }
                v
            })
        })
        .collect()
}

/// `(∂H/∂s_k, ∂K/∂s_k)` for every stencil point `k` of one vertex (fit order), by dual numbers,
/// `LANES` points per evaluation of `fit` (the points to `(H, K)`); `None` when the fit is not
/// smooth there (module docs).
pub(crate) fn dual_derivatives(
    s: &OrderedStencil,
    directions: &[[f64; 3]],
    fit: impl Fn(&[[DualN<LANES>; 3]]) -> Option<(DualN<LANES>, DualN<LANES>)>,
) -> Option<Vec<(f64, f64)>> {
    let mut out = Vec::with_capacity(s.ids.len());
    for first in (0..s.ids.len()).step_by(LANES) {
        let x = seeded_points(&s.points, &s.ids, directions, first);
        let (mean, gauss) = fit(&x)?;
        let count = LANES.min(s.ids.len() - first);
        out.extend((0..count).map(|l| (mean.d[l], gauss.d[l])));
    }
    Some(out)
}

/// Central differences of the mesh pass's own fit (the fallback for rank-deficient fits).
fn difference_derivatives(
    s: &OrderedStencil,
    plan: FitPlan,
    directions: &[[f64; 3]],
    opts: &crate::FitOptions,
) -> Vec<(f64, f64)> {
    let eps = 1e-6 * s.radius();
    let mut scratch = FitScratch::default();
    let n = s.points.len();
    let mut buffers: [Vec<f64>; 2] = [vec![0.0; n], vec![0.0; n]];
    let mut curvature = |points: &[[f64; 3]]| -> (f64, f64) {
        let [laplace, gh] = &mut buffers;
        let mut slices = WeightSlices {
            laplace,
            gh,
            grad: [&mut [], &mut [], &mut []],
            diamond: [&mut [], &mut [], &mut []],
        };
        let ring = &points[1..=s.ring_len];
        let extra = if s.extended {
            &points[1 + s.ring_len..]
        } else {
            &[]
        };
        let nb = Neighborhood::one_ring(points[0], ring, s.closed)
            .with_extra(extra)
            .with_normals(&s.normals);
        fit_planned(&nb, opts, &plan, &mut scratch, &mut slices).map_or((0.0, 0.0), |g| {
            (g.curvature.mean_curvature, g.curvature.gaussian_curvature)
        })
    };
    let mut x = s.points.clone();
    let mut out = Vec::with_capacity(n);
    for (k, &j) in s.ids.iter().enumerate() {
        let d = directions[j as usize];
        x[k] = [0, 1, 2].map(|c| s.points[k][c] + eps * d[c]);
        let plus = curvature(&x);
        x[k] = [0, 1, 2].map(|c| s.points[k][c] - eps * d[c]);
        let minus = curvature(&x);
        x[k] = s.points[k];
        out.push((
            (plus.0 - minus.0) / (2.0 * eps),
            (plus.1 - minus.1) / (2.0 * eps),
        ));
    }
    out
}

impl MeshStencils {
    /// `∂H_i/∂s_j` and `∂K_i/∂s_j` for the displacements `x_j ← x_j + s_j d_j`, `d =
    /// directions` (`N` 3-vectors), with every vertex's neighbourhood as planned (see the
    /// module docs). `mesh` must be the mesh these stencils were last computed or refreshed on.
    /// Parallel over vertices, each vertex sequential: bit-identical whatever the thread count.
    ///
    /// # Panics
    /// If `directions` or `mesh` do not have this stencil set's vertex count, or if the
    /// stencils fit cubics with [`crate::FitOptions::cubic_refit`] on (see
    /// [`MeshStencils::try_curvature_jacobian`]).
    pub fn curvature_jacobian(
        &self,
        mesh: &TriMesh,
        conn: &Connectivity,
        directions: &[[f64; 3]],
    ) -> CurvatureJacobian {
        match self.try_curvature_jacobian(mesh, conn, directions) {
            Ok(j) => j,
            Err(e) => panic!("{e}"),
        }
    }

    /// [`MeshStencils::curvature_jacobian`], or [`JacobianError::CubicRefit`] for cubic fits
    /// refitted in the fitted normal's frame (instead of silently differentiating a different
    /// fit).
    ///
    /// # Panics
    /// If `directions` or `mesh` do not have this stencil set's vertex count.
    pub fn try_curvature_jacobian(
        &self,
        mesh: &TriMesh,
        conn: &Connectivity,
        directions: &[[f64; 3]],
    ) -> Result<CurvatureJacobian, JacobianError> {
        let cull = self.jacobian_cull(mesh, conn, directions)?;
        let n = self.vertex_count();
        let rows: Vec<(Vec<(f64, f64)>, bool)> = (0..n)
            .into_par_iter()
            .map(|v| {
                self.vertex_jacobian(mesh, conn, v, directions, &cull, |s, kept| {
                    cubic_curvature_derivatives(s, directions, kept)
                })
            })
            .collect();
        let mut jacobian = CurvatureJacobian::with_capacity(self.indices().len());
        for (row, fd) in &rows {
            jacobian.push_row(row, *fd);
        }
        Ok(jacobian)
    }

    /// The cull normals of the Jacobian's cubic fits, after checking the inputs: the error
    /// of [`MeshStencils::try_curvature_jacobian`].
    ///
    /// # Panics
    /// If `directions` or `mesh` do not have this stencil set's vertex count.
    pub(crate) fn jacobian_cull(
        &self,
        mesh: &TriMesh,
        conn: &Connectivity,
        directions: &[[f64; 3]],
    ) -> Result<Vec<[f64; 3]>, JacobianError> {
        let options = self.options();
        if !options.has_curvature_jacobian() {
            return Err(JacobianError::CubicRefit);
        }
        let n = self.vertex_count();
        assert_eq!(directions.len(), n, "one direction per vertex");
        assert_eq!(mesh.vertex_count(), n, "the stencils' mesh");
        Ok(cull_normals(mesh, conn, options))
    }

    /// One row in the stored order, and whether it is a finite difference; the plain cubic
    /// fit's derivatives (fit order) come from `plain_cubic(stencil, kept)`.
    pub(crate) fn vertex_jacobian(
        &self,
        mesh: &TriMesh,
        conn: &Connectivity,
        v: usize,
        directions: &[[f64; 3]],
        cull: &[[f64; 3]],
        plain_cubic: impl FnOnce(&OrderedStencil, &[bool]) -> Option<Vec<(f64, f64)>>,
    ) -> (Vec<(f64, f64)>, bool) {
        let stored = &self.indices()[self.offsets()[v]..self.offsets()[v + 1]];
        let mut row = vec![(0.0, 0.0); stored.len()];
        let Some(plan) = self.plan(v) else {
            return (row, false);
        };
        if !self.vertices()[v].status.is_fitted() {
            return (row, false);
        }
        let status = self.vertices()[v].status;
        let mut s =
            OrderedStencil::gather(mesh, conn, v, plan, if plan.cubic { cull } else { &[] });
        let held = self.held_cull_of(v);
        if plan.cubic && !held.is_empty() {
            apply_held_cull(&mut s.normals, held, cull[v]);
        }
        let dual = if status.is_rank_deficient() {
            None
        } else if let VertexStatus::Cubic { corrected, .. } = status {
            s.kept().and_then(|kept| {
                if corrected {
                    dual_derivatives(&s, directions, |x| cubic_curvature(&s, x, &kept, true))
                } else {
                    plain_cubic(&s, &kept)
                }
            })
        } else {
            let h = s.radius();
            dual_derivatives(&s, directions, |x| fitted_curvature(&s, x, h))
        };
        let fd = dual.is_none();
        let values =
            dual.unwrap_or_else(|| difference_derivatives(&s, plan, directions, self.options()));
        for (&j, value) in s.ids.iter().zip(values) {
            let pos = match self.layout() {
                StencilLayout::CenterFirst => stored.iter().position(|&x| x == j),
                StencilLayout::SortedColumns => stored.binary_search(&j).ok(),
            }
            .expect("the ordered stencil holds the stored points");
            row[pos] = value;
        }
        (row, fd)
    }
}
