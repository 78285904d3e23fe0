//! Shared by the subcommands that write files: the scheme argument, refusing to overwrite the
//! input, and atomic writes (temporary file in the output's directory, renamed into place).

use std::fs;
use std::path::Path;

use clap::ValueEnum;
use quadfit_stencil::Scheme;

use crate::error::CliError;

/// Neighbourhood scheme of the fit (see `quadfit_stencil::Scheme`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SchemeArg {
    /// One-ring fit exactly as in the paper; minimum-norm solution where rank deficient.
    Paper,
    /// One-ring fit, adding the 2-ring where the one-ring fit is rank deficient or
    /// ill-conditioned.
    Adaptive,
    /// Weighted cubic fit of the 2-ring (3-ring where needed): second-order H and K on
    /// jittered and irregular meshes; boundary vertices as adaptive.
    Cubic,
    /// One-ring quadratic fit corrected for the cubic terms by the cubic 2-ring fit:
    /// second-order H and K on any mesh, with the one-ring's accuracy on regular meshes
    /// (plain cubic where the one-ring is too small); boundary vertices as adaptive.
    Corrected,
}

impl SchemeArg {
    /// The stencil crate's scheme.
    pub fn scheme(self) -> Scheme {
        match self {
            SchemeArg::Paper => Scheme::Paper,
            SchemeArg::Adaptive => Scheme::Adaptive,
            SchemeArg::Cubic => Scheme::Cubic,
            SchemeArg::Corrected => Scheme::Corrected,
        }
    }
    /// The name as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            SchemeArg::Paper => "paper",
            SchemeArg::Adaptive => "adaptive",
            SchemeArg::Cubic => "cubic",
            SchemeArg::Corrected => "corrected",
        }
    }
}

/// Fails when `output` names the same file as `input`.
pub fn refuse_input_overwrite(input: &Path, output: &Path) -> Result<(), CliError> {
    let refuse = || CliError::OverwriteInput {
        path: output.to_path_buf(),
    };
    if input == output {
        return Err(refuse());
    }
    if let (Ok(a), Ok(b)) = (fs::canonicalize(input), fs::canonicalize(output)) {
        if a == b {
            return Err(refuse());
        }
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let (Ok(a), Ok(b)) = (fs::metadata(input), fs::metadata(output)) {
            if (a.dev(), a.ino()) == (b.dev(), b.ino()) {
                return Err(refuse());
            }
        }
    }
    Ok(())
}

/// Writes `path` via a temporary file in the same directory, renamed into place on success.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut fs::File) -> Result<(), quadfit_mesh::io::WriteError>,
) -> Result<(), CliError> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let io = |what, source| CliError::Io {
        path: path.to_path_buf(),
        what,
        source,
    };
    let mut tmp = tempfile::Builder::new()
        .prefix(".quadfit-")
        .suffix(".tmp")
        .tempfile_in(dir)
        .map_err(|e| io("cannot create a temporary file in the output directory", e))?;
    let _guard = crate::interrupt::track_temp_file(tmp.path());
    write(tmp.as_file_mut()).map_err(|source| CliError::Write {
        path: path.to_path_buf(),
        source,
    })?;
    // Temporary files are created with mode 0600; give the output the permissions of the file
    // it replaces, or the usual 0644 of a new file.
    let permissions = match fs::metadata(path) {
        Ok(m) => Some(m.permissions()),
        Err(_) => default_permissions(),
    };
    if let Some(p) = permissions {
        tmp.as_file()
            .set_permissions(p)
            .map_err(|e| io("cannot set the output's permissions", e))?;
    }
    tmp.as_file()
        .sync_all()
        .map_err(|e| io("cannot flush the output", e))?;
    tmp.persist(path)
        .map_err(|e| io("cannot move the output into place", e.error))?;
    Ok(())
}

/// Permissions of a newly created output file (`rw-r--r--` on Unix).
#[cfg(unix)]
fn default_permissions() -> Option<fs::Permissions> {
    use std::os::unix::fs::PermissionsExt;
    Some(fs::Permissions::from_mode(0o644))
}

/// Permissions of a newly created output file (the temporary file's own elsewhere).
#[cfg(not(unix))]
fn default_permissions() -> Option<fs::Permissions> {
    None
}
