//! What a reader did to the file's content to make a [`crate::TriMesh`] of it.

use std::collections::BTreeMap;

use super::{Format, Location};
use crate::TriMesh;

/// Number of dropped faces whose location [`ReadReport::dropped_face_locations`] keeps.
pub const MAX_DROPPED_LOCATIONS: usize = 8;

/// Number of distinct kinds [`ReadReport::ignored`] keeps; further kinds are counted under
/// `"other"` (so a hostile OBJ file cannot grow the report without bound).
const MAX_IGNORED_KINDS: usize = 64;

/// A mesh read from a file, with the report of what the reader changed or skipped.
#[derive(Debug, Clone, PartialEq)]
pub struct ReadMesh {
    /// The triangle mesh.
    pub mesh: TriMesh,
    /// What was triangulated, dropped, welded or ignored.
    pub report: ReadReport,
}

/// What a reader did beyond copying triangles: every change to the file's connectivity is
/// counted here, so nothing is lost silently.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReadReport {
    /// Format the file was read as.
    pub format: Format,
    /// Number of polygons with more than 3 corners that were fan-triangulated.
    pub polygons_triangulated: usize,
    /// Number of triangles those polygons produced (`Σ (corners − 2)`, counted before
    /// dropping degenerate ones).
    pub triangles_from_polygons: usize,
    /// Number of triangles produced from PLY `tristrips` (degenerate strip triangles, which
    /// strips use to change parity, are skipped and not counted anywhere).
    pub triangles_from_strips: usize,
    /// Number of triangles dropped because they repeat a vertex index (a [`TriMesh`] forbids
    /// them); for STL this includes triangles that became degenerate by welding.
    pub dropped_faces: usize,
    /// Locations of the first [`MAX_DROPPED_LOCATIONS`] dropped triangles.
    pub dropped_face_locations: Vec<Location>,
    /// STL only: corners merged into an earlier vertex at the identical position
    /// (`3 × triangles − vertices`).
    pub welded_vertices: usize,
    /// Records or elements that carry nothing a [`TriMesh`] stores, by kind (e.g. `"vt"`,
    /// `"usemtl"`, `"element edge"`, `"trailing bytes"`), with their counts.
    pub ignored: BTreeMap<String, u64>,
}

impl ReadReport {
    /// An empty report for `format`.
    pub fn new(format: Format) -> Self {
        Self {
            format,
            polygons_triangulated: 0,
            triangles_from_polygons: 0,
            triangles_from_strips: 0,
            dropped_faces: 0,
            dropped_face_locations: Vec::new(),
            welded_vertices: 0,
            ignored: BTreeMap::new(),
        }
    }

    /// Records `count` ignored records of kind `kind`.
    pub(crate) fn ignore(&mut self, kind: &str, count: u64) {
        let key = if self.ignored.contains_key(kind) || self.ignored.len() < MAX_IGNORED_KINDS {
            kind
        } else {
            "other"
        };
        let entry = self.ignored.entry(key.to_string()).or_insert(0);
        *entry = entry.saturating_add(count);
    }

    /// Records a triangle dropped for repeating a vertex.
    pub(crate) fn drop_face(&mut self, at: Location) {
        self.dropped_faces += 1;
        if self.dropped_face_locations.len() < MAX_DROPPED_LOCATIONS {
            self.dropped_face_locations.push(at);
        }
    }
}
