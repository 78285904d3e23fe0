//! Error types of the readers and writers, and the [`Location`] they point at.

use std::fmt;
use std::path::PathBuf;

use thiserror::Error;

use super::Format;
use crate::MeshError;

/// Where in the input something was found: a 1-based line (text formats) or a byte offset
/// from the start of the input (binary data).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Location {
    /// 1-based line number in a text file (or in the text header of a binary PLY file).
    Line(usize),
    /// 0-based byte offset from the start of the input.
    Offset(u64),
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Line(line) => write!(f, "line {line}"),
            Location::Offset(offset) => write!(f, "byte offset {offset}"),
        }
    }
}

/// Why a mesh file could not be read. Every variant's message is one line saying what went
/// wrong and, where it applies, where (line or byte offset). [`ReadError::Io`] and
/// [`ReadError::UnknownFormat`] name the file themselves; for the others a CLI can print
/// `"{path}: {error}"`.
#[derive(Debug, Error)]
pub enum ReadError {
    /// The file could not be opened or read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// Neither the extension nor the content tells which format the file is in.
    #[error("{}: unknown mesh format (expected .obj, .ply, .off or .stl)", path.display())]
    UnknownFormat {
        /// The file.
        path: PathBuf,
    },
    /// The input is empty or contains only whitespace.
    #[error("{format}: the input is empty")]
    Empty {
        /// Format the input was read as.
        format: Format,
    },
    /// Malformed text: a bad token, a missing field, an unknown keyword.
    #[error("{format} line {line}: {message}")]
    Syntax {
        /// Format the input was read as.
        format: Format,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// Malformed binary data (e.g. a negative list length).
    #[error("{format} byte offset {offset}: {message}")]
    Binary {
        /// Format the input was read as.
        format: Format,
        /// Byte offset of the offending value.
        offset: u64,
        /// What is wrong.
        message: String,
    },
    /// The input ends before the data it declares.
    #[error("{format} {at}: the input ends while reading {expected}")]
    Truncated {
        /// Format the input was read as.
        format: Format,
        /// Where the data ran out (the line after the last one, or the offset of the
        /// incomplete record).
        at: Location,
        /// What was being read.
        expected: String,
    },
    /// A face refers to a vertex that does not exist.
    #[error(
        "{format} {at}: face {face} refers to vertex {index}, but {vertex_count} vertices are defined"
    )]
    IndexOutOfRange {
        /// Format the input was read as.
        format: Format,
        /// Where the face is.
        at: Location,
        /// 0-based number of the face record in the file (before triangulation).
        face: usize,
        /// The index as written in the file (1-based or negative for OBJ, 0-based otherwise).
        index: i64,
        /// Number of vertices the index is checked against (for OBJ negative indices: the
        /// vertices defined before the face).
        vertex_count: usize,
    },
    /// A vertex coordinate is NaN or infinite.
    #[error("{format} {at}: vertex {vertex} has the non-finite coordinate {value}")]
    NonFiniteCoordinate {
        /// Format the input was read as.
        format: Format,
        /// Where the vertex is.
        at: Location,
        /// 0-based vertex number (for STL: the corner number before welding).
        vertex: usize,
        /// The offending value.
        value: f64,
    },
    /// A declared count is impossible: more records than the remaining bytes can hold, or
    /// more vertices than a `u32` index can address.
    #[error("{format} {at}: the file declares {declared} {what}, but it can hold at most {max}")]
    CountTooLarge {
        /// Format the input was read as.
        format: Format,
        /// Where the count is declared.
        at: Location,
        /// What is counted (e.g. `"vertex elements"`, `"triangles"`).
        what: String,
        /// The declared count.
        declared: u64,
        /// The largest count that could be valid.
        max: u64,
    },
    /// Valid but unsupported input (e.g. a PLY file with float vertex indices, binary OFF).
    #[error("{format} {at}: unsupported: {message}")]
    Unsupported {
        /// Format the input was read as.
        format: Format,
        /// Where the unsupported feature is declared.
        at: Location,
        /// What is unsupported.
        message: String,
    },
    /// The parsed arrays do not form a valid [`crate::TriMesh`] (the readers check the
    /// invariants themselves, so this indicates a reader bug rather than a bad file).
    #[error("{format}: {source}")]
    InvalidMesh {
        /// Format the input was read as.
        format: Format,
        /// The violated invariant.
        source: MeshError,
    },
}

/// Why a mesh could not be written.
#[derive(Debug, Error)]
pub enum WriteError {
    /// The underlying writer failed.
    #[error("write failed: {0}")]
    Io(#[from] std::io::Error),
    /// A file could not be created or written.
    #[error("cannot write {}: {source}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// A per-vertex attribute does not have one value per vertex.
    #[error("attribute `{name}` has {len} values, but the mesh has {vertex_count} vertices")]
    AttributeLength {
        /// Attribute name (`"colors"` for the colours).
        name: String,
        /// Number of values given.
        len: usize,
        /// Number of vertices of the mesh.
        vertex_count: usize,
    },
    /// An attribute name cannot be written as a PLY property name (empty, non-ASCII,
    /// containing whitespace) or clashes with another property (`x`, `red`, another attribute).
    #[error("attribute name `{name}` is invalid: {reason}")]
    InvalidAttributeName {
        /// The name.
        name: String,
        /// Why it cannot be used.
        reason: &'static str,
    },
    /// The format cannot store vertex attributes (only PLY can).
    #[error("{format} cannot store vertex attributes; use PLY")]
    AttributesNotSupported {
        /// The requested format.
        format: Format,
    },
    /// The path's extension names no format with a writer (only PLY, OBJ and OFF are written).
    #[error("{}: no writer for this extension (expected .ply, .obj or .off)", path.display())]
    UnsupportedExtension {
        /// The file.
        path: PathBuf,
    },
}
