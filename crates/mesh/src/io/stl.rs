//! STL, ascii and binary. Every facet carries its own corner positions; corners at identical
//! positions (bit for bit, with `-0.0 == 0.0`) are welded into shared vertices. Facet normals
//! are ignored: the orientation comes from the corner order.
//!
//! A file is binary if its size is exactly `84 + 50·n` for the triangle count `n` in its
//! header (binary files may start with `solid` too); otherwise it is ascii if it starts with
//! `solid` and its first kilobyte is text, and binary (with a size error) if not.

use std::collections::HashMap;

use super::faces::{check_finite, Triangles};
use super::text::{parse_position, show, tokens, Lines};
use super::{Format, Location, ReadError, ReadMesh};

const FORMAT: Format = Format::Stl;
const HEADER_BYTES: usize = 84;
const TRIANGLE_BYTES: usize = 50;
/// How much of the file the ascii test looks at.
const SNIFF_BYTES: usize = 1024;

/// Reads an ascii or binary STL file from `bytes`.
pub(crate) fn read(bytes: &[u8]) -> Result<ReadMesh, ReadError> {
    if is_ascii(bytes) {
        read_ascii(bytes)
    } else {
        read_binary(bytes)
    }
}

/// True if `bytes` look like STL (ascii `solid` or a consistent binary size); for sniffing.
pub(crate) fn looks_like_stl(bytes: &[u8]) -> bool {
    has_binary_size(bytes) || is_ascii(bytes)
}

/// The triangle count of the binary header, if the file is long enough to have one.
fn declared_triangles(bytes: &[u8]) -> Option<u32> {
    let count = bytes.get(HEADER_BYTES - 4..HEADER_BYTES)?;
    Some(u32::from_le_bytes(count.try_into().ok()?))
}

/// True if the file size is exactly what its binary header declares.
fn has_binary_size(bytes: &[u8]) -> bool {
    declared_triangles(bytes).is_some_and(|n| {
        u64::from(n) * TRIANGLE_BYTES as u64 + HEADER_BYTES as u64 == bytes.len() as u64
    })
}

/// True for an ascii STL file: not of exact binary size, starts with `solid`, and its first
/// kilobyte has no control bytes other than whitespace.
fn is_ascii(bytes: &[u8]) -> bool {
    let head = &bytes[..bytes.len().min(SNIFF_BYTES)];
    !has_binary_size(bytes)
        && head.trim_ascii_start().starts_with(b"solid")
        && head.iter().all(|&b| b >= 0x20 || b.is_ascii_whitespace())
}

/// Merges corners at identical positions into shared vertices.
struct Welder {
    positions: Vec<[f64; 3]>,
    index_of: HashMap<[u64; 3], u32>,
    corners: usize,
}

impl Welder {
    fn with_capacity(corners: usize) -> Self {
        Self {
            positions: Vec::with_capacity(corners),
            index_of: HashMap::with_capacity(corners),
            corners: 0,
        }
    }

    /// The vertex at `position`, created if new.
    fn vertex(&mut self, position: [f64; 3], at: Location) -> Result<u32, ReadError> {
        check_finite(position, self.corners, FORMAT, at)?;
        self.corners += 1;
        let key = position.map(|c| (c + 0.0).to_bits()); // + 0.0 turns -0.0 into 0.0
        if let Some(&index) = self.index_of.get(&key) {
            return Ok(index);
        }
        let index = u32::try_from(self.positions.len()).map_err(|_| ReadError::CountTooLarge {
            format: FORMAT,
            at,
            what: "distinct vertices".to_string(),
            declared: self.positions.len() as u64 + 1,
            max: u64::from(u32::MAX),
        })?;
        self.index_of.insert(key, index);
        self.positions.push(position);
        Ok(index)
    }

    /// Records the welding in the report and builds the mesh.
    fn finish(self, mut triangles: Triangles) -> Result<ReadMesh, ReadError> {
        triangles.report_mut().welded_vertices = self.corners - self.positions.len();
        triangles.into_read_mesh(self.positions)
    }
}

/// Reads binary STL: 80-byte header, `u32` count, 50-byte records (normal, 3 corners,
/// attribute), all little-endian `f32`.
fn read_binary(bytes: &[u8]) -> Result<ReadMesh, ReadError> {
    let declared = declared_triangles(bytes).ok_or(ReadError::Truncated {
        format: FORMAT,
        at: Location::Offset(bytes.len() as u64),
        expected: "the 84-byte binary STL header".to_string(),
    })?;
    let body = &bytes[HEADER_BYTES..];
    let count = check_triangle_count(declared, body.len())?;
    let mut triangles = Triangles::new(FORMAT);
    let trailing = body.len() - count * TRIANGLE_BYTES;
    if trailing > 0 {
        triangles
            .report_mut()
            .ignore("trailing bytes", trailing as u64);
    }
    let mut welder = Welder::with_capacity(3 * count);
    for (t, record) in body.chunks_exact(TRIANGLE_BYTES).take(count).enumerate() {
        let at = Location::Offset((HEADER_BYTES + t * TRIANGLE_BYTES) as u64);
        let mut corners = [0u32; 3];
        for (k, corner) in corners.iter_mut().enumerate() {
            *corner = welder.vertex(vec3_at(record, 12 + 12 * k), at)?;
        }
        triangles.push_polygon(&corners, at);
    }
    welder.finish(triangles)
}

/// The declared triangle count if the body holds it: a file that ends inside a record is
/// `Truncated`; one of whole records that are too few has a `CountTooLarge` header.
fn check_triangle_count(declared: u32, body_len: usize) -> Result<usize, ReadError> {
    let whole = body_len / TRIANGLE_BYTES;
    match usize::try_from(declared) {
        Ok(count) if count <= whole => Ok(count),
        _ if body_len % TRIANGLE_BYTES != 0 => Err(ReadError::Truncated {
            format: FORMAT,
            at: Location::Offset((HEADER_BYTES + whole * TRIANGLE_BYTES) as u64),
            expected: format!("triangle {whole} of the {declared} declared"),
        }),
        _ => Err(ReadError::CountTooLarge {
            format: FORMAT,
            at: Location::Offset(HEADER_BYTES as u64 - 4),
            what: "triangles".to_string(),
            declared: u64::from(declared),
            max: whole as u64,
        }),
    }
}

/// The little-endian `f32` triple at `offset` of a 50-byte record, widened to `f64`.
fn vec3_at(record: &[u8], offset: usize) -> [f64; 3] {
    [0, 4, 8].map(|k| {
        let mut word = [0u8; 4];
        if let Some(src) = record.get(offset + k..offset + k + 4) {
            word.copy_from_slice(src);
        }
        f64::from(f32::from_le_bytes(word))
    })
}

/// Where the ascii reader is inside `solid … endsolid`.
enum AsciiState {
    /// Between facets.
    Outside,
    /// After `facet` (started on the given line).
    Facet(usize),
    /// After `outer loop`, with the corners read so far.
    Loop(usize, Vec<u32>),
}

/// Reads ascii STL: `solid`, then `facet normal … / outer loop / vertex x y z … / endloop /
/// endfacet` blocks, `endsolid`; several solids may follow each other. Loops with more than
/// three vertices are fan-triangulated.
fn read_ascii(bytes: &[u8]) -> Result<ReadMesh, ReadError> {
    let mut lines = Lines::new(bytes);
    let mut welder = Welder::with_capacity(0);
    let mut triangles = Triangles::new(FORMAT);
    let mut state = AsciiState::Outside;
    for (line, content) in lines.by_ref() {
        let mut tokens = tokens(content);
        let Some(keyword) = tokens.next() else {
            continue;
        };
        let misplaced = || ReadError::Syntax {
            format: FORMAT,
            line,
            message: format!("unexpected `{}`", show(keyword)),
        };
        state = match (keyword, state) {
            (b"solid" | b"endsolid", AsciiState::Outside) => AsciiState::Outside,
            (b"facet", AsciiState::Outside) => AsciiState::Facet(line),
            (b"outer", AsciiState::Facet(start)) => AsciiState::Loop(start, Vec::new()),
            (b"vertex", AsciiState::Loop(start, mut corners)) => {
                let position = parse_position(&mut tokens, FORMAT, line)?;
                corners.push(welder.vertex(position, Location::Line(line))?);
                AsciiState::Loop(start, corners)
            }
            (b"endloop", AsciiState::Loop(start, corners)) => {
                if corners.len() < 3 {
                    return Err(ReadError::Syntax {
                        format: FORMAT,
                        line,
                        message: format!("a loop needs 3 vertices, this one has {}", corners.len()),
                    });
                }
                triangles.push_polygon(&corners, Location::Line(start));
                AsciiState::Facet(start)
            }
            (b"endfacet", AsciiState::Facet(_)) => AsciiState::Outside,
            _ => return Err(misplaced()),
        };
    }
    if let AsciiState::Facet(start) | AsciiState::Loop(start, _) = state {
        return Err(ReadError::Truncated {
            format: FORMAT,
            at: Location::Line(lines.next_number()),
            expected: format!("the facet that starts on line {start}"),
        });
    }
    welder.finish(triangles)
}
