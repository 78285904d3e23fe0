//! # quadfit-flows
//!
//! Semi-implicit geometric flows on meshes with fixed connectivity, driven by the
//! quadratic-fitting operators of `quadfit-assembly`: each step refreshes the operators on the
//! current positions (values only, same pattern) and solves one sparse linear system, the
//! symbolic factorization reused across steps ([`solver`]).
//!
//! Implemented: mean curvature flow `x_t = Δx = 2Hn` ([`MeanCurvatureFlow`]; closed meshes or
//! fixed boundary positions, C0), surface diffusion `x_t = −(ΔH) n` and Willmore flow
//! `x_t = −[ΔH + 2H(H² − K)] n` ([`FourthOrderFlow`], mixed form with `H` as unknown; free, C0
//! or C1 boundaries), and the observers of every step ([`observe`]).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod cholesky;
pub mod energy;
mod flow;
mod fourth_order;
pub mod gram;
mod mcf;
pub mod minimizing;
pub mod observe;
pub mod product;
pub mod solver;
mod state;
pub mod surface;
pub mod tangential;

pub use flow::{FixBoundary, Flow, FlowKind, FlowOptions, Preserve, Stepping};
pub use fourth_order::{FourthOrderBoundary, FourthOrderFlow, FourthOrderKind};
pub use mcf::{Boundary, FlowError, MeanCurvatureFlow, StepReport};
pub use observe::Observation;
pub use solver::{Solver, SolverKind};
