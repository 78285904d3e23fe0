//! Object File Format (OFF, also `COFF`, `NOFF`, `STOFF` …): a header, a counts line,
//! one vertex per line, one polygon `n i1 … in [colour]` per line; `#` starts a comment.
//! Extra per-vertex values (colours, normals, texture coordinates) are ignored.

use std::io::{BufWriter, Write};

use super::faces::{check_finite, check_vertex_count, checked_index, Triangles};
use super::text::{
    expect_token, is_blank, parse_i64, parse_position, parse_u64, show, strip_comment, tokens,
    Lines,
};
use super::{Format, Location, ReadError, ReadMesh, WriteError};
use crate::TriMesh;

const FORMAT: Format = Format::Off;

/// Fewest bytes a vertex line can take (`0 0 0\n`): bounds the preallocation, so a hostile
/// count makes the reader run out of lines (`Truncated`) rather than memory.
const MIN_VERTEX_BYTES: usize = 6;

/// Reads an OFF file from `bytes`.
pub(crate) fn read(bytes: &[u8]) -> Result<ReadMesh, ReadError> {
    let mut lines = Lines::new(bytes);
    let counts = read_header(&mut lines)?;
    let max_vertices = (bytes.len() - lines.offset()) / MIN_VERTEX_BYTES + 1;
    let positions = read_vertices(&mut lines, &counts, max_vertices)?;
    let mut triangles = Triangles::new(FORMAT);
    read_faces(&mut lines, counts.faces, positions.len(), &mut triangles)?;
    let trailing = lines.by_ref().filter(|(_, l)| !is_blank(strip_comment(l)));
    let trailing = trailing.count() as u64;
    if trailing > 0 {
        triangles.report_mut().ignore("trailing lines", trailing);
    }
    triangles.into_read_mesh(positions)
}

/// Writes `mesh` as OFF (`OFF`, counts, vertices, `3 a b c` faces).
pub fn write_off(writer: impl Write, mesh: &TriMesh) -> Result<(), WriteError> {
    let mut w = BufWriter::new(writer);
    writeln!(w, "OFF")?;
    writeln!(w, "{} {} 0", mesh.vertex_count(), mesh.face_count())?;
    for [x, y, z] in mesh.positions() {
        writeln!(w, "{x} {y} {z}")?;
    }
    for [a, b, c] in mesh.faces() {
        writeln!(w, "3 {a} {b} {c}")?;
    }
    w.flush()?;
    Ok(())
}

/// Vertex and face counts and the line they were declared on.
struct Counts {
    line: usize,
    vertices: u64,
    faces: u64,
}

/// True for `OFF` with any of the optional prefixes `ST`, `C`, `N`.
pub(crate) fn is_off_keyword(token: &[u8]) -> bool {
    token
        .strip_suffix(b"OFF")
        .is_some_and(|prefix| prefix.iter().all(|b| b"STCN".contains(b)))
}

/// Reads the `OFF` keyword and the counts (on the same line or the next content line).
fn read_header(lines: &mut Lines<'_>) -> Result<Counts, ReadError> {
    let (line, header) = lines
        .next_content_line(true)
        .ok_or(ReadError::Empty { format: FORMAT })?;
    let mut header_tokens = tokens(header);
    let keyword = header_tokens.next().unwrap_or_default();
    if !is_off_keyword(keyword) {
        return Err(ReadError::Syntax {
            format: FORMAT,
            line,
            message: format!("expected the OFF header, found `{}`", show(keyword)),
        });
    }
    let mut rest = header_tokens.peekable();
    if rest.peek() == Some(&&b"BINARY"[..]) {
        return Err(ReadError::Unsupported {
            format: FORMAT,
            at: Location::Line(line),
            message: "binary OFF".to_string(),
        });
    }
    if rest.peek().is_some() {
        return parse_counts(rest, line);
    }
    let (line, counts) = lines
        .next_content_line(true)
        .ok_or_else(|| ReadError::Truncated {
            format: FORMAT,
            at: Location::Line(lines.next_number()),
            expected: "the counts line".to_string(),
        })?;
    parse_counts(tokens(counts), line)
}

/// Parses `vertices faces [edges]`.
fn parse_counts<'a>(
    mut tokens: impl Iterator<Item = &'a [u8]>,
    line: usize,
) -> Result<Counts, ReadError> {
    let mut count = |what| {
        let token = expect_token(&mut tokens, what, FORMAT, line)?;
        parse_u64(token, what, FORMAT, line)
    };
    Ok(Counts {
        line,
        vertices: count("the vertex count")?,
        faces: count("the face count")?,
    })
}

/// Reads the declared number of vertex lines, preallocating at most `max_vertices`.
fn read_vertices(
    lines: &mut Lines<'_>,
    counts: &Counts,
    max_vertices: usize,
) -> Result<Vec<[f64; 3]>, ReadError> {
    let count = check_vertex_count(counts.vertices, FORMAT, Location::Line(counts.line))?;
    let mut positions = Vec::with_capacity(count.min(max_vertices));
    for vertex in 0..count {
        let (line, content) = next_record(lines, "vertex", vertex as u64, counts.vertices)?;
        let position = parse_position(&mut tokens(content), FORMAT, line)?;
        positions.push(check_finite(
            position,
            vertex,
            FORMAT,
            Location::Line(line),
        )?);
    }
    Ok(positions)
}

/// Reads `count` polygon lines `n i1 … in [colour]`.
fn read_faces(
    lines: &mut Lines<'_>,
    count: u64,
    vertex_count: usize,
    triangles: &mut Triangles,
) -> Result<(), ReadError> {
    let mut corners = Vec::new();
    for face in 0..count {
        let (line, content) = next_record(lines, "face", face, count)?;
        let at = Location::Line(line);
        let mut tokens = tokens(content);
        let n = parse_u64(
            expect_token(&mut tokens, "the corner count", FORMAT, line)?,
            "the corner count",
            FORMAT,
            line,
        )?;
        if n < 3 {
            return Err(ReadError::Syntax {
                format: FORMAT,
                line,
                message: format!("a face needs at least 3 corners, this one has {n}"),
            });
        }
        corners.clear();
        for _ in 0..n {
            let token = expect_token(&mut tokens, "a vertex index", FORMAT, line)?;
            let index = parse_i64(token, "a vertex index", FORMAT, line)?;
            corners.push(checked_index(
                index,
                vertex_count,
                face as usize,
                FORMAT,
                at,
            )?);
        }
        triangles.push_polygon(&corners, at);
    }
    Ok(())
}

/// The next content line, or `Truncated` naming record `number` of `count`.
fn next_record<'a>(
    lines: &mut Lines<'a>,
    what: &str,
    number: u64,
    count: u64,
) -> Result<(usize, &'a [u8]), ReadError> {
    lines
        .next_content_line(true)
        .ok_or_else(|| ReadError::Truncated {
            format: FORMAT,
            at: Location::Line(lines.next_number()),
            expected: format!("{what} {number} of {count}"),
        })
}
