//! The cotangent preconditioner of the curvature energies' model solves (`docs/design.md` 4.7,
//! *Cotangent preconditioner*).
//!
//! The model of a curvature energy step is `S = diag(A)/τ + B` with `B = Σ_i J_iᵀ W_i J_i`
//! ([`crate::gram`]) plus the roughness penalty's blocks. The cubic fit's `J_i` reach over the
//! 2-ring, so `S` has the 4-ring pattern, and its Cholesky factor is most of the step's memory
//! (8.8 GB at 655k vertices). With `∂H/∂s ≈ ½Δ = ½ A⁻¹L` (the cotangent Laplacian `L`, `A` the
//! barycentric areas), `J_HᵀW_HH J_H ≈ ¼ Lᵀ A⁻¹ W_HH A⁻¹ L`, so
//!
//! ```text
//! P = diag(A)/τ + L diag(w) L,      w_k = W_HH,k / (4 A_k²),   W_HH,k = A_k (f_HH)₊,k
//! ```
//!
//! is SPD on any mesh with positive areas (`L` symmetric), has the 2-ring pattern, and agrees
//! with `S` in its leading bi-Laplacian part (Willmore: `w = 1/(2A)`). Rows of held vertices are
//! identity rows, as in `S`. PCG on `S` preconditioned by `P`'s factor
//! ([`crate::model_solver::ModelSolver::solve_preconditioned_from`]) took 10 iterations on
//! icospheres of 40k and 164k vertices (τ = 1e-3), 49 and 56 on valence-irregular spheres of
//! 40k and 164k, 21–131 on four shared meshes (τ̂ = 1e-7); `P` built from the paper fit's
//! `B` (also 2-ring) took 10 on icospheres but 373 and over 2000 on the irregular ones.

use crate::minimizing::add_metric_to_values;
use crate::product::SquarePattern;
use quadfit_assembly::cotan::CotanLaplacian;
use quadfit_assembly::CsrMatrix;
use quadfit_mesh::TriMesh;

/// `P` (module docs, `N×N`, both triangles) at `mesh` for the vertex areas `areas` (`N`), the
/// Gauss–Newton weights `weights[k] = [W_HH, W_HK, W_KK]_k` (`N`; only `W_HH` enters, clamped
/// at 0), the step `tau` and the held vertices `held` (`N`). Built when a factorization needs it
/// and given to it ([`crate::model_solver::ModelSolver::solve_preconditioned_from`]), which drops
/// it before the numeric factorization: PCG uses `P`'s factor only, and at 655k vertices `L`, the
/// pattern of `L diag(w) L` and `P`'s values are about 0.4 GB (`docs/design.md` 4.1).
pub fn cotangent_preconditioner(
    mesh: &TriMesh,
    areas: &[f64],
    weights: &[[f64; 3]],
    tau: f64,
    held: &[bool],
) -> CsrMatrix {
    let cotan = CotanLaplacian::new(mesh);
    let w: Vec<f64> = weights
        .iter()
        .zip(areas)
        .map(|(w, &a)| w[0].max(0.0) / (4.0 * a * a).max(f64::MIN_POSITIVE))
        .collect();
    let mut square = SquarePattern::new(cotan.view());
    square.multiply(cotan.view(), |_, k| w[k]);
    drop(cotan);
    let n = areas.len();
    let SquarePattern {
        row_ptr,
        col_idx,
        mut values,
    } = square;
    add_metric_to_values(&row_ptr, &col_idx, &mut values, areas, tau, held, |_, _| {});
    CsrMatrix::try_new(n, n, row_ptr, col_idx, values).expect("the pattern of L diag(w) L")
}
