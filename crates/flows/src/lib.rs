//! # quadfit-flows
//!
//! Geometric flows on meshes with fixed connectivity, driven by the quadratic-fitting operators
//! of `quadfit-assembly` (`docs/design.md`, section 4).
//!
//! The default is the **energy step** ([`minimizing`]): each time step minimises a quadratic
//! model of `E_h(x^k + s n) + ½|s|²_G/τ` by one SPD sparse solve (Cholesky, [`cholesky`]) and
//! backtracks on the true discrete energy `E_h`, with inverted faces and closing angles counting
//! as infinite energy; an accepted step never raises `E_h`. Energies ([`energy`]):
//! Willmore `∫H²`, Helfrich `∫(H − C)²`, total curvature `∫(k1² + k2²)` — their gradients are
//! exact derivatives of the fitted `H` and `K` (`quadfit_stencil::MeshStencils::curvature_jacobian`)
//! — and the area, stepped in the L² metric (mean curvature flow) or the H⁻¹ metric with the
//! volume kept (surface diffusion). Each step is followed, inside the line search, by a tangential
//! redistribution ([`tangential`]) that keeps the triangles from degenerating.
//!
//! The semi-implicit linear schemes of the first design — mean curvature flow
//! `(I − τΔ)x' = x` ([`MeanCurvatureFlow`]) and the mixed fourth-order form ([`FourthOrderFlow`])
//! — remain available ([`Stepping::SemiImplicit`]); their steps amplify the modes on which the
//! fitted Δ is not dissipative (`tests/stability.rs`). [`Flow`] is the one front with the run
//! options of `quadfit fair`; [`observe`] gives the per-step log.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod boundary;
pub mod cholesky;
pub mod cotangent_preconditioner;
mod defect_caps;
pub mod energy;
mod error;
mod flow;
mod fourth_order;
pub mod gram;
mod kept_volume;
mod mcf;
pub mod minimizing;
pub mod model_solver;
pub mod observe;
pub mod ordering;
pub mod product;
pub mod roughness_penalty;
pub mod solver;
mod state;
pub mod subtree_solve;
pub mod surface;
pub mod tangential;

pub use error::{FlowError, StepReport};
pub use flow::{FixBoundary, Flow, FlowKind, FlowOptions, Preserve, Stepping};
pub use fourth_order::{FourthOrderFlow, FourthOrderKind};
pub use mcf::MeanCurvatureFlow;
pub use observe::Observation;
pub use solver::{Solver, SolverKind};
