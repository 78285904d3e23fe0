//! Running a computation with the GIL released and no panic crossing into Python.

use std::panic::{catch_unwind, AssertUnwindSafe};

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

/// Runs `f` with the GIL released (`Python::detach`); a panic in it (or in a rayon task it
/// started, which rayon resumes on this thread) becomes a `RuntimeError` naming it as a bug.
pub fn detached<T, F>(py: Python<'_>, f: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce() -> PyResult<T> + Send,
{
    py.detach(|| catch_unwind(AssertUnwindSafe(f)))
        .unwrap_or_else(|payload| Err(panic_error(payload.as_ref())))
}

/// The `RuntimeError` for a caught panic.
fn panic_error(payload: &(dyn std::any::Any + Send)) -> PyErr {
    let what = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_string());
    PyRuntimeError::new_err(format!(
        "quadfit internal error (a bug, please report it): {what}"
    ))
}

/// Panics inside [`detached`] with `message`: lets the test suite check that a panic arrives
/// as a `RuntimeError` (there is no input that makes the library panic on purpose).
#[pyfunction]
#[pyo3(name = "_panic_for_test")]
pub fn panic_for_test(py: Python<'_>, message: String) -> PyResult<()> {
    detached(py, move || -> PyResult<()> { panic!("{message}") })
}
