//! `quadfit assemble`: one global operator as a Matrix Market file.
//!
//! `--op laplace` (Δ, N×N), `gh` (□, N×N), `grad` (∇, 3N×N stacked `[G_x; G_y; G_z]`, row
//! `c·N + i`), `diamond` (◇, 3N×N stacked likewise), `cotan` (the classical cotangent Laplacian
//! `L`, N×N, for comparison). Rows are the input vertices in input order; the file is written
//! atomically and never over the input.

use std::path::PathBuf;

use clap::ValueEnum;
use quadfit_assembly::cotan::cotangent_laplacian;
use quadfit_assembly::{CsrMatrix, Operators};
use quadfit_mesh::Connectivity;
use quadfit_stencil::FitOptions;

use crate::error::CliError;
use crate::load::{read_mesh, topology_hint};
use crate::output::{refuse_input_overwrite, write_atomically, SchemeArg};

/// Which operator to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum OperatorArg {
    /// Laplace–Beltrami Δ (N×N).
    Laplace,
    /// Giaquinta–Hildebrandt □ (N×N).
    Gh,
    /// Tangential gradient ∇, stacked 3N×N.
    Grad,
    /// Second tangential operator ◇, stacked 3N×N.
    Diamond,
    /// The classical cotangent Laplacian `L` (N×N, negative semi-definite), for comparison.
    Cotan,
}

/// Arguments of `quadfit assemble`.
#[derive(Debug, clap::Args)]
pub struct AssembleArgs {
    /// Input mesh (.obj, .ply, .off or .stl); must be manifold and consistently oriented.
    pub mesh: PathBuf,
    /// The operator.
    #[arg(long, value_enum)]
    pub op: OperatorArg,
    /// Fitting scheme.
    #[arg(long, value_enum, default_value = "adaptive")]
    pub scheme: SchemeArg,
    /// Output Matrix Market file (coordinate real general).
    #[arg(short, long)]
    pub output: PathBuf,
}

/// Runs `quadfit assemble`.
pub fn run(args: &AssembleArgs) -> Result<(), CliError> {
    refuse_input_overwrite(&args.mesh, &args.output)?;
    let mesh = read_mesh(&args.mesh)?.mesh;
    let conn = Connectivity::build(&mesh).map_err(|source| CliError::Topology {
        path: args.mesh.clone(),
        hint: topology_hint(&mesh, false),
        source,
    })?;
    let opts = FitOptions::default().with_scheme(args.scheme.scheme());
    let scalar = || Operators::assemble_scalar(&mesh, &conn, &opts);
    let vector = || Operators::assemble(&mesh, &conn, &opts);
    let stacked = |m: Option<CsrMatrix>| {
        m.ok_or_else(|| CliError::Internal("vector operators were not assembled".into()))
    };
    let matrix: CsrMatrix = match args.op {
        OperatorArg::Laplace => scalar().laplace().to_owned(),
        OperatorArg::Gh => scalar().gh().to_owned(),
        OperatorArg::Grad => stacked(vector().grad_stacked())?,
        OperatorArg::Diamond => stacked(vector().diamond_stacked())?,
        OperatorArg::Cotan => cotangent_laplacian(&mesh),
    };
    let m = matrix.view();
    write_atomically(&args.output, |w| {
        m.write_matrix_market_to(w).map_err(Into::into)
    })?;
    println!(
        "wrote: {} ({:?}, {} × {}, {} entries, scheme {})",
        args.output.display(),
        args.op,
        m.nrows(),
        m.ncols(),
        m.nnz(),
        args.scheme.name()
    );
    Ok(())
}
