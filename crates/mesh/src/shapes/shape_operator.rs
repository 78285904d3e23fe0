//! Tangent frames and the eigen-decomposition of a 2×2 shape operator, shared by the surfaces.

use crate::Vec3;

/// Principal curvatures `k1 ≥ k2` with unit directions `d1`, `d2 = n × d1`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Principal {
    pub k1: f64,
    pub k2: f64,
    pub d1: Vec3,
    pub d2: Vec3,
}

/// A right-handed orthonormal tangent frame `(e1, e2)` at unit normal `n`, `e1 × e2 = n`.
///
/// `e1` is the coordinate axis least aligned with `n`, made orthogonal to `n`
/// (`a − (a·n) n`, normalized); `e2 = n × e1`. Deterministic and continuous away from the
/// switch between axes.
pub(crate) fn tangent_frame(n: Vec3) -> (Vec3, Vec3) {
    let [x, y, z] = n.0.map(f64::abs);
    let axis = if x <= y && x <= z {
        Vec3([1.0, 0.0, 0.0])
    } else if y <= z {
        Vec3([0.0, 1.0, 0.0])
    } else {
        Vec3([0.0, 0.0, 1.0])
    };
    let e1 = (axis - n * axis.dot(n))
        .normalized()
        .expect("the least aligned axis is never parallel to a unit normal");
    (e1, n.cross(e1))
}

/// Eigen-decomposition of the symmetric shape operator `S = [[s11, s12], [s12, s22]]` written in
/// the orthonormal tangent frame `(e1, e2)` of normal `n`.
///
/// `k1,2 = (s11 + s22)/2 ± sqrt(((s11 − s22)/2)² + s12²)`; the `k1` eigenvector is at angle
/// `φ = ½ atan2(2 s12, s11 − s22)` from `e1`, i.e. `d1 = cos φ e1 + sin φ e2`, and `d2 = n × d1`.
pub(crate) fn principal_from_shape_operator(n: Vec3, e1: Vec3, e2: Vec3, s: [f64; 3]) -> Principal {
    let [s11, s12, s22] = s;
    let mean = 0.5 * (s11 + s22);
    let half_gap = (0.25 * (s11 - s22).powi(2) + s12 * s12).sqrt();
    let phi = 0.5 * (2.0 * s12).atan2(s11 - s22);
    let d1 = e1 * phi.cos() + e2 * phi.sin();
    Principal {
        k1: mean + half_gap,
        k2: mean - half_gap,
        d1,
        d2: n.cross(d1),
    }
}

/// Principal curvatures of the level set `F = const` whose outward normal is `∇F/|∇F|`.
///
/// Differentiating `F(x(s)) = const` twice along a unit-speed surface curve gives
/// `∇F·x'' + x'ᵀ (∇²F) x' = 0`, so the second fundamental form is
/// `b(t, t) = <n, x''> = −tᵀ (∇²F) t / |∇F|`, i.e. `S_ij = −e_iᵀ (∇²F) e_j / |∇F|` in an
/// orthonormal tangent frame `(e1, e2)`.
pub(crate) fn implicit_principal(gradient: Vec3, hessian: [[f64; 3]; 3]) -> Principal {
    let length = gradient.norm();
    let n = gradient * (1.0 / length);
    let (e1, e2) = tangent_frame(n);
    let form = |a: Vec3, b: Vec3| -> f64 {
        let hb = Vec3(hessian.map(|row| Vec3(row).dot(b)));
        -a.dot(hb) / length
    };
    principal_from_shape_operator(n, e1, e2, [form(e1, e1), form(e1, e2), form(e2, e2)])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tangent_frame_is_right_handed_and_orthonormal() {
        for n in [[0.0, 0.0, 1.0], [0.6, 0.0, -0.8], [0.48, 0.6, 0.64]] {
            let n = Vec3(n);
            let (e1, e2) = tangent_frame(n);
            assert!(e1.dot(n).abs() < 1e-15 && e2.dot(n).abs() < 1e-15);
            assert!((e1.norm() - 1.0).abs() < 1e-15 && (e2.norm() - 1.0).abs() < 1e-15);
            assert!((e1.cross(e2) - n).norm() < 1e-15);
        }
    }

    #[test]
    fn eigenvectors_of_a_rotated_diagonal_operator() {
        let (c, s) = (0.3f64.cos(), 0.3f64.sin());
        // S = R diag(2, -1) Rᵀ with R the rotation by 0.3.
        let s11 = 2.0 * c * c - s * s;
        let s12 = 3.0 * c * s;
        let s22 = 2.0 * s * s - c * c;
        let n = Vec3([0.0, 0.0, 1.0]);
        let p = principal_from_shape_operator(
            n,
            Vec3([1.0, 0.0, 0.0]),
            Vec3([0.0, 1.0, 0.0]),
            [s11, s12, s22],
        );
        assert!((p.k1 - 2.0).abs() < 1e-14 && (p.k2 + 1.0).abs() < 1e-14);
        assert!((p.d1 - Vec3([c, s, 0.0])).norm() < 1e-14);
        assert!((p.d2 - Vec3([-s, c, 0.0])).norm() < 1e-14);
    }
}
