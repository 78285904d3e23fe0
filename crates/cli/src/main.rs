//! The `quadfit` command: mesh inspection (`info`), per-vertex curvature (`curvature`) and
//! operator assembly (`assemble`), fairing flows (`fair`).
//!
//! Exit codes: `0` on success; `2` on any error (unreadable mesh, topology that the
//! requested computation cannot handle, output that cannot be written, bad arguments); `130`
//! when interrupted by SIGINT or SIGTERM (see [`interrupt`]). Errors are printed as a single
//! line `error: …` on stderr.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod assemble;
mod curvature;
mod error;
mod fair;
mod format;
mod info;
mod interrupt;
mod load;
mod output;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Consistent quadratic-fitting curvature operators on triangle meshes.
#[derive(Debug, Parser)]
#[command(name = "quadfit", version)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
enum Command {
    /// Print counts, topology, statistics and validation problems of a mesh.
    Info(info::InfoArgs),
    /// Compute per-vertex H, K, k1, k2 and normals and write them as PLY or CSV.
    Curvature(curvature::CurvatureArgs),
    /// Assemble a global operator (Δ, □, ∇, ◇) and write it as a Matrix Market file.
    Assemble(assemble::AssembleArgs),
    /// Fair a mesh by mean curvature flow, surface diffusion or Willmore flow.
    Fair(fair::FairArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    interrupt::install();
    let result = match cli.command {
        Command::Info(args) => info::run(&args),
        Command::Curvature(args) => curvature::run(&args),
        Command::Assemble(args) => assemble::run(&args),
        Command::Fair(args) => fair::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            match e {
                error::CliError::Interrupted { .. } => ExitCode::from(interrupt::EXIT_INTERRUPTED),
                _ => ExitCode::from(2),
            }
        }
    }
}
