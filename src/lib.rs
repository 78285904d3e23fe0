//! # quadfit
//!
//! Facade of the quadfit workspace: re-exports the crates.
pub use quadfit_mesh as mesh;
