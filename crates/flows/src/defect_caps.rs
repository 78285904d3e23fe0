//! Surface diffusion's caps on the vertices' angle defects (`docs/design.md` 4.4).
//!
//! The angle defect of vertex `i` is `δ_i = 2π − Σθ`, the sum over the corners at `i`: the
//! discrete integrated Gaussian curvature of an interior vertex. Lowering the piecewise-linear
//! area by concentrating curvature at one vertex, which the mesh cannot resolve, is what made
//! surface diffusion's W explode on the shared meshes. So a candidate in which an interior
//! moving vertex has
//!
//! ```text
//! |δ_i| > c_i = max(|δ_i⁰| + DEFECT_SLACK, DEFECT_ALLOWANCE)   and   |δ_i| > |δ_iᵏ| + DEFECT_TOLERANCE
//! ```
//!
//! (`δ⁰` the input's, `δᵏ` the current state's) counts as an infinite energy, like an inverted
//! face ([`DefectCaps::exceeds`]). The tangential redistribution keeps the same caps move by move
//! ([`DefectCaps::admits`]), so that it never turns an admissible normal step into a rejected
//! candidate.

use quadfit_mesh::{TriMesh, Vec3};
use rayon::prelude::*;

/// Least cap on an interior vertex's `|δ|` (degrees; module docs).
pub(crate) const DEFECT_ALLOWANCE: f64 = 45.0;
/// Slack of the cap above the input's `|δ⁰|` (degrees; module docs).
pub(crate) const DEFECT_SLACK: f64 = 20.0;
/// A defect above its cap may not grow by more than this (radians; rounding of the angles).
pub(crate) const DEFECT_TOLERANCE: f64 = 1e-9;
/// How far below the limit of [`DefectCaps::exceeds`] a redistribution move must stay
/// (radians): its defects are updated incrementally, so they differ from a fresh sum by rounding.
const SWEEP_MARGIN: f64 = 1e-10;

/// The three corner angles of the triangle `p` (radians), `atan2(|u × v|, u · v)` at each corner.
pub(crate) fn corner_angles(p: [Vec3; 3]) -> [f64; 3] {
    std::array::from_fn(|k| {
        let (u, v) = (p[(k + 1) % 3] - p[k], p[(k + 2) % 3] - p[k]);
        u.cross(v).norm().atan2(u.dot(v))
    })
}

/// The corner angles of every face of `faces` at `positions` into `angles`, one face after the
/// other in `faces`' order, computed in parallel (each face by the same code, so the values do
/// not depend on the thread count).
pub(crate) fn face_corner_angles(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    angles: &mut Vec<[f64; 3]>,
) {
    angles.clear();
    angles.par_extend(
        faces
            .par_iter()
            .map(|f| corner_angles(f.map(|v| Vec3::from(positions[v as usize])))),
    );
}

/// The angle defect `2π − Σθ` of each of the `n` vertices into `defects`, from the corner
/// `angles` of `faces` (as [`face_corner_angles`] gives them), summed in face order.
pub(crate) fn defects_from_angles(
    n: usize,
    faces: &[[u32; 3]],
    angles: &[[f64; 3]],
    defects: &mut Vec<f64>,
) {
    defects.clear();
    defects.resize(n, std::f64::consts::TAU);
    for (face, a) in faces.iter().zip(angles) {
        for k in 0..3 {
            defects[face[k] as usize] -= a[k];
        }
    }
}

/// The angle defect `2π − Σθ` of every vertex of `mesh` (radians); the result does not depend
/// on the thread count.
pub(crate) fn angle_defects(mesh: &TriMesh) -> Vec<f64> {
    let (mut angles, mut defects) = (Vec::new(), Vec::new());
    face_corner_angles(mesh.positions(), mesh.faces(), &mut angles);
    defects_from_angles(mesh.vertex_count(), mesh.faces(), &angles, &mut defects);
    defects
}

/// The caps `c_i` and the current state's defects `δᵏ` (module docs).
#[derive(Debug)]
pub(crate) struct DefectCaps {
    /// The cap on every vertex's `|δ|` (radians; infinite on the boundary and for fixed vertices).
    pub caps: Vec<f64>,
    /// The angle defects of the current state (refreshed on each accepted step).
    pub current: Vec<f64>,
}

impl DefectCaps {
    /// The caps of `mesh`, the input: `max(|δ⁰| + DEFECT_SLACK, DEFECT_ALLOWANCE)` at interior
    /// vertices that move; infinite where `unconstrained` (boundary and fixed vertices).
    pub(crate) fn new(mesh: &TriMesh, unconstrained: impl Fn(usize) -> bool) -> Self {
        let current = angle_defects(mesh);
        let caps = current
            .iter()
            .enumerate()
            .map(|(i, d)| {
                if unconstrained(i) {
                    f64::INFINITY
                } else {
                    (d.abs() + DEFECT_SLACK.to_radians()).max(DEFECT_ALLOWANCE.to_radians())
                }
            })
            .collect();
        Self { caps, current }
    }

    /// Whether the defect `d` at vertex `i` breaks the cap (module docs).
    pub(crate) fn exceeds(&self, i: usize, d: f64) -> bool {
        let d = d.abs();
        d > self.caps[i] && d > self.current[i].abs() + DEFECT_TOLERANCE
    }

    /// Whether a redistribution move that changes vertex `i`'s defect from `before` to `after`
    /// keeps the caps: it may lower `|δ_i|`, or raise it up to [`SWEEP_MARGIN`] below where
    /// [`exceeds`](Self::exceeds) starts.
    pub(crate) fn admits(&self, i: usize, before: f64, after: f64) -> bool {
        let limit = self.caps[i].max(self.current[i].abs());
        after.abs() <= before.abs() || after.abs() <= limit - SWEEP_MARGIN
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadfit_mesh::shapes::icosphere;

    /// The angle defects of a closed genus-0 mesh sum to 4π (Gauss–Bonnet).
    #[test]
    fn angle_defects_sum_to_two_pi_times_the_euler_characteristic() {
        let total: f64 = angle_defects(&icosphere(2, 1.0)).iter().sum();
        assert!((total - 4.0 * std::f64::consts::PI).abs() < 1e-9, "{total}");
    }

    #[test]
    fn a_redistribution_move_stays_below_where_a_candidate_exceeds_its_cap() {
        let caps = DefectCaps {
            caps: vec![1.0, 1.0, f64::INFINITY],
            current: vec![0.5, 1.5, 3.0],
        };
        // Below the cap, and above it as far as the current state already is.
        assert!(!caps.exceeds(0, 1.0) && caps.exceeds(0, 1.0 + 1e-6));
        assert!(!caps.exceeds(1, -1.5) && caps.exceeds(1, 1.5 + 1e-6));
        assert!(!caps.exceeds(2, 6.0));
        // A move may approach that limit, not reach it, unless it lowers |δ|.
        assert!(caps.admits(0, 0.5, 1.0 - 1e-9) && !caps.admits(0, 0.5, 1.0));
        assert!(!caps.admits(1, 1.4, 1.5) && caps.admits(1, 1.7, 1.6));
        assert!(caps.admits(2, 3.0, 6.0));
        for (i, before, after) in [(0, 0.5, 0.99), (1, -1.0, -1.49), (1, 1.7, 1.6)] {
            assert!(caps.admits(i, before, after));
            assert!(!caps.exceeds(i, after) || after.abs() <= before.abs());
        }
    }
}
