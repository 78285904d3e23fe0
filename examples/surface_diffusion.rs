//! Surface diffusion of a bumpy sphere: volume stays, area falls, the shape becomes round.
//!
//! ```text
//! cargo run --release --example surface_diffusion [OUT.ply]
//! ```

use quadfit::flows::{observe::CSV_HEADER, Flow, FlowKind, FlowOptions};
use quadfit::mesh::io::{write_path, VertexAttributes};
use quadfit::mesh::shapes::icosphere;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "target/surface_diffusion.ply".into());
    let mut mesh = icosphere(3, 1.0);
    let bumpy: Vec<[f64; 3]> = mesh
        .positions()
        .iter()
        .map(|p| p.map(|c| c * (1.0 + 0.15 * (p[0] * p[0] - p[1] * p[1] + p[0] * p[1]))))
        .collect();
    mesh.set_positions(bumpy)?;
    let mut flow = Flow::new(mesh, FlowOptions::new(FlowKind::SurfaceDiffusion, 2e-3))?;
    println!("{CSV_HEADER}");
    println!("{}", flow.observe().csv_row());
    for _ in 0..300 {
        flow.step()?;
        let o = flow.observe();
        if o.step % 30 == 0 {
            println!("{}", o.csv_row());
        }
    }
    std::fs::create_dir_all(
        std::path::Path::new(&out)
            .parent()
            .unwrap_or(std::path::Path::new(".")),
    )?;
    write_path(&out, flow.mesh(), &VertexAttributes::new())?;
    println!("wrote {out}");
    Ok(())
}
