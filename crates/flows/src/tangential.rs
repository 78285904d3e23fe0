//! Tangential redistribution (`docs/design.md`, "Tangential redistribution").
//!
//! After the normal step, every moving interior vertex is moved towards the centroid of its
//! one-ring, projected onto its tangent plane:
//!
//! ```text
//! x_i ← x_i + λ (I − n_i n_iᵀ) (x̄_i − x_i),      x̄_i = (1/|N(i)|) Σ_{j ∈ N(i)} x_j,
//! ```
//!
//! (tangential umbrella smoothing, in the spirit of Zhang–Bajaj–Xu 2009's separate tangential
//! step), one Gauss–Seidel sweep by colour classes (vertices sharing no face move together),
//! each vertex's move kept only where it inverts
//! no face, turns no incident face's normal by more than 30°, and does not lower the smallest
//! angle around the vertex. To first order it moves
//! points within the surface, so the shape does not change; it pulls a vertex away from the
//! short edges of its slivers, so thin triangles recover instead of flipping. Boundary vertices
//! and fixed vertices do not move; vertices without a normal neither.
//! The energy step accepts it only when it keeps most of the step's energy decrease
//! ([`crate::minimizing`]), so the energy guarantee holds with it.

use crate::surface::smallest_angle_cosine;
use quadfit_mesh::{Connectivity, Vec3};
use rayon::prelude::*;

/// Options of the tangential redistribution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Redistribution {
    /// Relaxation factor `λ ∈ (0, 1]` of one sweep.
    pub relaxation: f64,
    /// Sweeps per time step.
    pub sweeps: usize,
}

impl Default for Redistribution {
    /// `λ = 0.5`, one sweep per step.
    fn default() -> Self {
        Self {
            relaxation: 0.5,
            sweeps: 1,
        }
    }
}

/// Cosine of the largest turn of a face's normal one vertex move may cause (30°).
const MAX_TURN_COSINE: f64 = 0.866_025_403_784_438_6;

/// What a smoothing sweep works on: connectivity, directions and the orientation reference.
#[derive(Clone, Copy)]
pub(crate) struct SmoothingFrame<'a> {
    /// The faces.
    pub faces: &'a [[u32; 3]],
    /// One-rings.
    pub conn: &'a Connectivity,
    /// Faces around each vertex.
    pub vertex_faces: &'a VertexFaces,
    /// Unit normals (zero: the vertex does not move).
    pub normals: &'a [[f64; 3]],
    /// Which vertices may move.
    pub moving: &'a [bool],
    /// Area vectors the faces must keep pointing along.
    pub reference: &'a [Vec3],
}

/// One sweep of tangential umbrella smoothing (module docs), Gauss–Seidel by colour classes:
/// the vertices of one class share no face, so each moves against the current positions of its
/// ring independently of the others (in parallel, and with the same result for any thread
/// count), and the classes follow each other in colour order.
/// A vertex's move is kept only if every incident face keeps the orientation of `reference`
/// (area vectors, one per face) and the smallest angle of its incident faces does not decrease
/// (Freitag's "smart" smoothing), so the sweep never makes the worst local angle worse.
/// Returns the number of vertices moved.
pub(crate) fn smooth_tangentially(
    positions: &mut [[f64; 3]],
    frame: &SmoothingFrame,
    relaxation: f64,
) -> usize {
    let mut moved = 0;
    for class in frame.vertex_faces.colour_classes() {
        let moves: Vec<Option<[f64; 3]>> = class
            .par_iter()
            .map(|&i| smoothed_position(positions, frame, relaxation, i as usize))
            .collect();
        for (&i, m) in class.iter().zip(moves) {
            if let Some(p) = m {
                positions[i as usize] = p;
                moved += 1;
            }
        }
    }
    moved
}

/// Vertex `i`'s smoothed position if it passes the tests of [`smooth_tangentially`], from the
/// current `positions` of its ring.
fn smoothed_position(
    positions: &[[f64; 3]],
    frame: &SmoothingFrame,
    relaxation: f64,
    i: usize,
) -> Option<[f64; 3]> {
    let SmoothingFrame {
        faces,
        conn,
        vertex_faces,
        normals,
        moving,
        reference,
    } = *frame;
    let ring = conn.one_ring(i);
    let n = normals[i];
    if !moving[i] || !ring.is_closed() || ring.valence() == 0 || n == [0.0; 3] {
        return None;
    }
    let inv = 1.0 / ring.valence() as f64;
    let mut c = [0.0; 3];
    for &j in ring.neighbors() {
        for k in 0..3 {
            c[k] += positions[j as usize][k] * inv;
        }
    }
    let old = positions[i];
    let d: [f64; 3] = std::array::from_fn(|k| c[k] - old[k]);
    let dn = d[0] * n[0] + d[1] * n[1] + d[2] * n[2];
    let new: [f64; 3] = std::array::from_fn(|k| old[k] + relaxation * (d[k] - dn * n[k]));
    // Face `f`'s corners with vertex `i` at `at`.
    let corners = |f: usize, at: [f64; 3]| {
        faces[f].map(|v| {
            Vec3::from(if v as usize == i {
                at
            } else {
                positions[v as usize]
            })
        })
    };
    let area_vector = |p: [Vec3; 3]| (p[1] - p[0]).cross(p[2] - p[0]);
    let around = vertex_faces.faces(i);
    let keeps_orientation = around.iter().all(|&f| {
        let area = area_vector(corners(f, new));
        // Tangential: the face keeps its orientation and does not turn by more than
        // MAX_TURN (a larger turn folds the surface rather than sliding along it).
        area.dot(reference[f]) > 0.0
            && match (area.normalized(), area_vector(corners(f, old)).normalized()) {
                (Some(now), Some(was)) => now.dot(was) >= MAX_TURN_COSINE,
                _ => false,
            }
    });
    let largest_cosine = |at: [f64; 3]| {
        around
            .iter()
            .map(|&f| smallest_angle_cosine(corners(f, at)))
            .fold(-1.0, f64::max)
    };
    // A smaller largest cosine is a larger smallest angle.
    (keeps_orientation && largest_cosine(new) <= largest_cosine(old)).then_some(new)
}

/// The faces around every vertex (CSR), and a colouring of the vertices in which no two
/// vertices of one face share a colour.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct VertexFaces {
    offsets: Vec<usize>,
    faces: Vec<usize>,
    /// The vertices of each colour, in increasing order.
    classes: Vec<Vec<u32>>,
}

impl VertexFaces {
    /// The incidence lists of `faces` over `n` vertices.
    pub(crate) fn new(n: usize, faces: &[[u32; 3]]) -> Self {
        let mut offsets = vec![0usize; n + 1];
        for f in faces {
            for &v in f {
                offsets[v as usize + 1] += 1;
            }
        }
        for v in 0..n {
            offsets[v + 1] += offsets[v];
        }
        let mut next = offsets.clone();
        let mut list = vec![0; offsets[n]];
        for (fi, f) in faces.iter().enumerate() {
            for &v in f {
                list[next[v as usize]] = fi;
                next[v as usize] += 1;
            }
        }
        let mut incidence = Self {
            offsets,
            faces: list,
            classes: Vec::new(),
        };
        incidence.classes = incidence.greedy_colouring(faces);
        incidence
    }

    /// Greedy colouring in vertex order: each vertex takes the smallest colour that no vertex
    /// sharing a face with it has taken yet (at most its valence + 1 colours).
    fn greedy_colouring(&self, faces: &[[u32; 3]]) -> Vec<Vec<u32>> {
        let n = self.offsets.len() - 1;
        let mut colour = vec![usize::MAX; n];
        let mut taken: Vec<bool> = Vec::new();
        let mut classes: Vec<Vec<u32>> = Vec::new();
        for v in 0..n {
            taken.clear();
            for &f in self.faces(v) {
                for &u in &faces[f] {
                    let c = colour[u as usize];
                    if c != usize::MAX {
                        if taken.len() <= c {
                            taken.resize(c + 1, false);
                        }
                        taken[c] = true;
                    }
                }
            }
            let c = taken.iter().position(|&t| !t).unwrap_or(taken.len());
            colour[v] = c;
            if classes.len() <= c {
                classes.resize(c + 1, Vec::new());
            }
            classes[c].push(v as u32);
        }
        classes
    }

    /// The colour classes, in colour order (struct docs).
    pub(crate) fn colour_classes(&self) -> &[Vec<u32>] {
        &self.classes
    }

    /// The faces around `v`.
    pub(crate) fn faces(&self, v: usize) -> &[usize] {
        &self.faces[self.offsets[v]..self.offsets[v + 1]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadfit_mesh::shapes::{icosphere, jitter, Sphere};
    use quadfit_mesh::TriMesh;

    #[test]
    fn colour_classes_partition_the_vertices_and_split_every_face() {
        let mesh = icosphere(3, 1.0);
        let vf = VertexFaces::new(mesh.vertex_count(), mesh.faces());
        let mut colour = vec![None; mesh.vertex_count()];
        for (c, class) in vf.colour_classes().iter().enumerate() {
            assert!(class.windows(2).all(|w| w[0] < w[1]));
            for &v in class {
                assert_eq!(colour[v as usize].replace(c), None, "vertex {v} twice");
            }
        }
        assert!(colour.iter().all(Option::is_some));
        for f in mesh.faces() {
            let [a, b, c] = f.map(|v| colour[v as usize]);
            assert!(a != b && b != c && a != c, "{f:?}");
        }
        // Greedy colouring of a valence-5/6 mesh: at most valence + 1 colours.
        assert!(vf.colour_classes().len() <= 7);
    }

    /// A jittered sphere smoothed tangentially: its worst angle does not fall, the vertices stay
    /// close to the sphere (the moves are tangential), and the result is the same on one thread.
    #[test]
    fn a_sweep_keeps_the_worst_angle_and_the_surface_for_any_thread_count() {
        let sphere = Sphere {
            center: [0.0; 3],
            radius: 1.0,
        };
        let mesh = jitter(&icosphere(3, 1.0), &sphere, 0.3, 2);
        let conn = Connectivity::build(&mesh).unwrap();
        let vf = VertexFaces::new(mesh.vertex_count(), mesh.faces());
        let normals: Vec<[f64; 3]> = mesh
            .positions()
            .iter()
            .map(|p| {
                let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
                p.map(|c| c / r)
            })
            .collect();
        let moving = vec![true; mesh.vertex_count()];
        let reference = crate::surface::face_normals(&mesh);
        let frame = SmoothingFrame {
            faces: mesh.faces(),
            conn: &conn,
            vertex_faces: &vf,
            normals: &normals,
            moving: &moving,
            reference: &reference,
        };
        let sweep = || {
            let mut p = mesh.positions().to_vec();
            let moved = smooth_tangentially(&mut p, &frame, 0.5);
            (p, moved)
        };
        let (p, moved) = sweep();
        assert!(moved > mesh.vertex_count() / 2, "{moved}");
        let smoothed = TriMesh::new(p.clone(), mesh.faces().to_vec()).unwrap();
        let (before, after) = (
            crate::surface::min_angle_degrees(&mesh),
            crate::surface::min_angle_degrees(&smoothed),
        );
        assert!(after >= before, "{before} -> {after}");
        let off_sphere = p
            .iter()
            .map(|q| ((q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt() - 1.0).abs())
            .fold(0.0f64, f64::max);
        assert!(off_sphere < 0.01, "{off_sphere}");
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let (single, _) = pool.install(sweep);
        assert_eq!(single, p);
    }
}
