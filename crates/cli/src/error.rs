//! The error type of the command: every message is a single line.

use std::path::PathBuf;

use quadfit_mesh::io::{ReadError, WriteError};
use quadfit_mesh::TopologyError;
use thiserror::Error;

/// Everything that makes a `quadfit` subcommand fail. `main` prints `error: {self}` and
/// exits with status 2 ([`CliError::Interrupted`]: 130).
#[derive(Debug, Error)]
pub enum CliError {
    /// The mesh file could not be read or parsed.
    #[error("{}", read_message(path, source))]
    Read {
        /// The input file.
        path: PathBuf,
        /// What the reader reported.
        source: ReadError,
    },
    /// The one-rings could not be ordered (non-manifold or inconsistently oriented input).
    #[error("{}: cannot build connectivity: {source}; {hint}", path.display())]
    Topology {
        /// The input file.
        path: PathBuf,
        /// The first problem found.
        source: TopologyError,
        /// What to do about it (e.g. "rerun with --repair").
        hint: String,
    },
    /// `--repair` was asked for but could not make the mesh usable (e.g. a Möbius strip).
    #[error("{}: --repair failed: {source}", path.display())]
    Repair {
        /// The input file.
        path: PathBuf,
        /// Why.
        source: quadfit_mesh::RepairError,
    },
    /// The command line asks for something impossible (one line says what).
    #[error("{0}")]
    Usage(String),
    /// A flow could not start or a step failed.
    #[error("{}: {message}", path.display())]
    Flow {
        /// The input file.
        path: PathBuf,
        /// What failed (one line).
        message: String,
    },
    /// The output would replace the input.
    #[error("refusing to overwrite the input file {}", path.display())]
    OverwriteInput {
        /// The output path given.
        path: PathBuf,
    },
    /// The output file could not be written.
    #[error("{}: {source}", path.display())]
    Write {
        /// The output file.
        path: PathBuf,
        /// What failed.
        source: WriteError,
    },
    /// A file-system operation on the output failed.
    #[error("{}: {what}: {source}", path.display())]
    Io {
        /// The file involved.
        path: PathBuf,
        /// What was being done.
        what: &'static str,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// Writing to standard output failed.
    #[error("cannot write to standard output: {0}")]
    Stdout(#[source] std::io::Error),
    /// Internal: the JSON report could not be serialized.
    #[error("cannot serialize the JSON report: {0}")]
    Json(#[from] serde_json::Error),
    /// The run was stopped by SIGINT/SIGTERM after a step; what was written is said.
    #[error("{}: interrupted: {message}", path.display())]
    Interrupted {
        /// The input file.
        path: PathBuf,
        /// What was written (one line).
        message: String,
    },
    /// Internal inconsistency that should not happen (reported rather than panicking).
    #[error("internal error: {0}")]
    Internal(String),
}

/// `"{path}: {error}"`, without repeating the path where the reader's message names it.
fn read_message(path: &std::path::Path, source: &ReadError) -> String {
    match source {
        ReadError::Io { source, .. } => format!("{}: cannot read: {source}", path.display()),
        ReadError::UnknownFormat { .. } => format!(
            "{}: unknown mesh format (expected .obj, .ply, .off or .stl)",
            path.display()
        ),
        other => format!("{}: {other}", path.display()),
    }
}
