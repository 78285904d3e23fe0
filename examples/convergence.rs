//! Convergence report: for every shape (sphere, ellipsoid, torus), mesh family (regular,
//! jittered, valence-irregular) and scheme (paper, adaptive), the max and RMS errors of the
//! normal, ∇f, Δf, □f, H and K per refinement level and the fitted orders.
//!
//! ```text
//! cargo run --release --example convergence [OUT_DIR] [--finer]
//! ```
//! prints the tables and writes `OUT_DIR/convergence.csv` (default `target/convergence`) with
//! one row per (scheme, shape, family, level, quantity).

use quadfit::convergence::{Family, Series, Shape, QUANTITIES};
use quadfit::stencil::{FitOptions, Scheme};
use std::fmt::Write as _;
use std::path::PathBuf;

fn main() -> std::io::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let finer = args.iter().any(|a| a == "--finer");
    let out: PathBuf = args
        .iter()
        .find(|a| !a.starts_with("--"))
        .map_or_else(|| PathBuf::from("target/convergence"), PathBuf::from);
    std::fs::create_dir_all(&out)?;
    let mut csv = String::from(
        "scheme,shape,family,level,vertices,h_max,h_mean,quantity,max_error,rms_error\n",
    );
    for scheme in [Scheme::Paper, Scheme::Adaptive] {
        let opts = FitOptions::default().with_scheme(scheme);
        for shape in Shape::ALL {
            for family in Family::ALL {
                let levels: Vec<u32> = match shape {
                    Shape::Torus => vec![0, 1, 2, 3],
                    _ => vec![2, 3, 4, 5],
                }
                .into_iter()
                .map(|l| l + finer as u32)
                .collect();
                let series = Series::run(shape, family, &levels, &opts);
                print_series(scheme, &series);
                for (l, level) in levels.iter().zip(&series.levels) {
                    for (q, name) in QUANTITIES.iter().enumerate() {
                        let e = level.errors[q];
                        let _ = writeln!(
                            csv,
                            "{scheme:?},{},{},{l},{},{},{},{name},{:e},{:e}",
                            shape.name(),
                            family.name(),
                            level.vertices,
                            level.h_max,
                            level.h_mean,
                            e.max,
                            e.rms
                        );
                    }
                }
            }
        }
    }
    let path = out.join("convergence.csv");
    std::fs::write(&path, csv)?;
    println!("wrote {}", path.display());
    Ok(())
}

fn print_series(scheme: Scheme, s: &Series) {
    println!(
        "\n## {:?} scheme, {} {}",
        scheme,
        s.family.name(),
        s.shape.name()
    );
    print!("{:>8} {:>8} {:>6}", "vertices", "h_max", "2-ring");
    for q in QUANTITIES {
        print!(" {:>19}", format!("{q} max / rms"));
    }
    println!();
    for l in &s.levels {
        print!("{:>8} {:>8.4} {:>6}", l.vertices, l.h_max, l.extended);
        for e in l.errors {
            print!(" {:>9.2e} {:>9.2e}", e.max, e.rms);
        }
        println!();
    }
    print!("{:>24}", "order");
    for q in 0..QUANTITIES.len() {
        let (max, rms) = s.order(q);
        print!(" {:>9.2} {:>9.2}", max, rms);
    }
    println!();
}
