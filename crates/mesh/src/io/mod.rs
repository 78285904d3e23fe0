//! Mesh readers (OBJ, PLY, OFF, STL) and writers (PLY, OBJ, OFF).
//!
//! Reading gives a [`ReadMesh`]: the [`TriMesh`] and a [`ReadReport`] of everything the reader
//! did to the file's content: polygons fan-triangulated, faces dropped because they repeat a
//! vertex (a [`TriMesh`] forbids them; real files, and STL after welding, have them), STL
//! corners welded, and records that carry nothing a [`TriMesh`] stores (`vt`, `vn`, groups,
//! materials, unknown PLY elements) ignored.
//!
//! ```
//! use quadfit_mesh::io::{read_bytes, Format};
//! let obj = b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nf 1 2 3 4\n";
//! let read = read_bytes(obj, Format::Obj)?;
//! assert_eq!(read.mesh.faces(), &[[0, 1, 2], [0, 2, 3]]);
//! assert_eq!(read.report.polygons_triangulated, 1);
//! assert_eq!(read.report.ignored["vt"], 1);
//! # Ok::<(), quadfit_mesh::io::ReadError>(())
//! ```
//!
//! The parsers are written by hand rather than taken from `tobj`, `ply-rs` or `stl_io`
//! because those give no line numbers or byte offsets in their errors, and do not bound their
//! allocations when a header declares hostile counts. Here every error says what and where
//! ([`ReadError`], [`Location`]), every declared count is checked against the bytes that
//! remain before anything is allocated for it, and no input makes a reader panic.

mod attributes;
mod error;
mod faces;
mod obj;
mod off;
mod ply;
mod report;
mod stl;
mod text;

use std::fmt;
use std::fs::File;
use std::path::Path;

pub use attributes::VertexAttributes;
pub use error::{Location, ReadError, WriteError};
pub use obj::write_obj;
pub use off::write_off;
pub use ply::{write_ply, PlyEncoding};
pub use report::{ReadMesh, ReadReport, MAX_DROPPED_LOCATIONS};

use crate::TriMesh;

/// A mesh file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Format {
    /// Wavefront OBJ.
    Obj,
    /// Stanford PLY (ascii or binary).
    Ply,
    /// Object File Format.
    Off,
    /// STL (ascii or binary); read only.
    Stl,
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Format::Obj => "OBJ",
            Format::Ply => "PLY",
            Format::Off => "OFF",
            Format::Stl => "STL",
        })
    }
}

impl Format {
    /// The format named by the extension of `path` (case-insensitive), if any.
    ///
    /// ```
    /// use quadfit_mesh::io::Format;
    /// assert_eq!(Format::from_path("bunny.PLY".as_ref()), Some(Format::Ply));
    /// assert_eq!(Format::from_path("notes.txt".as_ref()), None);
    /// ```
    pub fn from_path(path: &Path) -> Option<Format> {
        let extension = path.extension()?.to_str()?.to_ascii_lowercase();
        match extension.as_str() {
            "obj" => Some(Format::Obj),
            "ply" => Some(Format::Ply),
            "off" => Some(Format::Off),
            "stl" => Some(Format::Stl),
            _ => None,
        }
    }

    /// The format the content looks like: the `ply` magic, an `OFF` header, an STL `solid`
    /// line or consistent binary STL size, or OBJ records; `None` if none fits.
    ///
    /// ```
    /// use quadfit_mesh::io::Format;
    /// assert_eq!(Format::sniff(b"ply\nformat ascii 1.0\n"), Some(Format::Ply));
    /// assert_eq!(Format::sniff(b"# cube\nv 0 0 0\n"), Some(Format::Obj));
    /// ```
    pub fn sniff(bytes: &[u8]) -> Option<Format> {
        let mut lines = text::Lines::new(bytes);
        let first_token = lines
            .next_content_line(true)
            .and_then(|(_, line)| text::tokens(line).next())
            .unwrap_or_default();
        if first_token == b"ply" {
            Some(Format::Ply)
        } else if off::is_off_keyword(first_token) {
            Some(Format::Off)
        } else if stl::looks_like_stl(bytes) {
            Some(Format::Stl)
        } else if obj::is_common_keyword(first_token) {
            Some(Format::Obj)
        } else {
            None
        }
    }
}

/// Reads the mesh file at `path`, choosing the format by extension, else by content.
pub fn read_path(path: impl AsRef<Path>) -> Result<ReadMesh, ReadError> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|source| ReadError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let format = Format::from_path(path)
        .or_else(|| Format::sniff(&bytes))
        .ok_or_else(|| ReadError::UnknownFormat {
            path: path.to_path_buf(),
        })?;
    read_bytes(&bytes, format)
}

/// Reads a mesh in `format` from `bytes`.
pub fn read_bytes(bytes: &[u8], format: Format) -> Result<ReadMesh, ReadError> {
    if text::is_blank(bytes) {
        return Err(ReadError::Empty { format });
    }
    match format {
        Format::Obj => obj::read(bytes),
        Format::Ply => ply::read(bytes),
        Format::Off => off::read(bytes),
        Format::Stl => stl::read(bytes),
    }
}

/// Writes `mesh` to `path` in the format of its extension: `.ply` as binary little-endian
/// PLY with `attrs`, `.obj` and `.off` (which fail with
/// [`WriteError::AttributesNotSupported`] unless `attrs` is empty).
pub fn write_path(
    path: impl AsRef<Path>,
    mesh: &TriMesh,
    attrs: &VertexAttributes,
) -> Result<(), WriteError> {
    let path = path.as_ref();
    let format = Format::from_path(path)
        .filter(|&f| f != Format::Stl)
        .ok_or_else(|| WriteError::UnsupportedExtension {
            path: path.to_path_buf(),
        })?;
    if format != Format::Ply && !attrs.is_empty() {
        return Err(WriteError::AttributesNotSupported { format });
    }
    let file_error = |source| WriteError::File {
        path: path.to_path_buf(),
        source,
    };
    let file = File::create(path).map_err(file_error)?;
    let written = match format {
        Format::Ply => write_ply(file, mesh, attrs, PlyEncoding::BinaryLittleEndian),
        Format::Obj => write_obj(file, mesh),
        _ => write_off(file, mesh), // Format::Off; STL was rejected above
    };
    written.map_err(|e| match e {
        WriteError::Io(source) => file_error(source),
        other => other,
    })
}
