//! Shared mesh loading, and the hint `info`, `curvature` and `fair` give for meshes whose
//! connectivity cannot be built as they are (the repair itself is
//! [`quadfit_mesh::repair_for_connectivity`]).

use std::path::Path;

use quadfit_mesh::io::{read_path, ReadMesh};
pub use quadfit_mesh::repair_for_connectivity;
use quadfit_mesh::{coincident_pairs, TriMesh};

use crate::error::CliError;

/// Reads the mesh at `path` (any supported format, see [`quadfit_mesh::io::read_path`]).
pub fn read_mesh(path: &Path) -> Result<ReadMesh, CliError> {
    read_path(path).map_err(|source| CliError::Read {
        path: path.to_path_buf(),
        source,
    })
}

/// A one-line hint for a mesh whose connectivity cannot be built: whether `--repair` would
/// fix it, and how. `has_repair`: whether the command at hand has a `--repair` option.
pub fn topology_hint(mesh: &TriMesh, has_repair: bool) -> String {
    match repair_for_connectivity(mesh) {
        Ok(r) if has_repair => format!(
            "rerun with --repair (it would: {})",
            r.changes.phrases().join(", ")
        ),
        Ok(r) => format!(
            "repair the mesh first (`quadfit curvature --repair` would: {})",
            r.changes.phrases().join(", ")
        ),
        Err(e) => format!("--repair cannot fix this either: {e}"),
    }
}

/// The summary line of `--weld` (`curvature`, `fair`).
pub fn weld_line(welded: usize, collapsed_faces: usize) -> String {
    match (welded, collapsed_faces) {
        (0, _) => "weld: no two vertices share a position".to_string(),
        (w, 0) => format!("weld: {w} vertices welded into an earlier one at the same position"),
        (w, c) => format!(
            "weld: {w} vertices welded into an earlier one at the same position, {c} faces \
             dropped (collapsed by welding)"
        ),
    }
}

/// `fair`'s note for a mesh with vertices at an earlier vertex's position (a seam left open,
/// each side a boundary) when `--weld` is not given; `None` when there are none.
pub fn seam_hint(mesh: &TriMesh) -> Option<String> {
    let welded = coincident_pairs(mesh.positions()).len();
    (welded > 0).then(|| {
        format!(
            "note: {welded} vertices share the position of an earlier vertex, so each seam they \
             form flows as two boundaries; --weld welds them"
        )
    })
}
