//! Consistent re-orientation of faces, component by component.
//!
//! Two faces sharing a manifold edge are consistently oriented when they traverse it in
//! opposite directions. A breadth-first walk over the faces assigns each face a flip flag
//! relative to the first face of its component; a contradiction means the component is not
//! orientable (a Möbius strip). The remaining global choice per component is made so that a
//! closed component encloses positive volume (outward normals, `docs/design.md` §2) and an open one keeps
//! the orientation of the majority of its input faces.

use crate::connectivity::{edge_groups, sorted_half_edges};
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

/// Face adjacency across manifold edges: `(neighbour face, same_direction)` per face.
fn face_adjacency(faces: &[[u32; 3]]) -> (Vec<Vec<(u32, bool)>>, Vec<bool>) {
    let mut adjacent = vec![Vec::new(); faces.len()];
    let mut touches_boundary = vec![false; faces.len()];
    let half_edges = sorted_half_edges(faces);
    for g in edge_groups(&half_edges) {
        match g {
            [h] => touches_boundary[h.face as usize] = true,
            [h0, h1] => {
                let same = h0.from == h1.from;
                adjacent[h0.face as usize].push((h1.face, same));
                adjacent[h1.face as usize].push((h0.face, same));
            }
            _ => {} // non-manifold edges do not constrain orientation here
        }
    }
    (adjacent, touches_boundary)
}

/// Computes the flips that orient every component consistently (see the module docs).
pub fn orientation_fix(mesh: &TriMesh) -> Result<OrientationFix, NonOrientable> {
    let faces = mesh.faces();
    let (adjacent, touches_boundary) = face_adjacency(faces);
    let mut flip = vec![false; faces.len()];
    let mut seen = vec![false; faces.len()];
    let mut queue = VecDeque::new();
    for seed in 0..faces.len() {
        if seen[seed] {
            continue;
        }
        let mut component = vec![seed as u32];
        seen[seed] = true;
        queue.push_back(seed as u32);
        while let Some(f) = queue.pop_front() {
            for &(g, same) in &adjacent[f as usize] {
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

    use crate::test_meshes::{TETRAHEDRON_FACES, TETRAHEDRON_POSITIONS};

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
        // A strip of 5 quads (10 triangles) whose ends are glued with a half twist.
        let k = 5u32;
        let mut v = Vec::new();
        for i in 0..k {
            let t = std::f64::consts::TAU * i as f64 / k as f64;
            for s in [-1.0, 1.0] {
                let w = 0.3 * s;
                let (c, d) = ((t / 2.0).cos(), (t / 2.0).sin());
                v.push([(1.0 + w * c) * t.cos(), (1.0 + w * c) * t.sin(), w * d]);
            }
        }
        let mut f = Vec::new();
        for i in 0..k {
            let (a, b) = (2 * i, 2 * i + 1);
            let (c, d) = if i + 1 < k {
                (2 * i + 2, 2 * i + 3)
            } else {
                (1, 0) // the half twist
            };
            f.push([a, c, d]);
            f.push([a, d, b]);
        }
        let m = TriMesh::new(v, f).unwrap();
        assert!(orientation_fix(&m).is_err());
    }
}
