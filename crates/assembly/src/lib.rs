//! # quadfit-assembly
//!
//! Global sparse matrices of the quadratic-fitting operators, and classical baselines.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod cotan;
