//! The PLY writer.

use std::io::{BufWriter, Write};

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

/// Packed records, `f64` values and `u32` indices in the requested byte order.
fn write_binary_body(
    w: &mut impl Write,
    mesh: &TriMesh,
    attrs: &VertexAttributes,
    big_endian: bool,
) -> std::io::Result<()> {
    let f64_bytes = |x: f64| {
        if big_endian {
            x.to_be_bytes()
        } else {
            x.to_le_bytes()
        }
    };
    for (v, position) in mesh.positions().iter().enumerate() {
        for value in position.iter().copied().chain(double_values(attrs, v)) {
            w.write_all(&f64_bytes(value))?;
        }
        if let Some(rgb) = attrs.colors().map(|c| c[v]) {
            w.write_all(&rgb)?;
        }
    }
    for face in mesh.faces() {
        w.write_all(&[3])?;
        for &index in face {
            let bytes = if big_endian {
                index.to_be_bytes()
            } else {
                index.to_le_bytes()
            };
            w.write_all(&bytes)?;
        }
    }
    Ok(())
}
