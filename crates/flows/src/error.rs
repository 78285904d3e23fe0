//! The errors of the flows and what a step reports: one error type for every flow.

use crate::solver::SolveError;
use quadfit_mesh::{MeshError, TopologyError};
use thiserror::Error;

/// Why a flow could not start or a step failed. After a failed step the flow keeps the last
/// good state.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FlowError {
    /// The time step is not a positive finite number.
    #[error("the time step must be positive and finite, got {0}")]
    TimeStep(f64),
    /// The mesh's one-rings cannot be ordered.
    #[error("cannot build connectivity: {0}")]
    Topology(#[from] TopologyError),
    /// The linear solve of a step failed.
    #[error("step {step}: {source}")]
    Solve {
        /// The step that failed.
        step: usize,
        /// What failed.
        source: SolveError,
    },
    /// A step produced non-finite positions.
    #[error("step {step}: the new positions are not finite (the flow diverged)")]
    NonFinite {
        /// The step that failed.
        step: usize,
    },
    /// The input mesh has no faces (a point cloud, or faces that all collapsed): there is no
    /// surface, so no energy, to flow.
    #[error("the mesh has no faces: there is no surface to fair")]
    NoFaces,
    /// The input mesh has faces of zero area: every step would be rejected as degenerate.
    #[error(
        "the input has {count} zero-area faces (first: face {first}); no step could pass the check for degenerate faces"
    )]
    DegenerateInput {
        /// Number of zero-area faces.
        count: usize,
        /// The first one.
        first: usize,
    },
    /// The energy steps of the curvature energies (Willmore, Helfrich, total curvature) need
    /// the derivatives of the fitted curvatures, which are not implemented for the cubic fits
    /// refitted in the fitted normal's frame (`quadfit_stencil::FitOptions::cubic_refit`; see
    /// `FitOptions::has_curvature_jacobian`). Turn the refit off, or use the semi-implicit
    /// stepping.
    #[error("the {flow} energy step needs the curvature Jacobian, which is not implemented for the {scheme:?} fit with cubic_refit; turn cubic_refit off")]
    UnsupportedScheme {
        /// The flow asked for.
        flow: &'static str,
        /// The fitting scheme.
        scheme: quadfit_stencil::Scheme,
    },
    /// The flow options do not fit the mesh (e.g. preserving volume of an open mesh).
    #[error("{0}")]
    Options(String),
    /// A step was rejected (inverted faces, energy increase) and adaptive stepping could not
    /// rescue it.
    #[error("step {step} rejected: {reason}")]
    Rejected {
        /// The step.
        step: usize,
        /// Why.
        reason: String,
    },
    /// An energy step found no step length that lowers the energy without inverting a face
    /// (`crate::minimizing`); the state is the last good one.
    #[error("step {step} cannot make progress: {reason}")]
    Stalled {
        /// The step.
        step: usize,
        /// Why.
        reason: String,
    },
    /// Internal: positions were rejected by the mesh.
    #[error("step {step}: {source}")]
    Mesh {
        /// The step that failed.
        step: usize,
        /// The mesh error.
        source: MeshError,
    },
}

/// What one step did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepReport {
    /// The step just completed (1-based).
    pub step: usize,
    /// Flow time after the step.
    pub time: f64,
    /// Relative residual of the solve.
    pub residual: f64,
}
