//! # quadfit-stencil
//!
//! Algorithm 3.1 of *Consistent approximations of some geometric differential operators and
//! their convergences* (the seed paper of this project): per vertex `i`, a least-squares
//! quadratic fit `x(u, v) = Σ_l c_l B_l(u, v)` of the stencil points (the one-ring, eq. (3.1)),
//! and from that *one* fitted surface linear-form weights `Op f(x_i) ≈ Σ_j w_ij f(x_j)` for
//!
//! * the tangential gradient ∇ (eq. (3.3), vector weights),
//! * the second tangential operator ◇ (eq. (3.4), vector weights),
//! * the Laplace–Beltrami operator Δ (eq. (3.5)),
//! * the Giaquinta–Hildebrandt operator □ (eq. (3.6)),
//!
//! plus the fitted normal, the mean-curvature normal `½ Δx = H n` and `H` (eq. (3.7)), the
//! Gaussian-curvature normal `½ □x = K n` and `K`, principal curvatures `k1 ≥ k2` and principal
//! directions. Sign conventions are those of `docs/design.md` §2: outward normals, `H = (k1 + k2)/2`,
//! so a sphere of radius `r` has `H = −1/r`, `K = 1/r²`.
//!
//! Entry points: [`fit_vertex`] for one vertex given its points, [`compute_stencils`] for a
//! whole mesh (parallel, bit-identical whatever the thread count), [`compute_curvatures`] for a
//! whole mesh's curvatures without the weights.
//!
//! Besides the paper's one-ring fit ([`Scheme::Paper`]) and its adaptive extension
//! ([`Scheme::Adaptive`], the default), [`Scheme::Cubic`] fits a weighted cubic to the 2-ring
//! (3-ring where needed), which makes `H` and `K` second-order accurate on jittered and
//! valence-irregular meshes; the operators are built from its fitted surface by the same
//! formulas, so the consistency identities hold for it too.
//!
//! ## Edge cases (asserted in `tests/edge_cases.rs` and `tests/mesh_pass.rs`)
//!
//! Every weight, normal and curvature is finite whatever the input geometry:
//!
//! * valence 3 and 4: [`Scheme::Paper`] returns the minimum-norm fit (flagged
//!   [`VertexStatus::is_rank_deficient`], not accurate); [`Scheme::Adaptive`] adds the 2-ring
//!   and reproduces a quadric exactly where the face normal is the true one;
//! * needle and cap triangles (angles below 0.1° or above 179.9°) and neighbours 1e-9 h apart:
//!   adaptive H and K within 0.5% on a quadric;
//! * planar regions: `H = K = k1 = k2 = 0` exactly;
//! * boundary corners of a single face: fitted (2-ring for the adaptive scheme), normal close
//!   to the face normal; a lone triangle gets its face normal and zero curvature;
//! * isolated vertices and vertices whose points all coincide: zeros and
//!   [`VertexStatus::Isolated`] / [`VertexStatus::Unfittable`].
//!
//! ```
//! use quadfit_stencil::{fit_vertex, FitOptions, Neighborhood};
//! // A regular hexagon of neighbours on the paraboloid z = (x² + y²)/2 (H = 1, K = 1 at 0).
//! let ring: Vec<[f64; 3]> = (0..6)
//!     .map(|k| {
//!         let t = std::f64::consts::TAU * k as f64 / 6.0;
//!         let (x, y) = (0.1 * t.cos(), 0.1 * t.sin());
//!         [x, y, (x * x + y * y) / 2.0]
//!     })
//!     .collect();
//! let nb = Neighborhood::one_ring([0.0; 3], &ring, true);
//! let fit = fit_vertex(&nb, &FitOptions::paper()).unwrap();
//! assert!((fit.mean_curvature - 1.0).abs() < 1e-9);
//! assert!((fit.gaussian_curvature - 1.0).abs() < 1e-9);
//! ```
#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod corrected;
mod cubic;
mod cubic_sensitivity;
mod curvature_pass;
mod dual;
mod fit;
mod geometry;
mod jacobian;
mod jacobian_cubic;
mod mesh_pass;
mod operators;
mod options;
mod parametrization;
mod roughness;
mod shared_derivatives;
mod vertex;
mod vertex_curvature;

pub use curvature_pass::compute_curvatures;
pub use fit::FitMethod;
pub use geometry::{Derivatives, FundamentalForms};
pub use jacobian::{CurvatureJacobian, JacobianError};
pub use mesh_pass::{
    compute_stencils, compute_stencils_with, MeshStencils, RefreshError, StencilLayout,
    StencilStorage, VertexStencil,
};
pub use options::{FitOptions, Scheme};
pub use parametrization::Parametrization;
pub use roughness::{
    RoughnessParts, RoughnessStencils, VertexRoughness, MIN_POINTS as ROUGHNESS_MIN_POINTS,
};
pub use vertex::{fit_vertex, FitError, Neighborhood, StencilWeights, VertexFit, VertexGeometry};
pub use vertex_curvature::{VertexCurvature, VertexStatus};
