//! Irregular-valence meshes: jitter followed by random, quality-constrained edge flips.

use super::edge_flip::{Flip, FlipMesh};
use super::rng::SplitMix64;
use super::{jitter, Surface};
use crate::{TriMesh, Vec3};

/// The valence-irregular unit sphere of the test suites: [`valence_irregular`] of the level-`level`
/// unit icosphere on the unit sphere with [`IrregularOptions::default`] and `seed`.
pub fn valence_irregular_sphere(level: u32, seed: u64) -> TriMesh {
    let sphere = super::Sphere {
        center: [0.0; 3],
        radius: 1.0,
    };
    valence_irregular(
        &super::icosphere(level, 1.0),
        &sphere,
        seed,
        &IrregularOptions::default(),
    )
}

/// Parameters of [`valence_irregular`]; [`Default`] is what the convergence suite uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IrregularOptions {
    /// Tangential [`jitter`] applied first, as a fraction of each vertex's shortest edge.
    pub jitter_fraction: f64,
    /// Probability with which an admissible edge is flipped when visited.
    pub flip_fraction: f64,
    /// Number of sweeps over all edges, each in a fresh random order.
    pub sweeps: usize,
    /// Smallest interior angle (degrees) allowed in a triangle created by a flip.
    pub min_angle_degrees: f64,
    /// Longest edge a flip may create, relative to the local edge length: `|cd| ≤
    /// max_edge_stretch · (ℓ_c + ℓ_d)/2`, with `ℓ_v` the mean length of the edges at `v` after
    /// the jitter. Keeps `max/mean` edge length bounded under refinement.
    pub max_edge_stretch: f64,
}

impl Default for IrregularOptions {
    /// `jitter_fraction = 0.2`, `flip_fraction = 0.5`, `sweeps = 3`, `min_angle_degrees = 15`,
    /// `max_edge_stretch = 1.75`. Over seeds 0–49 these gave valences from 3 to at least 9 on
    /// icosphere levels 3–4, ellipsoid level 3 and torus grids 32×16, 48×24 every time, on
    /// icosphere level 2 in 49 and ellipsoid level 2 in 48 of 50 runs; `max/mean` edge length
    /// stayed below 2.2 there and below 2.3 up to 33k-vertex tori (it is capped by
    /// `max_edge_stretch` times the largest local length over the mean).
    fn default() -> Self {
        Self {
            jitter_fraction: 0.2,
            flip_fraction: 0.5,
            sweeps: 3,
            min_angle_degrees: 15.0,
            max_edge_stretch: 1.75,
        }
    }
}

/// A mesh of the same vertices on `surface` with irregular valences (typically 3 to 10).
///
/// 1. `jitter(mesh, surface, options.jitter_fraction, seed)`;
/// 2. `options.sweeps` times: visit every edge in a random order and, with probability
///    `options.flip_fraction`, flip it — edge `(a, b)` with opposite vertices `c`, `d` becomes
///    `(c, d)` — provided the flip is *admissible*:
///    the edge is interior, `(c, d)` is not already an edge, `a` and `b` keep valence `≥ 3`,
///    `|cd| ≤ options.max_edge_stretch · (ℓ_c + ℓ_d)/2`, and both new triangles have every
///    angle `≥ options.min_angle_degrees` and a normal with positive dot product with the
///    surface normal at their projected centroid (not folded).
///
/// Vertex positions are those of step 1 (all on the surface); boundaries of open meshes are kept.
/// Deterministic: the jitter and the flips draw from SplitMix64 streams derived from `seed`.
pub fn valence_irregular(
    mesh: &TriMesh,
    surface: &dyn Surface,
    seed: u64,
    options: &IrregularOptions,
) -> TriMesh {
    let jittered = jitter(mesh, surface, options.jitter_fraction, seed);
    let criteria = FlipCriteria {
        positions: jittered.positions(),
        surface,
        min_angle: options.min_angle_degrees.to_radians(),
        max_edge_stretch: options.max_edge_stretch,
        local_length: mean_incident_edge_lengths(&jittered),
    };
    let mut flips = FlipMesh::new(jittered.vertex_count(), jittered.faces().to_vec());
    let mut rng = SplitMix64::new(seed ^ 0x5EED_F11F_5EED_F11F);
    for _ in 0..options.sweeps {
        let mut edges = flips.sorted_edges();
        rng.shuffle(&mut edges);
        for edge in edges {
            if rng.next_f64() >= options.flip_fraction {
                continue;
            }
            let keeps_valence = flips.valence(edge.0) > 3 && flips.valence(edge.1) > 3;
            if let Some(flip) = flips
                .plan(edge)
                .filter(|f| keeps_valence && criteria.admit(f))
            {
                flips.apply(flip);
            }
        }
    }
    TriMesh::new(jittered.positions().to_vec(), flips.into_faces())
        .expect("flips keep a valid mesh")
}

/// The geometric part of the admissibility test of [`valence_irregular`].
struct FlipCriteria<'a> {
    positions: &'a [[f64; 3]],
    surface: &'a dyn Surface,
    min_angle: f64,
    max_edge_stretch: f64,
    /// `ℓ_v`, the mean length of the edges at `v` before any flip.
    local_length: Vec<f64>,
}

impl FlipCriteria<'_> {
    fn point(&self, v: u32) -> Vec3 {
        Vec3(self.positions[v as usize])
    }

    /// The new edge `(c, d)` is not too long and both new faces are decent.
    fn admit(&self, flip: &Flip) -> bool {
        let [[_, d, c], _] = flip.new_faces;
        let scale = 0.5 * (self.local_length[c as usize] + self.local_length[d as usize]);
        let short = (self.point(c) - self.point(d)).norm() <= self.max_edge_stretch * scale;
        short && flip.new_faces.iter().all(|&face| self.is_decent(face))
    }

    /// All angles `≥ min_angle`, and the face normal on the outward side of the surface normal
    /// at the projected centroid.
    fn is_decent(&self, face: [u32; 3]) -> bool {
        let [a, b, c] = face.map(|v| self.point(v));
        let centroid = self.surface.project(((a + b + c) * (1.0 / 3.0)).into());
        let outward = (b - a)
            .cross(c - a)
            .dot(Vec3(self.surface.normal(centroid)))
            > 0.0;
        outward && smallest_angle(a, b, c) >= self.min_angle
    }
}

/// Mean length of the edges incident to each vertex (interior edges are seen from both faces,
/// which weights them equally; `NaN` for isolated vertices).
fn mean_incident_edge_lengths(mesh: &TriMesh) -> Vec<f64> {
    let mut sum = vec![0.0; mesh.vertex_count()];
    let mut count = vec![0usize; mesh.vertex_count()];
    for &[a, b, c] in mesh.faces() {
        for (i, j) in [(a, b), (b, c), (c, a)] {
            let (i, j) = (i as usize, j as usize);
            let length = (Vec3(mesh.position(i)) - Vec3(mesh.position(j))).norm();
            for v in [i, j] {
                sum[v] += length;
                count[v] += 1;
            }
        }
    }
    sum.iter().zip(&count).map(|(s, &n)| s / n as f64).collect()
}

/// Smallest interior angle of the triangle `abc`, each angle as `atan2(|u × v|, u · v)`.
fn smallest_angle(a: Vec3, b: Vec3, c: Vec3) -> f64 {
    let angle = |p: Vec3, q: Vec3, r: Vec3| {
        let (u, v) = (q - p, r - p);
        u.cross(v).norm().atan2(u.dot(v))
    };
    angle(a, b, c).min(angle(b, c, a)).min(angle(c, a, b))
}
