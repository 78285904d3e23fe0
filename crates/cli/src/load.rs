//! Shared mesh loading and the repair pipeline of `curvature --repair` (also used by `info`
//! to report the topology of meshes whose connectivity cannot be built as they are).

use std::path::Path;

use quadfit_mesh::io::{read_path, ReadMesh};
use quadfit_mesh::repair::{repair, RepairOptions};
use quadfit_mesh::{orientation_fix, Connectivity, TriMesh};

use crate::error::CliError;
use crate::manifold::split_non_manifold;

/// Reads the mesh at `path` (any supported format, see [`quadfit_mesh::io::read_path`]).
pub fn read_mesh(path: &Path) -> Result<ReadMesh, CliError> {
    read_path(path).map_err(|source| CliError::Read {
        path: path.to_path_buf(),
        source,
    })
}

/// What [`repair_for_connectivity`] changed.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize)]
pub struct RepairChanges {
    /// Zero-area faces dropped.
    pub degenerate_faces: usize,
    /// Duplicated faces dropped (the first of each set is kept).
    pub duplicate_faces: usize,
    /// Edges with three or more faces that were cut.
    pub cut_edges: usize,
    /// Input vertices split because their faces form several fans.
    pub split_vertices: usize,
    /// Vertex copies appended by the split (after the input's vertices).
    pub extra_vertices: usize,
    /// Faces reversed to orient every component consistently (closed ones outward).
    pub flipped_faces: usize,
}

impl RepairChanges {
    /// One phrase per change, e.g. `"2 duplicated faces dropped"`; empty if nothing changed.
    pub fn phrases(&self) -> Vec<String> {
        let mut out = Vec::new();
        let mut add = |n: usize, what: String| {
            if n > 0 {
                out.push(what);
            }
        };
        add(
            self.degenerate_faces,
            format!("{} zero-area faces dropped", self.degenerate_faces),
        );
        add(
            self.duplicate_faces,
            format!("{} duplicated faces dropped", self.duplicate_faces),
        );
        add(
            self.cut_edges,
            format!("{} non-manifold edges cut", self.cut_edges),
        );
        add(
            self.split_vertices,
            format!(
                "{} vertices split into manifold fans ({} extra copies)",
                self.split_vertices, self.extra_vertices
            ),
        );
        add(
            self.flipped_faces,
            format!("{} faces re-oriented", self.flipped_faces),
        );
        out
    }
}

/// A mesh made buildable by [`repair_for_connectivity`].
#[derive(Debug, Clone)]
pub struct Repaired {
    /// The repaired mesh; vertices `0..n` are the input's (same indices), further vertices
    /// are copies made by splitting non-manifold vertices.
    pub mesh: TriMesh,
    /// Its connectivity.
    pub conn: Connectivity,
    /// For every vertex of `mesh`, the input vertex it stands for.
    pub original: Vec<u32>,
    /// Input vertices that were split (values of their largest fan are reported).
    pub split_vertices: Vec<u32>,
    /// What changed.
    pub changes: RepairChanges,
}

/// The repairs of `curvature --repair`, none of which renumbers the input's vertices:
/// drop zero-area and duplicated faces, split non-manifold vertices and edges into manifold
/// fans (the largest fan keeps the vertex index, see [`crate::manifold`]), re-orient every
/// component consistently. Fails (with a one-line reason) when a component is not
/// orientable.
pub fn repair_for_connectivity(mesh: &TriMesh) -> Result<Repaired, String> {
    let drops = RepairOptions {
        weld_duplicates: false,
        drop_degenerate_faces: true,
        drop_duplicate_faces: true,
        reorient: false,
        drop_isolated_vertices: false,
    };
    let (dropped, report) = repair(mesh, drops).map_err(|e| e.to_string())?;
    let split = split_non_manifold(&dropped).map_err(|e| e.to_string())?;
    let fix = orientation_fix(&split.mesh).map_err(|e| e.to_string())?;
    let (positions, mut faces) = split.mesh.into_parts();
    fix.apply(&mut faces);
    let fixed = TriMesh::new(positions, faces).map_err(|e| e.to_string())?;
    let conn = Connectivity::build(&fixed).map_err(|e| e.to_string())?;
    Ok(Repaired {
        mesh: fixed,
        conn,
        changes: RepairChanges {
            degenerate_faces: report.degenerate_faces,
            duplicate_faces: report.duplicate_faces,
            cut_edges: split.cut_edges,
            split_vertices: split.split_vertices.len(),
            extra_vertices: split.original.len() - mesh.vertex_count(),
            flipped_faces: fix.flipped_count(),
        },
        original: split.original,
        split_vertices: split.split_vertices,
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
