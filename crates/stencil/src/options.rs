//! Options of the fit: neighbourhood scheme and numerical thresholds.

/// Which points enter each vertex's fit, and which fit (quadratic or cubic).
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
    /// The library default ([`FitOptions::default`], and that of `quadfit assemble` and of
    /// `quadfit fair`'s mcf and surface diffusion; `quadfit curvature` defaults to
    /// [`Scheme::Corrected`], the curvature-energy flows to [`Scheme::Cubic`]): on
    /// valence-irregular meshes (valences 3–9+) the paper scheme's H and K errors stall (its
    /// valence-3/4 fits are underdetermined), while this one converges; on regular meshes the
    /// two are identical vertex for vertex. Measurements: `cargo run --release --example
    /// convergence`.
    #[default]
    Adaptive,
    /// A weighted least-squares **cubic** fit of a larger neighbourhood, exact for cubic height
    /// functions, so `H` and `K` converge at order 2 on any mesh (jittered, valence-irregular),
    /// where the quadratic schemes give order 1 (see `crate::cubic` for the formulas):
    ///
    /// * neighbourhood: the 2-ring (centre, one-ring, 2-ring in traversal order: about 19 points
    ///   on valence-6 meshes); grown to the 3-ring where fewer than
    ///   [`FitOptions::cubic_min_points`] points have positive weight or the equilibrated normal
    ///   matrix is rank deficient or has condition above [`FitOptions::cubic_max_condition`];
    ///   where the 3-ring fails too, the unweighted quadratic fit of [`Scheme::Adaptive`]'s
    ///   extended neighbourhoods on the same points;
    /// * frame: tangent-plane projection about the area-weighted fan normal `n_0`;
    /// * basis `[u, v, u²/2, uv, v²/2, u³/6, u²v/2, uv²/2, v³/6]` (centre interpolated);
    /// * row weights `1/√(d² + ε)`, `ε = 0.01 · mean d²`, zero for points whose area-weighted
    ///   vertex normal has `n_j · n_0 ≤ 0` (Jiao–Zha 2008);
    /// * boundary vertices (open fans) get exactly the [`Scheme::Adaptive`] fit.
    ///
    /// The operators ∇, ◇, Δ, □ are built from the one fitted surface as in the paper, so
    /// `Δx = 2Hn`, `□x = 2Kn`, `∇x = I − nnᵀ` and zero row sums hold exactly. The curvature
    /// Jacobian of the energy-step curvature flows differentiates this fit too (not with
    /// [`FitOptions::cubic_refit`]: [`FitOptions::has_curvature_jacobian`]).
    Cubic,
    /// The one-ring quadratic fit of [`Scheme::Paper`], corrected for the surface's cubic terms
    /// by the cubic fit of [`Scheme::Cubic`] (same neighbourhoods, frame and weights; formulas in
    /// `crate::corrected`): the one-ring fits the residual heights after the 2-ring's fitted
    /// cubic part. Exact for cubic height functions, so `H` and `K` converge at order 2 on any
    /// mesh like the cubic scheme, with the one-ring's smaller error constant on regular
    /// meshes. Where the one-ring is too small or ill-conditioned for a quadratic fit (the
    /// adaptive scheme's extension test), the plain cubic fit; boundary vertices get the
    /// [`Scheme::Adaptive`] fit. The stencil is the cubic scheme's. The consistency identities
    /// hold exactly.
    Corrected,
}

impl Scheme {
    /// Whether the scheme fits cubics on closed fans ([`Scheme::Cubic`], [`Scheme::Corrected`]):
    /// their stencils are the 2-ring (3-ring where needed) with the backfacing cull.
    pub fn fits_cubics(&self) -> bool {
        matches!(self, Scheme::Cubic | Scheme::Corrected)
    }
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
    /// [`Scheme::Cubic`]: the least number of stencil points (centre excluded) with positive
    /// row weight for a cubic fit of the 2-ring; below it the 3-ring is used. Default `12`
    /// (9 unknowns; valence-3 vertices of random meshes have about 9 points in their 2-ring).
    pub cubic_min_points: usize,
    /// [`Scheme::Cubic`]: largest 1-norm condition estimate of the Jacobi-equilibrated
    /// 9×9 normal matrix for which a neighbourhood counts as well posed (otherwise it grows to
    /// the 3-ring, then falls back to the quadratic). Default `1e4`, well below
    /// [`FitOptions::max_cholesky_condition`], so planned cubic fits take the Cholesky path.
    pub cubic_max_condition: f64,
    /// [`Scheme::Cubic`]: fit a second time in the frame of the first fit's normal. Off by
    /// default: it adds 20–30% to the mesh pass and leaves the H RMS error on the jittered
    /// torus and ellipsoid unchanged to three digits (see `docs/design.md` §3.2).
    pub cubic_refit: bool,
    /// [`Scheme::Corrected`]: largest 1-norm condition estimate of the one-ring's scaled
    /// normal matrix (module `crate::fit`) for which the one-ring carries the quadratic part;
    /// above it, or when that matrix is rank deficient, the vertex gets the plain cubic fit.
    /// Default `1e6`, [`FitOptions::max_cholesky_condition`]'s: every accepted one-ring takes the
    /// Cholesky path. A test of the *whitened* matrix like the adaptive scheme's was measured
    /// on the 164k benchmark meshes and left out: at the adaptive scheme's `1e3` it sent 13% of
    /// the jittered and 62% of the random-sphere vertices to the plain cubic fit, with
    /// 1.1–1.7× larger H RMS errors there; at `1e4`–`1e7`, or left out, the errors agreed to
    /// three digits.
    pub corrected_max_condition: f64,
    /// [`Scheme::Cubic`] and [`Scheme::Corrected`]: hold the backfacing cull at the mesh pass
    /// that planned the stencils. [`crate::MeshStencils::refresh`] and the curvature Jacobian
    /// then keep every point the plan kept and drop every point it dropped, instead of
    /// re-deciding `n_k · n_0 > 0` on the moved mesh, so the fitted curvatures are smooth
    /// functions of the positions for as long as the stencils are refreshed (a point whose
    /// normal turns through the tangent plane otherwise drops out of the fit and the curvature
    /// jumps). Off by default; the curvature-energy flows turn it on (`docs/design.md` 4.1).
    pub hold_cull: bool,
}

impl FitOptions {
    /// Whether [`crate::MeshStencils::curvature_jacobian`] supports stencils fitted with these
    /// options: every scheme, except the cubic fits ([`Scheme::Cubic`], [`Scheme::Corrected`])
    /// with [`FitOptions::cubic_refit`] on.
    pub fn has_curvature_jacobian(&self) -> bool {
        !(self.scheme.fits_cubics() && self.cubic_refit)
    }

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

    /// The cubic scheme ([`Scheme::Cubic`]) with the default thresholds.
    pub fn cubic() -> Self {
        Self::default().with_scheme(Scheme::Cubic)
    }

    /// The corrected scheme ([`Scheme::Corrected`]) with the default thresholds.
    pub fn corrected() -> Self {
        Self::default().with_scheme(Scheme::Corrected)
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
            cubic_min_points: 12,
            cubic_max_condition: 1e4,
            cubic_refit: false,
            hold_cull: false,
            corrected_max_condition: 1e6,
        }
    }
}
