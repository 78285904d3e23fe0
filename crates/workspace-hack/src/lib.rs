//! No code: this crate only asks for the union of the dependency features that the test
//! command's three builds need, so that each dependency is compiled once (see its Cargo.toml).
#![forbid(unsafe_code)]
