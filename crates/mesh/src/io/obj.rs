//! Wavefront OBJ: `v` and `f` records; everything else is counted and ignored.
//!
//! Faces accept `i`, `i/t`, `i//n` and `i/t/n` corners and negative (relative) indices;
//! polygons are fan-triangulated. Positive indices may refer to vertices defined later in the
//! file (they are checked once the whole file is read); negative indices count back from the
//! last vertex defined before the face. A line ending in `\` continues on the next line.
//!
//! Hand-written, like the PLY, OFF and STL readers, rather than the `obj-rs` crate (`obj`):
//! every reader here reports a [`Location`] (line, byte offset) in one [`ReadError`] type and
//! bounds its allocation by the input size, which `tests/data/bad/` and the fuzz targets check.
//! `obj-rs` 0.7.4's `ObjError` wraps `ParseIntError` / `ParseFloatError` and a
//! `LoadError { kind, desc }` without a line number, reads `mtl` and texture data this crate
//! does not need, and would be a second error type to map.

use std::borrow::Cow;
use std::io::{BufWriter, Write};

use super::faces::{check_finite, check_vertex_count, Triangles};
use super::text::{parse_i64, parse_position, show, strip_comment, tokens, Lines};
use super::{Format, Location, ReadError, ReadMesh, WriteError};
use crate::TriMesh;

const FORMAT: Format = Format::Obj;

/// Reads an OBJ file from `bytes`.
pub(crate) fn read(bytes: &[u8]) -> Result<ReadMesh, ReadError> {
    let mut reader = ObjReader::new();
    for (line, content) in logical_lines(bytes) {
        reader.read_line(line, &content)?;
    }
    reader.finish()
}

/// Writes `mesh` as OBJ (`v` and `f` records only), coordinates in shortest round-trip form.
pub fn write_obj(writer: impl Write, mesh: &TriMesh) -> Result<(), WriteError> {
    let mut w = BufWriter::new(writer);
    writeln!(
        w,
        "# written by quadfit: {} vertices, {} triangles",
        mesh.vertex_count(),
        mesh.face_count()
    )?;
    for [x, y, z] in mesh.positions() {
        writeln!(w, "v {x} {y} {z}")?;
    }
    for &[a, b, c] in mesh.faces() {
        let [a, b, c] = [a, b, c].map(|i| u64::from(i) + 1);
        writeln!(w, "f {a} {b} {c}")?;
    }
    w.flush()?;
    Ok(())
}

/// Physical lines joined where a line ends in `\`, numbered by their first physical line.
fn logical_lines(bytes: &[u8]) -> impl Iterator<Item = (usize, Cow<'_, [u8]>)> {
    let mut lines = Lines::new(bytes);
    std::iter::from_fn(move || {
        let (number, first) = lines.next()?;
        let Some(mut pending) = first.strip_suffix(b"\\") else {
            return Some((number, Cow::Borrowed(first)));
        };
        let mut joined = Vec::new();
        loop {
            joined.extend_from_slice(pending);
            joined.push(b' ');
            let Some((_, next)) = lines.next() else { break };
            match next.strip_suffix(b"\\") {
                Some(continued) => pending = continued,
                None => {
                    joined.extend_from_slice(next);
                    break;
                }
            }
        }
        Some((number, Cow::Owned(joined)))
    })
}

/// True if `token` can be an OBJ keyword (letters, digits, `_`), so an unknown record is
/// ignored rather than taken for garbage.
fn is_keyword(token: &[u8]) -> bool {
    token.len() <= 32
        && token
            .iter()
            .all(|&b| b.is_ascii_alphanumeric() || b == b'_')
}

/// True for the keywords OBJ files usually start with (for sniffing the format).
pub(crate) fn is_common_keyword(token: &[u8]) -> bool {
    const COMMON: [&[u8]; 9] = [
        b"v", b"vn", b"vt", b"f", b"o", b"g", b"s", b"mtllib", b"usemtl",
    ];
    COMMON.contains(&token)
}

/// The largest positive index seen, checked against the vertex count at the end.
struct LargestIndex {
    index: i64,
    line: usize,
    face: usize,
}

/// State while reading an OBJ file line by line.
struct ObjReader {
    positions: Vec<[f64; 3]>,
    triangles: Triangles,
    corners: Vec<u32>,
    face_count: usize,
    largest_index: Option<LargestIndex>,
}

impl ObjReader {
    fn new() -> Self {
        Self {
            positions: Vec::new(),
            triangles: Triangles::new(FORMAT),
            corners: Vec::new(),
            face_count: 0,
            largest_index: None,
        }
    }

    fn read_line(&mut self, line: usize, content: &[u8]) -> Result<(), ReadError> {
        let mut tokens = tokens(strip_comment(content));
        let Some(keyword) = tokens.next() else {
            return Ok(());
        };
        match keyword {
            b"v" => self.read_vertex(tokens, line),
            b"f" => self.read_face(tokens, line),
            _ if is_keyword(keyword) => {
                let kind = String::from_utf8_lossy(keyword);
                self.triangles.report_mut().ignore(&kind, 1);
                Ok(())
            }
            _ => Err(ReadError::Syntax {
                format: FORMAT,
                line,
                message: format!("`{}` is not an OBJ keyword", show(keyword)),
            }),
        }
    }

    /// `v x y z [w | r g b]`: extra components are ignored.
    fn read_vertex<'a>(
        &mut self,
        mut tokens: impl Iterator<Item = &'a [u8]>,
        line: usize,
    ) -> Result<(), ReadError> {
        let at = Location::Line(line);
        let vertex = self.positions.len();
        check_vertex_count(vertex as u64 + 1, FORMAT, at)?;
        let position = parse_position(&mut tokens, FORMAT, line)?;
        self.positions
            .push(check_finite(position, vertex, FORMAT, at)?);
        Ok(())
    }

    /// `f c1 c2 c3 …` with corners `i`, `i/t`, `i//n` or `i/t/n`.
    fn read_face<'a>(
        &mut self,
        tokens: impl Iterator<Item = &'a [u8]>,
        line: usize,
    ) -> Result<(), ReadError> {
        let face = self.face_count;
        self.face_count += 1;
        self.corners.clear();
        for corner in tokens {
            let vertex_part = corner.split(|&b| b == b'/').next().unwrap_or(corner);
            let index = parse_i64(vertex_part, "a vertex index", FORMAT, line)?;
            let resolved = self.resolve_index(index, line, face)?;
            self.corners.push(resolved);
        }
        if self.corners.len() < 3 {
            return Err(ReadError::Syntax {
                format: FORMAT,
                line,
                message: format!(
                    "a face needs at least 3 corners, this one has {}",
                    self.corners.len()
                ),
            });
        }
        self.triangles
            .push_polygon(&self.corners, Location::Line(line));
        Ok(())
    }

    /// 0-based index of OBJ index `index` (1-based, or negative counting back from the last
    /// vertex defined so far).
    fn resolve_index(&mut self, index: i64, line: usize, face: usize) -> Result<u32, ReadError> {
        let defined = self.positions.len();
        let out_of_range = |vertex_count| ReadError::IndexOutOfRange {
            format: FORMAT,
            at: Location::Line(line),
            face,
            index,
            vertex_count,
        };
        if index == 0 {
            return Err(ReadError::Syntax {
                format: FORMAT,
                line,
                message: "vertex index 0 is invalid (OBJ indices start at 1)".to_string(),
            });
        }
        if index < 0 {
            let back = usize::try_from(index.unsigned_abs()).map_err(|_| out_of_range(defined))?;
            let resolved = defined.checked_sub(back).ok_or(out_of_range(defined))?;
            return u32::try_from(resolved).map_err(|_| out_of_range(defined));
        }
        let resolved = u32::try_from(index - 1).map_err(|_| out_of_range(defined))?;
        if self.largest_index.as_ref().is_none_or(|l| index > l.index) {
            self.largest_index = Some(LargestIndex { index, line, face });
        }
        Ok(resolved)
    }

    /// Checks forward references and builds the mesh.
    fn finish(self) -> Result<ReadMesh, ReadError> {
        let vertex_count = self.positions.len();
        if let Some(largest) = self.largest_index {
            if usize::try_from(largest.index).map_or(true, |i| i > vertex_count) {
                return Err(ReadError::IndexOutOfRange {
                    format: FORMAT,
                    at: Location::Line(largest.line),
                    face: largest.face,
                    index: largest.index,
                    vertex_count,
                });
            }
        }
        self.triangles.into_read_mesh(self.positions)
    }
}
