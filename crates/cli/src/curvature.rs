//! `quadfit curvature`: per-vertex H, K, k1, k2 and normals from the quadratic fit.
//!
//! Output rows (CSV) and PLY vertices are the input vertices in input order; `--repair` only
//! runs repairs that keep the vertex numbering (dropping zero-area and duplicated faces,
//! splitting non-manifold vertices and edges into manifold fans for the fit, re-orientation;
//! no welding, no removal of isolated vertices), so that stays true. A split vertex reports
//! the values of its largest fan; the PLY output has the repaired faces on the input vertices.
//! Unfittable and isolated vertices get zeros (never NaN) and are listed in the summary.
//! The output is written to a temporary file in the output's directory and renamed into place,
//! so a failed run never leaves a partial file.

use std::fmt;

use std::io::{BufWriter, Write};
use std::path::PathBuf;

use clap::ValueEnum;
use quadfit_mesh::io::{write_ply, PlyEncoding, VertexAttributes};
use quadfit_mesh::{weld_coincident, Connectivity, TriMesh, VertexKind, WeldedCopies};
use quadfit_stencil::{compute_curvatures, FitOptions, VertexCurvature, VertexStatus};
use rayon::prelude::*;

use crate::error::CliError;
use crate::format::{first_few, num};
use crate::load::{read_mesh, repair_for_connectivity, topology_hint, weld_line};
use crate::output::{refuse_input_overwrite, write_atomically, SchemeArg};

/// How many vertex indices the summary lists per category.
const INDICES_SHOWN: usize = 10;

/// The CSV header line.
pub const CSV_HEADER: &str = "H,K,k1,k2,nx,ny,nz";

/// Output file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum OutputFormat {
    /// Binary little-endian PLY: the mesh with `double` vertex properties H K k1 k2 nx ny nz.
    Ply,
    /// CSV: header `H,K,k1,k2,nx,ny,nz`, one row per vertex in input order.
    Csv,
}

impl fmt::Display for OutputFormat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            OutputFormat::Ply => "binary little-endian PLY",
            OutputFormat::Csv => "CSV",
        })
    }
}

/// Arguments of `quadfit curvature`.
#[derive(Debug, clap::Args)]
pub struct CurvatureArgs {
    /// Input mesh (.obj, .ply, .off or .stl).
    pub mesh: PathBuf,
    /// Output file (must differ from the input; replaced atomically if it exists).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Output format [default: csv if OUTPUT ends in .csv, else ply].
    #[arg(long, value_enum)]
    pub format: Option<OutputFormat>,
    /// Fitting scheme. The default, corrected, has second-order H and K on every mesh tried
    /// (regular, jittered, valence-irregular, random) at about 3× the adaptive scheme's fitting
    /// time; adaptive is the fastest second-order scheme on regular meshes.
    #[arg(long, value_enum, default_value = "corrected")]
    pub scheme: SchemeArg,
    /// Repair first: drop zero-area and duplicated faces, split non-manifold vertices/edges
    /// into manifold fans (a split vertex gets its largest fan's values), re-orient faces.
    /// Vertex numbering is preserved: no welding (see --weld), isolated vertices are kept.
    #[arg(long)]
    pub repair: bool,
    /// Weld vertices at bit-identical positions first (before --repair), so that seams of
    /// duplicated vertices (patch borders, UV seams) are fitted as interior edges instead of
    /// boundaries. Rows stay one per input vertex: a welded copy reports the values of the
    /// first vertex at its position; the PLY output has the welded faces.
    #[arg(long)]
    pub weld: bool,
}

impl CurvatureArgs {
    /// The output format: `--format`, else by the output's extension.
    fn output_format(&self) -> OutputFormat {
        self.format.unwrap_or_else(|| {
            let is_csv = self
                .output
                .extension()
                .and_then(|e| e.to_str())
                .is_some_and(|e| e.eq_ignore_ascii_case("csv"));
            if is_csv {
                OutputFormat::Csv
            } else {
                OutputFormat::Ply
            }
        })
    }
}

/// Per-category counts of the fit, for the summary.
#[derive(Debug, Default)]
struct Summary {
    boundary: usize,
    one_ring: usize,
    extended: usize,
    cubic: bool,
    cubic_fits: usize,
    corrected: Option<usize>,
    three_ring: usize,
    rank_deficient: Vec<u32>,
    unfittable: Vec<u32>,
    isolated: Vec<u32>,
    non_finite: Vec<u32>,
}

/// Runs `quadfit curvature`.
pub fn run(args: &CurvatureArgs) -> Result<(), CliError> {
    refuse_input_overwrite(&args.mesh, &args.output)?;
    let format = args.output_format();
    let read = read_mesh(&args.mesh)?;
    let mut lines = vec![format!(
        "mesh: {} ({} vertices, {} faces)",
        args.mesh.display(),
        read.mesh.vertex_count(),
        read.mesh.face_count()
    )];
    let n = read.mesh.vertex_count();
    // `--weld`: the input's vertices with the welded faces; `weld_map` sends each welded copy
    // to the vertex whose values it reports.
    let (input, weld_map) = if args.weld {
        let w = weld_coincident(&read.mesh, WeldedCopies::Kept);
        lines.push(weld_line(w.welded_vertices, w.collapsed_faces));
        (w.mesh, Some(w.map))
    } else {
        (read.mesh, None)
    };
    // `fit_mesh` and `conn`: what is fitted (with --repair possibly extra vertex copies after
    // the first `n`); `ply_mesh`: the repaired faces on the input vertices, for the PLY output.
    let (ply_mesh, fit_mesh, conn) = if args.repair {
        let r = repair_for_connectivity(&input).map_err(|source| CliError::Repair {
            path: args.mesh.clone(),
            source,
        })?;
        let changes = r.changes.phrases();
        if changes.is_empty() {
            lines.push("repair: nothing to repair".to_string());
        } else {
            lines.push(format!(
                "repair: {} (vertex order preserved)",
                changes.join(", ")
            ));
        }
        if !r.split_vertices.is_empty() {
            lines.push(format!(
                "  split vertices get the values of their largest fan: {}",
                first_few(&r.split_vertices, INDICES_SHOWN)
            ));
        }
        let faces: Vec<[u32; 3]> = r
            .mesh
            .faces()
            .iter()
            .map(|f| f.map(|v| r.original[v as usize]))
            .collect();
        let mesh = TriMesh::new(input.positions().to_vec(), faces)
            .map_err(|e| CliError::Internal(e.to_string()))?;
        (Some(mesh), r.mesh, r.conn)
    } else {
        let conn = Connectivity::build(&input).map_err(|source| CliError::Topology {
            path: args.mesh.clone(),
            hint: topology_hint(&input, true),
            source,
        })?;
        (None, input, conn)
    };
    // Only the per-vertex records: no weight arrays are kept (`compute_curvatures`).
    let mut values: Vec<VertexCurvature> = compute_curvatures(
        &fit_mesh,
        &conn,
        &FitOptions::default().with_scheme(args.scheme.scheme()),
    );
    let boundary = conn.vertex_kinds()[..n]
        .iter()
        .filter(|&&k| k == VertexKind::Boundary)
        .count();
    drop(conn);
    values.truncate(n);
    if let Some(map) = &weld_map {
        for (v, &first) in map.iter().enumerate() {
            values[v] = values[first as usize];
        }
    }
    let mut summary = Summary {
        boundary,
        cubic: args.scheme.scheme().fits_cubics(),
        corrected: (args.scheme == SchemeArg::Corrected).then_some(0),
        ..Summary::default()
    };
    for (i, v) in values.iter_mut().enumerate() {
        let i = i as u32;
        match v.status {
            VertexStatus::OneRing { .. } => summary.one_ring += 1,
            VertexStatus::Extended { .. } => summary.extended += 1,
            VertexStatus::Cubic {
                rings, corrected, ..
            } => {
                summary.cubic_fits += 1;
                summary.three_ring += usize::from(rings == 3);
                if let Some(c) = summary.corrected.as_mut() {
                    *c += usize::from(corrected);
                }
            }
            VertexStatus::Unfittable { .. } => summary.unfittable.push(i),
            VertexStatus::Isolated => summary.isolated.push(i),
        }
        if v.status.is_rank_deficient() {
            summary.rank_deficient.push(i);
        }
        if v.zero_non_finite() {
            summary.non_finite.push(i);
        }
    }
    let mesh = ply_mesh.as_ref().unwrap_or(&fit_mesh);
    write_atomically(&args.output, |w| match format {
        OutputFormat::Csv => write_csv(w, &values).map_err(Into::into),
        OutputFormat::Ply => write_ply(
            w,
            mesh,
            &attributes(&values),
            PlyEncoding::BinaryLittleEndian,
        ),
    })?;
    lines.push(format!("scheme: {}", args.scheme.name()));
    lines.extend(summary_lines(&values, &summary));
    lines.push(format!(
        "wrote: {} ({format}: H, K, k1, k2, nx, ny, nz per vertex)",
        args.output.display()
    ));
    let mut out = std::io::stdout().lock();
    for line in lines {
        writeln!(out, "{line}").map_err(CliError::Stdout)?;
    }
    out.flush().map_err(CliError::Stdout)
}

/// `[min, max]` of `f` over the fitted vertices.
fn range(values: &[VertexCurvature], f: impl Fn(&VertexCurvature) -> f64) -> String {
    let mut fitted = values.iter().filter(|v| v.status.is_fitted()).map(f);
    let Some(first) = fitted.next() else {
        return "n/a (no fitted vertex)".to_string();
    };
    let (min, max) = fitted.fold((first, first), |(lo, hi), x| (lo.min(x), hi.max(x)));
    format!("[{}, {}]", num(min), num(max))
}

/// The summary lines after the scheme line.
fn summary_lines(values: &[VertexCurvature], s: &Summary) -> Vec<String> {
    let listed = |what: &str, ids: &[u32]| {
        if ids.is_empty() {
            format!("{what}: 0")
        } else {
            format!(
                "{what}: {} (vertices {})",
                ids.len(),
                first_few(ids, INDICES_SHOWN)
            )
        }
    };
    let mut lines = vec![
        format!("vertices: {}", values.len()),
        format!("H range: {}", range(values, |v| v.mean_curvature)),
        format!("K range: {}", range(values, |v| v.gaussian_curvature)),
        format!("boundary vertices: {}", s.boundary),
    ];
    if s.cubic {
        lines.extend([
            format!("cubic fits: {}", s.cubic_fits),
            format!("  grown to the 3-ring: {}", s.three_ring),
        ]);
        if let Some(c) = s.corrected {
            lines.push(format!(
                "  one-ring quadratic part corrected: {c} (plain cubic: {})",
                s.cubic_fits - c
            ));
        }
        lines.extend([format!(
            "quadratic fallback (boundary or ill-posed cubic): {} (one-ring {}, extended {})",
            s.one_ring + s.extended,
            s.one_ring,
            s.extended
        )]);
    } else {
        lines.extend([
            format!("one-ring fits: {}", s.one_ring),
            format!("2-ring fallback (extended): {}", s.extended),
        ]);
    }
    lines.extend([
        listed("rank deficient (minimum-norm fit)", &s.rank_deficient),
        listed("unfittable (zeros written)", &s.unfittable),
        listed("isolated (zeros written)", &s.isolated),
    ]);
    if !s.non_finite.is_empty() {
        lines.push(listed(
            "non-finite results replaced by zeros",
            &s.non_finite,
        ));
    }
    lines
}

/// The PLY vertex attributes: scalars `H K k1 k2`, vector `normal` (`nx ny nz`).
fn attributes(values: &[VertexCurvature]) -> VertexAttributes {
    VertexAttributes::new()
        .with_scalar("H", values.iter().map(|v| v.mean_curvature).collect())
        .with_scalar("K", values.iter().map(|v| v.gaussian_curvature).collect())
        .with_scalar(
            "k1",
            values.iter().map(|v| v.principal_curvatures[0]).collect(),
        )
        .with_scalar(
            "k2",
            values.iter().map(|v| v.principal_curvatures[1]).collect(),
        )
        .with_vector("normal", values.iter().map(|v| v.normal).collect())
}

/// Rows of the CSV formatted per block, in parallel; blocks are written in order.
const CSV_BLOCK_ROWS: usize = 8192;

/// Writes the CSV: every value in the shortest decimal form that parses back to the same bits
/// (zmij; `NaN`, `inf` and `-inf` as Rust's `{}` writes them). Blocks of rows are formatted in
/// parallel, a few at a time, and written in order, so the output does not depend on the
/// thread count and at most a few blocks are held in memory.
fn write_csv(w: impl Write, values: &[VertexCurvature]) -> std::io::Result<()> {
    let mut w = BufWriter::new(w);
    writeln!(w, "{CSV_HEADER}")?;
    let batch = CSV_BLOCK_ROWS * 4 * rayon::current_num_threads();
    for rows in values.chunks(batch) {
        let blocks: Vec<Vec<u8>> = rows.par_chunks(CSV_BLOCK_ROWS).map(csv_block).collect();
        for b in blocks {
            w.write_all(&b)?;
        }
    }
    w.flush()
}

/// The CSV lines of `rows` (`H,K,k1,k2,nx,ny,nz`).
fn csv_block(rows: &[VertexCurvature]) -> Vec<u8> {
    let mut out = Vec::with_capacity(rows.len() * 7 * 24);
    let mut buffer = zmij::Buffer::new();
    for v in rows {
        let [k1, k2] = v.principal_curvatures;
        let [nx, ny, nz] = v.normal;
        for (k, x) in [v.mean_curvature, v.gaussian_curvature, k1, k2, nx, ny, nz]
            .into_iter()
            .enumerate()
        {
            if k > 0 {
                out.push(b',');
            }
            out.extend_from_slice(buffer.format(x).as_bytes());
        }
        out.push(b'\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Over several blocks and batches, every value (negative zero, subnormals, extremes and
    /// non-finite ones included) parses back to its own bits, rows in order.
    #[test]
    fn csv_values_round_trip_bit_for_bit_across_blocks() {
        let special = [
            -0.0,
            5e-324,
            f64::MIN_POSITIVE,
            f64::MAX,
            -1e-7,
            1.0 / 3.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        let n = 2 * CSV_BLOCK_ROWS * 4 + 17;
        let values: Vec<VertexCurvature> = (0..n)
            .map(|i| {
                let x = |k: usize| {
                    let t = (i * 7 + k) as f64;
                    if (i + k) % 97 == 0 {
                        special[(i + k) % special.len()]
                    } else {
                        (t * 0.618_033_988_749_895).sin() * 10f64.powi((i % 9) as i32 - 4)
                    }
                };
                VertexCurvature {
                    normal: [x(4), x(5), x(6)],
                    mean_curvature: x(0),
                    gaussian_curvature: x(1),
                    principal_curvatures: [x(2), x(3)],
                    principal_directions: [[0.0; 3]; 2],
                    status: VertexStatus::Isolated,
                }
            })
            .collect();
        let mut out = Vec::new();
        write_csv(&mut out, &values).unwrap();
        let text = String::from_utf8(out).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some(CSV_HEADER));
        let mut rows = 0;
        for (line, v) in lines.zip(&values) {
            let [k1, k2] = v.principal_curvatures;
            let [nx, ny, nz] = v.normal;
            let want = [v.mean_curvature, v.gaussian_curvature, k1, k2, nx, ny, nz];
            let got: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
            assert_eq!(got.len(), 7, "{line}");
            for (g, w) in got.iter().zip(want) {
                assert_eq!(g.to_bits(), w.to_bits(), "{line}");
            }
            rows += 1;
        }
        assert_eq!(rows, n);
        // NaN is written as Rust's `{}` writes it.
        let mut nan = values[0];
        nan.mean_curvature = f64::NAN;
        let mut out = Vec::new();
        write_csv(&mut out, &[nan]).unwrap();
        assert!(String::from_utf8(out)
            .unwrap()
            .lines()
            .nth(1)
            .unwrap()
            .starts_with("NaN,"));
    }
}
