//! The PLY writer.

use std::io::{BufWriter, Write};

use rayon::prelude::*;

use super::PlyEncoding;
use crate::io::{VertexAttributes, WriteError};
use crate::TriMesh;

/// Writes `mesh` as PLY with the per-vertex `attrs`.
///
/// The `vertex` element has `double x y z`, then one `double` per scalar attribute, three per
/// vector attribute, and `uchar red green blue` if colours are set; the `face` element has
/// `list uchar int vertex_indices` (`uint` if the vertex count exceeds `i32::MAX`). Ascii
/// values use Rust's shortest round-trip formatting, so reading the file back gives
/// bit-identical coordinates in every encoding.
///
/// Fails with [`WriteError::AttributeLength`] or [`WriteError::InvalidAttributeName`] before
/// writing anything if the attributes do not fit the mesh.
///
/// ```
/// use quadfit_mesh::io::{write_ply, PlyEncoding, VertexAttributes};
/// use quadfit_mesh::TriMesh;
/// let mesh = TriMesh::new(vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], vec![[0, 1, 2]])?;
/// let attrs = VertexAttributes::new().with_scalar("k", vec![0.5, 0.25, 0.0]);
/// let mut out = Vec::new();
/// write_ply(&mut out, &mesh, &attrs, PlyEncoding::Ascii)?;
/// assert!(String::from_utf8(out)?.contains("property double k\n"));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn write_ply(
    writer: impl Write,
    mesh: &TriMesh,
    attrs: &VertexAttributes,
    encoding: PlyEncoding,
) -> Result<(), WriteError> {
    attrs.check(mesh.vertex_count())?;
    let mut w = BufWriter::new(writer);
    write_header(&mut w, mesh, attrs, encoding)?;
    match encoding {
        PlyEncoding::Ascii => write_ascii_body(&mut w, mesh, attrs)?,
        PlyEncoding::BinaryLittleEndian => write_binary_body(&mut w, mesh, attrs, false)?,
        PlyEncoding::BinaryBigEndian => write_binary_body(&mut w, mesh, attrs, true)?,
    }
    w.flush()?;
    Ok(())
}

/// The header through `end_header`.
fn write_header(
    w: &mut impl Write,
    mesh: &TriMesh,
    attrs: &VertexAttributes,
    encoding: PlyEncoding,
) -> std::io::Result<()> {
    writeln!(w, "ply")?;
    writeln!(w, "format {} 1.0", encoding.keyword())?;
    writeln!(w, "comment written by quadfit")?;
    writeln!(w, "element vertex {}", mesh.vertex_count())?;
    for name in ["x", "y", "z"] {
        writeln!(w, "property double {name}")?;
    }
    for name in attrs.double_property_names() {
        writeln!(w, "property double {name}")?;
    }
    if attrs.colors().is_some() {
        for name in ["red", "green", "blue"] {
            writeln!(w, "property uchar {name}")?;
        }
    }
    writeln!(w, "element face {}", mesh.face_count())?;
    let index_type = if mesh.vertex_count() > i32::MAX as usize {
        "uint"
    } else {
        "int"
    };
    writeln!(w, "property list uchar {index_type} vertex_indices")?;
    writeln!(w, "end_header")
}

/// The `double` values of vertex `v` after `x y z`: scalars, then vector components.
fn double_values(attrs: &VertexAttributes, v: usize) -> impl Iterator<Item = f64> + '_ {
    let scalars = attrs.scalars().iter().map(move |(_, values)| values[v]);
    let vectors = attrs
        .vectors()
        .iter()
        .flat_map(move |(_, values)| values[v]);
    scalars.chain(vectors)
}

/// One line per vertex and per face.
fn write_ascii_body(
    w: &mut impl Write,
    mesh: &TriMesh,
    attrs: &VertexAttributes,
) -> std::io::Result<()> {
    for (v, [x, y, z]) in mesh.positions().iter().enumerate() {
        write!(w, "{x} {y} {z}")?;
        for value in double_values(attrs, v) {
            write!(w, " {value}")?;
        }
        if let Some([r, g, b]) = attrs.colors().map(|c| c[v]) {
            write!(w, " {r} {g} {b}")?;
        }
        writeln!(w)?;
    }
    for [a, b, c] in mesh.faces() {
        writeln!(w, "3 {a} {b} {c}")?;
    }
    Ok(())
}

/// Vertices or faces per block of the binary body; blocks are encoded in parallel, a few at a
/// time, and written in order (so at most a few blocks are held, and the bytes do not depend
/// on the thread count).
const BINARY_BLOCK: usize = 16384;

/// The binary body: per vertex `x y z`, the attribute doubles, the colour bytes; per face
/// `3 a b c` (uchar count, int indices).
fn write_binary_body(
    w: &mut impl Write,
    mesh: &TriMesh,
    attrs: &VertexAttributes,
    big_endian: bool,
) -> std::io::Result<()> {
    let vertex_record = |out: &mut Vec<u8>, v: usize| {
        let position = mesh.positions()[v];
        for value in position.iter().copied().chain(double_values(attrs, v)) {
            out.extend_from_slice(&if big_endian {
                value.to_be_bytes()
            } else {
                value.to_le_bytes()
            });
        }
        if let Some(rgb) = attrs.colors().map(|c| c[v]) {
            out.extend_from_slice(&rgb);
        }
    };
    write_blocks(w, mesh.vertex_count(), vertex_record)?;
    let face_record = |out: &mut Vec<u8>, f: usize| {
        out.push(3);
        for &index in &mesh.faces()[f] {
            out.extend_from_slice(&if big_endian {
                index.to_be_bytes()
            } else {
                index.to_le_bytes()
            });
        }
    };
    write_blocks(w, mesh.face_count(), face_record)
}

/// Writes `record(out, i)` for `i` in `0..count`, encoded in parallel blocks of
/// [`BINARY_BLOCK`] records and written in order.
fn write_blocks(
    w: &mut impl Write,
    count: usize,
    record: impl Fn(&mut Vec<u8>, usize) + Sync,
) -> std::io::Result<()> {
    let batch = BINARY_BLOCK * 4 * rayon::current_num_threads();
    for first in (0..count).step_by(batch) {
        let last = (first + batch).min(count);
        let blocks: Vec<Vec<u8>> = (first..last)
            .step_by(BINARY_BLOCK)
            .collect::<Vec<_>>()
            .into_par_iter()
            .map(|start| {
                let mut out = Vec::new();
                for i in start..(start + BINARY_BLOCK).min(last) {
                    record(&mut out, i);
                }
                out
            })
            .collect();
        for b in blocks {
            w.write_all(&b)?;
        }
    }
    Ok(())
}
