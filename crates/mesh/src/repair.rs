//! Explicit, reported repairs: weld identical positions, drop degenerate and duplicated faces,
//! re-orient components, drop isolated vertices.
//!
//! Nothing here runs implicitly: the caller chooses the steps with [`RepairOptions`] and gets a
//! [`RepairReport`] of what changed, plus the map from old to new vertex indices.
//!
//! [`repair_for_connectivity`] is the pipeline of `quadfit ... --repair`, which renumbers no
//! input vertex: drop zero-area and duplicated faces, split non-manifold vertices and edges
//! ([`crate::manifold`]), re-orient; it reports what changed as [`RepairChanges`].

use crate::manifold::split_non_manifold;
use crate::orientation::{orientation_fix, NonOrientable};
use crate::validate::{coincident_pairs, degenerate_face_area, sorted_face};
use crate::{Connectivity, MeshError, TopologyError, TriMesh};
use std::collections::HashSet;

/// Which repairs to run (in the order of the fields).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RepairOptions {
    /// Merge vertices with bit-identical positions (`-0.0 == 0.0`); faces that then repeat a
    /// vertex are dropped.
    pub weld_duplicates: bool,
    /// Drop faces of zero area (see [`crate::validate::ZERO_AREA_RELATIVE`]).
    pub drop_degenerate_faces: bool,
    /// Drop faces whose vertex set repeats an earlier face's (any order); the first is kept.
    pub drop_duplicate_faces: bool,
    /// Re-orient every component consistently, closed ones outward.
    pub reorient: bool,
    /// Remove vertices no face uses (renumbering the others, order kept).
    pub drop_isolated_vertices: bool,
}

impl RepairOptions {
    /// Every repair.
    pub fn all() -> Self {
        Self {
            weld_duplicates: true,
            drop_degenerate_faces: true,
            drop_duplicate_faces: true,
            reorient: true,
            drop_isolated_vertices: true,
        }
    }
    /// No repair.
    pub fn none() -> Self {
        Self {
            weld_duplicates: false,
            drop_degenerate_faces: false,
            drop_duplicate_faces: false,
            reorient: false,
            drop_isolated_vertices: false,
        }
    }
}

/// What [`repair()`] changed.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RepairReport {
    /// Vertices merged into an earlier vertex at the same position.
    pub welded_vertices: usize,
    /// Faces dropped because welding made them repeat a vertex.
    pub collapsed_faces: usize,
    /// Zero-area faces dropped.
    pub degenerate_faces: usize,
    /// Duplicated faces dropped.
    pub duplicate_faces: usize,
    /// Faces reversed by re-orientation.
    pub flipped_faces: usize,
    /// Isolated vertices removed.
    pub isolated_vertices: usize,
    /// For every input vertex its index in the output, `None` when removed. Welded vertices map
    /// to the vertex they were merged into.
    pub vertex_map: Vec<Option<u32>>,
}

impl RepairReport {
    /// Whether anything changed.
    pub fn changed_anything(&self) -> bool {
        self.welded_vertices
            + self.collapsed_faces
            + self.degenerate_faces
            + self.duplicate_faces
            + self.flipped_faces
            + self.isolated_vertices
            > 0
    }

    /// One line per repair that changed something, for printing.
    pub fn summary_lines(&self) -> Vec<String> {
        [
            (
                self.welded_vertices,
                "vertices welded (identical positions)",
            ),
            (self.collapsed_faces, "faces dropped (collapsed by welding)"),
            (self.degenerate_faces, "zero-area faces dropped"),
            (self.duplicate_faces, "duplicated faces dropped"),
            (self.flipped_faces, "faces re-oriented"),
            (self.isolated_vertices, "isolated vertices dropped"),
        ]
        .into_iter()
        .filter(|(n, _)| *n > 0)
        .map(|(n, what)| format!("{n} {what}"))
        .collect()
    }
}

/// Runs the chosen repairs (see [`RepairOptions`]) and reports what changed.
///
/// Fails only when re-orientation is asked for and a component is not orientable.
///
/// ```
/// use quadfit_mesh::{TriMesh, repair::{repair, RepairOptions}};
/// // Two triangles of a square with the second one flipped, plus an unused vertex.
/// let v = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0], [5.0, 5.0, 5.0]];
/// let mesh = TriMesh::new(v, vec![[0, 1, 2], [0, 3, 2]]).unwrap();
/// let (fixed, report) = repair(&mesh, RepairOptions::all()).unwrap();
/// assert_eq!(fixed.faces(), &[[0, 1, 2], [0, 2, 3]]);
/// assert_eq!((report.flipped_faces, report.isolated_vertices), (1, 1));
/// ```
pub fn repair(
    mesh: &TriMesh,
    options: RepairOptions,
) -> Result<(TriMesh, RepairReport), NonOrientable> {
    let mut report = RepairReport::default();
    let mut positions = mesh.positions().to_vec();
    let mut faces = mesh.faces().to_vec();
    let mut map: Vec<u32> = (0..positions.len() as u32).collect();
    if options.weld_duplicates {
        weld(&positions, &mut faces, &mut map, &mut report);
    }
    if options.drop_degenerate_faces {
        let current = rebuild(&positions, &faces);
        let before = faces.len();
        let mut f = 0;
        faces.retain(|_| {
            let keep = degenerate_face_area(&current, f).is_none();
            f += 1;
            keep
        });
        report.degenerate_faces = before - faces.len();
    }
    if options.drop_duplicate_faces {
        let before = faces.len();
        let mut seen = HashSet::with_capacity(faces.len());
        faces.retain(|&f| seen.insert(sorted_face(f)));
        report.duplicate_faces = before - faces.len();
    }
    if options.reorient {
        let fix = orientation_fix(&rebuild(&positions, &faces))?;
        report.flipped_faces = fix.flipped_count();
        fix.apply(&mut faces);
    }
    let mut vertex_map: Vec<Option<u32>> = map.iter().map(|&m| Some(m)).collect();
    if options.drop_isolated_vertices {
        drop_isolated(&mut positions, &mut faces, &mut vertex_map, &mut report);
    }
    report.vertex_map = vertex_map;
    Ok((rebuild(&positions, &faces), report))
}

/// What [`weld_coincident`] does with the vertices it welds into an earlier one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WeldedCopies {
    /// Removed; the other vertices keep their order (`fair --weld`).
    Removed,
    /// Kept in place and used by no face, so the numbering is the input's (`curvature --weld`).
    Kept,
}

/// A mesh whose vertices at bit-identical positions are welded ([`weld_coincident`]).
#[derive(Debug, Clone)]
pub struct Welded {
    /// The welded mesh: with [`WeldedCopies::Removed`] the welded copies removed and the other
    /// vertices in input order; with [`WeldedCopies::Kept`] every input vertex, no face using a
    /// welded copy.
    pub mesh: TriMesh,
    /// For every input vertex its vertex in `mesh`; a welded copy maps to the first vertex at
    /// its position (`N_in` entries).
    pub map: Vec<u32>,
    /// Input vertices welded into an earlier one.
    pub welded_vertices: usize,
    /// Faces dropped because welding made them repeat a vertex.
    pub collapsed_faces: usize,
}

/// Welds every vertex into the first vertex at the bit-identical position (`-0.0 == 0.0`):
/// faces are pointed at it and faces that then repeat a vertex are dropped, as
/// [`RepairOptions::weld_duplicates`]. Seams of duplicated vertices (patch borders, UV seams)
/// become interior edges. `copies` says whether the welded copies are removed (the other
/// vertices keep their order; isolated input vertices stay) or kept unused (the numbering is
/// the input's). Welding can create non-manifold vertices and edges (patches that meet at a
/// point or along a fin), which [`repair_for_connectivity`] splits, and duplicated faces,
/// which it drops.
pub fn weld_coincident(mesh: &TriMesh, copies: WeldedCopies) -> Welded {
    let positions = mesh.positions();
    let mut faces = mesh.faces().to_vec();
    let mut map: Vec<u32> = (0..positions.len() as u32).collect();
    let mut report = RepairReport::default();
    weld(positions, &mut faces, &mut map, &mut report);
    let (positions, map) = if copies == WeldedCopies::Removed {
        // Kept: the first vertex at every position; a kept vertex's new index counts the kept
        // vertices before it.
        let mut renumber = vec![u32::MAX; positions.len()];
        let mut kept = Vec::with_capacity(positions.len() - report.welded_vertices);
        for (v, &m) in map.iter().enumerate() {
            if m == v as u32 {
                renumber[v] = kept.len() as u32;
                kept.push(positions[v]);
            }
        }
        for f in &mut faces {
            *f = f.map(|v| renumber[v as usize]);
        }
        let map = map.iter().map(|&m| renumber[m as usize]).collect();
        (kept, map)
    } else {
        (positions.to_vec(), map)
    };
    Welded {
        mesh: TriMesh::new(positions, faces)
            .expect("welding keeps indices in range, faces non-repeating, coordinates finite"),
        map,
        welded_vertices: report.welded_vertices,
        collapsed_faces: report.collapsed_faces,
    }
}

/// A mesh from arrays that satisfy the [`TriMesh`] invariants by construction here.
fn rebuild(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> TriMesh {
    TriMesh::new(positions.to_vec(), faces.to_vec())
        .expect("repair keeps indices in range, faces non-repeating, coordinates finite")
}

/// Points faces at the first vertex of each exact position; drops faces that collapse.
fn weld(
    positions: &[[f64; 3]],
    faces: &mut Vec<[u32; 3]>,
    map: &mut [u32],
    report: &mut RepairReport,
) {
    let pairs = coincident_pairs(positions);
    for &(v, first) in &pairs {
        map[v as usize] = first;
    }
    report.welded_vertices = pairs.len();
    let before = faces.len();
    for f in faces.iter_mut() {
        *f = f.map(|v| map[v as usize]);
    }
    faces.retain(|f| f[0] != f[1] && f[1] != f[2] && f[0] != f[2]);
    report.collapsed_faces = before - faces.len();
}

/// Removes vertices no face uses, renumbering in order.
fn drop_isolated(
    positions: &mut Vec<[f64; 3]>,
    faces: &mut [[u32; 3]],
    vertex_map: &mut [Option<u32>],
    report: &mut RepairReport,
) {
    let mut used = vec![false; positions.len()];
    for f in faces.iter() {
        for &v in f {
            used[v as usize] = true;
        }
    }
    let mut renumber = vec![u32::MAX; positions.len()];
    let mut next = 0u32;
    for (v, &u) in used.iter().enumerate() {
        if u {
            renumber[v] = next;
            positions[next as usize] = positions[v];
            next += 1;
        }
    }
    report.isolated_vertices = positions.len() - next as usize;
    positions.truncate(next as usize);
    for f in faces.iter_mut() {
        *f = f.map(|v| renumber[v as usize]);
    }
    for m in vertex_map.iter_mut() {
        *m = m.and_then(|v| (renumber[v as usize] != u32::MAX).then_some(renumber[v as usize]));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_meshes::{TETRAHEDRON_FACES, TETRAHEDRON_POSITIONS};
    use crate::{validate, Connectivity};

    /// A tetrahedron as "triangle soup": every face has its own three vertices (like STL).
    fn soup_tetrahedron() -> TriMesh {
        let (p, faces) = (TETRAHEDRON_POSITIONS, TETRAHEDRON_FACES);
        let mut v = Vec::new();
        let mut f = Vec::new();
        for face in faces {
            let base = v.len() as u32;
            v.extend(face.map(|i| p[i as usize]));
            f.push([base, base + 1, base + 2]);
        }
        TriMesh::new(v, f).unwrap()
    }

    #[test]
    fn welding_coincident_vertices_compacts_or_keeps_the_numbering() {
        let soup = soup_tetrahedron();
        let compact = weld_coincident(&soup, WeldedCopies::Removed);
        assert_eq!(compact.mesh.vertex_count(), 4);
        assert_eq!((compact.welded_vertices, compact.collapsed_faces), (8, 0));
        assert!(Connectivity::build(&compact.mesh)
            .unwrap()
            .boundary_loops()
            .is_empty());
        let kept = weld_coincident(&soup, WeldedCopies::Kept);
        assert_eq!(kept.mesh.vertex_count(), soup.vertex_count());
        assert_eq!(kept.mesh.positions(), soup.positions());
        let used: HashSet<u32> = kept.mesh.faces().iter().flatten().copied().collect();
        assert_eq!(used.len(), 4);
        for (v, (&c, &k)) in compact.map.iter().zip(&kept.map).enumerate() {
            // Both maps send a vertex to one at its position; kept maps to the first copy.
            assert_eq!(compact.mesh.position(c as usize), soup.position(v));
            assert_eq!(soup.position(k as usize), soup.position(v));
            assert!(k as usize <= v && used.contains(&k));
        }
        // The compact mesh is the kept one with the unused copies removed, in order.
        let firsts: Vec<[f64; 3]> = (0..soup.vertex_count())
            .filter(|&v| kept.map[v] == v as u32)
            .map(|v| soup.position(v))
            .collect();
        assert_eq!(compact.mesh.positions(), &firsts[..]);
    }

    #[test]
    fn welding_a_soup_gives_a_closed_mesh() {
        let (m, r) = repair(&soup_tetrahedron(), RepairOptions::all()).unwrap();
        assert_eq!(m.vertex_count(), 4);
        assert_eq!(r.welded_vertices, 8);
        assert_eq!(r.isolated_vertices, 8);
        assert!(validate(&m).is_clean());
        assert_eq!(Connectivity::build(&m).unwrap().euler_characteristic(), 2);
        assert_eq!(r.vertex_map.len(), 12);
        assert!(r.vertex_map.iter().all(|m| m.is_some()));
    }

    #[test]
    fn no_options_change_nothing() {
        let m = soup_tetrahedron();
        let (out, r) = repair(&m, RepairOptions::none()).unwrap();
        assert_eq!(out, m);
        assert!(!r.changed_anything());
    }

    #[test]
    fn degenerate_and_duplicate_faces_are_dropped() {
        let v = vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [2.0, 0.0, 0.0]];
        let m = TriMesh::new(v, vec![[0, 1, 2], [0, 1, 3], [2, 0, 1]]).unwrap();
        let (out, r) = repair(&m, RepairOptions::all()).unwrap();
        assert_eq!(out.faces(), &[[0, 1, 2]]);
        assert_eq!(
            (r.degenerate_faces, r.duplicate_faces, r.isolated_vertices),
            (1, 1, 1)
        );
        assert_eq!(r.vertex_map, vec![Some(0), Some(1), Some(2), None]);
        assert_eq!(r.summary_lines().len(), 3);
    }
}

/// Why [`repair_for_connectivity`] could not make a mesh buildable (the messages are those of
/// the underlying errors).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RepairError {
    /// A component cannot be oriented consistently (a Möbius-like band).
    #[error(transparent)]
    NonOrientable(#[from] NonOrientable),
    /// The repaired faces do not form a valid mesh.
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// The connectivity of the repaired mesh cannot be built.
    #[error(transparent)]
    Topology(#[from] TopologyError),
}

/// What [`repair_for_connectivity`] changed.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct RepairChanges {
    /// Zero-area faces dropped.
    pub degenerate_faces: usize,
    /// Duplicated faces dropped (the first of each set is kept).
    pub duplicate_faces: usize,
    /// Edges with three or more faces that were cut.
    pub cut_edges: usize,
    /// Input vertices split because their faces form several fans.
    pub split_vertices: usize,
    /// Vertex copies appended by the split (after the input's vertices).
    pub extra_vertices: usize,
    /// Faces reversed to orient every component consistently (closed ones outward).
    pub flipped_faces: usize,
}

impl RepairChanges {
    /// One phrase per change, e.g. `"2 duplicated faces dropped"`; empty if nothing changed.
    pub fn phrases(&self) -> Vec<String> {
        let mut out = Vec::new();
        let mut add = |n: usize, what: String| {
            if n > 0 {
                out.push(what);
            }
        };
        add(
            self.degenerate_faces,
            format!("{} zero-area faces dropped", self.degenerate_faces),
        );
        add(
            self.duplicate_faces,
            format!("{} duplicated faces dropped", self.duplicate_faces),
        );
        add(
            self.cut_edges,
            format!("{} non-manifold edges cut", self.cut_edges),
        );
        add(
            self.split_vertices,
            format!(
                "{} vertices split into manifold fans ({} extra copies)",
                self.split_vertices, self.extra_vertices
            ),
        );
        add(
            self.flipped_faces,
            format!("{} faces re-oriented", self.flipped_faces),
        );
        out
    }
}

/// A mesh made buildable by [`repair_for_connectivity`].
#[derive(Debug, Clone)]
pub struct Repaired {
    /// The repaired mesh; vertices `0..n` are the input's (same indices), further vertices
    /// are copies made by splitting non-manifold vertices.
    pub mesh: TriMesh,
    /// Its connectivity.
    pub conn: Connectivity,
    /// For every vertex of `mesh`, the input vertex it stands for.
    pub original: Vec<u32>,
    /// Input vertices that were split (values of their largest fan are reported).
    pub split_vertices: Vec<u32>,
    /// What changed.
    pub changes: RepairChanges,
}

/// The repairs of `quadfit curvature --repair` (and of `info` and `fair`), none of which renumbers the input's vertices:
/// drop zero-area and duplicated faces, split non-manifold vertices and edges into manifold
/// fans (the largest fan keeps the vertex index, see [`crate::manifold`]), re-orient every
/// component consistently. Fails ([`RepairError`]) when a component is not orientable.
pub fn repair_for_connectivity(mesh: &TriMesh) -> Result<Repaired, RepairError> {
    let drops = RepairOptions {
        weld_duplicates: false,
        drop_degenerate_faces: true,
        drop_duplicate_faces: true,
        reorient: false,
        drop_isolated_vertices: false,
    };
    let (dropped, report) = repair(mesh, drops)?;
    let split = split_non_manifold(&dropped)?;
    let fix = orientation_fix(&split.mesh)?;
    let (positions, mut faces) = split.mesh.into_parts();
    fix.apply(&mut faces);
    let fixed = TriMesh::new(positions, faces)?;
    let conn = Connectivity::build(&fixed)?;
    Ok(Repaired {
        mesh: fixed,
        conn,
        changes: RepairChanges {
            degenerate_faces: report.degenerate_faces,
            duplicate_faces: report.duplicate_faces,
            cut_edges: split.cut_edges,
            split_vertices: split.split_vertices.len(),
            extra_vertices: split.original.len() - mesh.vertex_count(),
            flipped_faces: fix.flipped_count(),
        },
        original: split.original,
        split_vertices: split.split_vertices,
    })
}
