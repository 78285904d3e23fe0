//! `read_mesh` (OBJ, PLY, OFF, STL into arrays, with the reader's report) and `info` (what
//! `quadfit info --json` holds, from [`quadfit_mesh::info::mesh_info`]).

use std::io::ErrorKind;
use std::path::PathBuf;

use numpy::PyArray2;
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyPermissionError, PyValueError};
use pyo3::prelude::*;
use quadfit_mesh::info::{mesh_info, ReadSummary};
use quadfit_mesh::io::{read_path, ReadError};

use crate::arrays::rows3;
use crate::guard::detached;
use crate::input;

/// `ReadError` as the Python exception: `FileNotFoundError`, `PermissionError` or `OSError`
/// for the file system, `ValueError` for the content; the message names the file.
fn read_error(path: &std::path::Path, e: ReadError) -> PyErr {
    match e {
        ReadError::Io { source, .. } => {
            let message = format!("{}: cannot read: {source}", path.display());
            match source.kind() {
                ErrorKind::NotFound => PyFileNotFoundError::new_err(message),
                ErrorKind::PermissionDenied => PyPermissionError::new_err(message),
                _ => PyOSError::new_err(message),
            }
        }
        ReadError::UnknownFormat { .. } => PyValueError::new_err(format!(
            "{}: unknown mesh format (expected .obj, .ply, .off or .stl)",
            path.display()
        )),
        other => PyValueError::new_err(format!("{}: {other}", path.display())),
    }
}

/// `(V, F, format, report)` of [`read_mesh`].
type ReadResult<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<i64>>,
    String,
    String,
);

/// The mesh at `path`: `(V, F, format, report)`, `V` float64 (N, 3), `F` int64 (M, 3), the
/// format's name and the reader's report as JSON (the keys of `quadfit info --json`'s
/// `read_report`).
#[pyfunction]
pub fn read_mesh(py: Python<'_>, path: PathBuf) -> PyResult<ReadResult<'_>> {
    let (positions, faces, format, report) = detached(py, || {
        let read = read_path(&path).map_err(|e| read_error(&path, e))?;
        let report = serde_json::to_string(&ReadSummary::from(&read.report))
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let format = read.report.format.to_string();
        let (positions, faces) = read.mesh.into_parts();
        let faces: Vec<[i64; 3]> = faces.iter().map(|f| f.map(i64::from)).collect();
        Ok((positions, faces, format, report))
    })?;
    Ok((rows3(py, positions), rows3(py, faces), format, report))
}

/// `quadfit info --json` of the mesh `V`, `F` as a JSON string (`path`, `format` and
/// `read_report` null).
#[pyfunction]
pub fn info(py: Python<'_>, v: &Bound<'_, PyAny>, f: &Bound<'_, PyAny>) -> PyResult<String> {
    let mesh = input::mesh(v, f)?;
    detached(py, move || {
        serde_json::to_string(&mesh_info(&mesh, None))
            .map_err(|e| PyValueError::new_err(e.to_string()))
    })
}
