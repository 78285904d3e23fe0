//! Curvature energies `E = Σ_i A_i f(H_i, K_i)` (`docs/design.md`, "Energies").
//!
//! `A_i` are the barycentric vertex areas ([`crate::observe::barycentric_areas`]) and `H_i`,
//! `K_i` the fitted curvatures (3.7). The L² gradient flow of `∫ f(H, K) dA` moves the surface
//! with normal velocity `V = −δE/δV` where (`docs/design.md` §4.2, with `x_t = V n`, outward `n`)
//!
//! ```text
//! δE/δV = ½ Δf_H + □f_K + f_H (2H² − K) + 2HK f_K − 2H f,
//! ```
//!
//! so `f = H²` gives Willmore flow `V = −[ΔH + 2H(H² − K)]`, `f = (H − C)²` the Helfrich flow
//! with spontaneous curvature `C`, and `f = k1² + k2² = 4H² − 2K` the total-curvature flow,
//! which on a closed surface is Willmore flow at four times the speed (`∫K dA` is topological).
//! The flows step the discrete `E` itself ([`crate::minimizing`]), never the PDE's right-hand
//! side: the derivatives below are what its exact gradient and Gauss–Newton model need.

/// A curvature energy density `f(H, K)` with the derivatives a Gauss–Newton step needs.
pub trait Energy: Send + Sync + std::fmt::Debug {
    /// `f(H, K)`.
    fn density(&self, h: f64, k: f64) -> f64;
    /// `(∂f/∂H, ∂f/∂K)`.
    fn gradient(&self, h: f64, k: f64) -> [f64; 2];
    /// `[[f_HH, f_HK], [f_HK, f_KK]]` as `[f_HH, f_HK, f_KK]`; the Gauss–Newton model keeps its
    /// positive semi-definite part.
    fn hessian(&self, h: f64, k: f64) -> [f64; 3];
    /// A short name (`willmore`, …).
    fn name(&self) -> &'static str;
}

/// Willmore energy `f = H²` (`W = ∫H² dA`, `4π` for every round sphere).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Willmore;

impl Energy for Willmore {
    fn density(&self, h: f64, _k: f64) -> f64 {
        h * h
    }
    fn gradient(&self, h: f64, _k: f64) -> [f64; 2] {
        [2.0 * h, 0.0]
    }
    fn hessian(&self, _h: f64, _k: f64) -> [f64; 3] {
        [2.0, 0.0, 0.0]
    }
    fn name(&self) -> &'static str {
        "willmore"
    }
}

/// Helfrich bending energy with spontaneous curvature `C`: `f = (H − C)²`. With the outward
/// normal a sphere of radius `r` has `H = −1/r`, so `C = −1/r₀` makes the sphere of radius `r₀`
/// a minimiser (energy 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Helfrich {
    /// Spontaneous curvature `C`.
    pub spontaneous_curvature: f64,
}

impl Energy for Helfrich {
    fn density(&self, h: f64, _k: f64) -> f64 {
        let d = h - self.spontaneous_curvature;
        d * d
    }
    fn gradient(&self, h: f64, _k: f64) -> [f64; 2] {
        [2.0 * (h - self.spontaneous_curvature), 0.0]
    }
    fn hessian(&self, _h: f64, _k: f64) -> [f64; 3] {
        [2.0, 0.0, 0.0]
    }
    fn name(&self) -> &'static str {
        "helfrich"
    }
}

/// Total curvature `f = k1² + k2² = 4H² − 2K`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TotalCurvature;

impl Energy for TotalCurvature {
    fn density(&self, h: f64, k: f64) -> f64 {
        4.0 * h * h - 2.0 * k
    }
    fn gradient(&self, h: f64, _k: f64) -> [f64; 2] {
        [8.0 * h, -2.0]
    }
    fn hessian(&self, _h: f64, _k: f64) -> [f64; 3] {
        [8.0, 0.0, 0.0]
    }
    fn name(&self) -> &'static str {
        "total-curvature"
    }
}

/// The positive semi-definite part of the symmetric 2×2 matrix `[[a, b], [b, c]]`.
pub(crate) fn psd_part([a, b, c]: [f64; 3]) -> [f64; 3] {
    let mean = 0.5 * (a + c);
    let radius = (0.25 * (a - c) * (a - c) + b * b).sqrt();
    let (l1, l2) = (mean + radius, mean - radius);
    if l2 >= 0.0 {
        return [a, b, c];
    }
    if l1 <= 0.0 {
        return [0.0; 3];
    }
    // Keep l1 with its unit eigenvector e: l1 e eᵀ.
    let e = if b != 0.0 {
        [l1 - c, b]
    } else if a >= c {
        [1.0, 0.0]
    } else {
        [0.0, 1.0]
    };
    let n2 = e[0] * e[0] + e[1] * e[1];
    [
        l1 * e[0] * e[0] / n2,
        l1 * e[0] * e[1] / n2,
        l1 * e[1] * e[1] / n2,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_central_differences() {
        let energies: [&dyn Energy; 3] = [
            &Willmore,
            &Helfrich {
                spontaneous_curvature: -0.7,
            },
            &TotalCurvature,
        ];
        let (h, k, e) = (0.3, -0.2, 1e-6);
        for f in energies {
            let [fh, fk] = f.gradient(h, k);
            let dh = (f.density(h + e, k) - f.density(h - e, k)) / (2.0 * e);
            let dk = (f.density(h, k + e) - f.density(h, k - e)) / (2.0 * e);
            assert!(
                (fh - dh).abs() < 1e-8 && (fk - dk).abs() < 1e-8,
                "{}",
                f.name()
            );
            let [fhh, fhk, fkk] = f.hessian(h, k);
            let dhh = (f.gradient(h + e, k)[0] - f.gradient(h - e, k)[0]) / (2.0 * e);
            let dkk = (f.gradient(h, k + e)[1] - f.gradient(h, k - e)[1]) / (2.0 * e);
            let dhk = (f.gradient(h, k + e)[0] - f.gradient(h, k - e)[0]) / (2.0 * e);
            assert!((fhh - dhh).abs() < 1e-6 && (fkk - dkk).abs() < 1e-6);
            assert!((fhk - dhk).abs() < 1e-6);
        }
    }

    #[test]
    fn psd_part_keeps_psd_matrices_and_clips_indefinite_ones() {
        assert_eq!(psd_part([2.0, 0.5, 1.0]), [2.0, 0.5, 1.0]);
        assert_eq!(psd_part([-1.0, 0.0, -2.0]), [0.0; 3]);
        let [a, b, c] = psd_part([1.0, 2.0, 1.0]); // eigenvalues 3, −1
        assert!((a - 1.5).abs() < 1e-12 && (b - 1.5).abs() < 1e-12 && (c - 1.5).abs() < 1e-12);
    }
}
