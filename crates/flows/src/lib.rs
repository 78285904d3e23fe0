//! # quadfit-flows
//!
//! Semi-implicit geometric flows on meshes with fixed connectivity, driven by the
//! quadratic-fitting operators of `quadfit-assembly`: each step refreshes the operators on the
//! current positions (values only, same pattern) and solves one sparse linear system, the
//! symbolic factorization reused across steps ([`solver`]).
//!
//! Implemented: mean curvature flow `x_t = Δx = 2Hn` ([`MeanCurvatureFlow`]), with closed meshes
//! or fixed boundary positions (C0), and the observers of every step ([`observe`]).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod mcf;
pub mod observe;
pub mod solver;

pub use mcf::{Boundary, FlowError, MeanCurvatureFlow, StepReport};
pub use observe::Observation;
