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
use std::ops::Range;
use std::path::Path;

use rayon::prelude::*;

use crate::connectivity::{edges_with_face_counts, sorted_half_edges, HalfEdge};
use crate::io::ReadReport;
use crate::shapes::valences_from_edges;
use crate::validate::validate_with;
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
        PartialStats::of(values).finish()
    }

    /// [`Stats::of`] the values `values(r)` yields for consecutive ranges `r` of `0..len`, the
    /// ranges in parallel. Each range is summed in order and the ranges' sums are added in
    /// order, so the result does not depend on the thread count (the mean's last bits may
    /// differ from one sequential sum).
    fn of_ranges<I: Iterator<Item = f64>>(
        len: usize,
        values: impl Fn(Range<usize>) -> I + Sync,
    ) -> Option<Self> {
        /// Values per range.
        const RANGE: usize = 1 << 14;
        let parts: Vec<PartialStats> = (0..len.div_ceil(RANGE))
            .into_par_iter()
            .map(|k| PartialStats::of(values(k * RANGE..((k + 1) * RANGE).min(len))))
            .collect();
        parts
            .into_iter()
            .fold(PartialStats::EMPTY, PartialStats::merge)
            .finish()
    }
}

/// Running minimum, maximum, sum and count of finite values, for [`Stats`].
#[derive(Debug, Clone, Copy)]
struct PartialStats {
    min: f64,
    max: f64,
    sum: f64,
    n: usize,
}

impl PartialStats {
    /// No values yet.
    const EMPTY: Self = Self {
        min: f64::INFINITY,
        max: f64::NEG_INFINITY,
        sum: 0.0,
        n: 0,
    };

    /// The finite values of `values`, in order.
    fn of(values: impl IntoIterator<Item = f64>) -> Self {
        values
            .into_iter()
            .filter(|x| x.is_finite())
            .fold(Self::EMPTY, |s, x| Self {
                min: s.min.min(x),
                max: s.max.max(x),
                sum: s.sum + x,
                n: s.n + 1,
            })
    }

    /// `self`'s values followed by `other`'s.
    fn merge(self, other: Self) -> Self {
        Self {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
            sum: self.sum + other.sum,
            n: self.n + other.n,
        }
    }

    /// The statistics, `None` without values.
    fn finish(self) -> Option<Stats> {
        (self.n > 0).then(|| Stats {
            min: self.min,
            mean: self.sum / self.n as f64,
            max: self.max,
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
    /// Every problem found by [`validate`](crate::validate()).
    pub problems: Vec<ProblemInfo>,
}

/// Topology `info` reports: the connectivity of `mesh` as it is, or else of the copy
/// `repair_for_connectivity` makes (with what that changed and why the mesh itself failed).
enum Topology {
    /// The mesh as given has connectivity.
    Mesh(Connectivity),
    /// Only the repaired copy has: its connectivity, the repairs, the mesh's own error.
    Repaired(Connectivity, RepairChanges, String),
}

/// [`Topology`] of `mesh` (`half_edges`: its [`sorted_half_edges`]), or why neither the mesh nor
/// its repaired copy has connectivity.
fn topology(mesh: &TriMesh, half_edges: &[HalfEdge]) -> Result<Topology, String> {
    let error = match Connectivity::build_with(mesh, half_edges) {
        Ok(conn) => return Ok(Topology::Mesh(conn)),
        Err(e) => e,
    };
    match repair_for_connectivity(mesh) {
        Ok(r) => Ok(Topology::Repaired(r.conn, r.changes, error.to_string())),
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

/// The three corner angles of the faces `faces`, in degrees.
fn face_angles(mesh: &TriMesh, faces: Range<usize>) -> impl Iterator<Item = f64> + '_ {
    faces.flat_map(move |f| {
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
    // One sort of the half-edges serves the validation, the edges and the connectivity.
    let half_edges = sorted_half_edges(mesh.faces());
    let problems = validate_with(mesh, &half_edges).problems;
    let edges = edges_with_face_counts(&half_edges);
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
    let topology = topology(mesh, &half_edges);
    drop(half_edges);
    let components = match &topology {
        // The same union–find labels as `face_components` (`vertex_components`).
        Ok(Topology::Mesh(conn)) => conn.component_count(),
        _ => face_components(mesh),
    };
    let mut report = MeshInfo {
        path: source.map(|(path, _)| path.display().to_string()),
        format: source.map(|(_, r)| r.format.to_string()),
        vertices: mesh.vertex_count(),
        faces: mesh.face_count(),
        edges: edges.len(),
        components,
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
        edge_length: Stats::of_ranges(edges.len(), |r| {
            edges[r].iter().map(|&((a, b), _)| mesh.distance(a, b))
        }),
        angle_degrees: Stats::of_ranges(mesh.face_count(), |r| face_angles(mesh, r)),
        area: mesh.area(),
        bounding_box,
        read_report: source.map(|(_, r)| r.into()),
        problem_counts: BTreeMap::new(),
        problems: Vec::new(),
    };
    let conn = topology.map(|t| match t {
        Topology::Mesh(conn) => {
            report.connectivity.built = true;
            report.connectivity.topology_from = "mesh";
            conn
        }
        Topology::Repaired(conn, repairs, error) => {
            report.connectivity.topology_from = "repaired";
            report.connectivity.error = Some(error);
            report.connectivity.repairs = Some(repairs);
            conn
        }
    });
    match conn {
        Ok(conn) => {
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

#[cfg(test)]
mod tests {
    //! The report built from one shared half-edge sort equals what the separate passes
    //! (`validate`, `edges_with_face_counts`, `vertex_components`) give, on clean, badly
    //! oriented, non-orientable and non-manifold meshes, and does not depend on the thread
    //! count.

    use super::*;
    use crate::shapes::{icosphere, jitter, Sphere};
    use crate::test_meshes::{bowtie, mobius_strip};
    use crate::validate;

    /// The test meshes: a jittered sphere of 40962 vertices (several parallel blocks of every
    /// pass); the same with three faces flipped (topology from the repaired copy); a Möbius
    /// strip (no topology); two triangles sharing a vertex (non-manifold, repaired).
    fn meshes() -> Vec<(&'static str, TriMesh)> {
        let sphere = Sphere {
            center: [0.0; 3],
            radius: 1.0,
        };
        let clean = jitter(&icosphere(6, 1.0), &sphere, 0.3, 7);
        let mut faces = clean.faces().to_vec();
        for f in [3, 50, 700] {
            faces[f].swap(1, 2);
        }
        let flipped = TriMesh::new(clean.positions().to_vec(), faces).unwrap();
        vec![
            ("clean", clean),
            ("flipped", flipped),
            ("mobius", mobius_strip()),
            ("bowtie", bowtie()),
        ]
    }

    fn report_with_threads(mesh: &TriMesh, threads: usize) -> MeshInfo {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| mesh_info(mesh, None))
    }

    #[test]
    fn shared_passes_give_what_the_separate_passes_give() {
        for (name, mesh) in meshes() {
            let r = mesh_info(&mesh, None);
            let problems: Vec<String> = validate(&mesh)
                .problems
                .iter()
                .map(ToString::to_string)
                .collect();
            let reported: Vec<String> = r.problems.iter().map(|p| p.message.clone()).collect();
            assert_eq!(reported, problems, "{name}");
            let edges = mesh.edges_with_face_counts();
            // The edge list against a plain count of the faces' sides.
            let mut sides = BTreeMap::new();
            for &[a, b, c] in mesh.faces() {
                for (p, q) in [(a, b), (b, c), (c, a)] {
                    *sides.entry((p.min(q), p.max(q))).or_insert(0usize) += 1;
                }
            }
            assert_eq!(edges, sides.into_iter().collect::<Vec<_>>(), "{name}");
            assert_eq!(r.edges, edges.len(), "{name}");
            let boundary = edges.iter().filter(|(_, n)| *n == 1).count();
            assert_eq!(r.boundary_edges, boundary, "{name}");
            assert_eq!(r.components, face_components(&mesh), "{name}");
            let built = Connectivity::build(&mesh);
            assert_eq!(r.connectivity.built, built.is_ok(), "{name}");
            assert_eq!(r.connectivity.error.is_some(), built.is_err(), "{name}");
            let lengths = edges.iter().map(|&((a, b), _)| mesh.distance(a, b));
            let sequential = Stats::of(lengths).unwrap();
            let parallel = r.edge_length.unwrap();
            assert_eq!(
                (parallel.min, parallel.max),
                (sequential.min, sequential.max)
            );
            // Only the order of the sum differs.
            assert!((parallel.mean - sequential.mean).abs() <= 1e-12 * sequential.mean);
        }
        let kinds: Vec<&str> = meshes()
            .iter()
            .map(|(_, m)| mesh_info(m, None).connectivity.topology_from)
            .collect();
        assert_eq!(kinds, ["mesh", "repaired", "none", "repaired"]);
    }

    #[test]
    fn report_does_not_depend_on_the_thread_count() {
        for (name, mesh) in meshes() {
            let one = report_with_threads(&mesh, 1);
            for threads in [2, 5] {
                assert_eq!(
                    report_with_threads(&mesh, threads),
                    one,
                    "{name}, {threads} threads"
                );
            }
        }
    }
}
