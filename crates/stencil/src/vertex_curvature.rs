//! What the fit gives at one vertex, in a mesh pass ([`crate::MeshStencils::vertices`]) and for
//! a single neighbourhood ([`crate::VertexGeometry::curvature`]): the normal, `H`, `K`, the
//! principal curvatures and directions, and how the vertex was fitted.

#[cfg(doc)]
use crate::Scheme;
use crate::{FitError, FitMethod};

/// How a vertex was fitted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VertexStatus {
    /// One-ring fit of Algorithm 3.1.
    OneRing {
        /// How the normal equations were solved.
        method: FitMethod,
    },
    /// Adaptive scheme: one-ring plus `extra` 2-ring points, tangent-projection parameters.
    Extended {
        /// How the normal equations were solved.
        method: FitMethod,
        /// Number of 2-ring points added.
        extra: u32,
    },
    /// [`Scheme::Cubic`] and [`Scheme::Corrected`]: the weighted cubic fit of the one-ring and
    /// the `rings − 1` further rings (tangent-projection parameters about the fan normal).
    Cubic {
        /// How the (equilibrated) normal equations were solved; `Svd { rank }` out of 9.
        method: FitMethod,
        /// Rings in the stencil: 2, or 3 where the 2-ring was too small or ill-conditioned.
        rings: u8,
        /// [`Scheme::Corrected`]: whether the quadratic part is the corrected one-ring fit
        /// (`false`: the plain cubic fit, as with [`Scheme::Cubic`]).
        corrected: bool,
    },
    /// No fit possible: zero weights, zero curvature, normal from the fan (or zero).
    Unfittable {
        /// Why.
        reason: FitError,
    },
    /// The vertex belongs to no face: zero weights, zero curvature, zero normal.
    Isolated,
}

impl VertexStatus {
    /// Whether the vertex got a real fit.
    pub fn is_fitted(&self) -> bool {
        matches!(
            self,
            VertexStatus::OneRing { .. }
                | VertexStatus::Extended { .. }
                | VertexStatus::Cubic { .. }
        )
    }
    /// How the normal equations were solved (`None` without a fit).
    pub fn method(&self) -> Option<FitMethod> {
        match self {
            VertexStatus::OneRing { method }
            | VertexStatus::Extended { method, .. }
            | VertexStatus::Cubic { method, .. } => Some(*method),
            _ => None,
        }
    }

    /// Whether this is a cubic fit ([`Scheme::Cubic`], [`Scheme::Corrected`]).
    pub fn is_cubic(&self) -> bool {
        matches!(self, VertexStatus::Cubic { .. })
    }

    /// Whether the fit is the minimum-norm one of a rank-deficient system.
    pub fn is_rank_deficient(&self) -> bool {
        match self {
            VertexStatus::OneRing { method } | VertexStatus::Extended { method, .. } => {
                !method.is_full_rank()
            }
            VertexStatus::Cubic { method, .. } => !method.has_full_rank(9),
            _ => false,
        }
    }
}

/// Per-vertex results of the fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VertexCurvature {
    /// Unit normal (outward), zero for isolated vertices.
    pub normal: [f64; 3],
    /// Mean curvature `H` (3.7).
    pub mean_curvature: f64,
    /// Gaussian curvature `K`.
    pub gaussian_curvature: f64,
    /// `[k1, k2]`, `k1 ≥ k2`.
    pub principal_curvatures: [f64; 2],
    /// Unit principal directions of `k1`, `k2`.
    pub principal_directions: [[f64; 3]; 2],
    /// How the vertex was fitted.
    pub status: VertexStatus,
}

impl VertexCurvature {
    /// Replaces non-finite values (never expected: the fits are finite whatever the input) by
    /// zeros, curvatures all together; true if any were found. What the CLI's and the Python
    /// package's outputs apply, so that they never hold NaN.
    pub fn zero_non_finite(&mut self) -> bool {
        let finite = self.mean_curvature.is_finite()
            && self.gaussian_curvature.is_finite()
            && self.principal_curvatures.iter().all(|x| x.is_finite())
            && self.normal.iter().all(|x| x.is_finite());
        if !finite {
            self.mean_curvature = 0.0;
            self.gaussian_curvature = 0.0;
            self.principal_curvatures = [0.0; 2];
            self.normal = self.normal.map(|x| if x.is_finite() { x } else { 0.0 });
        }
        let directions_finite = self
            .principal_directions
            .iter()
            .flatten()
            .all(|x| x.is_finite());
        if !directions_finite {
            self.principal_directions = [[0.0; 3]; 2];
        }
        !finite || !directions_finite
    }

    /// Zero curvatures with `normal` and `status` (a vertex without a fit).
    pub(crate) fn unfitted(normal: [f64; 3], status: VertexStatus) -> Self {
        Self {
            normal,
            mean_curvature: 0.0,
            gaussian_curvature: 0.0,
            principal_curvatures: [0.0; 2],
            principal_directions: [[0.0; 3]; 2],
            status,
        }
    }
}
