//! Willmore flow: a bumpy sphere relaxes to the round one, `∫H² dA → 4π`; then a C1 fairing of
//! a noisy open patch (boundary and first ring fixed).
//!
//! ```text
//! cargo run --release --example willmore [OUT.ply]
//! ```

use quadfit::flows::{observe::CSV_HEADER, FixBoundary, Flow, FlowKind, FlowOptions};
use quadfit::mesh::io::{write_path, VertexAttributes};
use quadfit::mesh::shapes::{edge_length_stats, graph_grid, icosphere, GraphSurface, SplitMix64};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "target/willmore.ply".into());
    let mut mesh = icosphere(3, 1.0);
    let bumpy: Vec<[f64; 3]> = mesh
        .positions()
        .iter()
        .map(|p| p.map(|c| c * (1.0 + 0.15 * (p[0] * p[0] - p[1] * p[1] + p[0] * p[1]))))
        .collect();
    mesh.set_positions(bumpy)?;
    let mut flow = Flow::new(mesh, FlowOptions::new(FlowKind::Willmore, 2e-3))?;
    println!("{CSV_HEADER}");
    println!("{}", flow.observe().csv_row());
    for _ in 0..150 {
        flow.step()?;
        let o = flow.observe();
        if o.step % 15 == 0 {
            println!("{}", o.csv_row());
        }
    }
    println!("4π = {}", 4.0 * std::f64::consts::PI);
    std::fs::create_dir_all(
        std::path::Path::new(&out)
            .parent()
            .unwrap_or(std::path::Path::new(".")),
    )?;
    write_path(&out, flow.mesh(), &VertexAttributes::new())?;
    println!("wrote {out}");

    // C1 fairing of a noisy graph patch.
    let patch = graph_grid(20, &GraphSurface::default());
    let h = edge_length_stats(&patch).1;
    let mut rng = SplitMix64::new(1);
    let boundary = patch.boundary_vertex_mask();
    let mut noisy = patch.clone();
    noisy.set_positions(
        patch
            .positions()
            .iter()
            .zip(&boundary)
            .map(|(p, &b)| {
                if b {
                    *p
                } else {
                    [p[0], p[1], p[2] + 0.1 * h * (2.0 * rng.next_f64() - 1.0)]
                }
            })
            .collect(),
    )?;
    let mut options = FlowOptions::new(FlowKind::Willmore, 0.05 * h.powi(4));
    options.fix_boundary = FixBoundary::C1;
    let mut fair = Flow::new(noisy, options)?;
    let w0 = fair.observe().willmore_energy;
    for _ in 0..20 {
        fair.step()?;
    }
    println!(
        "C1 fairing of a noisy patch: W {w0} -> {}",
        fair.observe().willmore_energy
    );
    Ok(())
}
