//! One vertex: Algorithm 3.1 from its points to weights and curvatures.

use crate::corrected::fit_corrected;
use crate::cubic::{cubic_well_posed, fit_cubic, CubicInverse, CubicStencil};
use crate::fit::{
    pseudo_inverse, scaled_basis, scaled_moments, scaled_normal_matrix, FitMethod, PseudoInverse,
};
use crate::geometry::{principal_curvatures, principal_directions, Derivatives, FundamentalForms};
use crate::operators::{omega, Forms, PointWeights};
use crate::parametrization::{
    normalized_angle_params, tangent_projection_params, whiten, Parametrization,
};
use crate::roughness::roughness_of_cubic_fit;
use crate::vertex_curvature::{VertexCurvature, VertexStatus};
use crate::{FitOptions, Scheme};
use nalgebra::Vector6;
use quadfit_mesh::Vec3;
use thiserror::Error;

/// Why a vertex could not be fitted. The mesh pass reports such vertices and gives them zero
/// weights and zero curvature (never NaN).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum FitError {
    /// The vertex has no neighbours.
    #[error("vertex has no neighbours")]
    NoNeighbors,
    /// Every stencil point coincides with the centre.
    #[error("all neighbours coincide with the vertex")]
    AllPointsCoincident,
    /// The fitted `x_u × x_v` vanishes (collinear neighbours, or a fold): no tangent plane.
    #[error("the fitted surface has no tangent plane (degenerate neighbourhood)")]
    NoTangentPlane,
    /// A computed quantity was not finite.
    #[error("the fit produced a non-finite value")]
    NonFinite,
}

/// The points of one vertex's stencil.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Neighborhood<'a> {
    /// Position of the vertex `x_i`.
    pub center: [f64; 3],
    /// Its ordered one-ring `x_{i_1} … x_{i_n}` (see `quadfit_mesh::OneRing`).
    pub ring: &'a [[f64; 3]],
    /// Whether the fan is closed (interior vertex) or open (boundary vertex).
    pub closed: bool,
    /// Candidate extra points (the 2-ring) for [`Scheme::Adaptive`], the points beyond the
    /// one-ring for [`Scheme::Cubic`] (2-ring, or 2- and 3-ring); empty for the paper scheme.
    pub extra: &'a [[f64; 3]],
    /// Unit vertex normals of `ring` then `extra` (same order), for the backfacing cull of
    /// [`Scheme::Cubic`] (a point with `n_j · n_0 ≤ 0` gets weight zero, `n_0` the fan normal of
    /// the centre); empty: no cull. Ignored by the quadratic schemes.
    pub normals: &'a [[f64; 3]],
}

impl<'a> Neighborhood<'a> {
    /// A one-ring neighbourhood (no extra points).
    pub fn one_ring(center: [f64; 3], ring: &'a [[f64; 3]], closed: bool) -> Self {
        Self {
            center,
            ring,
            closed,
            extra: &[],
            normals: &[],
        }
    }

    /// A one-ring with candidate 2-ring points for the adaptive scheme.
    pub fn with_extra(self, extra: &'a [[f64; 3]]) -> Self {
        Self { extra, ..self }
    }

    /// The same neighbourhood with vertex normals of `ring` then `extra` for the cubic
    /// scheme's backfacing cull (see [`Neighborhood::normals`]).
    pub fn with_normals(self, normals: &'a [[f64; 3]]) -> Self {
        Self { normals, ..self }
    }
}

/// Weights of all four operators over the stencil points `[x_i, ring…, extra used…]`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StencilWeights {
    /// Δ weights (3.5); they sum to zero.
    pub laplace: Vec<f64>,
    /// □ weights (3.6); they sum to zero.
    pub gh: Vec<f64>,
    /// ∇ weights (3.3), one array per component (`grad[c][k]`: component `c` at point `k`),
    /// as the mesh pass stores them ([`crate::VertexStencil::grad`]).
    pub grad: [Vec<f64>; 3],
    /// ◇ weights (3.4), one array per component, like `grad`.
    pub diamond: [Vec<f64>; 3],
}

/// `a[r]`, or `a` itself when it is empty (an operator that is not stored).
pub(crate) fn sub_or_empty(a: &mut [f64], r: std::ops::Range<usize>) -> &mut [f64] {
    if a.is_empty() {
        a
    } else {
        &mut a[r]
    }
}

/// Mutable slices that receive one vertex's weights (all of the stencil's length); the vector
/// operators ∇ and ◇ one slice per component, as the global matrices store them, or all six
/// empty when those operators are not stored.
pub(crate) struct WeightSlices<'s> {
    pub laplace: &'s mut [f64],
    pub gh: &'s mut [f64],
    pub grad: [&'s mut [f64]; 3],
    pub diamond: [&'s mut [f64]; 3],
}

impl WeightSlices<'_> {
    /// The sub-slices `r` of all eight arrays.
    pub(crate) fn range(&mut self, r: std::ops::Range<usize>) -> WeightSlices<'_> {
        WeightSlices {
            laplace: &mut self.laplace[r.clone()],
            gh: &mut self.gh[r.clone()],
            grad: self.grad.each_mut().map(|g| sub_or_empty(g, r.clone())),
            diamond: self.diamond.each_mut().map(|d| sub_or_empty(d, r.clone())),
        }
    }

    /// Whether ∇ and ◇ weights are stored.
    pub(crate) fn has_vector(&self) -> bool {
        !self.grad[0].is_empty()
    }

    /// All eight arrays, scalar ones first.
    pub(crate) fn arrays(&mut self) -> [&mut [f64]; 8] {
        let [gx, gy, gz] = self.grad.each_mut();
        let [dx, dy, dz] = self.diamond.each_mut();
        [
            &mut *self.laplace,
            &mut *self.gh,
            &mut **gx,
            &mut **gy,
            &mut **gz,
            &mut **dx,
            &mut **dy,
            &mut **dz,
        ]
    }

    /// Writes the weights `weight_at(k)` of the points `k = 1 … len − 1` and gives the centre
    /// `w_0 = −Σ_{k≥1} w_k` in every array, so each row annihilates constants exactly. The
    /// vector weights are used only when ∇ and ◇ are stored.
    pub(crate) fn write_points(
        &mut self,
        len: usize,
        mut weight_at: impl FnMut(usize) -> PointWeights,
    ) {
        let vector = self.has_vector();
        let WeightSlices {
            laplace,
            gh,
            grad,
            diamond,
        } = self;
        let (mut sl, mut sg) = (0.0, 0.0);
        let (mut sgrad, mut sdia) = ([0.0; 3], [0.0; 3]);
        for k in 1..len {
            let (l, g, vector_weights) = weight_at(k);
            laplace[k] = l;
            gh[k] = g;
            sl += l;
            sg += g;
            if let (true, Some((gr, di))) = (vector, vector_weights) {
                for c in 0..3 {
                    grad[c][k] = gr[c];
                    diamond[c][k] = di[c];
                    sgrad[c] += gr[c];
                    sdia[c] += di[c];
                }
            }
        }
        laplace[0] = -sl;
        gh[0] = -sg;
        if vector {
            for c in 0..3 {
                grad[c][0] = -sgrad[c];
                diamond[c][0] = -sdia[c];
            }
        }
    }

    /// Sets every weight to zero.
    pub(crate) fn clear(&mut self) {
        for a in self.arrays() {
            a.fill(0.0);
        }
    }
}

/// Geometry of the fitted surface at one vertex: the per-vertex result a mesh pass stores
/// ([`VertexCurvature`]: normal, curvatures, how it was fitted) and what a single fit also has.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VertexGeometry {
    /// Unit normal `x_u × x_v / |x_u × x_v|` (outward for counter-clockwise rings),
    /// `H = ½ Σ_j w^Δ_j nᵀx_j` (3.7), `K = ½ Σ_j w^□_j nᵀx_j`, principal curvatures and
    /// directions, and how the normal equations were solved (`Svd { rank }` out of 6 basis
    /// functions for the quadratic fit, out of 9 for the cubic one of [`Scheme::Cubic`]).
    pub curvature: VertexCurvature,
    /// Fitted derivatives at the vertex (3.2).
    pub derivatives: Derivatives,
    /// Mean-curvature normal `½ Σ_j w^Δ_j x_j = H n` (3.7).
    pub mean_curvature_normal: [f64; 3],
    /// Gaussian-curvature normal `½ Σ_j w^□_j x_j = K n`.
    pub gaussian_curvature_normal: [f64; 3],
    /// Condition estimate of the scaled normal matrix (of the Jacobi-equilibrated one for the
    /// cubic fit).
    pub condition: f64,
    /// Number of stencil points used (centre included).
    pub stencil_len: usize,
    /// Parametrization used.
    pub parametrization: Parametrization,
}

/// Everything Algorithm 3.1 gives at one vertex: geometry and weights.
#[derive(Debug, Clone, PartialEq)]
pub struct VertexFit {
    /// Fitted geometry (normal, curvatures, derivatives).
    pub geometry: VertexGeometry,
    /// `H` (shortcut for `geometry.curvature.mean_curvature`).
    pub mean_curvature: f64,
    /// `K` (shortcut for `geometry.curvature.gaussian_curvature`).
    pub gaussian_curvature: f64,
    /// Weights over `[x_i, ring…, extra…]` (extra points only when the adaptive scheme used them).
    pub weights: StencilWeights,
}

/// Reusable buffers of one fit (explicit so a mesh pass allocates them once per thread).
#[derive(Debug, Default, Clone)]
pub(crate) struct FitScratch {
    params: Vec<[f64; 2]>,
    points: Vec<[f64; 3]>,
    weights: Vec<f64>,
    /// The last well-posed cubic plan's inverse, which the fit right after it (same points,
    /// their row weights and parameters still in `weights` and `params`) takes instead of
    /// recomputing them; consumed by every fit.
    planned: Option<CubicInverse>,
    /// The normalized-angle parameters of the one-ring that the last [`needs_extension`]
    /// computed (before whitening), which the one-ring fit right after it (same ring, same
    /// `h`) takes instead of recomputing them; `ring_params_planned` says whether they are
    /// there, and every fit consumes it.
    ring_params: Vec<[f64; 2]>,
    ring_params_planned: bool,
    /// Whether a cubic fit should leave its fit roughness in `roughness`.
    pub(crate) wants_roughness: bool,
    /// The last fit's roughness `σ` where its cubic solve is the roughness fit
    /// ([`crate::roughness::roughness_of_cubic_fit`]); set by every fit when `wants_roughness`.
    pub(crate) roughness: Option<f64>,
}

/// Algorithm 3.1 at one vertex with the chosen scheme (see [`Scheme`]).
///
/// With [`Scheme::Cubic`] the cubic fit uses `ring` and all of `extra` (pass the 2-ring there)
/// when the fan is closed and the fit is well posed, otherwise the quadratic fit of the same
/// points ([`VertexStatus::is_cubic`] of [`VertexGeometry::curvature`] says which).
///
/// ```
/// use quadfit_stencil::{fit_vertex, FitOptions, Neighborhood};
/// let ring = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]];
/// let fit = fit_vertex(&Neighborhood::one_ring([0.0; 3], &ring, true), &FitOptions::paper()).unwrap();
/// // Valence 4 is underdetermined: the minimum-norm fit of Remark 3.1 (rank 5 of 6).
/// let curvature = fit.geometry.curvature;
/// assert_eq!(curvature.status.method(), Some(quadfit_stencil::FitMethod::Svd { rank: 5 }));
/// assert_eq!(curvature.normal, [0.0, 0.0, 1.0]);
/// assert!(fit.weights.laplace.iter().sum::<f64>().abs() < 1e-12);
/// ```
pub fn fit_vertex(nb: &Neighborhood, opts: &FitOptions) -> Result<VertexFit, FitError> {
    let mut scratch = FitScratch::default();
    let plan = plan_fit(nb, opts, &mut scratch)?;
    let n = plan.len;
    let mut arrays: [Vec<f64>; 8] = std::array::from_fn(|_| vec![0.0; n]);
    let [laplace, gh, gx, gy, gz, dx, dy, dz] = &mut arrays;
    let geometry = fit_planned(
        nb,
        opts,
        &plan,
        &mut scratch,
        &mut WeightSlices {
            laplace,
            gh,
            grad: [gx, gy, gz],
            diamond: [dx, dy, dz],
        },
    )?;
    let [laplace, gh, gx, gy, gz, dx, dy, dz] = arrays;
    let w = StencilWeights {
        laplace,
        gh,
        grad: [gx, gy, gz],
        diamond: [dx, dy, dz],
    };
    Ok(VertexFit {
        mean_curvature: geometry.curvature.mean_curvature,
        gaussian_curvature: geometry.curvature.gaussian_curvature,
        geometry,
        weights: w,
    })
}

/// Which points a vertex's fit uses and how it is fitted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FitPlan {
    /// Stencil length `1 + ring + (extra if extended)`.
    pub len: usize,
    /// Rings used: 1 (one-ring only), 2 (plus the 2-ring), 3 (plus 2- and 3-ring). The extra
    /// points of the neighbourhood are used iff `rings > 1`.
    pub rings: u8,
    /// Cubic fit ([`Scheme::Cubic`]) rather than quadratic.
    pub cubic: bool,
}

impl FitPlan {
    /// Whether the extra points (beyond the one-ring) are used.
    pub(crate) fn extended(&self) -> bool {
        self.rings > 1
    }
}

/// Radius `h = max_k |x_k − x_i|` of a set of points around `center`.
fn radius(center: [f64; 3], pts: &[[f64; 3]]) -> f64 {
    let c = Vec3::from(center);
    pts.iter()
        .map(|&p| (Vec3::from(p) - c).norm())
        .fold(0.0, f64::max)
}

/// Whether the adaptive scheme must extend the neighbourhood beyond the one-ring: fewer than
/// five usable ring points, or a rank-deficient or ill-conditioned one-ring fit (see
/// [`FitOptions::max_condition`]). Looks at `nb.ring` only, so callers can gather the 2-ring
/// just for the vertices that need it. Always `false` for [`Scheme::Paper`].
pub(crate) fn needs_extension(
    nb: &Neighborhood,
    opts: &FitOptions,
    scratch: &mut FitScratch,
) -> Result<bool, FitError> {
    scratch.ring_params_planned = false;
    if nb.ring.is_empty() {
        return Err(FitError::NoNeighbors);
    }
    if opts.scheme == Scheme::Paper {
        return Ok(false);
    }
    let h = radius(nb.center, nb.ring);
    if !(h > 0.0 && h.is_finite()) {
        return Ok(true);
    }
    scratch.params.clear();
    scratch.params.push([0.0, 0.0]);
    let usable = normalized_angle_params(nb.center, nb.ring, nb.closed, h, &mut scratch.params);
    scratch.ring_params.clone_from(&scratch.params);
    scratch.ring_params_planned = true;
    let well_posed = usable >= 5 && {
        let inv = whiten(&mut scratch.params);
        let p = pseudo_inverse(&scaled_normal_matrix(&scratch.params, inv), opts);
        p.method.is_full_rank() && p.condition <= opts.max_condition
    };
    Ok(!well_posed)
}

/// The plan for a neighbourhood whose candidate extra points are `extra_len` many: extended
/// when the one-ring needs it and there is something to add.
pub(crate) fn plan_with(ring_len: usize, extend: bool, extra_len: usize) -> FitPlan {
    plan_rings(ring_len, if extend { 2 } else { 1 }, extra_len, false)
}

/// The plan of a fit over the one-ring and, with `rings > 1`, its `extra_len` extra points
/// (one-ring only when there are none).
pub(crate) fn plan_rings(ring_len: usize, rings: u8, extra_len: usize, cubic: bool) -> FitPlan {
    let rings = if extra_len > 0 { rings } else { 1 };
    FitPlan {
        len: 1 + ring_len + if rings > 1 { extra_len } else { 0 },
        rings,
        cubic,
    }
}

/// Whether the cubic fit of the one-ring plus all extra points of `nb` is well posed (see
/// [`crate::cubic::cubic_well_posed`]); `false` for open fans and when there is no fan normal.
/// When it is, the scratch keeps the normal matrix's inverse for the fit of the same points.
pub(crate) fn cubic_plan_ok(
    nb: &Neighborhood,
    opts: &FitOptions,
    scratch: &mut FitScratch,
) -> bool {
    scratch.planned = None;
    if !nb.closed || nb.ring.is_empty() {
        return false;
    }
    let Some(n0) = fan_normal(nb) else {
        return false;
    };
    let FitScratch {
        params,
        points,
        weights,
        planned,
        ..
    } = scratch;
    gather_points(nb, true, points);
    let normals = nb.normals;
    let well_posed = cubic_well_posed(points, normals, n0, nb.ring[0], opts, params, weights);
    *planned = well_posed;
    planned.is_some()
}

/// `points` ← the centre, the one-ring and, when `extended`, the extra (2- or 3-ring) points.
fn gather_points(nb: &Neighborhood, extended: bool, points: &mut Vec<[f64; 3]>) {
    points.clear();
    points.push(nb.center);
    points.extend_from_slice(nb.ring);
    if extended {
        points.extend_from_slice(nb.extra);
    }
}

/// [`needs_extension`] and [`plan_with`] for a neighbourhood that carries its extra points.
pub(crate) fn plan_fit(
    nb: &Neighborhood,
    opts: &FitOptions,
    scratch: &mut FitScratch,
) -> Result<FitPlan, FitError> {
    if nb.ring.is_empty() {
        return Err(FitError::NoNeighbors);
    }
    if opts.scheme.fits_cubics() && nb.closed {
        let rings = if nb.extra.is_empty() { 1 } else { 2 };
        let cubic = cubic_plan_ok(nb, opts, scratch);
        return Ok(plan_rings(nb.ring.len(), rings, nb.extra.len(), cubic));
    }
    let extend = needs_extension(nb, opts, scratch)?;
    Ok(plan_with(nb.ring.len(), extend, nb.extra.len()))
}

/// Area-weighted normal of the fan `Σ_k (x_k − x_i) × (x_{k+1} − x_i)` (unit), the normal
/// estimate of the tangent-projection parametrization.
pub(crate) fn fan_normal(nb: &Neighborhood) -> Option<Vec3> {
    let c = Vec3::from(nb.center);
    let n = nb.ring.len();
    let pairs = if nb.closed { n } else { n.saturating_sub(1) };
    let sum = (0..pairs).fold(Vec3::default(), |acc, k| {
        acc + (Vec3::from(nb.ring[k]) - c).cross(Vec3::from(nb.ring[(k + 1) % n]) - c)
    });
    sum.normalized()
}

/// Runs the fit as planned, writing the weights into `out` and returning the geometry.
pub(crate) fn fit_planned(
    nb: &Neighborhood,
    opts: &FitOptions,
    plan: &FitPlan,
    scratch: &mut FitScratch,
    out: &mut WeightSlices,
) -> Result<VertexGeometry, FitError> {
    let FitScratch {
        params,
        points,
        weights,
        planned,
        ring_params,
        ring_params_planned,
        wants_roughness,
        roughness,
    } = scratch;
    *roughness = None;
    let planned = planned.take();
    let ring_params_planned = std::mem::take(ring_params_planned);
    gather_points(nb, plan.extended(), points);
    let h = radius(nb.center, points);
    if !(h > 0.0 && h.is_finite()) {
        return Err(FitError::AllPointsCoincident);
    }
    if plan.cubic {
        let n0 = fan_normal(nb).ok_or(FitError::NoTangentPlane)?;
        let normals = &nb.normals[..nb.normals.len().min(points.len() - 1)];
        let st = CubicStencil {
            points,
            normals,
            n0,
            first: nb.ring[0],
            h,
            planned: planned.as_ref(),
        };
        let fit = if opts.scheme == Scheme::Corrected {
            fit_corrected(&st, nb.ring.len(), opts, params, weights, out)
        } else {
            fit_cubic(&st, opts, params, weights, out)
        }
        .ok_or(FitError::NoTangentPlane)?;
        if *wants_roughness {
            *roughness = (nb.closed
                && plan.extended()
                && fit.method == FitMethod::Cholesky
                && !opts.cubic_refit)
                .then(|| roughness_of_cubic_fit(points, params, weights, &fit.coefficients, h))
                .flatten();
        }
        let status = VertexStatus::Cubic {
            method: fit.method,
            rings: plan.rings,
            corrected: fit.corrected,
        };
        let geometry = curvature_from_weights(
            nb.center,
            points,
            out.laplace,
            out.gh,
            fit.derivatives,
            &fit.forms,
            (status, fit.condition),
            Parametrization::TangentProjection,
        );
        check_finite(&geometry, out)?;
        return Ok(geometry);
    }
    params.clear();
    params.push([0.0, 0.0]);
    let parametrization = if plan.extended() {
        let n = fan_normal(nb).ok_or(FitError::NoTangentPlane)?;
        tangent_projection_params(nb.center, n, nb.ring[0], &points[1..], params);
        Parametrization::TangentProjection
    } else {
        if ring_params_planned {
            // The plan's parameters: the same ring, centre and `h` (the centre adds a zero
            // distance to the radius), so the same bits.
            std::mem::swap(params, ring_params);
        } else {
            normalized_angle_params(nb.center, nb.ring, nb.closed, h, params);
        }
        Parametrization::NormalizedAngles
    };
    let inv_h = 1.0 / h;
    let pinv = pseudo_inverse(&scaled_normal_matrix(params, inv_h), opts);
    let derivatives = fitted_derivatives(&pinv, params, points, inv_h);
    let ff = FundamentalForms::new(&derivatives).ok_or(FitError::NoTangentPlane)?;
    let forms = Forms::new(&derivatives, &ff, out.has_vector(), |c| {
        omega(&pinv.inverse, inv_h, c)
    });
    write_weights(&forms, params, inv_h, out);
    let method = pinv.method;
    let status = if plan.extended() {
        let extra = (points.len() - 1 - nb.ring.len()) as u32;
        VertexStatus::Extended { method, extra }
    } else {
        VertexStatus::OneRing { method }
    };
    let geometry = curvature_from_weights(
        nb.center,
        points,
        out.laplace,
        out.gh,
        derivatives,
        &ff,
        (status, pinv.condition),
        parametrization,
    );
    check_finite(&geometry, out)?;
    Ok(geometry)
}

/// `X = D M⁺ Σ_k b_k (x_k − x_i)ᵀ`: rows 1–5 are `x_u, x_v, x_uu, x_uv, x_vv` (eq. (3.2)).
/// Positions relative to the centre keep the sums well scaled; constants are annihilated since
/// `q_0 = 0` puts the constant basis function in the row space of `A`.
fn fitted_derivatives(
    pinv: &PseudoInverse,
    params: &[[f64; 2]],
    points: &[[f64; 3]],
    inv_h: f64,
) -> Derivatives {
    let x = pinv.inverse * scaled_moments(params, points, inv_h);
    Derivatives::from_scaled_rows(|i| [x[(i + 1, 0)], x[(i + 1, 1)], x[(i + 1, 2)]], inv_h)
}

/// Weights `w_k = ω · b_k` at every stencil point; the centre weight is set to `−Σ_{k≥1} w_k`,
/// so every row annihilates constants exactly (in exact arithmetic it already does, see
/// `fitted_derivatives`).
fn write_weights(
    forms: &Forms<Vector6<f64>>,
    params: &[[f64; 2]],
    inv_h: f64,
    out: &mut WeightSlices,
) {
    out.write_points(params.len(), |k| {
        let b = scaled_basis(params[k], inv_h);
        forms.point_weights(|w| w.dot(&b))
    });
}

/// `H n = ½ Σ w^Δ_j x_j`, `H = nᵀ(H n)` (3.7) and likewise `K` from □, principal curvatures.
#[allow(clippy::too_many_arguments)]
fn curvature_from_weights(
    center: [f64; 3],
    points: &[[f64; 3]],
    laplace: &[f64],
    gh: &[f64],
    derivatives: Derivatives,
    ff: &FundamentalForms,
    (status, condition): (VertexStatus, f64),
    parametrization: Parametrization,
) -> VertexGeometry {
    let c = Vec3::from(center);
    let apply = |w: &[f64]| {
        w.iter()
            .zip(points)
            .skip(1)
            .fold(Vec3::default(), |acc, (&wk, &p)| {
                acc + (Vec3::from(p) - c) * wk
            })
            * 0.5
    };
    let n = Vec3::from(ff.normal);
    let hn = apply(laplace);
    let kn = apply(gh);
    let (h, k) = (n.dot(hn), n.dot(kn));
    let (k1, k2) = principal_curvatures(h, k);
    let (d1, d2) = principal_directions(&derivatives, ff, k1);
    VertexGeometry {
        curvature: VertexCurvature {
            normal: ff.normal,
            mean_curvature: h,
            gaussian_curvature: k,
            principal_curvatures: [k1, k2],
            principal_directions: [d1, d2],
            status,
        },
        derivatives,
        mean_curvature_normal: hn.into(),
        gaussian_curvature_normal: kn.into(),
        condition,
        stencil_len: points.len(),
        parametrization,
    }
}

fn check_finite(g: &VertexGeometry, w: &mut WeightSlices) -> Result<(), FitError> {
    let g = &g.curvature;
    let scalars = [g.mean_curvature, g.gaussian_curvature]
        .into_iter()
        .chain(g.normal)
        .chain(g.principal_curvatures)
        .chain(g.principal_directions.into_iter().flatten());
    let weights_finite = w.arrays().iter().all(|a| a.iter().all(|x| x.is_finite()));
    if weights_finite && scalars.into_iter().all(f64::is_finite) {
        Ok(())
    } else {
        Err(FitError::NonFinite)
    }
}
