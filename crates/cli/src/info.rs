//! `quadfit info`: counts, topology, statistics, reader report and validation problems.
//!
//! Topology (boundary loops, genus) needs [`Connectivity::build`]. When that fails on the mesh
//! as read (non-manifold edges or vertices, inconsistent orientation), boundary loops and
//! genus are those of the copy `curvature --repair` uses (duplicate/zero-area faces dropped,
//! non-manifold vertices split into manifold fans, faces re-oriented; said so in the output).
//! When even that fails (a non-orientable component), only what the raw arrays give is
//! reported (vertex, face, edge, component and boundary-edge counts, Euler characteristic
//! `V − E + F`, valences, statistics, problems). `components` always counts the components
//! of the mesh as read (faces joined by shared vertices).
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

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use quadfit_mesh::io::ReadReport;
use quadfit_mesh::shapes::valences_from_edges;
use quadfit_mesh::validate::validate;
use quadfit_mesh::{vertex_components, Connectivity, Problem, TriMesh, Vec3};
use serde::Serialize;

use crate::error::CliError;
use crate::format::{first_few, num};
use crate::load::{read_mesh, repair_for_connectivity, RepairChanges};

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

/// `{min, mean, max}` of a set of numbers.
#[derive(Debug, Clone, Copy, Serialize)]
struct Stats {
    min: f64,
    mean: f64,
    max: f64,
}

impl Stats {
    /// Statistics of the finite values of `values`; `None` when there are none.
    fn of(values: impl IntoIterator<Item = f64>) -> Option<Self> {
        let (mut min, mut max, mut sum, mut n) = (f64::INFINITY, f64::NEG_INFINITY, 0.0, 0usize);
        for x in values.into_iter().filter(|x| x.is_finite()) {
            min = min.min(x);
            max = max.max(x);
            sum += x;
            n += 1;
        }
        (n > 0).then(|| Stats {
            min,
            mean: sum / n as f64,
            max,
        })
    }
}

/// Axis-aligned bounding box.
#[derive(Debug, Clone, Copy, Serialize)]
struct BoundingBox {
    min: [f64; 3],
    max: [f64; 3],
}

/// Counts of one component (JSON `component_details`).
#[derive(Debug, Clone, Copy, Serialize)]
struct ComponentJson {
    vertices: usize,
    edges: usize,
    faces: usize,
    boundary_loops: usize,
    euler_characteristic: i64,
    genus: i64,
}

/// Whether and how connectivity was built.
#[derive(Debug, Clone, Serialize)]
struct ConnectivityJson {
    /// Connectivity of the mesh as read could be built.
    built: bool,
    /// Why not (when `built` is false).
    error: Option<String>,
    /// `"mesh"` (as read), `"repaired"` (the copy `curvature --repair` uses) or `"none"`.
    topology_from: &'static str,
    /// What the repair changed (when `topology_from` is `"repaired"`).
    #[serde(serialize_with = "repair_changes_json")]
    repairs: Option<RepairChanges>,
}

/// Serializes [`RepairChanges`] through [`RepairChangesJson`].
fn repair_changes_json<S: serde::Serializer>(
    changes: &Option<RepairChanges>,
    serializer: S,
) -> Result<S::Ok, S::Error> {
    serde::Serialize::serialize(&changes.as_ref().map(RepairChangesJson::from), serializer)
}

/// [`RepairChanges`] as JSON (the mesh crate has no serde dependency).
#[derive(Debug, Clone, Serialize)]
struct RepairChangesJson {
    degenerate_faces: usize,
    duplicate_faces: usize,
    cut_edges: usize,
    split_vertices: usize,
    extra_vertices: usize,
    flipped_faces: usize,
}

impl From<&RepairChanges> for RepairChangesJson {
    fn from(c: &RepairChanges) -> Self {
        Self {
            degenerate_faces: c.degenerate_faces,
            duplicate_faces: c.duplicate_faces,
            cut_edges: c.cut_edges,
            split_vertices: c.split_vertices,
            extra_vertices: c.extra_vertices,
            flipped_faces: c.flipped_faces,
        }
    }
}

/// The reader's report.
#[derive(Debug, Clone, Serialize)]
struct ReadReportJson {
    polygons_triangulated: usize,
    triangles_from_polygons: usize,
    triangles_from_strips: usize,
    dropped_faces: usize,
    dropped_face_locations: Vec<String>,
    welded_vertices: usize,
    ignored: BTreeMap<String, u64>,
}

impl From<&ReadReport> for ReadReportJson {
    fn from(r: &ReadReport) -> Self {
        Self {
            polygons_triangulated: r.polygons_triangulated,
            triangles_from_polygons: r.triangles_from_polygons,
            triangles_from_strips: r.triangles_from_strips,
            dropped_faces: r.dropped_faces,
            dropped_face_locations: r
                .dropped_face_locations
                .iter()
                .map(ToString::to_string)
                .collect(),
            welded_vertices: r.welded_vertices,
            ignored: r.ignored.clone(),
        }
    }
}

/// One validation problem.
#[derive(Debug, Clone, Serialize)]
struct ProblemJson {
    kind: &'static str,
    message: String,
}

/// Everything `info` reports (serialized as the `--json` object).
#[derive(Debug, Clone, Serialize)]
struct InfoReport {
    path: String,
    format: String,
    vertices: usize,
    faces: usize,
    edges: usize,
    components: usize,
    component_details: Option<Vec<ComponentJson>>,
    isolated_vertices: usize,
    boundary_edges: usize,
    boundary_loops: Option<usize>,
    boundary_loop_lengths: Option<Vec<usize>>,
    euler_characteristic: i64,
    genus: Option<i64>,
    connectivity: ConnectivityJson,
    valence_histogram: BTreeMap<usize, usize>,
    edge_length: Option<Stats>,
    angle_degrees: Option<Stats>,
    area: f64,
    bounding_box: Option<BoundingBox>,
    read_report: ReadReportJson,
    problem_counts: BTreeMap<&'static str, usize>,
    problems: Vec<ProblemJson>,
}

/// Runs `quadfit info`.
pub fn run(args: &InfoArgs) -> Result<(), CliError> {
    let read = read_mesh(&args.mesh)?;
    let report = analyze(&args.mesh, &read.mesh, &read.report);
    let mut out = std::io::stdout().lock();
    if args.json {
        let text = serde_json::to_string_pretty(&report)?;
        writeln!(out, "{text}").map_err(CliError::Stdout)?;
    } else {
        print_text(&mut out, &report).map_err(CliError::Stdout)?;
    }
    out.flush().map_err(CliError::Stdout)
}

/// Connectivity of `mesh` as it is, or else of the copy `curvature --repair` would use (with
/// what that changed), or else why neither can be built.
fn connectivity(mesh: &TriMesh) -> Result<(Connectivity, Option<RepairChanges>), String> {
    let error = match Connectivity::build(mesh) {
        Ok(conn) => return Ok((conn, None)),
        Err(e) => e,
    };
    match repair_for_connectivity(mesh) {
        Ok(r) => Ok((r.conn, Some(r.changes))),
        Err(e) => Err(format!("{error}; repairing fails too: {e}")),
    }
}

/// Number of connected components of faces (works on non-manifold meshes too).
fn face_components(mesh: &TriMesh) -> usize {
    let labels = vertex_components(mesh.vertex_count(), mesh.faces());
    mesh.faces()
        .iter()
        .map(|f| labels[f[0] as usize] as usize + 1)
        .max()
        .unwrap_or(0)
}

/// The three corner angles of every face, in degrees.
fn face_angles(mesh: &TriMesh) -> impl Iterator<Item = f64> + '_ {
    (0..mesh.face_count()).flat_map(move |f| {
        let [a, b, c] = mesh.face_positions(f).map(Vec3::from);
        [(a, b, c), (b, c, a), (c, a, b)].map(|(p, q, r)| {
            let (u, v) = (q - p, r - p);
            u.cross(v).norm().atan2(u.dot(v)).to_degrees()
        })
    })
}

/// Computes the report.
fn analyze(path: &Path, mesh: &TriMesh, read_report: &ReadReport) -> InfoReport {
    let problems = validate(mesh).problems;
    let edges = mesh.edges_with_face_counts();
    let mut used = vec![false; mesh.vertex_count()];
    for f in mesh.faces() {
        for &v in f {
            used[v as usize] = true;
        }
    }
    let referenced = used.iter().filter(|&&u| u).count();
    let mut valence_histogram = BTreeMap::new();
    for (v, k) in valences_from_edges(mesh.vertex_count(), &edges)
        .into_iter()
        .enumerate()
    {
        if used[v] {
            *valence_histogram.entry(k).or_insert(0) += 1;
        }
    }
    let bounding_box = mesh.positions().split_first().map(|(first, rest)| {
        let (mut min, mut max) = (*first, *first);
        for p in rest {
            for k in 0..3 {
                min[k] = min[k].min(p[k]);
                max[k] = max[k].max(p[k]);
            }
        }
        BoundingBox { min, max }
    });
    let conn = connectivity(mesh);
    let mut report = InfoReport {
        path: path.display().to_string(),
        format: read_report.format.to_string(),
        vertices: mesh.vertex_count(),
        faces: mesh.face_count(),
        edges: edges.len(),
        components: 0,
        component_details: None,
        isolated_vertices: mesh.vertex_count() - referenced,
        boundary_edges: edges.iter().filter(|(_, n)| *n == 1).count(),
        boundary_loops: None,
        boundary_loop_lengths: None,
        euler_characteristic: referenced as i64 - edges.len() as i64 + mesh.face_count() as i64,
        genus: None,
        connectivity: ConnectivityJson {
            built: false,
            error: None,
            topology_from: "none",
            repairs: None,
        },
        valence_histogram,
        edge_length: Stats::of(edges.iter().map(|&((a, b), _)| mesh.distance(a, b))),
        angle_degrees: Stats::of(face_angles(mesh)),
        area: mesh.area(),
        bounding_box,
        read_report: read_report.into(),
        problem_counts: BTreeMap::new(),
        problems: Vec::new(),
    };
    match conn {
        Ok((conn, repairs)) => {
            report.connectivity.built = repairs.is_none();
            report.connectivity.topology_from = if repairs.is_some() {
                "repaired"
            } else {
                "mesh"
            };
            if repairs.is_some() {
                report.connectivity.error = Connectivity::build(mesh).err().map(|e| e.to_string());
            }
            report.connectivity.repairs = repairs;
            report.components = face_components(mesh);
            report.component_details = Some(
                conn.components()
                    .iter()
                    .map(|c| ComponentJson {
                        vertices: c.vertices,
                        edges: c.edges,
                        faces: c.faces,
                        boundary_loops: c.boundary_loops,
                        euler_characteristic: c.euler_characteristic(),
                        genus: c.genus(),
                    })
                    .collect(),
            );
            report.boundary_loops = Some(conn.boundary_loops().len());
            report.boundary_loop_lengths =
                Some(conn.boundary_loops().iter().map(Vec::len).collect());
            report.euler_characteristic = conn.euler_characteristic();
            report.genus = Some(conn.genus());
        }
        Err(e) => {
            report.components = face_components(mesh);
            report.connectivity.error = Some(e);
        }
    }
    for p in &problems {
        *report.problem_counts.entry(p.kind()).or_insert(0) += 1;
    }
    report.problems = problems
        .iter()
        .map(|p: &Problem| ProblemJson {
            kind: p.kind(),
            message: p.to_string(),
        })
        .collect();
    report
}

/// Prints the human-readable report.
fn print_text(out: &mut impl Write, r: &InfoReport) -> std::io::Result<()> {
    writeln!(out, "mesh: {} ({})", r.path, r.format)?;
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
    let rr = &r.read_report;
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
            writeln!(out, "  {kind}: {count}")?;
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
