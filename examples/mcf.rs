//! Mean curvature flow of a sphere: prints the observers per step and writes the final mesh.
//!
//! ```text
//! cargo run --release --example mcf [OUT.ply]
//! ```
//! A unit icosphere (level 4) under `x_t = Δx` with τ = 1e-3 for 100 steps: its radius follows
//! `r(t)² = 1 − 4t` (printed next to the measured one).

use quadfit::flows::{observe::CSV_HEADER, Flow, FlowKind, FlowOptions};
use quadfit::mesh::io::{write_path, VertexAttributes};
use quadfit::mesh::shapes::icosphere;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "target/mcf.ply".into());
    let mut flow = Flow::new(
        icosphere(4, 1.0),
        FlowOptions::new(FlowKind::MeanCurvature, 1e-3),
    )?;
    println!("{CSV_HEADER},exact_r2,measured_r2");
    for _ in 0..100 {
        flow.step()?;
        let o = flow.observe();
        if o.step % 10 == 0 {
            let r2 = o.area / (4.0 * std::f64::consts::PI);
            println!("{},{},{}", o.csv_row(), 1.0 - 4.0 * o.time, r2);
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
