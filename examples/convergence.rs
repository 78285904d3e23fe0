//! Convergence report: for every shape (sphere, ellipsoid, torus), mesh family (regular,
//! jittered, valence-irregular) and scheme (paper, adaptive, cubic, corrected), the max and RMS
//! errors of the normal, ∇f, Δf, □f, H and K per refinement level and the fitted orders.
//!
//! ```text
//! cargo run --release --example convergence [OUT_DIR] [--finer]
//! ```
//! prints the tables and writes, under `OUT_DIR` (default `target/convergence`),
//! `convergence.csv` with one row per (scheme, shape, family, level, quantity) and one log-log
//! plot per scheme, shape and family, `SCHEME-FAMILY-SHAPE.svg` (RMS errors as lines, max errors
//! as circles, against the maximum edge length h).

use plotters::prelude::*;
use quadfit::convergence::{Family, Series, Shape, QUANTITIES};
use quadfit::stencil::{FitOptions, Scheme};
use std::error::Error;
use std::fmt::Write as _;
use std::path::Path;
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn Error>> {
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
    for scheme in [
        Scheme::Paper,
        Scheme::Adaptive,
        Scheme::Cubic,
        Scheme::Corrected,
    ] {
        let opts = FitOptions::default().with_scheme(scheme);
        for shape in Shape::ALL {
            for family in Family::ALL {
                let levels = shape.study_levels(finer);
                let series = Series::run(shape, family, &levels, &opts);
                print_series(scheme, &series);
                let name = format!(
                    "{}-{}-{}.svg",
                    format!("{scheme:?}").to_lowercase(),
                    family.name(),
                    shape.name()
                );
                plot_series(scheme, &series, &out.join(name))?;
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
    print!(
        "{:>8} {:>8} {:>6} {:>6}",
        "vertices", "h_max", "2-ring", "3-ring"
    );
    for q in QUANTITIES {
        print!(" {:>19}", format!("{q} max / rms"));
    }
    println!();
    for l in &s.levels {
        print!(
            "{:>8} {:>8.4} {:>6} {:>6}",
            l.vertices, l.h_max, l.extended, l.three_ring
        );
        for e in l.errors {
            print!(" {:>9.2e} {:>9.2e}", e.max, e.rms);
        }
        println!();
    }
    print!("{:>31}", "order");
    for q in 0..QUANTITIES.len() {
        let (max, rms) = s.order(q);
        print!(" {:>9.2} {:>9.2}", max, rms);
    }
    println!();
}

/// Log-log plot of one series: RMS error (lines) and max error (circles) of every quantity
/// against `h_max`.
fn plot_series(scheme: Scheme, s: &Series, path: &Path) -> Result<(), Box<dyn Error>> {
    let h: Vec<f64> = s.levels.iter().map(|l| l.h_max).collect();
    let errors = s
        .levels
        .iter()
        .flat_map(|l| l.errors.iter().flat_map(|e| [e.max, e.rms]));
    let positive: Vec<f64> = errors.filter(|e| *e > 0.0).collect();
    let (emin, emax) = positive
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &e| (a.min(e), b.max(e)));
    let (hmin, hmax) = h
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
    let root = SVGBackend::new(path, (720, 520)).into_drawing_area();
    root.fill(&WHITE)?;
    let title = format!(
        "{:?} scheme, {} {}",
        scheme,
        s.family.name(),
        s.shape.name()
    );
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(
            (hmin / 1.2..hmax * 1.2).log_scale(),
            (emin.max(1e-16) / 2.0..emax * 2.0).log_scale(),
        )?;
    chart
        .configure_mesh()
        .x_desc("h (maximum edge length)")
        .x_label_formatter(&|x| format!("{x:.3}"))
        .y_label_formatter(&|y| format!("{y:.0e}"))
        .y_desc("error (lines: RMS, circles: max)")
        .draw()?;
    for (q, name) in QUANTITIES.iter().enumerate() {
        let color = Palette99::pick(q).to_rgba();
        let (max_order, rms_order) = s.order(q);
        let rms: Vec<(f64, f64)> = h
            .iter()
            .zip(&s.levels)
            .map(|(&h, l)| (h, l.errors[q].rms))
            .collect();
        chart
            .draw_series(LineSeries::new(rms, color.stroke_width(2)))?
            .label(format!(
                "{name}: order {max_order:.2} max, {rms_order:.2} RMS"
            ))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        let max = h
            .iter()
            .zip(&s.levels)
            .map(|(&h, l)| Circle::new((h, l.errors[q].max), 4, color));
        chart.draw_series(max)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}
