//! One-off timing and peak memory of flow steps on large icospheres (complements
//! `cargo bench --bench flow_step`, which covers the sizes criterion can sample in minutes).
//!
//! ```text
//! /usr/bin/time -v cargo run --release --example flow_step_timing -- LEVEL mcf|willmore|sd energy|energy-model|energy-cotangent|lu|bicgstab [STEPS [MODEL_REFRESH]]
//! ```
//! prints the set-up time and the time of each step (and, apart, of observing its result) at
//! τ = 1e-3 on the unit icosphere of the given level: `energy` is the default energy step
//! (`docs/design.md` 4.1; `energy-model` and `energy-cotangent` force the curvature energies'
//! preconditioner, `docs/design.md` 4.7), `lu` and `bicgstab` the semi-implicit schemes with that solver (with
//! its iterations and residual). `MODEL_REFRESH` is the curvature energies' `FlowOptions::model_refresh`
//! (default `DEFAULT_MODEL_REFRESH`: `docs/design.md` 4.1, *Reused Gauss–Newton matrix*).

use quadfit::flows::minimizing::ModelPreconditioner;
use quadfit::flows::{Flow, FlowKind, FlowOptions, SolverKind, Stepping};
use quadfit::mesh::shapes::icosphere;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let level: u32 = args.first().map_or(Ok(7), |a| a.parse())?;
    let kind = match args.get(1).map(String::as_str) {
        Some("willmore") => FlowKind::Willmore,
        Some("sd") => FlowKind::SurfaceDiffusion,
        _ => FlowKind::MeanCurvature,
    };
    let method = args.get(2).map_or("energy", String::as_str);
    let solver = match method {
        "lu" => Some(SolverKind::Lu),
        "bicgstab" => Some(SolverKind::BiCgStab),
        _ => None,
    };
    let steps: usize = args.get(3).map_or(Ok(3), |a| a.parse())?;
    let refresh: usize = args
        .get(4)
        .map_or(Ok(quadfit::flows::minimizing::DEFAULT_MODEL_REFRESH), |a| {
            a.parse()
        })?;
    let mesh = icosphere(level, 1.0);
    let n = mesh.vertex_count();
    let start = Instant::now();
    let mut options = FlowOptions::new(kind, 1e-3);
    if solver.is_some() {
        options.stepping = Stepping::SemiImplicit;
        options.solver = solver;
    }
    options.model_refresh = refresh;
    options.model_preconditioner = match method {
        "energy-model" => ModelPreconditioner::Model,
        "energy-cotangent" => ModelPreconditioner::Cotangent,
        _ => ModelPreconditioner::Auto,
    };
    let mut flow = Flow::new(mesh, options)?;
    println!(
        "{kind:?}, {method}, {n} vertices, model refresh {refresh}: set-up {:.3} s",
        start.elapsed().as_secs_f64()
    );
    for _ in 0..steps {
        let t = Instant::now();
        flow.step()?;
        let seconds = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let o = flow.observe();
        println!(
            "step {}: {seconds:.3} s (observe {:.3} s), {} iterations, residual {:.1e}, \
             energy {:.6e}, α {}, redistributed {}",
            o.step,
            t.elapsed().as_secs_f64(),
            o.solver_iterations,
            o.residual,
            o.energy,
            o.step_length,
            o.redistributed
        );
    }
    Ok(())
}
