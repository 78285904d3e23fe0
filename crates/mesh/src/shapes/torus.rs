//! The torus of revolution around the z axis.

use super::Surface;
use crate::Vec3;

/// The torus `x(u, v) = ((R + r cos v) cos u, (R + r cos v) sin u, r sin v)`, `R > r > 0`.
///
/// * projection (closest point): with the ring point `c = R (x, y, 0)/sqrt(x² + y²)`,
///   `c + r (p − c)/|p − c|` (points on the z axis use the ring point `(R, 0, 0)`);
/// * outward normal `n = (p − c)/r = (cos v cos u, cos v sin u, sin v)`;
/// * with `cos v = n · (cos u, sin u, 0)`:
///   `k1 = −cos v/(R + r cos v)` along the parallel `(−sin u, cos u, 0)`,
///   `k2 = −1/r` along the meridian, `d2 = n × d1`,
///   `H = −(R + 2r cos v) / (2r (R + r cos v))`, `K = cos v / (r (R + r cos v))`;
///   `K < 0` on the inner half (`cos v < 0`), `K = 0` on the top and bottom circles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Torus {
    /// Major radius `R` (distance from the z axis to the tube centre).
    pub major: f64,
    /// Minor radius `r < R` (tube radius).
    pub minor: f64,
}

impl Torus {
    /// Unit vector `(cos u, sin u, 0)` from the z axis towards `p` (`e_x` on the axis).
    fn radial(&self, p: [f64; 3]) -> Vec3 {
        Vec3([p[0], p[1], 0.0])
            .normalized()
            .unwrap_or(Vec3([1.0, 0.0, 0.0]))
    }

    /// Outward unit normal `(p − c)/|p − c|` (the radial direction at the ring itself).
    fn unit_normal(&self, p: [f64; 3]) -> Vec3 {
        let radial = self.radial(p);
        (Vec3(p) - radial * self.major)
            .normalized()
            .unwrap_or(radial)
    }

    /// `cos v = n · (cos u, sin u, 0)`.
    fn cos_v(&self, p: [f64; 3]) -> f64 {
        self.unit_normal(p).dot(self.radial(p))
    }

    /// Distance `R + r cos v` from the z axis.
    fn axis_distance(&self, p: [f64; 3]) -> f64 {
        self.major + self.minor * self.cos_v(p)
    }
}

impl Surface for Torus {
    fn project(&self, p: [f64; 3]) -> [f64; 3] {
        let ring = self.radial(p) * self.major;
        (ring + self.unit_normal(p) * self.minor).into()
    }

    fn normal(&self, p: [f64; 3]) -> [f64; 3] {
        self.unit_normal(p).into()
    }

    fn mean_curvature(&self, p: [f64; 3]) -> f64 {
        let cos_v = self.cos_v(p);
        -(self.major + 2.0 * self.minor * cos_v)
            / (2.0 * self.minor * (self.major + self.minor * cos_v))
    }

    fn gaussian_curvature(&self, p: [f64; 3]) -> f64 {
        self.cos_v(p) / (self.minor * self.axis_distance(p))
    }

    fn principal_curvatures(&self, p: [f64; 3]) -> (f64, f64) {
        (-self.cos_v(p) / self.axis_distance(p), -1.0 / self.minor)
    }

    fn principal_directions(&self, p: [f64; 3]) -> ([f64; 3], [f64; 3]) {
        let [x, y, _] = self.radial(p).0;
        let d1 = Vec3([-y, x, 0.0]);
        (d1.into(), self.unit_normal(p).cross(d1).into())
    }

    fn name(&self) -> &str {
        "torus"
    }
}
