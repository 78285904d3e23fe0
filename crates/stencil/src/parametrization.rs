//! Local parametrization of the stencil points (Algorithm 3.1, step 1).

use quadfit_mesh::Vec3;

/// How the stencil points are mapped to parameters `q_k ∈ R²` (`q_0 = 0` for the centre).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Parametrization {
    /// Algorithm 3.1: `q_k = |x_{i_k} − x_i| (cos θ_k, sin θ_k)` with `θ_1 = 0`,
    /// `θ_k = β_1 + … + β_{k−1}`, `β_k = 2π α_k / Σ_j α_j` for a closed fan and `β_k = α_k`
    /// (no normalization) for an open boundary fan, where `α_k` is the angle at `x_i` between the
    /// edges to `x_{i_k}` and `x_{i_{k+1}}`.
    NormalizedAngles,
    /// Orthogonal projection onto the tangent plane of a normal estimate:
    /// `q = ((y − x_i)·t₁, (y − x_i)·t₂)`, `t₁` along the projected first edge, `t₂ = n × t₁`.
    /// Used by the adaptive scheme for extended (2-ring) neighbourhoods.
    TangentProjection,
}

/// Points closer to the centre than this fraction of `h` count as coincident with it: they get
/// `q = 0` and do not take part in the angle sums.
pub(crate) const COINCIDENT_RELATIVE: f64 = 1e-12;

/// Angle between two vectors in `[0, π]`, `atan2(|a × b|, a · b)` (accurate for small angles).
fn angle_between(a: Vec3, b: Vec3) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// Algorithm 3.1 step 1 for the one-ring `ring` (ordered, see `quadfit_mesh::OneRing`) around
/// `center`; appends `q_1 … q_n` to `out` (the caller has pushed `q_0`). Returns the number of
/// ring points that are not coincident with the centre. Allocates nothing beyond `out`, which
/// holds `[r_k, α_k]` between the two sweeps.
pub(crate) fn normalized_angle_params(
    center: [f64; 3],
    ring: &[[f64; 3]],
    closed: bool,
    h: f64,
    out: &mut Vec<[f64; 2]>,
) -> usize {
    let c = Vec3::from(center);
    let d = |k: usize| Vec3::from(ring[k]) - c;
    let start = out.len();
    out.resize(start + ring.len(), [0.0, 0.0]);
    // First sweep: out[start + k] = [r_k, α_k] for usable k (α between k and the next usable
    // neighbour, cyclically for a closed fan), [0, 0] for coincident ones; m usable in all.
    let usable = |k: usize| d(k).norm() > COINCIDENT_RELATIVE * h;
    let first = (0..ring.len()).find(|&k| usable(k));
    let mut m = 0;
    let mut total = 0.0;
    let mut previous: Option<usize> = None;
    for k in (0..ring.len()).filter(|&k| usable(k)) {
        m += 1;
        out[start + k] = [d(k).norm(), f64::NAN];
        if let Some(p) = previous {
            let a = angle_between(d(p), d(k));
            out[start + p][1] = a;
            total += a;
        }
        previous = Some(k);
    }
    if let (true, Some(last), Some(first)) = (closed, previous, first) {
        if m > 0 {
            let a = angle_between(d(last), d(first));
            out[start + last][1] = a;
            total += a;
        }
    }
    let scale = if closed && total > 0.0 {
        std::f64::consts::TAU / total
    } else {
        1.0
    };
    // Second sweep: q_k = r_k (cos θ_k, sin θ_k), θ advancing by the normalized angles.
    let mut theta = 0.0f64;
    for q in &mut out[start..] {
        let [r, alpha] = *q;
        if r == 0.0 && alpha == 0.0 {
            continue; // coincident with the centre: q = 0
        }
        *q = [r * theta.cos(), r * theta.sin()];
        if !alpha.is_nan() {
            theta += scale * alpha;
        }
    }
    m
}

/// Tangent-plane projection parameters of `points` around `center` for unit normal `n`, with
/// `t₁` the projection of `first − center` (or any tangent if that vanishes); appends to `out`.
pub(crate) fn tangent_projection_params(
    center: [f64; 3],
    n: Vec3,
    first: [f64; 3],
    points: &[[f64; 3]],
    out: &mut Vec<[f64; 2]>,
) {
    let c = Vec3::from(center);
    let e = Vec3::from(first) - c;
    let t1 = (e - n * e.dot(n))
        .normalized()
        .unwrap_or_else(|| any_tangent(n));
    let t2 = n.cross(t1);
    out.extend(points.iter().map(|&p| {
        let d = Vec3::from(p) - c;
        [d.dot(t1), d.dot(t2)]
    }));
}

/// Maps the parameters by `L = Σ^{-1/2}` (`Σ = Σ_k q_k q_kᵀ`, their second-moment matrix), in
/// place, and returns `1/max_k |L q_k|`. By Lemma 4.1 the fitted surface does not depend on such a
/// linear change of parameters, so the condition of the whitened normal matrix measures how close
/// the node set is to a degenerate (conic) one, not how anisotropic it is. Returns `1/h` of the
/// unchanged parameters when `Σ` is singular (the fit is then rank deficient anyway).
pub(crate) fn whiten(params: &mut [[f64; 2]]) -> f64 {
    let (mut a, mut b, mut c) = (0.0, 0.0, 0.0);
    for q in params.iter() {
        a += q[0] * q[0];
        b += q[0] * q[1];
        c += q[1] * q[1];
    }
    // Eigen-decomposition of [[a, b], [b, c]].
    let mean = 0.5 * (a + c);
    let diff = (0.25 * (a - c) * (a - c) + b * b).sqrt();
    let (l1, l2) = (mean + diff, mean - diff);
    let max_norm = |p: &[[f64; 2]]| p.iter().map(|q| q[0].hypot(q[1])).fold(0.0, f64::max);
    if l2.is_nan() || l2 <= 1e-300 * l1.max(1e-300) {
        return 1.0 / max_norm(params).max(f64::MIN_POSITIVE);
    }
    let theta = 0.5 * (2.0 * b).atan2(a - c);
    let (cs, sn) = (theta.cos(), theta.sin());
    let (s1, s2) = (1.0 / l1.sqrt(), 1.0 / l2.sqrt());
    for q in params.iter_mut() {
        let (x, y) = (cs * q[0] + sn * q[1], -sn * q[0] + cs * q[1]);
        *q = [s1 * x, s2 * y];
    }
    1.0 / max_norm(params).max(f64::MIN_POSITIVE)
}

/// A unit vector orthogonal to the unit vector `n`.
fn any_tangent(n: Vec3) -> Vec3 {
    let axis = if n.0[0].abs() < 0.9 {
        Vec3([1.0, 0.0, 0.0])
    } else {
        Vec3([0.0, 1.0, 0.0])
    };
    (axis - n * axis.dot(n))
        .normalized()
        .unwrap_or(Vec3([0.0, 0.0, 1.0]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planar_regular_hexagon_keeps_its_angles() {
        let ring: Vec<[f64; 3]> = (0..6)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / 6.0;
                [2.0 * t.cos(), 2.0 * t.sin(), 0.0]
            })
            .collect();
        let mut q = vec![[0.0, 0.0]];
        assert_eq!(
            normalized_angle_params([0.0; 3], &ring, true, 2.0, &mut q),
            6
        );
        for (k, p) in ring.iter().enumerate() {
            assert!((q[k + 1][0] - p[0]).abs() < 1e-14 && (q[k + 1][1] - p[1]).abs() < 1e-14);
        }
    }

    #[test]
    fn closed_fan_angles_are_normalized_to_a_full_turn() {
        // A cone-like ring: angles sum to less than 2π but are stretched to 2π.
        let ring: Vec<[f64; 3]> = (0..5)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / 5.0;
                [t.cos(), t.sin(), 1.0]
            })
            .collect();
        let mut q = vec![[0.0, 0.0]];
        normalized_angle_params([0.0; 3], &ring, true, 2f64.sqrt(), &mut q);
        let step = q[2][1].atan2(q[2][0]);
        assert!((step - std::f64::consts::TAU / 5.0).abs() < 1e-14);
        assert!((q[1][0] - 2f64.sqrt()).abs() < 1e-14);
    }

    #[test]
    fn open_fan_is_not_normalized() {
        let ring = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]];
        let mut q = vec![[0.0, 0.0]];
        normalized_angle_params([0.0; 3], &ring, false, 1.0, &mut q);
        assert!((q[3][0] + 1.0).abs() < 1e-15 && q[3][1].abs() < 1e-15);
    }

    #[test]
    fn coincident_neighbour_gets_the_centre_parameter() {
        let ring = [
            [1.0, 0.0, 0.0],
            [0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [-1.0, -1.0, 0.0],
        ];
        let mut q = vec![[0.0, 0.0]];
        let usable = normalized_angle_params([0.0; 3], &ring, true, 1.0, &mut q);
        assert_eq!(usable, 3);
        assert_eq!(q[2], [0.0, 0.0]);
        assert!(q.iter().flatten().all(|c| c.is_finite()));
    }
}
