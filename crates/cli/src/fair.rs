//! `quadfit fair`: run a geometric flow on a mesh and write the faired mesh.
//!
//! The output (and every frame) is written atomically; the input is never overwritten unless
//! `--force`. A step that fails (solver error, divergence, rejected step without `--adaptive`)
//! stops the run: the last good state is still written to the output (and the log up to it),
//! and the command exits with status 2 naming the step. SIGINT/SIGTERM stops the run after the
//! current step in the same way (exit status 130); a second signal aborts at once, leaving the
//! previous output file (see [`crate::interrupt`]).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::ValueEnum;
use indicatif::{ProgressBar, ProgressStyle};
use quadfit_flows::minimizing::{ModelPreconditioner, DEFAULT_MODEL_REFRESH};
use quadfit_flows::{
    FixBoundary, Flow, FlowError, FlowKind, FlowOptions, Observation, Preserve, SolverKind,
    Stepping,
};
use quadfit_mesh::io::{write_obj, write_off, write_ply, Format, PlyEncoding, VertexAttributes};
use quadfit_mesh::{weld_coincident, TriMesh, WeldedCopies};

use crate::error::CliError;
use crate::load::{read_mesh, repair_for_connectivity, seam_hint, topology_hint, weld_line};
use crate::output::{refuse_input_overwrite, write_atomically, SchemeArg};

/// The flow to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FlowArg {
    /// Mean curvature flow `x_t = Δx` (decreases the area).
    Mcf,
    /// Surface diffusion `x_t = −(ΔH) n` (decreases the area, keeps the volume of every closed
    /// component and of every open one whose boundary is fixed).
    SurfaceDiffusion,
    /// Willmore flow `x_t = −[ΔH + 2H(H² − K)] n` (decreases ∫H² dA).
    Willmore,
    /// Helfrich flow, decreasing ∫(H − C)² dA (C from --spontaneous-curvature).
    Helfrich,
    /// Total-curvature flow, decreasing ∫(k1² + k2²) dA.
    TotalCurvature,
}

/// How a step is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SteppingArg {
    /// Energy-decreasing minimizing-movement steps (every accepted step lowers the energy).
    Energy,
    /// The semi-implicit linear schemes (mcf, surface-diffusion, willmore only).
    SemiImplicit,
}

/// Fixed vertices.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FixArg {
    /// Every vertex moves.
    None,
    /// Boundary vertices fixed.
    C0,
    /// Boundary vertices and their neighbours fixed (fourth-order flows).
    C1,
}

/// Quantity kept constant by rescaling after every step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PreserveArg {
    /// Enclosed volume (closed meshes).
    Volume,
    /// Surface area.
    Area,
}

/// The linear solver of the steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SolverArg {
    /// By size.
    Auto,
    /// Sparse LU (symbolic analysis reused).
    Lu,
    /// BiCGStab with ILU(1), warm-started.
    Bicgstab,
}

/// Which factor preconditions the curvature energies' model solves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PreconditionerArg {
    /// The cotangent matrix above 200 000 vertices, the model's own factor below.
    Auto,
    /// The factor of an earlier step's model (fewest iterations; with the cubic fit a 4-ring
    /// factor, 8.8 GB at 655k vertices).
    Model,
    /// The factor of the cotangent matrix `A/τ + L diag(w) L` (2-ring pattern, less memory).
    Cotangent,
}

/// Arguments of `quadfit fair`.
#[derive(Debug, clap::Args)]
pub struct FairArgs {
    /// Input mesh (.obj, .ply, .off or .stl); manifold and consistently oriented.
    pub mesh: PathBuf,
    /// Output mesh (.ply, .obj or .off).
    #[arg(short, long)]
    pub output: PathBuf,
    /// The flow.
    #[arg(long, value_enum)]
    pub flow: FlowArg,
    /// Number of steps.
    #[arg(long, default_value_t = 10)]
    pub steps: usize,
    /// Time step τ (absolute; with --relative-dt the scale-free τ̂).
    #[arg(long)]
    pub dt: f64,
    /// Read --dt as the scale-free τ̂: τ = τ̂·(A/4π) for mcf, τ = τ̂·(A/4π)² for the
    /// fourth-order flows, A the input's area (the same relative step as on a mesh scaled to the
    /// unit sphere's area). The log's `time` stays absolute.
    #[arg(long)]
    pub relative_dt: bool,
    /// Spontaneous curvature C of --flow helfrich (−1/r₀ makes spheres of radius r₀ optimal).
    #[arg(long, allow_hyphen_values = true)]
    pub spontaneous_curvature: Option<f64>,
    /// Energy steps (default) or the semi-implicit linear schemes.
    #[arg(long, value_enum, default_value = "energy")]
    pub stepping: SteppingArg,
    /// Turn off the tangential redistribution after every energy step (on by default).
    #[arg(long)]
    pub no_redistribution: bool,
    /// Fixed vertices.
    #[arg(long, value_enum, default_value = "none")]
    pub fix_boundary: FixArg,
    /// Rescale after every step to keep volume or area.
    #[arg(long, value_enum)]
    pub preserve: Option<PreserveArg>,
    /// Halve τ and retry when a step fails or is rejected (down to τ/1024).
    #[arg(long)]
    pub adaptive: bool,
    /// Largest relative increase of the flow's energy (area for mcf and surface diffusion,
    /// the curvature energy otherwise) a step may cause before it is rejected (the energy steps
    /// never raise it; this guards the semi-implicit schemes and the rescaling).
    #[arg(long, default_value_t = 1e-6)]
    pub energy_tolerance: f64,
    /// Fitting scheme: the curvature energies' E_h, the observed H, the semi-implicit operators.
    /// Default: cubic for willmore, helfrich and total-curvature (second-order H and K on any
    /// mesh; its backfacing cull held at the first fit, so E_h is continuous; with the roughness
    /// penalty); adaptive for mcf and surface-diffusion, whose steps need no fit
    #[arg(long, value_enum)]
    pub scheme: Option<SchemeArg>,
    /// Weight β of the curvature energies' roughness penalty β Σ A_i σ_i, σ_i the mean squared
    /// residual of vertex i's cubic 2-ring fit over ρ⁴ (O(h⁴) on smooth surfaces): it makes the
    /// mesh-scale oscillations the fits misread cost energy. 0 turns it off. Default: 10 for
    /// willmore, helfrich and total-curvature; ignored by the other flows
    #[arg(long, allow_hyphen_values = true)]
    pub roughness_penalty: Option<f64>,
    /// Write the per-step observers as CSV.
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Write a frame every K steps (with --frames).
    #[arg(long, requires = "frames")]
    pub every: Option<usize>,
    /// Directory for the frames (`frame_00010.ply`, …).
    #[arg(long, requires = "every")]
    pub frames: Option<PathBuf>,
    /// Linear solver (auto: sparse LU below 200 000 vertices, BiCGStab with ILU(1) above).
    #[arg(long, value_enum, default_value = "auto")]
    pub solver: SolverArg,
    /// Preconditioner of the curvature energies' steps (willmore, helfrich, total-curvature;
    /// `docs/design.md` 4.7). The result is the same to the solver's tolerance; only time and
    /// memory differ.
    #[arg(long, value_enum, default_value = "auto")]
    pub preconditioner: PreconditionerArg,
    /// The curvature energies' steps assemble their Gauss–Newton matrix every K steps and reuse
    /// it in between, after a full step (`docs/design.md` 4.1); 1 (the default) assembles it
    /// every step. Each step still has the exact gradient and never raises the energy. Reuse
    /// saves time on large smooth meshes; on real meshes its steps backtrack more and runs can
    /// take longer. Ignored by the other flows.
    #[arg(long, value_name = "K", default_value_t = DEFAULT_MODEL_REFRESH,
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
    pub model_refresh: usize,
    /// Repair first, as `curvature --repair` does: drop zero-area and duplicated faces, split
    /// non-manifold vertices and edges into manifold fans (the copies are appended after the
    /// input's vertices and flow independently), re-orient faces. The output is the repaired
    /// mesh; without splits its vertices are the input's in input order.
    #[arg(long)]
    pub repair: bool,
    /// Weld vertices at bit-identical positions first (before --repair), so that seams of
    /// duplicated vertices (patch borders, UV seams) flow as interior edges instead of held or
    /// free boundaries. The output then lacks the welded copies; the other vertices keep the
    /// input's order.
    #[arg(long)]
    pub weld: bool,
    /// Allow the output to replace the input file.
    #[arg(long)]
    pub force: bool,
}

impl FairArgs {
    fn kind(&self) -> Result<FlowKind, CliError> {
        Ok(match (self.flow, self.spontaneous_curvature) {
            (FlowArg::Helfrich, Some(c)) if c.is_finite() => FlowKind::Helfrich {
                spontaneous_curvature: c,
            },
            (FlowArg::Helfrich, _) => {
                return Err(CliError::Usage(
                    "--flow helfrich needs a finite --spontaneous-curvature".into(),
                ))
            }
            (_, Some(_)) => {
                return Err(CliError::Usage(
                    "--spontaneous-curvature is for --flow helfrich".into(),
                ))
            }
            (FlowArg::Mcf, None) => FlowKind::MeanCurvature,
            (FlowArg::SurfaceDiffusion, None) => FlowKind::SurfaceDiffusion,
            (FlowArg::Willmore, None) => FlowKind::Willmore,
            (FlowArg::TotalCurvature, None) => FlowKind::TotalCurvature,
        })
    }

    /// The absolute τ for a mesh of area `area` (see `--relative-dt`).
    fn tau(&self, kind: FlowKind, area: f64) -> f64 {
        if !self.relative_dt {
            return self.dt;
        }
        let scale = area / (4.0 * std::f64::consts::PI);
        if kind.is_fourth_order() {
            self.dt * scale * scale
        } else {
            self.dt * scale
        }
    }

    fn options(&self, kind: FlowKind, area: f64) -> FlowOptions {
        let mut o = FlowOptions::new(kind, self.tau(kind, area));
        o.stepping = match self.stepping {
            SteppingArg::Energy => Stepping::Energy,
            SteppingArg::SemiImplicit => Stepping::SemiImplicit,
        };
        if self.no_redistribution {
            o.redistribution = None;
        }
        o.fix_boundary = match self.fix_boundary {
            FixArg::None => FixBoundary::None,
            FixArg::C0 => FixBoundary::C0,
            FixArg::C1 => FixBoundary::C1,
        };
        o.preserve = self.preserve.map(|p| match p {
            PreserveArg::Volume => Preserve::Volume,
            PreserveArg::Area => Preserve::Area,
        });
        o.adaptive = self.adaptive;
        o.energy_tolerance = self.energy_tolerance;
        if let Some(scheme) = self.scheme {
            o.fit = o.fit.with_scheme(scheme.scheme());
        }
        if let Some(beta) = self.roughness_penalty {
            o.roughness_penalty = beta;
        }
        o.solver = match self.solver {
            SolverArg::Auto => None,
            SolverArg::Lu => Some(SolverKind::Lu),
            SolverArg::Bicgstab => Some(SolverKind::BiCgStab),
        };
        o.model_preconditioner = match self.preconditioner {
            PreconditionerArg::Auto => ModelPreconditioner::Auto,
            PreconditionerArg::Model => ModelPreconditioner::Model,
            PreconditionerArg::Cotangent => ModelPreconditioner::Cotangent,
        };
        o.model_refresh = self.model_refresh;
        o
    }
}

/// Writes `mesh` in the format of `path`'s extension, atomically.
fn write_mesh(path: &Path, mesh: &TriMesh) -> Result<(), CliError> {
    let format = Format::from_path(path).ok_or_else(|| {
        CliError::Usage(format!(
            "{}: the output must end in .ply, .obj or .off",
            path.display()
        ))
    })?;
    write_atomically(path, |w| match format {
        Format::Obj => write_obj(w, mesh),
        Format::Off => write_off(w, mesh),
        _ => write_ply(
            w,
            mesh,
            &VertexAttributes::new(),
            PlyEncoding::BinaryLittleEndian,
        ),
    })
}

/// Runs `quadfit fair`.
pub fn run(args: &FairArgs) -> Result<(), CliError> {
    if !args.force {
        refuse_input_overwrite(&args.mesh, &args.output)?;
    }
    if matches!(Format::from_path(&args.output), None | Some(Format::Stl)) {
        return Err(CliError::Usage(format!(
            "{}: the output must end in .ply, .obj or .off",
            args.output.display()
        )));
    }
    if args.energy_tolerance.is_nan() || args.energy_tolerance < 0.0 {
        return Err(CliError::Usage(
            "--energy-tolerance must be a non-negative number".into(),
        ));
    }
    if args
        .roughness_penalty
        .is_some_and(|b| !(b.is_finite() && b >= 0.0))
    {
        return Err(CliError::Usage(
            "--roughness-penalty must be a finite non-negative number".into(),
        ));
    }
    if args.every == Some(0) {
        return Err(CliError::Usage("--every must be at least 1".into()));
    }
    let mut mesh = read_mesh(&args.mesh)?.mesh;
    if args.weld {
        let w = weld_coincident(&mesh, WeldedCopies::Removed);
        println!("{}", weld_line(w.welded_vertices, w.collapsed_faces));
        mesh = w.mesh;
    } else if let Some(hint) = seam_hint(&mesh) {
        println!("{hint}");
    }
    if args.repair {
        let r = repair_for_connectivity(&mesh).map_err(|source| CliError::Repair {
            path: args.mesh.clone(),
            source,
        })?;
        let changes = r.changes.phrases();
        if !changes.is_empty() {
            println!("repair: {}", changes.join(", "));
        }
        mesh = r.mesh;
    }
    let kind = args.kind()?;
    let options = args.options(kind, mesh.area());
    let mut flow = Flow::new(mesh, options).map_err(|e| {
        // The hint needs the mesh as read, which `Flow::new` consumed: read it again, on this
        // error path only.
        let hint = match e {
            FlowError::Topology(_) | FlowError::DegenerateInput { .. } if !args.repair => {
                read_mesh(&args.mesh).ok().map(|read| {
                    let mesh = if args.weld {
                        weld_coincident(&read.mesh, WeldedCopies::Removed).mesh
                    } else {
                        read.mesh
                    };
                    topology_hint(&mesh, true)
                })
            }
            _ => None,
        };
        CliError::Flow {
            path: args.mesh.clone(),
            message: match hint {
                Some(h) => format!("{e}; {h}"),
                None => e.to_string(),
            },
        }
    })?;
    if let Some(dir) = &args.frames {
        std::fs::create_dir_all(dir).map_err(|source| CliError::Io {
            path: dir.clone(),
            what: "cannot create the frames directory",
            source,
        })?;
    }
    let mut log = vec![flow.observe()];
    let bar = ProgressBar::new(args.steps as u64).with_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} steps  {msg}  ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut failure = None;
    let mut interrupted = false;
    crate::interrupt::set_graceful();
    for _ in 0..args.steps {
        if crate::interrupt::requested() {
            interrupted = true;
            break;
        }
        match flow.step() {
            Ok(report) => {
                // The observers need a fresh fit of the curvature (for mcf and surface
                // diffusion the step itself needs none): taken per step only for the log.
                if args.log.is_some() {
                    let o = flow.observe();
                    bar.set_message(format!(
                        "E = {:.6}, W = {:.6}, area = {:.6}",
                        o.energy, o.willmore_energy, o.area
                    ));
                    log.push(o);
                } else {
                    bar.set_message(format!(
                        "E = {:.6}, area = {:.6}",
                        flow.energy(),
                        flow.mesh().area()
                    ));
                }
                bar.inc(1);
                if let (Some(k), Some(dir)) = (args.every, &args.frames) {
                    if report.step % k == 0 {
                        let path = dir.join(format!("frame_{:05}.ply", report.step));
                        write_mesh(&path, flow.mesh())?;
                    }
                }
            }
            Err(e) => {
                failure = Some(e);
                break;
            }
        }
    }
    bar.finish_and_clear();
    write_mesh(&args.output, flow.mesh())?;
    if let Some(path) = &args.log {
        write_log(path, &log)?;
    }
    let last = match log.last() {
        Some(o) if o.step == flow.step_index() => *o,
        _ => flow.observe(),
    };
    if interrupted {
        return Err(CliError::Interrupted {
            path: args.mesh.clone(),
            message: format!(
                "stopped after step {} of {}; that state was written to {}",
                last.step,
                args.steps,
                args.output.display()
            ),
        });
    }
    if let Some(e) = failure {
        return Err(CliError::Flow {
            path: args.mesh.clone(),
            message: format!(
                "{e}; the last good state (step {}) was written to {}",
                last.step,
                args.output.display()
            ),
        });
    }
    println!(
        "{} steps of {:?} (τ = {:e}): t = {}, energy {} -> {}, area {} -> {}, W {} -> {}, min angle {:.2}° -> {:.2}°, τ halved {} times; wrote {}",
        last.step,
        args.flow,
        options.tau,
        last.time,
        log[0].energy,
        last.energy,
        log[0].area,
        last.area,
        log[0].willmore_energy,
        last.willmore_energy,
        log[0].min_angle,
        last.min_angle,
        flow.halvings(),
        args.output.display()
    );
    Ok(())
}

/// Writes the observers as CSV (header `step,time,area,volume,willmore_energy,max_abs_h,
/// solver_iterations,residual,energy,min_angle`), atomically.
fn write_log(path: &Path, log: &[Observation]) -> Result<(), CliError> {
    let mut text = String::new();
    let _ = writeln!(text, "{}", quadfit_flows::observe::CSV_HEADER);
    for o in log {
        let _ = writeln!(text, "{}", o.csv_row());
    }
    write_atomically(path, |w| {
        use std::io::Write;
        w.write_all(text.as_bytes()).map_err(Into::into)
    })
}
