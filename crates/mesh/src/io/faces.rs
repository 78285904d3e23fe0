//! Turning the polygons and strips of a file into triangles, shared by all readers:
//! fan triangulation, dropping triangles that repeat a vertex, index checks.

use super::{Format, Location, ReadError, ReadMesh, ReadReport};
use crate::TriMesh;

/// The triangles read so far and the report they are counted in.
pub(crate) struct Triangles {
    faces: Vec<[u32; 3]>,
    report: ReadReport,
}

impl Triangles {
    /// No triangles yet; the report is for `format`.
    pub(crate) fn new(format: Format) -> Self {
        Self {
            faces: Vec::new(),
            report: ReadReport::new(format),
        }
    }

    /// The report, for readers that record ignored records or welding.
    pub(crate) fn report_mut(&mut self) -> &mut ReadReport {
        &mut self.report
    }

    /// Adds polygon `corners` (at least 3 corners, checked by the caller) as the fan
    /// `(c0, c_k, c_{k+1})`, dropping (and reporting) triangles that repeat a vertex.
    pub(crate) fn push_polygon(&mut self, corners: &[u32], at: Location) {
        let Some((&first, rest)) = corners.split_first() else {
            return;
        };
        if corners.len() > 3 {
            self.report.polygons_triangulated += 1;
            self.report.triangles_from_polygons += corners.len() - 2;
        }
        for pair in rest.windows(2) {
            let triangle = [first, pair[0], pair[1]];
            if is_degenerate(triangle) {
                self.report.drop_face(at);
            } else {
                self.faces.push(triangle);
            }
        }
    }

    /// Adds one triangle strip (no restart markers): triangle `k` is `(s_k, s_{k+1}, s_{k+2})`
    /// for even `k` and `(s_{k+1}, s_k, s_{k+2})` for odd `k`, so all have the orientation
    /// of the first. Degenerate triangles are how strips change parity; they are skipped
    /// without being reported.
    /// Appends one triangle the caller checked: distinct in-range corners, from a one-triangle
    /// polygon (the binary PLY fast path).
    pub(crate) fn push_checked_triangle(&mut self, triangle: [u32; 3]) {
        self.faces.push(triangle);
    }

    /// Reserves room for `additional` more triangles.
    pub(crate) fn reserve(&mut self, additional: usize) {
        self.faces.reserve(additional);
    }

    pub(crate) fn push_strip(&mut self, strip: &[u32]) {
        for (k, w) in strip.windows(3).enumerate() {
            let triangle = if k % 2 == 0 {
                [w[0], w[1], w[2]]
            } else {
                [w[1], w[0], w[2]]
            };
            if !is_degenerate(triangle) {
                self.faces.push(triangle);
                self.report.triangles_from_strips += 1;
            }
        }
    }

    /// Builds the mesh from `positions` and the collected triangles.
    pub(crate) fn into_read_mesh(self, positions: Vec<[f64; 3]>) -> Result<ReadMesh, ReadError> {
        let format = self.report.format;
        let mesh = TriMesh::new(positions, self.faces)
            .map_err(|source| ReadError::InvalidMesh { format, source })?;
        Ok(ReadMesh {
            mesh,
            report: self.report,
        })
    }
}

/// True if the triangle uses a vertex twice.
fn is_degenerate([a, b, c]: [u32; 3]) -> bool {
    a == b || b == c || a == c
}

/// Checks a 0-based vertex index read from the file against the number of vertices.
pub(crate) fn checked_index(
    index: i64,
    vertex_count: usize,
    face: usize,
    format: Format,
    at: Location,
) -> Result<u32, ReadError> {
    usize::try_from(index)
        .ok()
        .filter(|&i| i < vertex_count)
        .and_then(|i| u32::try_from(i).ok())
        .ok_or(ReadError::IndexOutOfRange {
            format,
            at,
            face,
            index,
            vertex_count,
        })
}

/// Rejects vertex counts a `u32` face index cannot address.
pub(crate) fn check_vertex_count(
    declared: u64,
    format: Format,
    at: Location,
) -> Result<usize, ReadError> {
    usize::try_from(declared)
        .ok()
        .filter(|_| declared <= u64::from(u32::MAX))
        .ok_or_else(|| ReadError::CountTooLarge {
            format,
            at,
            what: "vertices".to_string(),
            declared,
            max: u64::from(u32::MAX),
        })
}

/// Returns `Err(NonFiniteCoordinate)` if a coordinate of vertex `vertex` is NaN or infinite.
pub(crate) fn check_finite(
    position: [f64; 3],
    vertex: usize,
    format: Format,
    at: Location,
) -> Result<[f64; 3], ReadError> {
    match position.iter().find(|c| !c.is_finite()) {
        Some(&value) => Err(ReadError::NonFiniteCoordinate {
            format,
            at,
            vertex,
            value,
        }),
        None => Ok(position),
    }
}
