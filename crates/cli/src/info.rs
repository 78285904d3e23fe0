//! `quadfit info`: counts, topology, statistics, reader report and validation problems.
//!
//! The report is [`quadfit_mesh::info::mesh_info`] (shared with the Python package's `info`).
//! Topology (boundary loops, genus) needs connectivity. When that fails on the mesh as read
//! (non-manifold edges or vertices, inconsistent orientation), boundary loops and genus are
//! those of the copy `curvature --repair` uses (duplicate/zero-area faces dropped, non-manifold
//! vertices split into manifold fans, faces re-oriented; said so in the output). When even that
//! fails (a non-orientable component), only what the raw arrays give is reported (vertex, face,
//! edge, component and boundary-edge counts, Euler characteristic `V − E + F`, valences,
//! statistics, problems). `components` always counts the components of the mesh as read (faces
//! joined by shared vertices).
//!
//! # JSON (`--json`)
//!
//! One object with these keys (absent values are `null`):
//!
//! | key | type | meaning |
//! |---|---|---|
//! | `path`, `format` | string | input file and the format it was read as (`OBJ`, `PLY`, `OFF`, `STL`) |
//! | `vertices`, `faces`, `edges` | integer | counts (edges: unique undirected) |
//! | `components` | integer | connected components of faces (isolated vertices not counted) |
//! | `component_details` | array or null | per component `{vertices, edges, faces, boundary_loops, euler_characteristic, genus}` of the mesh topology was computed on |
//! | `isolated_vertices` | integer | vertices no face uses |
//! | `boundary_edges` | integer | edges with exactly one face |
//! | `boundary_loops` | integer or null | number of boundary loops (needs connectivity) |
//! | `boundary_loop_lengths` | array or null | vertices per loop, in loop order |
//! | `euler_characteristic` | integer | `V − E + F`, `V` counting only vertices of faces (of the repaired copy when topology came from it) |
//! | `genus` | integer or null | total genus `Σ_c (2 − χ_c − b_c)/2` (needs connectivity) |
//! | `connectivity` | object | `{built: bool, error: string or null, topology_from: "mesh" / "repaired" / "none", repairs: null or {degenerate_faces, duplicate_faces, cut_edges, split_vertices, extra_vertices, flipped_faces}}`; `built` is whether the mesh as read has connectivity |
//! | `valence_histogram` | object | valence (as a decimal string key) → number of vertices; isolated vertices (valence 0) are not included |
//! | `edge_length` | object or null | `{min, mean, max}` over unique edges |
//! | `angle_degrees` | object or null | `{min, mean, max}` over all face corners |
//! | `area` | number | total surface area |
//! | `bounding_box` | object or null | `{min: [x, y, z], max: [x, y, z]}` |
//! | `read_report` | object | `{polygons_triangulated, triangles_from_polygons, triangles_from_strips, dropped_faces, dropped_face_locations: [string], welded_vertices, ignored: {kind: count}}` |
//! | `problem_counts` | object | problem kind → count |
//! | `problems` | array | every problem, `{kind, message}` (kinds of `quadfit_mesh::Problem::kind`) |

use std::io::Write;
use std::path::PathBuf;

use quadfit_mesh::info::{mesh_info, MeshInfo, Stats};

use crate::error::CliError;
use crate::format::{first_few, num};
use crate::load::read_mesh;

/// How many problems of each kind the text output lists.
const PROBLEMS_SHOWN: usize = 3;

/// Arguments of `quadfit info`.
#[derive(Debug, clap::Args)]
pub struct InfoArgs {
    /// Mesh file (.obj, .ply, .off or .stl; other extensions are recognized by content).
    pub mesh: PathBuf,
    /// Print one JSON object instead of text (keys documented in crates/cli/src/info.rs).
    #[arg(long)]
    pub json: bool,
}

/// Runs `quadfit info`.
pub fn run(args: &InfoArgs) -> Result<(), CliError> {
    let read = read_mesh(&args.mesh)?;
    let report = mesh_info(&read.mesh, Some((&args.mesh, &read.report)));
    let mut out = std::io::stdout().lock();
    if args.json {
        let text = serde_json::to_string_pretty(&report)?;
        writeln!(out, "{text}").map_err(CliError::Stdout)?;
    } else {
        print_text(&mut out, &report).map_err(CliError::Stdout)?;
    }
    out.flush().map_err(CliError::Stdout)
}

/// Prints the human-readable report.
fn print_text(out: &mut impl Write, r: &MeshInfo) -> std::io::Result<()> {
    // `run` always gives the source, so path, format and read report are present.
    let unknown = "unknown";
    writeln!(
        out,
        "mesh: {} ({})",
        r.path.as_deref().unwrap_or(unknown),
        r.format.as_deref().unwrap_or(unknown)
    )?;
    writeln!(
        out,
        "vertices: {} ({} isolated)",
        r.vertices, r.isolated_vertices
    )?;
    writeln!(out, "faces: {}", r.faces)?;
    writeln!(
        out,
        "edges: {} ({} on the boundary)",
        r.edges, r.boundary_edges
    )?;
    writeln!(out, "components: {}", r.components)?;
    match &r.boundary_loop_lengths {
        Some(lengths) if lengths.is_empty() => writeln!(out, "boundary loops: 0 (closed)")?,
        Some(lengths) => writeln!(
            out,
            "boundary loops: {} (lengths {})",
            lengths.len(),
            first_few(lengths, 12)
        )?,
        None => writeln!(out, "boundary loops: unknown (no connectivity)")?,
    }
    writeln!(out, "euler characteristic: {}", r.euler_characteristic)?;
    match r.genus {
        Some(g) => writeln!(out, "genus: {g}")?,
        None => writeln!(out, "genus: unknown (no connectivity)")?,
    }
    if let Some(details) = &r.component_details {
        if details.len() > 1 {
            let parts: Vec<String> = details
                .iter()
                .map(|c| format!("{}f/g{}/b{}", c.faces, c.genus, c.boundary_loops))
                .collect();
            let of = if r.connectivity.topology_from == "repaired" {
                format!("of the repaired copy ({} components)", details.len())
            } else {
                "faces/genus/boundary loops".to_string()
            };
            writeln!(out, "  per component {of}: {}", first_few(&parts, 12))?;
        }
    }
    let histogram: Vec<String> = r
        .valence_histogram
        .iter()
        .map(|(k, n)| format!("{k}: {n}"))
        .collect();
    writeln!(out, "valence histogram: {}", histogram.join(", "))?;
    let stats = |s: &Option<Stats>| match s {
        Some(s) => format!(
            "min {}, mean {}, max {}",
            num(s.min),
            num(s.mean),
            num(s.max)
        ),
        None => "n/a (no faces)".to_string(),
    };
    writeln!(out, "edge length: {}", stats(&r.edge_length))?;
    writeln!(out, "face angles (degrees): {}", stats(&r.angle_degrees))?;
    writeln!(out, "area: {}", num(r.area))?;
    if let Some(b) = &r.bounding_box {
        writeln!(
            out,
            "bounding box: [{}, {}, {}] .. [{}, {}, {}]",
            num(b.min[0]),
            num(b.min[1]),
            num(b.min[2]),
            num(b.max[0]),
            num(b.max[1]),
            num(b.max[2])
        )?;
    }
    if let Some(rr) = &r.read_report {
        let mut reader = [
            format!(
                "{} polygons triangulated ({} triangles)",
                rr.polygons_triangulated, rr.triangles_from_polygons
            ),
            format!("{} triangles from strips", rr.triangles_from_strips),
            format!("{} faces dropped", rr.dropped_faces),
            format!("{} vertices welded", rr.welded_vertices),
        ];
        if !rr.dropped_face_locations.is_empty() {
            reader[2].push_str(&format!(" (at {})", rr.dropped_face_locations.join(", ")));
        }
        writeln!(out, "reader: {}", reader.join("; "))?;
        if !rr.ignored.is_empty() {
            let ignored: Vec<String> = rr.ignored.iter().map(|(k, n)| format!("{k} {n}")).collect();
            writeln!(out, "  ignored records: {}", ignored.join(", "))?;
        }
    }
    let c = &r.connectivity;
    match (c.topology_from, &c.error, &c.repairs) {
        ("mesh", _, _) => writeln!(out, "connectivity: ok")?,
        ("repaired", Some(e), Some(changes)) => writeln!(
            out,
            "connectivity: cannot be built as read ({e}); boundary loops and genus are those of the copy `curvature --repair` uses ({})",
            changes.phrases().join(", ")
        )?,
        (_, e, _) => writeln!(
            out,
            "connectivity: could not be built ({}); topology from raw arrays only",
            e.as_deref().unwrap_or("unknown reason")
        )?,
    }
    if r.problems.is_empty() {
        writeln!(out, "problems: none")?;
    } else {
        writeln!(out, "problems: {}", r.problems.len())?;
        for (kind, count) in &r.problem_counts {
            // The one problem no `--repair` fixes: it renumbers no vertex.
            let remedy = match *kind {
                "coincident_vertex" => " (`curvature --weld` and `fair --weld` weld them)",
                _ => "",
            };
            writeln!(out, "  {kind}: {count}{remedy}")?;
            for p in r
                .problems
                .iter()
                .filter(|p| p.kind == *kind)
                .take(PROBLEMS_SHOWN)
            {
                writeln!(out, "    {}", p.message)?;
            }
            if *count > PROBLEMS_SHOWN {
                writeln!(out, "    … and {} more", count - PROBLEMS_SHOWN)?;
            }
        }
    }
    Ok(())
}
