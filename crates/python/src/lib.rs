//! `quadfit._quadfit`: the Rust extension module behind the Python package `quadfit`.
//!
//! The public API, with its docstrings, is the pure-Python layer in `python/quadfit/`; these
//! functions take and return plain arrays and strings, and are not meant to be called
//! directly (their signatures are in `python/quadfit/_quadfit.pyi`). Every function
//!
//! * checks its array arguments (`input.rs`): `ValueError`/`TypeError` naming the argument;
//! * copies the input once into the library's types, with the GIL held (another Python thread
//!   could otherwise write the array while it is read), then computes with the GIL released;
//! * runs the computation under `catch_unwind` (`guard.rs`): a Rust panic becomes a
//!   `RuntimeError`, never an abort nor a `pyo3_runtime.PanicException`;
//! * hands results to numpy without a copy where the library's arrays can be moved
//!   ([`numpy::PyArray1::from_vec`]).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod arrays;
mod curvature;
mod fair;
mod guard;
mod input;
mod mesh_io;
mod sparse;

use pyo3::prelude::*;

/// The extension module.
#[pymodule]
fn _quadfit(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(mesh_io::read_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(mesh_io::info, m)?)?;
    m.add_function(wrap_pyfunction!(curvature::curvature, m)?)?;
    m.add_function(wrap_pyfunction!(sparse::operator, m)?)?;
    m.add_function(wrap_pyfunction!(fair::fair, m)?)?;
    m.add_function(wrap_pyfunction!(guard::panic_for_test, m)?)?;
    Ok(())
}
