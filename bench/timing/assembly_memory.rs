//! Peak memory of operator assembly against the size of its two main outputs.
//!
//! ```text
//! cargo run --release --example assembly_memory [LEVEL] [--scalar]
//! ```
//! builds an icosphere of the given subdivision level (default 8: 655 362 vertices), assembles
//! `quadfit_assembly::Operators` (Δ, □, ∇, ◇; with `--scalar` Δ and □ only) and prints the vertex count, the
//! number of non-zeros, the assembly time and the peak resident memory (`VmHWM` of
//! `/proc/self/status`, Linux only) before and after assembly, next to the size of Δ and □ in
//! CSR (`row_ptr` and `col_idx` as `usize`, values as `f64`, each matrix on its own). The
//! project's target is a peak below 3× the size of those two matrices.

use quadfit::mesh::{shapes::icosphere, Connectivity};
use quadfit::stencil::FitOptions;
use quadfit_assembly::{CsrView, Operators};
use std::error::Error;
use std::time::Instant;

/// A `kB` field of `/proc/self/status` in bytes, if the file and the field exist.
fn proc_status_bytes(field: &str) -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with(field))?;
    let kb: u64 = line[field.len()..]
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some(kb * 1024)
}

/// Bytes of one CSR matrix: `row_ptr` and `col_idx` as `usize`, values as `f64`.
fn csr_bytes(m: &CsrView<'_>) -> u64 {
    use std::mem::size_of_val;
    (size_of_val(m.row_ptr()) + size_of_val(m.col_idx()) + size_of_val(m.values())) as u64
}

/// The large arrays an `Operators` keeps, by what they hold (from the public accessors; the
/// private per-vertex fit plans are not counted). The weight arrays are the CSR values.
fn retained_bytes(ops: &Operators) -> Vec<(&'static str, u64)> {
    use std::mem::size_of_val;
    let st = ops.stencils();
    let vector = |w: fn(&quadfit::stencil::MeshStencils, usize) -> &[f64]| {
        (0..3).map(|c| size_of_val(w(st, c))).sum::<usize>()
    };
    let parts = [
        (
            "stencils: offsets + indices (u32)",
            size_of_val(st.offsets()) + size_of_val(st.indices()),
        ),
        (
            "weights Δ, □, ∇, ◇ (= CSR values)",
            size_of_val(st.laplace_weights())
                + size_of_val(st.gh_weights())
                + vector(quadfit::stencil::MeshStencils::grad_weights)
                + vector(quadfit::stencil::MeshStencils::diamond_weights),
        ),
        (
            "stencils: per-vertex curvature",
            size_of_val(st.vertices()) + size_of_val(st.is_boundary()),
        ),
        (
            "CSR column indices (usize)",
            size_of_val(ops.laplace().col_idx()),
        ),
    ];
    parts.into_iter().map(|(w, b)| (w, b as u64)).collect()
}

fn mib(bytes: u64) -> f64 {
    bytes as f64 / (1024.0 * 1024.0)
}

fn show(label: &str, bytes: Option<u64>) {
    match bytes {
        Some(b) => println!("{label:<34} {:>10.1} MiB", mib(b)),
        None => println!("{label:<34} {:>10} (no /proc/self/status)", "n/a"),
    }
}

fn main() -> Result<(), Box<dyn Error>> {
    let level: u32 = match std::env::args().nth(1) {
        Some(arg) => arg
            .parse()
            .map_err(|e| format!("LEVEL must be a subdivision level, got {arg:?}: {e}"))?,
        None => 8,
    };
    if level > 10 {
        return Err(format!("level {level} is too large (at most 10)").into());
    }

    let mesh = icosphere(level, 1.0);
    let conn = Connectivity::build(&mesh)?;
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let hwm_before = proc_status_bytes("VmHWM:");
    let rss_before = proc_status_bytes("VmRSS:");

    let scalar = std::env::args().any(|a| a == "--scalar");
    let start = Instant::now();
    let ops = if scalar {
        Operators::assemble_scalar(&mesh, &conn, &FitOptions::default())
    } else {
        Operators::assemble(&mesh, &conn, &FitOptions::default())
    };
    let seconds = start.elapsed().as_secs_f64();

    let hwm_after = proc_status_bytes("VmHWM:");
    let rss_after = proc_status_bytes("VmRSS:");
    let laplace = ops.laplace();
    let gh = ops.gh();
    let outputs = csr_bytes(&laplace) + csr_bytes(&gh);

    let what = if scalar {
        "Δ, □ only"
    } else {
        "Δ, □, ∇, ◇"
    };
    println!("icosphere level {level}, {threads} hardware threads, operators {what}");
    println!("{:<34} {:>10}", "vertices", ops.vertex_count());
    println!(
        "{:<34} {:>10}",
        "nnz (Δ, □ share one pattern)",
        laplace.nnz()
    );
    println!(
        "{:<34} {:>10.3} s  ({:.2} µs/vertex)",
        "assembly time",
        seconds,
        seconds * 1e6 / ops.vertex_count() as f64
    );
    show("VmRSS before assembly", rss_before);
    show("VmHWM before assembly", hwm_before);
    show("VmRSS after assembly", rss_after);
    show("VmHWM after assembly (peak)", hwm_after);
    println!("{:<34} {:>10.1} MiB", "Δ in CSR", mib(csr_bytes(&laplace)));
    println!("{:<34} {:>10.1} MiB", "□ in CSR", mib(csr_bytes(&gh)));
    println!("{:<34} {:>10.1} MiB", "Δ + □ in CSR", mib(outputs));
    let retained = retained_bytes(&ops);
    println!(
        "{:<34} {:>10.1} MiB",
        "retained by Operators (arrays)",
        mib(retained.iter().map(|(_, b)| b).sum())
    );
    for (what, bytes) in &retained {
        println!("  {what:<32} {:>10.1} MiB", mib(*bytes));
    }
    if let (Some(peak), Some(before)) = (hwm_after, hwm_before) {
        let ratio = peak as f64 / outputs as f64;
        let growth = peak.saturating_sub(before) as f64 / outputs as f64;
        println!("{:<34} {:>10.2}×", "peak / (Δ + □)", ratio);
        println!("{:<34} {:>10.2}×", "(peak − before) / (Δ + □)", growth);
        println!(
            "target peak < 3× (Δ + □): {}",
            if ratio < 3.0 { "met" } else { "NOT met" }
        );
    }
    Ok(())
}
