//! Everything `quadfit info` reports about a mesh: counts, topology, statistics, the reader's
//! report and every validation problem, as plain data ([`MeshInfo`], from [`mesh_info`]).
//!
//! Topology (boundary loops, genus) needs [`Connectivity::build`]. When that fails on the mesh
//! as given (non-manifold edges or vertices, inconsistent orientation), boundary loops and
//! genus are those of the copy [`repair_for_connectivity`] makes (duplicate/zero-area faces
//! dropped, non-manifold vertices split into manifold fans, faces re-oriented; said so in
//! [`ConnectivityInfo::topology_from`]). When even that fails (a non-orientable component),
//! only what the raw arrays give is reported (vertex, face, edge, component and boundary-edge
//! counts, Euler characteristic `V − E + F`, valences, statistics, problems). `components`
//! always counts the components of the mesh as given (faces joined by shared vertices).
//!
//! With the `serde` feature every type here is `serde::Serialize`; the field names are the
//! keys of `quadfit info --json` (documented in the CLI's `info.rs`) and of the Python
//! package's `info`.

use std::collections::BTreeMap;
use std::path::Path;

use crate::io::ReadReport;
use crate::shapes::valences_from_edges;
use crate::validate::validate;
use crate::{
    repair_for_connectivity, vertex_components, Connectivity, Problem, RepairChanges, TriMesh, Vec3,
};

/// `{min, mean, max}` of a set of numbers.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Stats {
    /// Smallest value.
    pub min: f64,
    /// Arithmetic mean.
    pub mean: f64,
    /// Largest value.
    pub max: f64,
}

impl Stats {
    /// Statistics of the finite values of `values`; `None` when there are none.
    pub fn of(values: impl IntoIterator<Item = f64>) -> Option<Self> {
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
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct BoundingBox {
    /// Smallest coordinates.
    pub min: [f64; 3],
    /// Largest coordinates.
    pub max: [f64; 3],
}

/// Counts of one connected component (of the mesh topology was computed on).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct ComponentCounts {
    /// Vertices of the component.
    pub vertices: usize,
    /// Unique undirected edges.
    pub edges: usize,
    /// Faces.
    pub faces: usize,
    /// Boundary loops.
    pub boundary_loops: usize,
    /// `V − E + F` of the component.
    pub euler_characteristic: i64,
    /// `(2 − χ − b)/2`.
    pub genus: i64,
}

/// Whether and how connectivity was built.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct ConnectivityInfo {
    /// Connectivity of the mesh as given could be built.
    pub built: bool,
    /// Why not (when `built` is false).
    pub error: Option<String>,
    /// `"mesh"` (as given), `"repaired"` (the copy of [`repair_for_connectivity`]) or
    /// `"none"`.
    pub topology_from: &'static str,
    /// What the repair changed (when `topology_from` is `"repaired"`).
    pub repairs: Option<RepairChanges>,
}

/// The reader's report ([`ReadReport`] with locations as text).
#[derive(Debug, Clone, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct ReadSummary {
    /// Polygons with more than 3 corners that were fan-triangulated.
    pub polygons_triangulated: usize,
    /// Triangles those polygons produced.
    pub triangles_from_polygons: usize,
    /// Triangles produced from PLY tristrips.
    pub triangles_from_strips: usize,
    /// Triangles dropped because they repeat a vertex index.
    pub dropped_faces: usize,
    /// Where the first dropped triangles were (`line N` / `byte offset B`).
    pub dropped_face_locations: Vec<String>,
    /// STL only: corners merged into an earlier vertex at the identical position.
    pub welded_vertices: usize,
    /// Ignored records or elements by kind, with their counts.
    pub ignored: BTreeMap<String, u64>,
}

impl From<&ReadReport> for ReadSummary {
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
#[derive(Debug, Clone, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct ProblemInfo {
    /// [`Problem::kind`].
    pub kind: &'static str,
    /// The problem as one line of text.
    pub message: String,
}

/// Everything `quadfit info` reports about a mesh.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct MeshInfo {
    /// The file the mesh was read from (`None` for a mesh given as arrays).
    pub path: Option<String>,
    /// The format it was read as (`OBJ`, `PLY`, `OFF`, `STL`; `None` for arrays).
    pub format: Option<String>,
    /// Number of vertices.
    pub vertices: usize,
    /// Number of faces.
    pub faces: usize,
    /// Number of unique undirected edges.
    pub edges: usize,
    /// Connected components of faces (isolated vertices not counted).
    pub components: usize,
    /// Per component counts of the mesh topology was computed on (needs connectivity).
    pub component_details: Option<Vec<ComponentCounts>>,
    /// Vertices no face uses.
    pub isolated_vertices: usize,
    /// Edges with exactly one face.
    pub boundary_edges: usize,
    /// Number of boundary loops (needs connectivity).
    pub boundary_loops: Option<usize>,
    /// Vertices per boundary loop, in loop order (needs connectivity).
    pub boundary_loop_lengths: Option<Vec<usize>>,
    /// `V − E + F`, `V` counting only vertices of faces (of the repaired copy when topology
    /// came from it).
    pub euler_characteristic: i64,
    /// Total genus `Σ_c (2 − χ_c − b_c)/2` (needs connectivity).
    pub genus: Option<i64>,
    /// Whether and how connectivity was built.
    pub connectivity: ConnectivityInfo,
    /// Valence → number of vertices (isolated vertices not included).
    pub valence_histogram: BTreeMap<usize, usize>,
    /// Edge length statistics over unique edges (`None` without edges).
    pub edge_length: Option<Stats>,
    /// Face corner angles in degrees (`None` without faces).
    pub angle_degrees: Option<Stats>,
    /// Total surface area.
    pub area: f64,
    /// Bounding box (`None` without vertices).
    pub bounding_box: Option<BoundingBox>,
    /// The reader's report (`None` for arrays).
    pub read_report: Option<ReadSummary>,
    /// Problem kind → count.
    pub problem_counts: BTreeMap<&'static str, usize>,
    /// Every problem found by [`validate`].
    pub problems: Vec<ProblemInfo>,
}

/// Connectivity of `mesh` as it is, or else of the copy `repair_for_connectivity` makes (with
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

/// The report of `mesh`; `source`: the file it was read from and the reader's report (`None`
/// for a mesh given as arrays: `path`, `format` and `read_report` are then `None`).
///
/// ```
/// use quadfit_mesh::{info::mesh_info, shapes::icosphere};
/// let info = mesh_info(&icosphere(2, 1.0), None);
/// assert_eq!((info.vertices, info.genus, info.boundary_loops), (162, Some(0), Some(0)));
/// assert!(info.problems.is_empty() && info.path.is_none());
/// ```
pub fn mesh_info(mesh: &TriMesh, source: Option<(&Path, &ReadReport)>) -> MeshInfo {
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
    let mut report = MeshInfo {
        path: source.map(|(path, _)| path.display().to_string()),
        format: source.map(|(_, r)| r.format.to_string()),
        vertices: mesh.vertex_count(),
        faces: mesh.face_count(),
        edges: edges.len(),
        components: face_components(mesh),
        component_details: None,
        isolated_vertices: mesh.vertex_count() - referenced,
        boundary_edges: edges.iter().filter(|(_, n)| *n == 1).count(),
        boundary_loops: None,
        boundary_loop_lengths: None,
        euler_characteristic: referenced as i64 - edges.len() as i64 + mesh.face_count() as i64,
        genus: None,
        connectivity: ConnectivityInfo {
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
        read_report: source.map(|(_, r)| r.into()),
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
            report.component_details = Some(
                conn.components()
                    .iter()
                    .map(|c| ComponentCounts {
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
        Err(e) => report.connectivity.error = Some(e),
    }
    for p in &problems {
        *report.problem_counts.entry(p.kind()).or_insert(0) += 1;
    }
    report.problems = problems
        .iter()
        .map(|p: &Problem| ProblemInfo {
            kind: p.kind(),
            message: p.to_string(),
        })
        .collect();
    report
}
