//! Options of the fit: neighbourhood scheme and numerical thresholds.

/// Which points enter each vertex's quadratic fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scheme {
    /// Exactly the paper: the one-ring with the normalized-angle parametrization of
    /// Algorithm 3.1; where valence < 5 (fewer than six points) or the fit is rank deficient, the
    /// minimum-norm least-squares solution of Remark 3.1.
    Paper,
    /// The paper's one-ring fit wherever it is well posed; where the vertex has fewer than five
    /// usable neighbours or the scaled normal matrix is rank deficient or ill-conditioned
    /// ([`FitOptions::max_condition`]), the 2-ring is added and all points
    /// are parametrized by orthogonal projection onto the tangent plane of the area-weighted
    /// face normal ([`crate::Parametrization::TangentProjection`]).
    ///
    /// The default: on valence-irregular meshes (valences 3–9+) the paper scheme's H and K errors
    /// stall (its valence-3/4 fits are underdetermined), while this one converges; on regular
    /// meshes the two are identical vertex for vertex. Measurements: `cargo run --release
    /// --example convergence`.
    #[default]
    Adaptive,
}

/// Numerical options of the fit. Use [`FitOptions::paper`] or [`FitOptions::default`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// Neighbourhood scheme.
    pub scheme: Scheme,
    /// Singular values of the *scaled* normal matrix `AᵀA` below this are dropped in the
    /// pseudo-inverse (Remark 3.1: `1e-8`).
    pub singular_threshold: f64,
    /// The fast path (Cholesky of the scaled normal matrix) is used only when the 1-norm condition
    /// estimate `‖M‖₁‖M⁻¹‖₁` is below this; otherwise the SVD path decides. Rounding in the fast
    /// path is then below about `1e-16 · max_cholesky_condition` relative.
    pub max_cholesky_condition: f64,
    /// [`Scheme::Adaptive`] extends the neighbourhood when the condition estimate of the
    /// one-ring's *whitened* normal matrix exceeds this (or the fit is rank deficient). Whitening
    /// (`q ↦ Σ^{-1/2} q`, which leaves the fitted surface unchanged by Lemma 4.1) makes the test
    /// blind to mere anisotropy: regular grids keep their one-ring fits. Default `1e3`: on
    /// jittered spheres, ellipsoids and tori (icosphere levels 3–7, tori 32×16–512×256) it raises
    /// the max-error orders of Δf, □f, H and K from 0.68–0.87 (threshold `1e4`, almost no vertex
    /// extended) to 0.89–0.95, extending 13–17% of the vertices.
    pub max_condition: f64,
    /// Always use the SVD path (for testing the fast path against it).
    pub force_svd: bool,
}

impl FitOptions {
    /// The paper's scheme with its thresholds.
    pub fn paper() -> Self {
        Self {
            scheme: Scheme::Paper,
            ..Self::default()
        }
    }

    /// The adaptive scheme (the default).
    pub fn adaptive() -> Self {
        Self::default()
    }

    /// The same options with another scheme.
    pub fn with_scheme(self, scheme: Scheme) -> Self {
        Self { scheme, ..self }
    }
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            scheme: Scheme::Adaptive,
            singular_threshold: 1e-8,
            max_cholesky_condition: 1e6,
            max_condition: 1e3,
            force_svd: false,
        }
    }
}
