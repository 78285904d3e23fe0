//! Tangential redistribution (`docs/design.md`, "Tangential redistribution").
//!
//! After the normal step, every moving interior vertex that is not well shaped (an incident
//! angle at or below [`Redistribution::well_shaped_angle`]: 30° for the curvature energies,
//! every vertex for the area flows) is moved towards the centroid of its one-ring, projected
//! onto its tangent plane:
//!
//! ```text
//! x_i ← x_i + λ (I − n_i n_iᵀ) (x̄_i − x_i),      x̄_i = (1/|N(i)|) Σ_{j ∈ N(i)} x_j,
//! ```
//!
//! (tangential umbrella smoothing, in the spirit of Zhang–Bajaj–Xu 2009's separate tangential
//! step), one Gauss–Seidel sweep in vertex order, each vertex's move kept only where it inverts
//! no face, turns no incident face's normal by more than 30°, does not lower the smallest
//! angle around the vertex, and, for surface diffusion, takes no vertex's angle defect past the
//! cap the energy step puts on it (`defect_caps.rs`; otherwise the redistributed candidate is
//! rejected where the plain one passes). To first order it moves
//! points within the surface, so the shape does not change; it pulls a vertex away from the
//! short edges of its slivers, so thin triangles recover instead of flipping. Boundary vertices
//! and fixed vertices do not move; vertices without a normal neither. In the curvature energies
//! a well-shaped vertex stays: moving it gains no quality that matters, but changes the fitted
//! energy, which on a good mesh near its optimum costs the step its redistributed candidate and
//! a second refit. The area flows' candidates need no fit, and their runs on the shared meshes
//! measured worse without the smoothing of well-shaped vertices (`docs/design.md` 4.5,
//! *Well-shaped vertices stay*).
//! The energy step accepts it only when it keeps most of the step's energy decrease
//! ([`crate::minimizing`]), so the energy guarantee holds with it.

use crate::defect_caps::{corner_angles, defects_from_angles, face_corner_angles, DefectCaps};
use crate::surface::area_vector_and_smallest_angle_cosine;
use quadfit_mesh::{Connectivity, Vec3};
use rayon::prelude::*;

/// Options of the tangential redistribution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Redistribution {
    /// Relaxation factor `λ ∈ (0, 1]` of one sweep.
    pub relaxation: f64,
    /// Sweeps per time step.
    pub sweeps: usize,
    /// A vertex whose incident angles are all above this many degrees is well shaped and stays
    /// where it is (module docs); `60` or more smooths every vertex (no triangle has all its
    /// angles above 60°).
    pub well_shaped_angle: f64,
}

/// [`Redistribution::well_shaped_angle`] of [`Redistribution::for_curvature_energies`], in
/// degrees (`docs/design.md` 4.5, *Well-shaped vertices stay*).
pub const CURVATURE_ENERGY_WELL_SHAPED_ANGLE: f64 = 30.0;

/// [`Redistribution::well_shaped_angle`] that smooths every vertex (the default, and the area
/// flows'): no triangle has all its angles above 60°.
pub const EVERY_VERTEX: f64 = 60.0;

impl Default for Redistribution {
    /// `λ = 0.5`, one sweep per step, every vertex smoothed ([`EVERY_VERTEX`]): what the area
    /// flows take.
    fn default() -> Self {
        Self {
            relaxation: 0.5,
            sweeps: 1,
            well_shaped_angle: EVERY_VERTEX,
        }
    }
}

impl Redistribution {
    /// What the curvature energies take: the [`Default`] with the vertices whose angles are all
    /// above [`CURVATURE_ENERGY_WELL_SHAPED_ANGLE`] left as they are (module docs).
    pub fn for_curvature_energies() -> Self {
        Self {
            well_shaped_angle: CURVATURE_ENERGY_WELL_SHAPED_ANGLE,
            ..Self::default()
        }
    }

    /// The cosine of [`Redistribution::well_shaped_angle`]: a vertex whose faces' smallest-angle
    /// cosines are all below this is left as it is.
    fn well_shaped_cosine(&self) -> f64 {
        self.well_shaped_angle.to_radians().cos()
    }
}

/// Cosine of the largest turn of a face's normal one vertex move may cause (30°).
const MAX_TURN_COSINE: f64 = 0.866_025_403_784_438_6;

/// What a smoothing sweep works on: connectivity, directions and the orientation reference.
#[derive(Clone, Copy)]
pub(crate) struct SmoothingFrame<'a> {
    /// The faces in sweep order, and the faces around each vertex.
    pub faces: &'a SweepFaces,
    /// One-rings.
    pub conn: &'a Connectivity,
    /// Unit normals (zero: the vertex does not move).
    pub normals: &'a [[f64; 3]],
    /// Which vertices may move.
    pub moving: &'a [bool],
    /// Area vectors the faces must keep pointing along.
    pub reference: &'a [Vec3],
    /// Surface diffusion's caps on the angle defects, kept by every move (`None`: no caps).
    pub defects: Option<&'a DefectCaps>,
}

/// One Gauss–Seidel sweep of tangential umbrella smoothing with the relaxation and the
/// well-shaped angle of `options` (its `sweeps` are the caller's), in vertex order (module
/// docs). A well-shaped vertex (every incident angle above `options.well_shaped_angle`) is
/// not moved. A vertex's move is kept only if every incident face keeps the orientation of `reference`
/// (area vectors, one per face), the smallest angle of its incident faces does not decrease
/// (Freitag's "smart" smoothing), so the sweep never makes the worst local angle worse, and,
/// with `frame.defects`, the angle defects of the vertices of those faces keep their caps
/// (updated incrementally from one pass over the faces at the start).
/// Returns the number of vertices moved.
pub(crate) fn smooth_tangentially(
    positions: &mut [[f64; 3]],
    frame: &SmoothingFrame,
    options: &Redistribution,
    scratch: &mut SweepScratch,
) -> usize {
    let well_shaped = options.well_shaped_cosine();
    let SweepFaces {
        original,
        corners,
        around,
    } = frame.faces;
    let mut moved = 0;
    let at =
        |positions: &[[f64; 3]], p: usize| corners[p].map(|v| Vec3::from(positions[v as usize]));
    // Unit normal, smallest-angle cosine and reference of every face at the current positions,
    // in sweep order, kept up to date as vertices move: each face is evaluated once here and
    // once per trial move of a corner, not again before each corner's trial (bit for bit the
    // same values).
    let state = &mut scratch.states;
    state.clear();
    state.par_extend(
        (0..corners.len())
            .into_par_iter()
            .map(|p| FaceState::of(at(positions, p), frame.reference[original[p] as usize])),
    );
    // The corner angles of every face (in sweep order) and the angle defects at the current
    // positions, kept up to date like the face states.
    let (angles, defects) = (&mut scratch.angles, &mut scratch.defects);
    if frame.defects.is_some() {
        face_corner_angles(positions, corners, angles);
        defects_from_angles(positions.len(), corners, angles, defects);
    }
    // The faces around the current vertex after its trial move (reused), their corner angles,
    // and the defects the move would give the vertices of those faces.
    let mut trial: Vec<FaceState> = Vec::new();
    let mut trial_angles: Vec<[f64; 3]> = Vec::new();
    let mut moved_defects: Vec<(u32, f64)> = Vec::new();
    for i in 0..positions.len() {
        let faces = around.faces(i);
        let before = faces
            .iter()
            .map(|&p| state[p as usize].cosine)
            .fold(-1.0, f64::max);
        // Well shaped: every incident angle above the well-shaped angle.
        if before < well_shaped {
            continue;
        }
        let Some(target) = tangential_target(positions, frame, i, options.relaxation) else {
            continue;
        };
        let old = positions[i];
        positions[i] = target;
        let mut after = -1.0f64;
        trial.clear();
        let keeps_orientation = faces.iter().all(|&p| {
            let was = &state[p as usize];
            let (area, now) = FaceState::with_area(at(positions, p as usize), was.reference);
            after = after.max(now.cosine);
            trial.push(now);
            // Tangential: the face keeps its orientation and does not turn by more than
            // MAX_TURN (a larger turn folds the surface rather than sliding along it; false
            // where either normal is undefined, NaN).
            area.dot(was.reference) > 0.0 && now.normal.dot(was.normal) >= MAX_TURN_COSINE
        });
        // Surface diffusion: the defects of the faces' corners keep their caps.
        let mut keeps_caps = || match frame.defects {
            None => true,
            Some(caps) => {
                let trial_move = TrialMove {
                    faces,
                    corners,
                    angles,
                    defects,
                };
                trial_move.defects_after(
                    |p| at(positions, p),
                    &mut trial_angles,
                    &mut moved_defects,
                );
                moved_defects
                    .iter()
                    .all(|&(u, d)| caps.admits(u as usize, defects[u as usize], d))
            }
        };
        // A smaller largest cosine is a larger smallest angle.
        if keeps_orientation && after <= before && keeps_caps() {
            moved += 1;
            for (&p, &t) in faces.iter().zip(&trial) {
                state[p as usize] = t;
            }
            if frame.defects.is_some() {
                for (&p, &a) in faces.iter().zip(&trial_angles) {
                    angles[p as usize] = a;
                }
                for &(u, d) in &moved_defects {
                    defects[u as usize] = d;
                }
            }
        } else {
            positions[i] = old;
        }
    }
    moved
}

/// The faces around a vertex whose trial move is being checked against the defect caps, with
/// the sweep's corner angles and defects from before the move.
struct TrialMove<'s> {
    /// Sweep positions of the faces around the vertex.
    faces: &'s [u32],
    /// Corners of every face, in sweep order.
    corners: &'s [[u32; 3]],
    /// Corner angles of every face before the move, in sweep order.
    angles: &'s [[f64; 3]],
    /// Angle defects of every vertex before the move.
    defects: &'s [f64],
}

impl TrialMove<'_> {
    /// The corner angles of the faces after the move (`at`: a face's corners at the moved
    /// positions) into `after`, and the defect of each of their corner vertices,
    /// `δ_u − Σ (θ_u after − θ_u before)`, into `out` (each vertex once).
    fn defects_after(
        &self,
        at: impl Fn(usize) -> [Vec3; 3],
        after: &mut Vec<[f64; 3]>,
        out: &mut Vec<(u32, f64)>,
    ) {
        after.clear();
        out.clear();
        for &p in self.faces {
            let p = p as usize;
            let (c, now, was) = (self.corners[p], corner_angles(at(p)), self.angles[p]);
            after.push(now);
            for k in 0..3 {
                let change = now[k] - was[k];
                match out.iter_mut().find(|e| e.0 == c[k]) {
                    Some(e) => e.1 -= change,
                    None => out.push((c[k], self.defects[c[k] as usize] - change)),
                }
            }
        }
    }
}

/// Where vertex `i` moves (module docs): `x_i + λ (I − n_i n_iᵀ)(x̄_i − x_i)`; `None` for a
/// vertex that stays (fixed, on the boundary, isolated, or without a normal).
fn tangential_target(
    positions: &[[f64; 3]],
    frame: &SmoothingFrame,
    i: usize,
    relaxation: f64,
) -> Option<[f64; 3]> {
    let ring = frame.conn.one_ring(i);
    let n = frame.normals[i];
    if !frame.moving[i] || !ring.is_closed() || ring.valence() == 0 || n == [0.0; 3] {
        return None;
    }
    let inv = 1.0 / ring.valence() as f64;
    let mut c = [0.0; 3];
    for &j in ring.neighbors() {
        for k in 0..3 {
            c[k] += positions[j as usize][k] * inv;
        }
    }
    let x = positions[i];
    let d: [f64; 3] = std::array::from_fn(|k| c[k] - x[k]);
    let dn = d[0] * n[0] + d[1] * n[1] + d[2] * n[2];
    Some(std::array::from_fn(|k| {
        x[k] + relaxation * (d[k] - dn * n[k])
    }))
}

/// The face states of a sweep, kept between sweeps so that their buffer (56 bytes a face, 73 MB
/// at 655k vertices) is allocated once, not mapped and zeroed by the system on every sweep.
#[derive(Debug, Default)]
pub(crate) struct SweepScratch {
    states: Vec<FaceState>,
    /// The corner angles of every face (sweep order) and the angle defects, when the sweep
    /// keeps caps on them.
    angles: Vec<[f64; 3]>,
    defects: Vec<f64>,
}

/// What the sweep compares of a face: its unit normal (NaN if degenerate, so that every
/// comparison with it fails), the cosine of its smallest angle
/// ([`crate::surface::smallest_angle_cosine`]) and the area vector it must keep pointing along;
/// the sweep's main memory stream, read and written in sweep order ([`SweepFaces`]).
#[derive(Debug, Clone, Copy)]
struct FaceState {
    normal: Vec3,
    cosine: f64,
    reference: Vec3,
}

impl FaceState {
    /// The state of the triangle `p` with orientation `reference`.
    fn of(p: [Vec3; 3], reference: Vec3) -> Self {
        Self::with_area(p, reference).1
    }

    /// The area vector `(p₁ − p₀) × (p₂ − p₀)` of `p` beside its state.
    fn with_area(p: [Vec3; 3], reference: Vec3) -> (Vec3, Self) {
        let (area, cosine) = area_vector_and_smallest_angle_cosine(p);
        let normal = area.normalized().unwrap_or(Vec3([f64::NAN; 3]));
        (
            area,
            Self {
                normal,
                cosine,
                reference,
            },
        )
    }
}

/// The faces renumbered in the order a sweep in vertex order first touches them (by their
/// smallest corner, ties in face order), corners unchanged: the sweep then reads and writes its
/// face states nearly in sequence instead of at random. Only the sweep's memory order changes;
/// every face is evaluated as before.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SweepFaces {
    /// The face index of every sweep position (M).
    original: Vec<u32>,
    /// The corners of every face, in sweep order (M).
    corners: Vec<[u32; 3]>,
    /// The sweep positions of the faces around every vertex.
    around: VertexFaces,
}

impl SweepFaces {
    /// The faces around vertex `v`, as indices into the faces `new` was given.
    pub(crate) fn faces_around(&self, v: usize) -> impl Iterator<Item = usize> + '_ {
        self.around
            .faces(v)
            .iter()
            .map(|&p| self.original[p as usize] as usize)
    }

    /// The sweep order of `faces` over `n` vertices.
    pub(crate) fn new(n: usize, faces: &[[u32; 3]]) -> Self {
        let mut original: Vec<u32> = (0..faces.len() as u32).collect();
        original.sort_by_key(|&f| faces[f as usize].iter().min().copied());
        let corners: Vec<[u32; 3]> = original.iter().map(|&f| faces[f as usize]).collect();
        let around = VertexFaces::new(n, &corners);
        Self {
            original,
            corners,
            around,
        }
    }
}

/// The faces around every vertex (CSR).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct VertexFaces {
    offsets: Vec<usize>,
    faces: Vec<u32>,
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
                list[next[v as usize]] = fi as u32;
                next[v as usize] += 1;
            }
        }
        Self {
            offsets,
            faces: list,
        }
    }

    /// The faces around `v`, in increasing order.
    pub(crate) fn faces(&self, v: usize) -> &[u32] {
        &self.faces[self.offsets[v]..self.offsets[v + 1]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::defect_caps::angle_defects;
    use crate::surface::tests::centred_uniforms;
    use crate::surface::{area_weighted_normals_at, face_normals, smallest_angle_cosine};
    use quadfit_mesh::shapes::icosphere;
    use quadfit_mesh::TriMesh;

    /// The sweep as first written: faces in their own order, every face around a vertex
    /// evaluated afresh before and after its trial move.
    fn reference_sweep(
        positions: &mut [[f64; 3]],
        frame: &SmoothingFrame,
        faces: &[[u32; 3]],
        options: &Redistribution,
    ) {
        let vertex_faces = VertexFaces::new(positions.len(), faces);
        let corners =
            |positions: &[[f64; 3]], f: usize| faces[f].map(|v| Vec3::from(positions[v as usize]));
        let unit = |p: [Vec3; 3]| (p[1] - p[0]).cross(p[2] - p[0]).normalized();
        for i in 0..positions.len() {
            let around: Vec<usize> = vertex_faces.faces(i).iter().map(|&f| f as usize).collect();
            let largest = |positions: &[[f64; 3]]| {
                around
                    .iter()
                    .map(|&f| smallest_angle_cosine(corners(positions, f)))
                    .fold(-1.0, f64::max)
            };
            let before = largest(positions);
            if before < options.well_shaped_cosine() {
                continue;
            }
            let Some(target) = tangential_target(positions, frame, i, options.relaxation) else {
                continue;
            };
            let old = positions[i];
            let was: Vec<Option<Vec3>> = around
                .iter()
                .map(|&f| unit(corners(positions, f)))
                .collect();
            positions[i] = target;
            let keeps = around.iter().zip(&was).all(|(&f, was)| {
                let p = corners(positions, f);
                let area = (p[1] - p[0]).cross(p[2] - p[0]);
                area.dot(frame.reference[f]) > 0.0
                    && matches!((area.normalized(), was),
                        (Some(now), Some(was)) if now.dot(*was) >= MAX_TURN_COSINE)
            });
            if !(keeps && largest(positions) <= before) {
                positions[i] = old;
            }
        }
    }

    #[test]
    fn sweep_faces_are_the_faces_ordered_by_their_smallest_corner() {
        let mesh = icosphere(3, 1.0);
        let faces = mesh.faces();
        let sweep = SweepFaces::new(mesh.vertex_count(), faces);
        let mut seen = vec![false; faces.len()];
        for (p, &f) in sweep.original.iter().enumerate() {
            assert!(
                !std::mem::replace(&mut seen[f as usize], true),
                "face {f} twice"
            );
            assert_eq!(sweep.corners[p], faces[f as usize]);
        }
        let smallest = |c: &[u32; 3]| *c.iter().min().unwrap();
        assert!(sweep
            .corners
            .windows(2)
            .all(|w| smallest(&w[0]) <= smallest(&w[1])));
        for v in 0..mesh.vertex_count() {
            for &p in sweep.around.faces(v) {
                assert!(sweep.corners[p as usize].contains(&(v as u32)));
            }
        }
    }

    /// A sweep with relaxation `relaxation` that may move every vertex (no vertex is well
    /// shaped above 60°).
    fn every_vertex(relaxation: f64) -> Redistribution {
        Redistribution {
            relaxation,
            ..Redistribution::default()
        }
    }

    /// The icosphere of level 4 with its vertices jittered by up to ±0.01 per coordinate.
    fn rough_sphere() -> TriMesh {
        let mesh = icosphere(4, 1.0);
        let mut next = centred_uniforms(11);
        // A rough mesh: moves are rejected as well as kept.
        let p: Vec<[f64; 3]> = mesh
            .positions()
            .iter()
            .map(|x| x.map(|c| c + 0.02 * next()))
            .collect();
        TriMesh::new(p, mesh.faces().to_vec()).unwrap()
    }

    /// What a sweep of a mesh works on besides the moving vertices and the caps.
    struct Fixture {
        conn: Connectivity,
        sweep_faces: SweepFaces,
        normals: Vec<[f64; 3]>,
        reference: Vec<Vec3>,
    }

    impl Fixture {
        fn of(mesh: &TriMesh) -> Self {
            Self {
                conn: Connectivity::build(mesh).unwrap(),
                sweep_faces: SweepFaces::new(mesh.vertex_count(), mesh.faces()),
                normals: area_weighted_normals_at(mesh.positions(), mesh.faces()),
                reference: face_normals(mesh),
            }
        }

        fn frame<'a>(
            &'a self,
            moving: &'a [bool],
            defects: Option<&'a DefectCaps>,
        ) -> SmoothingFrame<'a> {
            SmoothingFrame {
                faces: &self.sweep_faces,
                conn: &self.conn,
                normals: &self.normals,
                moving,
                reference: &self.reference,
                defects,
            }
        }
    }

    /// The largest `|δ_i| − max(c_i, |δ_i⁰|)` after one sweep of `mesh` (every vertex moving)
    /// with the caps `c_i = |δ_i⁰| + 10⁻³` kept (`keep`) or not, and the number of vertices moved.
    fn largest_excess_over_caps(mesh: &TriMesh, keep: bool) -> (f64, usize) {
        let fixture = Fixture::of(mesh);
        let moving = vec![true; mesh.vertex_count()];
        let mut caps = DefectCaps::new(mesh, |_| false);
        caps.caps = caps.current.iter().map(|d| d.abs() + 1e-3).collect();
        let frame = fixture.frame(&moving, keep.then_some(&caps));
        let mut p = mesh.positions().to_vec();
        let options = every_vertex(1.0);
        let moved = smooth_tangentially(&mut p, &frame, &options, &mut SweepScratch::default());
        let after = angle_defects(&TriMesh::new(p, mesh.faces().to_vec()).unwrap());
        let excess = (0..after.len())
            .map(|i| after[i].abs() - caps.caps[i].max(caps.current[i].abs()))
            .fold(f64::NEG_INFINITY, f64::max);
        (excess, moved)
    }

    /// With caps, no move takes a vertex's angle defect past its cap (docs/design.md 4.4), and
    /// the sweep still moves most vertices; without, the same sweep does break them.
    #[test]
    fn a_sweep_with_defect_caps_keeps_them() {
        let mesh = rough_sphere();
        let (free, moved_free) = largest_excess_over_caps(&mesh, false);
        let (capped, moved) = largest_excess_over_caps(&mesh, true);
        eprintln!("excess without caps {free:e} ({moved_free} moved), with {capped:e} ({moved})");
        assert!(free > 1e-3, "{free}");
        assert!(capped <= 0.0, "{capped}");
        assert!(moved > 0 && moved < moved_free, "{moved} of {moved_free}");
    }

    /// A vertex whose incident angles are all above the well-shaped angle is not moved: on the
    /// icosphere (smallest angle 54°) a sweep with 40° moves none, the sweep of every vertex
    /// some; on a rough sphere the 40° sweep moves fewer vertices than that one, and every
    /// vertex it moves had an angle of at most 40° around it or a lower neighbour moved first.
    #[test]
    fn well_shaped_vertices_stay() {
        let above_40 = Redistribution {
            well_shaped_angle: 40.0,
            ..Redistribution::default()
        };
        let sweep = |mesh: &TriMesh, options: Redistribution| {
            let fixture = Fixture::of(mesh);
            let moving = vec![true; mesh.vertex_count()];
            let mut p = mesh.positions().to_vec();
            let frame = fixture.frame(&moving, None);
            smooth_tangentially(&mut p, &frame, &options, &mut SweepScratch::default());
            p
        };
        let smooth = icosphere(3, 1.0);
        let untouched = sweep(&smooth, above_40);
        assert_eq!(untouched, smooth.positions());
        let all = sweep(&smooth, every_vertex(0.5));
        let moved = |p: &[[f64; 3]], mesh: &TriMesh| {
            (0..p.len())
                .filter(|&i| p[i] != mesh.positions()[i])
                .collect::<Vec<_>>()
        };
        assert!(!moved(&all, &smooth).is_empty());
        let rough = rough_sphere();
        let some = moved(&sweep(&rough, above_40), &rough);
        let every = moved(&sweep(&rough, every_vertex(0.5)), &rough);
        assert!(
            !some.is_empty() && some.len() < every.len(),
            "{} of {}",
            some.len(),
            every.len()
        );
        let faces = VertexFaces::new(rough.vertex_count(), rough.faces());
        let conn = Connectivity::build(&rough).unwrap();
        let at =
            |f: u32| rough.faces()[f as usize].map(|v| Vec3::from(rough.positions()[v as usize]));
        for &i in &some {
            // Gauss–Seidel: a vertex is judged after its lower neighbours moved, so an angle at
            // the input may be above 40° only where a neighbour moved before it.
            let largest_cosine = faces
                .faces(i)
                .iter()
                .map(|&f| smallest_angle_cosine(at(f)))
                .fold(-1.0, f64::max);
            let lower_moved = || {
                conn.one_ring(i)
                    .neighbors()
                    .iter()
                    .any(|&j| (j as usize) < i && some.binary_search(&(j as usize)).is_ok())
            };
            assert!(
                largest_cosine > above_40.well_shaped_cosine() || lower_moved(),
                "vertex {i}"
            );
        }
    }

    #[test]
    fn the_sweep_with_kept_face_states_moves_vertices_as_recomputing_them_does() {
        let mesh = rough_sphere();
        let fixture = Fixture::of(&mesh);
        let moving: Vec<bool> = (0..mesh.vertex_count()).map(|v| v % 7 != 0).collect();
        let frame = fixture.frame(&moving, None);
        let options = [0.5, 1.0]
            .map(every_vertex)
            .into_iter()
            .chain([Redistribution {
                well_shaped_angle: 40.0,
                ..every_vertex(0.5)
            }]);
        for options in options {
            let mut kept = mesh.positions().to_vec();
            let mut recomputed = kept.clone();
            let moved =
                smooth_tangentially(&mut kept, &frame, &options, &mut SweepScratch::default());
            reference_sweep(&mut recomputed, &frame, mesh.faces(), &options);
            let candidates = moving.iter().filter(|&&m| m).count();
            assert!(moved > 0 && moved < candidates, "{moved} of {candidates}");
            assert_eq!(kept, recomputed);
        }
    }
}
