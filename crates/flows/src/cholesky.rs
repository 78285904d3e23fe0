//! Sparse Cholesky `A = P L Lᵀ Pᵀ` for the symmetric positive definite systems of the flows
//! ([`CholeskySolver`]): the fill-reducing ordering and the elimination tree / supernode
//! structure are computed on the first call and reused by every later call with the same
//! pattern, each time step only refactoring numerically.
//!
//! ## faer API used (faer 0.24.4, low-level sparse Cholesky)
//!
//! The low-level API is used rather than the high-level
//! `faer::sparse::linalg::solvers::{SymbolicLlt, Llt}` because it takes the ordering and the
//! parallelism explicitly (the high-level one always orders with AMD and reads faer's *global*
//! parallelism, `faer::get_global_parallelism()`), and because it lets the factor storage and
//! the workspace be owned and reused here.
//!
//! * Symbolic analysis, once per pattern:
//!   `faer::sparse::linalg::cholesky::factorize_symbolic_cholesky(A, Side::Lower,
//!   SymmetricOrdering::Amd, CholeskySymbolicParams { supernodal_flop_ratio_threshold:
//!   faer::sparse::linalg::SupernodalThreshold::AUTO, .. })`, returning a
//!   `faer::sparse::linalg::cholesky::SymbolicCholesky<usize>` (AMD permutation, elimination
//!   tree, column counts, and the simplicial or supernodal structure — faer picks supernodal
//!   when the flop count per factor entry is high, as for the 2-ring patterns of the
//!   fourth-order flows).
//! * Numeric factorization, every call:
//!   `SymbolicCholesky::factorize_numeric_llt(L_values, A, Side::Lower,
//!   faer::linalg::cholesky::llt::factor::LltRegularization::default(), par,
//!   &mut faer::dyn_stack::MemStack, Spec::<LltParams, f64>::default())`, with the workspace
//!   `faer::dyn_stack::MemBuffer::try_new(SymbolicCholesky::factorize_numeric_llt_scratch::<f64>(par, ..))`.
//!   With the default (zero) regularization, a pivot that is not `> 0` (negative, zero or NaN)
//!   is `faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot`, reported as
//!   [`SolveError::NotPositiveDefinite`].
//! * Solve: `faer::sparse::linalg::cholesky::LltRef::new(&symbolic, &L_values)
//!   .solve_in_place_with_conj(Conj::No, rhs, Par::Seq, stack)`, workspace from
//!   `SymbolicCholesky::solve_in_place_scratch::<f64>(k, Par::Seq)`.
//!
//! `LLᵀ` rather than `LDLᵀ`: the matrices are SPD by construction, and `LLᵀ` is the variant that
//! *checks* it — faer's `LDLᵀ` without regularization only stops on a zero or non-finite pivot,
//! so an indefinite matrix would be factored silently.
//!
//! ## Input
//!
//! `A` is CSR with both triangles stored. faer's CSR view of `A` is, without a copy, the
//! column-major `Aᵀ`, which equals `A`; faer reads one triangle of it (`Side::Lower` of `Aᵀ`,
//! i.e. the CSR entries with column ≥ row). The residual check multiplies by the full `A`, so an
//! unsymmetric matrix shows up as [`SolveError::Inaccurate`] rather than as a wrong answer.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{LltError, LltRegularization};
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, SymbolicCholesky, SymbolicCholeskyRaw,
    SymmetricOrdering,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::{Conj, Mat, Par, Side};
use quadfit_assembly::CsrView;

#[cfg(doc)]
use crate::solver::DIRECT_RESIDUAL_TOLERANCE;
use crate::solver::{accept_direct_solutions, SolveError};

/// Sparse Cholesky of SPD matrices with one fixed pattern; symbolic analysis (ordering + etree) done once and reused.
///
/// * The analysis (AMD ordering, elimination tree, supernodes) of the first call is kept with a
///   copy of its pattern; a later call with the same pattern only refactors numerically. A call
///   with a different pattern redoes the analysis (so a wrong pattern can never reach faer's
///   numeric factorization, which would panic or read out of bounds of its structure).
/// * The factor storage is kept between calls (no reallocation per time step).
/// * Threading: see [`with_par`](Self::with_par); [`new`](Self::new) is sequential, and the
///   result is bit-identical whatever the rayon thread count.
pub struct CholeskySolver {
    par: Par,
    threshold: SupernodalThreshold,
    analysis: Option<Analysis>,
    /// Symbolic analyses done so far (for the tests).
    analyses: usize,
}

/// The symbolic analysis of one pattern, and the storage of its factor.
struct Analysis {
    row_ptr: Vec<usize>,
    col_idx: Vec<usize>,
    symbolic: SymbolicCholesky<usize>,
    l_values: Vec<f64>,
}

impl Default for CholeskySolver {
    /// [`CholeskySolver::new`].
    fn default() -> Self {
        Self::new()
    }
}

impl std::fmt::Debug for CholeskySolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut d = f.debug_struct("CholeskySolver");
        d.field("par", &self.par);
        if let Some(a) = &self.analysis {
            let kind = match a.symbolic.raw() {
                SymbolicCholeskyRaw::Simplicial(_) => "simplicial",
                SymbolicCholeskyRaw::Supernodal(_) => "supernodal",
            };
            d.field("n", &a.symbolic.nrows())
                .field("a_nnz", &a.col_idx.len())
                .field("l_nnz", &a.symbolic.len_val())
                .field("kind", &kind);
        }
        d.finish_non_exhaustive()
    }
}

impl CholeskySolver {
    /// A sequential solver ([`Par::Seq`]) without an analysis yet.
    pub fn new() -> Self {
        Self::with_par(Par::Seq)
    }

    /// A solver running the numeric factorization with the parallelism `par`.
    ///
    /// Only the numeric factorization uses `par`; the triangular solves are always sequential:
    /// faer's dense matrix × vector product splits its inner dimension between the threads, so
    /// a one-column solve with `Par::Rayon(n)` depends on `n` (and differs from `Par::Seq`
    /// even for `n = 1`). With faer's `rayon` feature the numeric factorization was measured
    /// bit-identical for `Par::Seq`, `Par::rayon(1)` and `Par::rayon(2)` on `(I + τG)²`
    /// (G a graph Laplacian of icospheres with 41k and 164k vertices), but that feature is off
    /// in this workspace (enabling it makes faer's global parallelism — which the high-level
    /// LU of [`crate::solver::LuSolver`] reads — follow the rayon pool, and the one-column LU
    /// solves then depend on the thread count), so `Par::Seq` is the only value available.
    pub fn with_par(par: Par) -> Self {
        Self {
            par,
            threshold: SupernodalThreshold::AUTO,
            analysis: None,
            analyses: 0,
        }
    }

    /// A solver forcing faer's simplicial or supernodal factorization (tests).
    #[cfg(test)]
    fn with_threshold(threshold: SupernodalThreshold) -> Self {
        Self {
            threshold,
            ..Self::new()
        }
    }

    /// Solves `A X = B` for the columns of `b` (overwritten with `X` on success, untouched on
    /// error), returning the largest relative residual `‖A x − b‖ / ‖b‖` over the columns.
    ///
    /// `a`: `N×N` CSR with sorted columns and *both* triangles stored (the full symmetric
    /// pattern, diagonal included). Same contract as [`crate::solver::LuSolver::solve`]:
    ///
    /// * a matrix that is not positive definite (a pivot `≤ 0` or NaN, e.g. an indefinite or
    ///   singular matrix, or a missing diagonal entry) is [`SolveError::NotPositiveDefinite`];
    /// * a non-finite entry of `a` is [`SolveError::Numeric`], a non-square `a` or a failed
    ///   analysis (out of memory, index overflow) [`SolveError::Symbolic`];
    /// * a non-finite solution, or a residual above [`DIRECT_RESIDUAL_TOLERANCE`] (an
    ///   ill-conditioned or unsymmetric `a`), is [`SolveError::Inaccurate`].
    ///
    /// # Panics
    ///
    /// If a column of `b` does not have `N` entries.
    pub fn solve(&mut self, a: CsrView, b: &mut [Vec<f64>]) -> Result<f64, SolveError> {
        let n = a.nrows();
        if a.ncols() != n {
            return Err(SolveError::Symbolic(format!(
                "Cholesky of a non-square {n}×{} matrix",
                a.ncols()
            )));
        }
        for (j, col) in b.iter().enumerate() {
            assert_eq!(col.len(), n, "right-hand side {j} has the wrong length");
        }
        if let Some(p) = a.values().iter().position(|v| !v.is_finite()) {
            let row = a.row_ptr().partition_point(|&s| s <= p) - 1;
            return Err(SolveError::Numeric(format!(
                "Cholesky: non-finite matrix entry in row {row}"
            )));
        }
        if n == 0 {
            return Ok(0.0);
        }

        // Column-major view of Aᵀ = A.
        let at = a.as_faer().transpose();
        let same_pattern = self
            .analysis
            .as_ref()
            .is_some_and(|s| s.row_ptr == a.row_ptr() && s.col_idx == a.col_idx());
        if !same_pattern {
            self.analysis = None;
            let params = CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: self.threshold,
                ..Default::default()
            };
            let symbolic = factorize_symbolic_cholesky(
                at.symbolic(),
                Side::Lower,
                SymmetricOrdering::Amd,
                params,
            )
            .map_err(|e| SolveError::Symbolic(format!("Cholesky: {e:?}")))?;
            let l_values = vec![0.0; symbolic.len_val()];
            self.analysis = Some(Analysis {
                row_ptr: a.row_ptr().to_vec(),
                col_idx: a.col_idx().to_vec(),
                symbolic,
                l_values,
            });
            self.analyses += 1;
        }
        let analysis = self.analysis.as_mut().expect("analysed above");
        let symbolic = &analysis.symbolic;

        let out_of_memory =
            |what: &str| SolveError::Numeric(format!("Cholesky: out of memory ({what})"));
        let mut mem = MemBuffer::try_new(
            symbolic.factorize_numeric_llt_scratch::<f64>(self.par, Default::default()),
        )
        .map_err(|_| out_of_memory("Cholesky factorization workspace"))?;
        let llt = symbolic
            .factorize_numeric_llt(
                &mut analysis.l_values,
                at,
                Side::Lower,
                LltRegularization::default(),
                self.par,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .map_err(|e| match e {
                LltError::NonPositivePivot { .. } => SolveError::NotPositiveDefinite,
            })?;
        drop(mem);

        let mut rhs = Mat::from_fn(n, b.len(), |i, j| b[j][i]);
        let mut mem = MemBuffer::try_new(symbolic.solve_in_place_scratch::<f64>(b.len(), Par::Seq))
            .map_err(|_| out_of_memory("Cholesky solve workspace"))?;
        llt.solve_in_place_with_conj(Conj::No, rhs.as_mut(), Par::Seq, MemStack::new(&mut mem));

        accept_direct_solutions(a, rhs.as_ref(), b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::{relative_residual, LuSolver};
    use quadfit_assembly::CsrMatrix;
    use quadfit_mesh::shapes::icosphere;

    /// Neighbour lists (sorted) with weights `1 / |x_i − x_j|` of the icosphere of `level`.
    fn weighted_graph(level: u32) -> Vec<Vec<(usize, f64)>> {
        let mesh = icosphere(level, 1.0);
        let p = mesh.positions();
        let mut nb: Vec<Vec<(usize, f64)>> = vec![Vec::new(); mesh.vertex_count()];
        for f in mesh.faces() {
            for k in 0..3 {
                let (i, j) = (f[k] as usize, f[(k + 1) % 3] as usize);
                if nb[i].iter().all(|e| e.0 != j) {
                    let d: f64 = (0..3).map(|c| (p[i][c] - p[j][c]).powi(2)).sum();
                    let w = 1.0 / d.sqrt();
                    nb[i].push((j, w));
                    nb[j].push((i, w));
                }
            }
        }
        nb
    }

    /// `I + τ G` (`shift` added to the diagonal instead of 1 when given), `G` the weighted graph
    /// Laplacian: SPD for `τ ≥ 0`, 1-ring pattern.
    fn shifted_laplacian(nb: &[Vec<(usize, f64)>], tau: f64, shift: f64) -> CsrMatrix {
        let n = nb.len();
        let (mut row_ptr, mut col_idx, mut values) = (vec![0], Vec::new(), Vec::new());
        for (i, row) in nb.iter().enumerate() {
            let mut entries: Vec<(usize, f64)> = row.iter().map(|&(j, w)| (j, -tau * w)).collect();
            entries.push((i, shift + tau * row.iter().map(|e| e.1).sum::<f64>()));
            entries.sort_by_key(|e| e.0);
            for (j, v) in entries {
                col_idx.push(j);
                values.push(v);
            }
            row_ptr.push(col_idx.len());
        }
        CsrMatrix::try_new(n, n, row_ptr, col_idx, values).unwrap()
    }

    /// `B²` for a symmetric CSR `B` (2-ring pattern).
    fn square(b: &CsrMatrix) -> CsrMatrix {
        let b = b.view();
        let n = b.nrows();
        let (mut acc, mut mark) = (vec![0.0; n], vec![usize::MAX; n]);
        let (mut row_ptr, mut col_idx, mut values) = (vec![0], Vec::new(), Vec::new());
        for i in 0..n {
            let mut cols = Vec::new();
            let (ci, vi) = b.row(i);
            for (&k, &bik) in ci.iter().zip(vi) {
                let (ck, vk) = b.row(k);
                for (&j, &bkj) in ck.iter().zip(vk) {
                    if mark[j] != i {
                        mark[j] = i;
                        acc[j] = 0.0;
                        cols.push(j);
                    }
                    acc[j] += bik * bkj;
                }
            }
            cols.sort_unstable();
            for j in cols {
                col_idx.push(j);
                values.push(acc[j]);
            }
            row_ptr.push(col_idx.len());
        }
        CsrMatrix::try_new(n, n, row_ptr, col_idx, values).unwrap()
    }

    /// Three right-hand sides: smooth, oscillating, and zero.
    fn rhs(n: usize) -> Vec<Vec<f64>> {
        vec![
            (0..n).map(|i| (i as f64 * 0.01).sin() + 0.5).collect(),
            (0..n)
                .map(|i| if i % 2 == 0 { 1.0 } else { -2.0 })
                .collect(),
            vec![0.0; n],
        ]
    }

    const THRESHOLDS: [SupernodalThreshold; 2] = [
        SupernodalThreshold::FORCE_SIMPLICIAL,
        SupernodalThreshold::FORCE_SUPERNODAL,
    ];

    fn assert_close(x: &[Vec<f64>], y: &[Vec<f64>], tol: f64) {
        for (cx, cy) in x.iter().zip(y) {
            let scale = cy.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            for (p, q) in cx.iter().zip(cy) {
                assert!((p - q).abs() <= tol * scale, "{p} vs {q}");
            }
        }
    }

    #[test]
    fn agrees_with_lu_on_both_factorization_kinds_and_by_default() {
        let nb = weighted_graph(3);
        let one_ring = shifted_laplacian(&nb, 0.5, 1.0);
        let two_ring = square(&one_ring);
        for a in [&one_ring, &two_ring] {
            let mut expected = rhs(a.view().nrows());
            LuSolver::new().solve(a.view(), &mut expected).unwrap();
            let mut solvers: Vec<CholeskySolver> =
                THRESHOLDS.map(CholeskySolver::with_threshold).into();
            solvers.push(CholeskySolver::default());
            for solver in &mut solvers {
                let mut x = rhs(a.view().nrows());
                let residual = solver.solve(a.view(), &mut x).unwrap();
                assert!(residual < 1e-12, "{residual:e}");
                assert_close(&x, &expected, 1e-10);
                assert_eq!(x[2], vec![0.0; x[2].len()]);
            }
            let kinds: Vec<String> = solvers.iter().map(|s| format!("{s:?}")).collect();
            assert!(kinds[0].contains("simplicial") && kinds[1].contains("supernodal"));
        }
    }

    #[test]
    fn reuses_the_analysis_for_new_values_and_redoes_it_for_a_new_pattern() {
        let nb = weighted_graph(2);
        for threshold in THRESHOLDS {
            let mut solver = CholeskySolver::with_threshold(threshold);
            for tau in [0.1, 3.0] {
                let a = square(&shifted_laplacian(&nb, tau, 1.0));
                let mut expected = rhs(a.view().nrows());
                LuSolver::new().solve(a.view(), &mut expected).unwrap();
                let mut x = rhs(a.view().nrows());
                solver.solve(a.view(), &mut x).unwrap();
                assert_close(&x, &expected, 1e-10);
                assert_eq!(solver.analyses, 1, "{threshold:?}: analysis redone");
            }
            // The 1-ring pattern is new: analysed again, still right.
            let a = shifted_laplacian(&nb, 1.0, 1.0);
            let mut expected = rhs(a.view().nrows());
            LuSolver::new().solve(a.view(), &mut expected).unwrap();
            let mut x = rhs(a.view().nrows());
            solver.solve(a.view(), &mut x).unwrap();
            assert_close(&x, &expected, 1e-10);
            assert_eq!(solver.analyses, 2);
        }
    }

    #[test]
    fn indefinite_singular_and_non_finite_matrices_are_errors() {
        let nb = weighted_graph(2);
        let n = nb.len();
        // Indefinite, 1-ring: G − I/2 (−1/2 on the constants, positive on the high
        // frequencies).
        let indefinite = shifted_laplacian(&nb, 1.0, -0.5);
        // Indefinite, 2-ring: (I + G)² − 2 I (−1 on the constants).
        let indefinite_2 = {
            let (nr, nc, ptr, col, mut val) =
                square(&shifted_laplacian(&nb, 1.0, 1.0)).into_parts();
            for i in 0..nr {
                let k = ptr[i] + col[ptr[i]..ptr[i + 1]].binary_search(&i).unwrap();
                val[k] -= 2.0;
            }
            CsrMatrix::try_new(nr, nc, ptr, col, val).unwrap()
        };
        // Singular (positive semidefinite): G itself, constants in its kernel.
        let singular = shifted_laplacian(&nb, 1.0, 0.0);
        // [[1, 2, 0], [2, 1, 0], [0, 0, 1]]: eigenvalues −1, 1, 3.
        let small = CsrMatrix::try_new(
            3,
            3,
            vec![0, 2, 4, 5],
            vec![0, 1, 0, 1, 2],
            vec![1.0, 2.0, 2.0, 1.0, 1.0],
        )
        .unwrap();
        for threshold in THRESHOLDS {
            for a in [&indefinite, &indefinite_2, &small] {
                let m = a.view().nrows();
                let mut b = vec![vec![1.0; m]];
                let result = CholeskySolver::with_threshold(threshold).solve(a.view(), &mut b);
                assert_eq!(
                    result,
                    Err(SolveError::NotPositiveDefinite),
                    "{threshold:?}"
                );
                assert_eq!(
                    b,
                    vec![vec![1.0; m]],
                    "the right-hand side is kept on error"
                );
            }
            // Exactly singular: a pivot rounds to a tiny positive or non-positive value; either
            // way an error, never a panic or NaN.
            let mut b = vec![(0..n).map(|i| i as f64).collect::<Vec<f64>>()];
            let before = b.clone();
            let result = CholeskySolver::with_threshold(threshold).solve(singular.view(), &mut b);
            assert!(
                matches!(
                    result,
                    Err(SolveError::NotPositiveDefinite | SolveError::Inaccurate { .. })
                ),
                "{result:?}"
            );
            assert_eq!(b, before);
        }
        let (nr, nc, ptr, col, mut val) = shifted_laplacian(&nb, 1.0, 1.0).into_parts();
        val[7] = f64::NAN;
        let a = CsrMatrix::try_new(nr, nc, ptr, col, val).unwrap();
        let mut b = vec![vec![1.0; n]];
        assert!(matches!(
            CholeskySolver::new().solve(a.view(), &mut b),
            Err(SolveError::Numeric(_))
        ));
        assert_eq!(b, vec![vec![1.0; n]]);
    }

    #[test]
    fn multiple_right_hand_sides_match_single_column_solves() {
        let a = square(&shifted_laplacian(&weighted_graph(3), 0.7, 1.0));
        let n = a.view().nrows();
        let mut solver = CholeskySolver::new();
        let mut block = rhs(n);
        solver.solve(a.view(), &mut block).unwrap();
        for (j, col) in rhs(n).into_iter().enumerate() {
            let mut single = vec![col.clone()];
            solver.solve(a.view(), &mut single).unwrap();
            assert_close(&single, &block[j..=j], 1e-12);
            assert!(relative_residual(a.view(), &block[j], &col) < 1e-12);
        }
        // No columns: still factored (and checked), nothing to solve.
        assert_eq!(solver.solve(a.view(), &mut []), Ok(0.0));
        assert_eq!(solver.analyses, 1);
    }

    #[test]
    fn bit_identical_across_rayon_thread_counts() {
        let a = square(&shifted_laplacian(&weighted_graph(4), 1.0, 1.0));
        let n = a.view().nrows();
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| {
                    let mut one = vec![rhs(n).swap_remove(1)];
                    let mut three = rhs(n);
                    let mut solver = CholeskySolver::new();
                    solver.solve(a.view(), &mut one).unwrap();
                    solver.solve(a.view(), &mut three).unwrap();
                    let bits = |x: &[Vec<f64>]| -> Vec<u64> {
                        x.iter().flatten().map(|v| v.to_bits()).collect()
                    };
                    (bits(&one), bits(&three))
                })
        };
        assert_eq!(run(1), run(2));
    }
}
