//! Validation: every problem of a mesh, listed, without stopping at the first one.
//!
//! [`validate()`] reports what [`crate::Connectivity::build`] would refuse (non-manifold edges and
//! vertices, inconsistent orientation, non-orientable components) and what later stages should
//! know about (zero-area faces, duplicated faces, isolated vertices, vertices at identical
//! positions). [`crate::repair()`] fixes the fixable ones.

use crate::connectivity::{edge_groups, fan_pairs, sorted_half_edges, HalfEdge};
use crate::orientation::orientation_fix_with;
use crate::{TriMesh, UnionFind, Vec3};
use rayon::prelude::*;
use std::fmt;

/// Relative area below which a face counts as degenerate: `2·area ≤ ε · (longest edge)²`,
/// i.e. the face's largest angle is within about `ε` radians of 180° or its corners coincide.
/// Needles and caps with angles of 0.01° (≈ 1.7e-4 rad) are far above this and are kept.
pub const ZERO_AREA_RELATIVE: f64 = 1e-12;

/// One problem found in a mesh.
#[derive(Debug, Clone, PartialEq)]
pub enum Problem {
    /// A vertex that no face uses.
    IsolatedVertex {
        /// The vertex.
        vertex: u32,
    },
    /// A vertex at exactly the same position as an earlier one (a seam that is not welded).
    CoincidentVertex {
        /// The later vertex.
        vertex: u32,
        /// The first vertex at that position.
        same_as: u32,
    },
    /// A face with (numerically) zero area, see [`ZERO_AREA_RELATIVE`].
    ZeroAreaFace {
        /// The face.
        face: u32,
        /// Its area.
        area: f64,
    },
    /// A face with the same three vertices as an earlier face (in any order).
    DuplicateFace {
        /// The later face.
        face: u32,
        /// The first face with these vertices.
        same_as: u32,
    },
    /// An edge shared by more than two faces.
    NonManifoldEdge {
        /// Smaller vertex index.
        a: u32,
        /// Larger vertex index.
        b: u32,
        /// Number of faces on the edge.
        face_count: usize,
    },
    /// A vertex whose faces form several fans.
    NonManifoldVertex {
        /// The vertex.
        vertex: u32,
        /// Number of fans.
        fans: usize,
    },
    /// Neighbouring faces disagree on orientation, but the components are orientable:
    /// re-orienting (see [`crate::repair()`]) flips `faces_to_flip` faces.
    InconsistentOrientation {
        /// Number of edges traversed twice in the same direction.
        edges: usize,
        /// Faces a re-orientation would flip.
        faces_to_flip: usize,
    },
    /// A component that cannot be oriented (e.g. a Möbius strip).
    NonOrientable {
        /// A face of the component.
        face: u32,
    },
}

impl Problem {
    /// Short machine-readable name of the problem kind (used as a JSON key by the CLI).
    pub fn kind(&self) -> &'static str {
        match self {
            Problem::IsolatedVertex { .. } => "isolated_vertex",
            Problem::CoincidentVertex { .. } => "coincident_vertex",
            Problem::ZeroAreaFace { .. } => "zero_area_face",
            Problem::DuplicateFace { .. } => "duplicate_face",
            Problem::NonManifoldEdge { .. } => "non_manifold_edge",
            Problem::NonManifoldVertex { .. } => "non_manifold_vertex",
            Problem::InconsistentOrientation { .. } => "inconsistent_orientation",
            Problem::NonOrientable { .. } => "non_orientable",
        }
    }

    /// Whether [`crate::Connectivity::build`] refuses a mesh with this problem.
    pub fn blocks_connectivity(&self) -> bool {
        matches!(
            self,
            Problem::NonManifoldEdge { .. }
                | Problem::NonManifoldVertex { .. }
                | Problem::InconsistentOrientation { .. }
                | Problem::NonOrientable { .. }
        )
    }
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Problem::IsolatedVertex { vertex } => write!(f, "vertex {vertex} is isolated (no face uses it)"),
            Problem::CoincidentVertex { vertex, same_as } => {
                write!(f, "vertex {vertex} has the same position as vertex {same_as}")
            }
            Problem::ZeroAreaFace { face, area } => write!(f, "face {face} has zero area ({area:e})"),
            Problem::DuplicateFace { face, same_as } => {
                write!(f, "face {face} repeats the vertices of face {same_as}")
            }
            Problem::NonManifoldEdge { a, b, face_count } => {
                write!(f, "edge ({a}, {b}) is shared by {face_count} faces (non-manifold)")
            }
            Problem::NonManifoldVertex { vertex, fans } => {
                write!(f, "vertex {vertex} joins {fans} separate fans (non-manifold)")
            }
            Problem::InconsistentOrientation { edges, faces_to_flip } => write!(
                f,
                "inconsistent orientation: {edges} edges traversed twice in one direction; re-orienting flips {faces_to_flip} faces"
            ),
            Problem::NonOrientable { face } => {
                write!(f, "the component of face {face} is not orientable (Möbius-like)")
            }
        }
    }
}

/// All problems of a mesh, in a fixed order of kinds, each kind in index order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ValidationReport {
    /// The problems found.
    pub problems: Vec<Problem>,
}

impl ValidationReport {
    /// No problem at all.
    pub fn is_clean(&self) -> bool {
        self.problems.is_empty()
    }
    /// Number of problems of the kind named `kind` (see [`Problem::kind`]).
    pub fn count(&self, kind: &str) -> usize {
        self.problems.iter().filter(|p| p.kind() == kind).count()
    }
    /// Whether [`crate::Connectivity::build`] would refuse the mesh.
    pub fn blocks_connectivity(&self) -> bool {
        self.problems.iter().any(Problem::blocks_connectivity)
    }
}

/// Lists every problem of `mesh` (see [`Problem`]). Cost `O(F log F)`.
///
/// ```
/// use quadfit_mesh::{TriMesh, validate::{validate, Problem}};
/// let v = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [9.0, 9.0, 9.0]];
/// let report = validate(&TriMesh::new(v, vec![[0, 1, 2]]).unwrap());
/// assert_eq!(report.problems, vec![Problem::IsolatedVertex { vertex: 3 }]);
/// ```
pub fn validate(mesh: &TriMesh) -> ValidationReport {
    validate_with(mesh, &sorted_half_edges(mesh.faces()))
}

/// [`validate()`] with the mesh's [`sorted_half_edges`] already at hand (`quadfit info` shares
/// them with the connectivity and the edge statistics).
pub(crate) fn validate_with(mesh: &TriMesh, half_edges: &[HalfEdge]) -> ValidationReport {
    let mut problems = Vec::new();
    isolated_vertices(mesh, &mut problems);
    coincident_vertices(mesh, &mut problems);
    zero_area_faces(mesh, &mut problems);
    duplicate_faces(mesh, &mut problems);
    let doubled = edge_problems(half_edges, &mut problems);
    non_manifold_vertices(mesh, &mut problems);
    // With no manifold edge traversed twice in one direction, the faces as given are a
    // consistent orientation (no flips), so no component can be non-orientable and there is
    // nothing to count: the walk is needed only when `doubled > 0`.
    if doubled > 0 {
        match orientation_fix_with(mesh, half_edges) {
            Ok(fix) => problems.push(Problem::InconsistentOrientation {
                edges: doubled,
                faces_to_flip: fix.flipped_count(),
            }),
            Err(e) => problems.push(Problem::NonOrientable { face: e.face }),
        }
    }
    ValidationReport { problems }
}

fn isolated_vertices(mesh: &TriMesh, out: &mut Vec<Problem>) {
    let mut used = vec![false; mesh.vertex_count()];
    for f in mesh.faces() {
        for &v in f {
            used[v as usize] = true;
        }
    }
    out.extend(
        used.iter()
            .enumerate()
            .filter(|(_, &u)| !u)
            .map(|(v, _)| Problem::IsolatedVertex { vertex: v as u32 }),
    );
}

/// Bit pattern of a position, with `-0.0` folded onto `0.0`, for exact-duplicate detection.
pub(crate) fn position_key(p: [f64; 3]) -> [u64; 3] {
    p.map(|c| if c == 0.0 { 0u64 } else { c.to_bits() })
}

fn coincident_vertices(mesh: &TriMesh, out: &mut Vec<Problem>) {
    out.extend(
        coincident_pairs(mesh.positions())
            .into_iter()
            .map(|(vertex, same_as)| Problem::CoincidentVertex { vertex, same_as }),
    );
}

/// Every vertex `v` at the bit-identical position (`-0.0 == 0.0`) of an earlier vertex, as
/// `(v, first)` with `first` the first vertex at that position, in increasing `v`: what
/// validation reports as coincident and what welding merges
/// ([`crate::repair::weld_coincident`]).
pub fn coincident_pairs(positions: &[[f64; 3]]) -> Vec<(u32, u32)> {
    let keys: Vec<[u64; 3]> = positions.iter().map(|&p| position_key(p)).collect();
    later_duplicates(&keys)
}

/// Every `(i, j)` with `keys[i] == keys[j]`, `j` the first index of that key and `i > j`, in
/// increasing `i`. By sorting `(key, index)` pairs (`O(n log n)`, no hashing; the pairs are
/// distinct, so the parallel sort's result does not depend on the thread count).
fn later_duplicates<K: Ord + Copy + Send>(keys: &[K]) -> Vec<(u32, u32)> {
    let mut order: Vec<(K, u32)> = keys
        .iter()
        .enumerate()
        .map(|(i, &k)| (k, i as u32))
        .collect();
    order.par_sort_unstable();
    let mut pairs: Vec<(u32, u32)> = order
        .chunk_by(|a, b| a.0 == b.0)
        .flat_map(|run| run[1..].iter().map(move |&(_, i)| (i, run[0].1)))
        .collect();
    pairs.sort_unstable();
    pairs
}

/// Area of face `f` if it is degenerate by [`ZERO_AREA_RELATIVE`].
pub(crate) fn degenerate_face_area(mesh: &TriMesh, f: usize) -> Option<f64> {
    let [a, b, c] = mesh.face_positions(f).map(Vec3::from);
    let twice_area = (b - a).cross(c - a).norm();
    let longest = (b - a).norm().max((c - b).norm()).max((a - c).norm());
    (twice_area <= ZERO_AREA_RELATIVE * longest * longest).then_some(twice_area / 2.0)
}

fn zero_area_faces(mesh: &TriMesh, out: &mut Vec<Problem>) {
    let found: Vec<Problem> = (0..mesh.face_count())
        .into_par_iter()
        .filter_map(|f| {
            degenerate_face_area(mesh, f).map(|area| Problem::ZeroAreaFace {
                face: f as u32,
                area,
            })
        })
        .collect();
    out.extend(found);
}

/// The vertex set of a face as a sorted triple, for duplicate detection.
pub(crate) fn sorted_face(f: [u32; 3]) -> [u32; 3] {
    let mut s = f;
    s.sort_unstable();
    s
}

fn duplicate_faces(mesh: &TriMesh, out: &mut Vec<Problem>) {
    let keys: Vec<[u32; 3]> = mesh.faces().iter().map(|&f| sorted_face(f)).collect();
    out.extend(
        later_duplicates(&keys)
            .into_iter()
            .map(|(face, same_as)| Problem::DuplicateFace { face, same_as }),
    );
}

/// Non-manifold edges into `out`; returns the number of manifold edges traversed twice in one
/// direction (orientation conflicts).
fn edge_problems(half_edges: &[HalfEdge], out: &mut Vec<Problem>) -> usize {
    let mut doubled = 0;
    for g in edge_groups(half_edges) {
        if g.len() > 2 {
            out.push(Problem::NonManifoldEdge {
                a: g[0].from.min(g[0].to),
                b: g[0].from.max(g[0].to),
                face_count: g.len(),
            });
        } else if g.len() == 2 && g[0].from == g[1].from {
            doubled += 1;
        }
    }
    doubled
}

/// A vertex is non-manifold when the link graph of its incident faces (one edge `a — b` per
/// face `[v, a, b]`) has more than one connected component. Independent of orientation.
fn non_manifold_vertices(mesh: &TriMesh, out: &mut Vec<Problem>) {
    let n = mesh.vertex_count();
    // The link edges of every vertex, as CSR (`start[v]..start[v + 1]` into `links`): the
    // connectivity's fan pairs.
    let (start, links) = fan_pairs(n, mesh.faces());
    // Blocks of vertices in parallel, joined in vertex order.
    const BLOCK: usize = 16384;
    let blocks: Vec<Vec<Problem>> = (0..n.div_ceil(BLOCK))
        .into_par_iter()
        .map(|k| {
            let mut scratch = LinkScratch::default();
            (k * BLOCK..((k + 1) * BLOCK).min(n))
                .filter_map(|v| {
                    let fans = scratch.components(&links[start[v]..start[v + 1]]);
                    (fans > 1).then_some(Problem::NonManifoldVertex {
                        vertex: v as u32,
                        fans,
                    })
                })
                .collect()
        })
        .collect();
    out.extend(blocks.into_iter().flatten());
}

/// Buffers for [`LinkScratch::components`], reused from vertex to vertex.
#[derive(Default)]
struct LinkScratch {
    nodes: Vec<u32>,
    sets: UnionFind,
}

impl LinkScratch {
    /// Number of connected components of a small graph given by its edges.
    fn components(&mut self, edges: &[(u32, u32)]) -> usize {
        let nodes = &mut self.nodes;
        nodes.clear();
        nodes.extend(edges.iter().flat_map(|&(a, b)| [a, b]));
        nodes.sort_unstable();
        nodes.dedup();
        let sets = &mut self.sets;
        sets.reset(nodes.len());
        let idx = |x: u32| nodes.binary_search(&x).unwrap_or(0) as u32;
        let merges = edges
            .iter()
            .filter(|&&(a, b)| sets.union(idx(a), idx(b)))
            .count();
        nodes.len() - merges
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::test_meshes::{bowtie, TETRAHEDRON_FACES, TETRAHEDRON_POSITIONS};

    fn tetrahedron() -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        (TETRAHEDRON_POSITIONS.to_vec(), TETRAHEDRON_FACES.to_vec())
    }

    #[test]
    fn later_duplicates_pair_each_repeat_with_the_first_occurrence() {
        let keys = [5, 3, 5, 9, 3, 5, 1];
        assert_eq!(later_duplicates(&keys), vec![(2, 0), (4, 1), (5, 0)]);
        assert!(later_duplicates::<u8>(&[]).is_empty());
    }

    #[test]
    fn clean_tetrahedron() {
        let (v, f) = tetrahedron();
        assert!(validate(&TriMesh::new(v, f).unwrap()).is_clean());
    }

    #[test]
    fn finds_every_kind_at_once() {
        let (mut v, mut f) = tetrahedron();
        v.push([7.0, 7.0, 7.0]); // 4: isolated
        v.push([1.0, 0.0, 0.0]); // 5: coincident with 1
        f.push([1, 2, 3]); // duplicate of face 3 -> edge (1,2) etc. now in 3 faces
        f[0].swap(1, 2);
        let r = validate(&TriMesh::new(v, f).unwrap());
        assert_eq!(r.count("isolated_vertex"), 2, "{:?}", r.problems); // 4 and 5
        assert_eq!(r.count("coincident_vertex"), 1);
        assert_eq!(r.count("duplicate_face"), 1);
        assert_eq!(r.count("non_manifold_edge"), 3);
        assert!(r.blocks_connectivity());
    }

    #[test]
    fn zero_area_face_is_found_but_needles_are_not() {
        let v = vec![[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.5, 1e-4, 0.0]];
        let r = validate(&TriMesh::new(v, vec![[0, 1, 2], [0, 1, 3]]).unwrap());
        let zero: Vec<_> = r
            .problems
            .iter()
            .filter(|p| p.kind() == "zero_area_face")
            .collect();
        assert_eq!(zero.len(), 1);
        assert!(matches!(zero[0], Problem::ZeroAreaFace { face: 0, .. }));
    }

    #[test]
    fn flipped_face_is_inconsistent_but_orientable() {
        let (v, mut f) = tetrahedron();
        f[1].swap(1, 2);
        let r = validate(&TriMesh::new(v, f).unwrap());
        assert_eq!(
            r.problems,
            vec![Problem::InconsistentOrientation {
                edges: 3,
                faces_to_flip: 1
            }]
        );
    }

    #[test]
    fn bowtie_is_non_manifold_vertex() {
        let r = validate(&bowtie());
        assert_eq!(
            r.problems,
            vec![Problem::NonManifoldVertex { vertex: 0, fans: 2 }]
        );
    }
}
