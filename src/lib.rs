//! # quadfit
//!
//! Consistent quadratic-fitting discretizations of the tangential gradient ∇, the second
//! tangential operator ◇, the Laplace–Beltrami operator Δ and the Giaquinta–Hildebrandt
//! operator □ on triangle meshes, with mean and Gaussian curvature from `Δx = 2Hn`, `□x = 2Kn`.
//!
//! This facade re-exports the workspace crates:
//! [`mesh`] (mesh type, I/O, validation, one-rings, analytic shapes),
//! [`stencil`] (Algorithm 3.1 per vertex and per mesh), [`assembly`] (global sparse operators,
//! interop, cotangent baselines), [`flows`] (semi-implicit geometric flows), and adds [`convergence`] (the convergence studies behind the
//! tests and `examples/convergence.rs`).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod convergence;
pub use quadfit_assembly as assembly;
pub use quadfit_flows as flows;
pub use quadfit_mesh as mesh;
pub use quadfit_stencil as stencil;
