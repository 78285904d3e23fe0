//! Consistent re-orientation of faces, component by component.
//!
//! Two faces sharing a manifold edge are consistently oriented when they traverse it in
//! opposite directions. A breadth-first walk over the faces assigns each face a flip flag
//! relative to the first face of its component; a contradiction means the component is not
//! orientable (a Möbius strip). The remaining global choice per component is made so that a
//! closed component encloses positive volume (outward normals, `docs/design.md` §2) and an open one keeps
//! the orientation of the majority of its input faces.

use crate::connectivity::{edge_groups, sorted_half_edges, HalfEdge};
use crate::{TriMesh, Vec3};
use std::collections::VecDeque;
use thiserror::Error;

/// A component whose faces cannot be oriented consistently.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("component containing face {face} is not orientable (Möbius-like): no consistent face orientation exists")]
pub struct NonOrientable {
    /// A face of the offending component.
    pub face: u32,
}

/// Which faces to flip so every component is consistently (and, when closed, outward) oriented.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OrientationFix {
    /// `flip[f]` is true when face `f` must be reversed.
    pub flip: Vec<bool>,
}

impl OrientationFix {
    /// Number of faces to reverse.
    pub fn flipped_count(&self) -> usize {
        self.flip.iter().filter(|&&b| b).count()
    }

    /// Applies the fix: reverses the flagged faces (`[a, b, c] → [a, c, b]`).
    pub fn apply(&self, faces: &mut [[u32; 3]]) {
        for (f, &flip) in faces.iter_mut().zip(&self.flip) {
            if flip {
                f.swap(1, 2);
            }
        }
    }
}

/// No neighbour across this side of a face (a boundary or non-manifold edge).
const NO_FACE: u32 = u32::MAX;

/// Face adjacency across manifold edges: per face up to three `(neighbour face,
/// same_direction)` entries, unused slots [`NO_FACE`] (a face has three sides, so a flat
/// `F×3` array, not a list per face); and whether the face has a boundary side.
fn face_adjacency(
    face_count: usize,
    half_edges: &[HalfEdge],
) -> (Vec<[(u32, bool); 3]>, Vec<bool>) {
    let mut adjacent = vec![[(NO_FACE, false); 3]; face_count];
    let mut touches_boundary = vec![false; face_count];
    let mut push = |f: u32, entry: (u32, bool)| {
        let slots = &mut adjacent[f as usize];
        if let Some(slot) = slots.iter_mut().find(|s| s.0 == NO_FACE) {
            *slot = entry;
        }
    };
    for g in edge_groups(half_edges) {
        match g {
            [h] => touches_boundary[h.face as usize] = true,
            [h0, h1] => {
                let same = h0.from == h1.from;
                push(h0.face, (h1.face, same));
                push(h1.face, (h0.face, same));
            }
            _ => {} // non-manifold edges do not constrain orientation here
        }
    }
    (adjacent, touches_boundary)
}

/// Computes the flips that orient every component consistently (see the module docs).
pub fn orientation_fix(mesh: &TriMesh) -> Result<OrientationFix, NonOrientable> {
    orientation_fix_with(mesh, &sorted_half_edges(mesh.faces()))
}

/// [`orientation_fix`] with the mesh's [`sorted_half_edges`] already at hand.
pub(crate) fn orientation_fix_with(
    mesh: &TriMesh,
    half_edges: &[HalfEdge],
) -> Result<OrientationFix, NonOrientable> {
    let faces = mesh.faces();
    let (adjacent, touches_boundary) = face_adjacency(faces.len(), half_edges);
    let mut flip = vec![false; faces.len()];
    let mut seen = vec![false; faces.len()];
    let mut queue = VecDeque::new();
    let mut component = Vec::new();
    for seed in 0..faces.len() {
        if seen[seed] {
            continue;
        }
        component.clear();
        component.push(seed as u32);
        seen[seed] = true;
        queue.push_back(seed as u32);
        while let Some(f) = queue.pop_front() {
            for &(g, same) in adjacent[f as usize].iter().take_while(|e| e.0 != NO_FACE) {
                let want = flip[f as usize] ^ same;
                if seen[g as usize] {
                    if flip[g as usize] != want {
                        return Err(NonOrientable { face: seed as u32 });
                    }
                    continue;
                }
                seen[g as usize] = true;
                flip[g as usize] = want;
                component.push(g);
                queue.push_back(g);
            }
        }
        if choose_global_sign(mesh, &component, &flip, &touches_boundary) {
            for &f in &component {
                flip[f as usize] = !flip[f as usize];
            }
        }
    }
    Ok(OrientationFix { flip })
}

/// Whether the whole component should be reversed once more: closed components so that the
/// enclosed volume is positive, open ones so that most input faces keep their orientation.
fn choose_global_sign(mesh: &TriMesh, component: &[u32], flip: &[bool], boundary: &[bool]) -> bool {
    let closed = component.iter().all(|&f| !boundary[f as usize]);
    if closed {
        let volume: f64 = component
            .iter()
            .map(|&f| {
                let [a, b, c] = mesh.face_positions(f as usize).map(Vec3::from);
                let v = a.dot(b.cross(c));
                if flip[f as usize] {
                    -v
                } else {
                    v
                }
            })
            .sum();
        volume < 0.0
    } else {
        let flipped = component.iter().filter(|&&f| flip[f as usize]).count();
        2 * flipped > component.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::test_meshes::{mobius_strip, TETRAHEDRON_FACES, TETRAHEDRON_POSITIONS};

    fn tetrahedron_faces() -> Vec<[u32; 3]> {
        TETRAHEDRON_FACES.to_vec()
    }
    fn tetrahedron(f: Vec<[u32; 3]>) -> TriMesh {
        TriMesh::new(TETRAHEDRON_POSITIONS.to_vec(), f).unwrap()
    }

    #[test]
    fn consistent_outward_mesh_needs_no_flip() {
        let fix = orientation_fix(&tetrahedron(tetrahedron_faces())).unwrap();
        assert_eq!(fix.flipped_count(), 0);
    }

    #[test]
    fn inward_closed_mesh_is_turned_outward() {
        let mut f = tetrahedron_faces();
        for x in &mut f {
            x.swap(1, 2);
        }
        let m = tetrahedron(f.clone());
        let fix = orientation_fix(&m).unwrap();
        assert_eq!(fix.flipped_count(), 4);
        fix.apply(&mut f);
        assert!(tetrahedron(f).signed_volume() > 0.0);
    }

    #[test]
    fn single_flipped_face_is_repaired() {
        let mut f = tetrahedron_faces();
        f[2].swap(1, 2);
        let fix = orientation_fix(&tetrahedron(f.clone())).unwrap();
        assert_eq!(fix.flip, vec![false, false, true, false]);
        fix.apply(&mut f);
        assert_eq!(f, tetrahedron_faces());
    }

    #[test]
    fn mobius_strip_is_not_orientable() {
        assert!(orientation_fix(&mobius_strip()).is_err());
    }
}
