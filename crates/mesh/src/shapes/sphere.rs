//! The round sphere.

use super::shape_operator::tangent_frame;
use super::Surface;
use crate::Vec3;

/// The sphere `|x − center| = radius`.
///
/// * projection (closest point): `center + r (p − center)/|p − center|`
///   (the centre itself goes to the north pole `center + r e_z`);
/// * outward normal `n = (p − center)/r`;
/// * every point is umbilic: `k1 = k2 = −1/r`, `H = −1/r`, `K = 1/r²`
///   (`b_ij = <n, x_ij> = −g_ij / r`); principal directions are an arbitrary orthonormal
///   tangent frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Centre.
    pub center: [f64; 3],
    /// Radius `r > 0`.
    pub radius: f64,
}

impl Sphere {
    /// Unit direction from the centre to `p` (`e_z` for the centre itself).
    fn direction(&self, p: [f64; 3]) -> Vec3 {
        (Vec3(p) - Vec3(self.center))
            .normalized()
            .unwrap_or(Vec3([0.0, 0.0, 1.0]))
    }
}

impl Surface for Sphere {
    fn project(&self, p: [f64; 3]) -> [f64; 3] {
        (Vec3(self.center) + self.direction(p) * self.radius).into()
    }

    fn normal(&self, p: [f64; 3]) -> [f64; 3] {
        self.direction(p).into()
    }

    fn mean_curvature(&self, _p: [f64; 3]) -> f64 {
        -1.0 / self.radius
    }

    fn gaussian_curvature(&self, _p: [f64; 3]) -> f64 {
        1.0 / (self.radius * self.radius)
    }

    fn principal_curvatures(&self, _p: [f64; 3]) -> (f64, f64) {
        (-1.0 / self.radius, -1.0 / self.radius)
    }

    fn principal_directions(&self, p: [f64; 3]) -> ([f64; 3], [f64; 3]) {
        let (e1, e2) = tangent_frame(self.direction(p));
        (e1.into(), e2.into())
    }

    fn name(&self) -> &str {
        "sphere"
    }
}
