//! The solves of the energy steps' SPD models `(G/τ + B) s = −g` ([`ModelSolver`],
//! `docs/design.md` 4.7): conjugate gradients preconditioned by the Cholesky factor of an
//! earlier step's model, refactored only when that factor no longer fits.
//!
//! From one step to the next the model matrix `S_k` changes by `O(τ)` (the mesh moves by
//! `O(τ)`), so `P = L_{k₀} L_{k₀}ᵀ`, the factor of `S_{k₀}`, has `P⁻¹S_k ≈ I` and PCG
//! ([`crate::solver::pcg`]) converges in a few iterations — each a product with `S_k` and two
//! triangular solves, against a numeric factorization that costs tens of them. The factor is
//! renewed (a direct solve, [`CholeskySolver::solve`]) when PCG needs more than
//! [`REFACTOR_AFTER`] iterations or breaks down, or the order changed; the step being solved then
//! gets the direct solution. A matrix of another pattern and the same order is first tried with
//! the kept factor too: any SPD preconditioner leaves PCG's solution that of the matrix. The
//! solve's accuracy only shapes the step direction: the energy step's line search is on the exact
//! energy, and `gᵀs < 0` is checked on the `s` it gets.
//!
//! [`ModelSolver::solve_preconditioned_from`] keeps instead the factor of a narrower SPD matrix
//! `P` that the caller builds on demand (the curvature energies' cotangent preconditioner,
//! [`crate::cotangent_preconditioner`]): PCG on `S` with up to [`PRECONDITIONER_ITERATIONS`]
//! iterations; `P` is rebuilt and refactored when a solve needs more than twice (plus 10) the
//! iterations of the first solve after its last factorization, or does not converge; when even a
//! fresh `P` does not make PCG converge (or `P` cannot be factored), `S` itself is factored and
//! the solver keeps to `S`'s factor from then on, as [`ModelSolver::solve_from`].

use crate::cholesky::CholeskySolver;
use crate::solver::{pcg_from, SolveError};
use quadfit_assembly::{CsrMatrix, CsrView};

/// Relative residual `‖S s − b‖ / ‖b‖` of the PCG solves.
pub const PCG_TOLERANCE: f64 = 1e-6;
/// PCG iterations above which the factor is renewed by a direct solve.
pub const REFACTOR_AFTER: usize = 12;
/// PCG iterations allowed with the factor of a narrower preconditioner
/// ([`ModelSolver::solve_preconditioned_from`]) before it is refactored, or `S` factored.
pub const PRECONDITIONER_ITERATIONS: usize = 400;

/// What one [`ModelSolver::solve`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelSolve {
    /// Relative residual of the solution.
    pub residual: f64,
    /// PCG iterations (0 for a direct solve).
    pub iterations: usize,
    /// Whether the matrix was factored (a direct solve).
    pub factored: bool,
    /// Whether a narrower preconditioner was factored for this solve
    /// ([`ModelSolver::solve_preconditioned_from`]).
    pub preconditioner_factored: bool,
}

/// Solves SPD model systems, reusing one Cholesky factor across steps as a preconditioner
/// (module docs). Deterministic: the result does not depend on the rayon thread count.
#[derive(Debug, Default)]
pub struct ModelSolver {
    cholesky: CholeskySolver,
    /// Whether `cholesky` holds a factor usable as a preconditioner.
    factored: bool,
    /// Factorizations so far.
    factorizations: usize,
    /// Whether the kept factor is rounded to `f32` after each factorization.
    single_precision: bool,
    /// What the kept factor is of, for [`ModelSolver::solve_preconditioned_from`].
    kept: Kept,
    /// Factorizations of a narrower preconditioner so far.
    preconditioner_factorizations: usize,
}

/// What [`ModelSolver`]'s kept factor is of.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
enum Kept {
    /// A model matrix `S` (or nothing yet).
    #[default]
    Model,
    /// A narrower preconditioner `P`; PCG needed `fresh` iterations in the first solve after
    /// its factorization.
    Preconditioner { fresh: usize },
    /// A narrower preconditioner that should be rebuilt before the next solve.
    StalePreconditioner,
    /// `S` itself, after a narrower preconditioner failed: the solver no longer builds `P`.
    ModelAfterPreconditioner,
}

impl ModelSolver {
    /// A solver without a factor yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// A solver that keeps each factor rounded to `f32`, in place, as the preconditioner
    /// ([`CholeskySolver::keep_in_single_precision`]): half the memory traffic of every PCG
    /// iteration, no extra memory. The direct solve of a refactoring step stays `f64`; a narrower
    /// preconditioner ([`ModelSolver::solve_preconditioned_from`]) is factored in `f32`
    /// ([`CholeskySolver::factor_in_single_precision`]).
    pub fn with_single_precision_preconditioner() -> Self {
        Self {
            single_precision: true,
            ..Self::default()
        }
    }

    /// Numeric factorizations of model matrices done so far.
    pub fn factorizations(&self) -> usize {
        self.factorizations
    }

    /// Numeric factorizations of narrower preconditioners done so far
    /// ([`ModelSolver::solve_preconditioned_from`]).
    pub fn preconditioner_factorizations(&self) -> usize {
        self.preconditioner_factorizations
    }

    /// Solves `S s = b` as [`ModelSolver::solve_from`], but preconditions PCG with the kept factor
    /// of the SPD matrix `preconditioner()` (`N×N`, both triangles; built only when the solver
    /// needs a new factor of it, and dropped before its numeric factorization,
    /// [`CholeskySolver::factor`]) instead of a factor of `S` (module docs). Errors as
    /// [`ModelSolver::solve`]; a `P` that cannot be factored is not an error (`S` is factored),
    /// except when its factor does not fit in memory ([`SolveError::OutOfMemory`]).
    pub fn solve_preconditioned_from(
        &mut self,
        s: CsrView,
        b: Vec<f64>,
        guess: Option<&[f64]>,
        preconditioner: impl FnOnce() -> CsrMatrix,
    ) -> Result<(Vec<f64>, ModelSolve), SolveError> {
        if self.kept == Kept::ModelAfterPreconditioner {
            return self.solve_from(s, b, guess);
        }
        let n = s.nrows();
        if let Kept::Preconditioner { fresh } = self.kept {
            if let Some((x, solve)) = self.kept_factor_pcg(s, &b, guess, PRECONDITIONER_ITERATIONS)
            {
                if solve.iterations > 2 * fresh + 10 {
                    self.kept = Kept::StalePreconditioner;
                }
                return Ok((x, solve));
            }
        }
        // A fresh factor of P.
        let p = preconditioner();
        self.factored = false;
        // An indefinite or non-finite P gives way to S's own factor; a P whose factor does not
        // fit in memory is an error (S's factor is larger).
        let factored = match p.view().nrows() == n {
            true => match self.factor_preconditioner(p) {
                Ok(_) => true,
                Err(e @ SolveError::OutOfMemory(_)) => return Err(e),
                Err(_) => false,
            },
            false => false,
        };
        if factored {
            self.factored = true;
            self.preconditioner_factorizations += 1;
            if let Some((x, solve)) = self.kept_factor_pcg(s, &b, guess, PRECONDITIONER_ITERATIONS)
            {
                self.kept = Kept::Preconditioner {
                    fresh: solve.iterations,
                };
                return Ok((
                    x,
                    ModelSolve {
                        preconditioner_factored: true,
                        ..solve
                    },
                ));
            }
        }
        self.kept = Kept::ModelAfterPreconditioner;
        self.factored = false;
        self.solve_from(s, b, guess)
    }

    /// The factor of a narrower preconditioner `p`: in `f32` from the start for a solver that
    /// keeps its factors in single precision ([`CholeskySolver::factor_in_single_precision`]: the
    /// `f64` factor, twice the bytes, never exists), in `f64` otherwise.
    fn factor_preconditioner(&mut self, p: CsrMatrix) -> Result<(), SolveError> {
        match self.single_precision {
            true => self.cholesky.factor_in_single_precision(p),
            false => self.cholesky.factor(p),
        }
    }

    /// PCG on `s` preconditioned by the kept factor, to [`PCG_TOLERANCE`] within `limit`
    /// iterations; `None` without a kept factor of `s`'s order, or when PCG does not converge
    /// or breaks down. A kept factor of the same order preconditions any SPD matrix: PCG's
    /// convergence, not a pattern check (41 ms at 655k vertices, 5 % of an mcf step), decides
    /// whether it still fits.
    fn kept_factor_pcg(
        &mut self,
        s: CsrView,
        b: &[f64],
        guess: Option<&[f64]>,
        limit: usize,
    ) -> Option<(Vec<f64>, ModelSolve)> {
        if !(self.factored && self.cholesky.factor_order() == Some(s.nrows())) {
            return None;
        }
        let cholesky = &mut self.cholesky;
        let (x, stats) = pcg_from(
            s,
            b,
            guess,
            |r, z| cholesky.apply_inverse(r, z),
            PCG_TOLERANCE,
            limit,
        )
        .ok()?;
        stats.converged.then_some((
            x,
            ModelSolve {
                residual: stats.residual,
                iterations: stats.iterations,
                factored: false,
                preconditioner_factored: false,
            },
        ))
    }

    /// Solves `S s = b` (`S`: `N×N` SPD CSR with both triangles, `b`: `N`): PCG with the kept
    /// factor when it converges within [`REFACTOR_AFTER`] iterations, a direct Cholesky solve
    /// (which becomes the kept factor) otherwise. Errors as [`CholeskySolver::solve`]; a PCG
    /// that breaks down (`pᵀS p ≤ 0`) falls back to the direct solve, which then reports an
    /// indefinite `S` as [`SolveError::NotPositiveDefinite`] (PCG itself does not certify
    /// definiteness: the energy steps' models are SPD by construction).
    pub fn solve(&mut self, s: CsrView, b: Vec<f64>) -> Result<(Vec<f64>, ModelSolve), SolveError> {
        self.solve_from(s, b, None)
    }

    /// [`ModelSolver::solve`], with PCG started from `guess` (`N`), e.g. the solution of the
    /// previous step's model, where that guess has a model value below zero's
    /// ([`crate::solver::pcg_from`]; the direct solve ignores it).
    pub fn solve_from(
        &mut self,
        s: CsrView,
        b: Vec<f64>,
        guess: Option<&[f64]>,
    ) -> Result<(Vec<f64>, ModelSolve), SolveError> {
        // Otherwise a direct solve, which analyses a new pattern again.
        if let Some(solved) = self.kept_factor_pcg(s, &b, guess, REFACTOR_AFTER) {
            return Ok(solved);
        }
        self.factored = false;
        let mut x = vec![b];
        let residual = self.cholesky.solve(s, &mut x)?;
        if self.single_precision {
            self.cholesky.keep_in_single_precision();
        }
        self.factored = true;
        self.factorizations += 1;
        Ok((
            x.pop().expect("one column"),
            ModelSolve {
                residual,
                iterations: 0,
                factored: true,
                preconditioner_factored: false,
            },
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::relative_residual;
    use quadfit_assembly::CsrMatrix;

    /// `diag(c_i) + graph Laplacian` of a cycle of `c.len()` vertices (SPD).
    fn cycle(c: &[f64]) -> CsrMatrix {
        let n = c.len();
        let (mut rp, mut ci, mut v) = (vec![0], Vec::new(), Vec::new());
        for (i, ci_) in c.iter().enumerate() {
            let mut row = [((i + n - 1) % n, -1.0), (i, 2.0 + ci_), ((i + 1) % n, -1.0)];
            row.sort_by_key(|e| e.0);
            for (j, x) in row {
                ci.push(j);
                v.push(x);
            }
            rp.push(ci.len());
        }
        CsrMatrix::try_new(n, n, rp, ci, v).unwrap()
    }

    #[test]
    fn the_previous_solution_as_a_guess_saves_iterations() {
        let n: usize = 400;
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.3).cos()).collect();
        let base: Vec<f64> = (0..n).map(|i| 0.1 + 0.01 * (i % 7) as f64).collect();
        let mut solver = ModelSolver::with_single_precision_preconditioner();
        let (previous, _) = solver.solve(cycle(&base).view(), b.clone()).unwrap();
        // A change the kept factor no longer solves in one iteration.
        let near: Vec<f64> = base
            .iter()
            .enumerate()
            .map(|(i, c)| c * (1.0 + 0.5 * (i % 2) as f64))
            .collect();
        let s = cycle(&near);
        let (_, cold) = solver.solve(s.view(), b.clone()).unwrap();
        let (x, warm) = solver
            .solve_from(s.view(), b.clone(), Some(&previous))
            .unwrap();
        assert!(!cold.factored && !warm.factored);
        assert!(warm.iterations < cold.iterations, "{warm:?} {cold:?}");
        assert!(relative_residual(s.view(), &x, &b) <= 2.0 * PCG_TOLERANCE);
    }

    #[test]
    fn a_nearby_matrix_is_solved_by_pcg_and_a_distant_one_refactored() {
        let n: usize = 400;
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.3).cos()).collect();
        let base: Vec<f64> = (0..n).map(|i| 0.1 + 0.01 * (i % 7) as f64).collect();
        let mut solver = ModelSolver::new();

        let (_, first) = solver.solve(cycle(&base).view(), b.clone()).unwrap();
        assert!(first.factored && solver.factorizations() == 1);

        // O(τ) change of the model: PCG with the kept factor, to the tolerance.
        let near: Vec<f64> = base.iter().map(|c| c * 1.01).collect();
        let s = cycle(&near);
        let (x, second) = solver.solve(s.view(), b.clone()).unwrap();
        assert!(!second.factored && second.iterations >= 1, "{second:?}");
        assert!(relative_residual(s.view(), &x, &b) <= 2.0 * PCG_TOLERANCE);
        assert_eq!(solver.factorizations(), 1);

        // A matrix far from the factor: refactored and solved directly.
        let far: Vec<f64> = (0..n).map(|i| 10f64.powi((i % 5) as i32 - 2)).collect();
        let s = cycle(&far);
        let (x, third) = solver.solve(s.view(), b.clone()).unwrap();
        assert!(third.factored, "{third:?}");
        assert_eq!(solver.factorizations(), 2);
        assert!(relative_residual(s.view(), &x, &b) < 1e-12);
    }

    #[test]
    fn a_matrix_of_another_pattern_gets_its_own_solution() {
        let n: usize = 200;
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin()).collect();
        let mut solver = ModelSolver::new();
        solver
            .solve(cycle(&vec![0.2; n]).view(), b.clone())
            .unwrap();
        // A diagonal matrix: same order, another pattern; the kept factor preconditions it or
        // a direct solve analyses it afresh, and either way the solution is its own.
        let d: Vec<f64> = (0..n).map(|i| 1.0 + (i % 3) as f64).collect();
        let diagonal =
            CsrMatrix::try_new(n, n, (0..=n).collect(), (0..n).collect(), d.clone()).unwrap();
        let (x, _) = solver.solve(diagonal.view(), b.clone()).unwrap();
        for ((xi, bi), di) in x.iter().zip(&b).zip(&d) {
            assert!(
                (xi - bi / di).abs() <= 1e-5 * (bi / di).abs().max(1e-3),
                "{xi} vs {}",
                bi / di
            );
        }
        // Another order: factored anew.
        let (x, small) = solver
            .solve(cycle(&[0.2; 10]).view(), vec![1.0; 10])
            .unwrap();
        assert!(small.factored && x.len() == 10);
    }

    #[test]
    fn a_narrow_preconditioner_is_kept_across_nearby_matrices() {
        let n: usize = 400;
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.3).cos()).collect();
        let base: Vec<f64> = (0..n).map(|i| 0.1 + 0.01 * (i % 7) as f64).collect();
        // P: the same cycle with a uniform diagonal, S: the cycle with `base`.
        let p = cycle(&vec![0.12; n]);
        let mut solver = ModelSolver::with_single_precision_preconditioner();
        let mut built = 0;
        let s = cycle(&base);
        let (x, first) = solver
            .solve_preconditioned_from(s.view(), b.clone(), None, || {
                built += 1;
                p.clone()
            })
            .unwrap();
        assert!(first.preconditioner_factored && !first.factored && first.iterations > 1);
        assert!(relative_residual(s.view(), &x, &b) <= 2.0 * PCG_TOLERANCE);
        let near = cycle(&base.iter().map(|c| c * 1.01).collect::<Vec<_>>());
        let (x, second) = solver
            .solve_preconditioned_from(near.view(), b.clone(), None, || {
                built += 1;
                p.clone()
            })
            .unwrap();
        assert!(
            !second.preconditioner_factored && !second.factored,
            "{second:?}"
        );
        assert!(relative_residual(near.view(), &x, &b) <= 2.0 * PCG_TOLERANCE);
        assert_eq!((built, solver.preconditioner_factorizations()), (1, 1));
        assert_eq!(solver.factorizations(), 0);
    }

    #[test]
    fn a_preconditioner_that_fails_gives_way_to_the_models_own_factor() {
        // A nearly singular path Laplacian (CG needs about n iterations) with P = I: PCG does
        // not converge within PRECONDITIONER_ITERATIONS, so S is factored, and kept.
        let n: usize = 3000;
        let s = cycle(&vec![1e-6; n]);
        let identity =
            CsrMatrix::try_new(n, n, (0..=n).collect(), (0..n).collect(), vec![1.0; n]).unwrap();
        let b: Vec<f64> = (0..n).map(|i| if i < n / 2 { 1.0 } else { -1.0 }).collect();
        let mut solver = ModelSolver::new();
        let mut built = 0;
        let (x, first) = solver
            .solve_preconditioned_from(s.view(), b.clone(), None, || {
                built += 1;
                identity.clone()
            })
            .unwrap();
        assert!(first.factored, "{first:?}");
        assert!(relative_residual(s.view(), &x, &b) < 1e-10);
        let (_, second) = solver
            .solve_preconditioned_from(s.view(), b.clone(), None, || {
                built += 1;
                identity.clone()
            })
            .unwrap();
        assert!(!second.factored && second.iterations <= 1, "{second:?}");
        assert_eq!((built, solver.factorizations()), (1, 1));
        assert_eq!(solver.preconditioner_factorizations(), 1);
        // A P that cannot be factored (indefinite) is not an error either.
        let mut solver = ModelSolver::new();
        let indefinite = cycle(&vec![-3.0; n]);
        let (x, solve) = solver
            .solve_preconditioned_from(s.view(), b.clone(), None, || indefinite)
            .unwrap();
        assert!(solve.factored && solver.preconditioner_factorizations() == 0);
        assert!(relative_residual(s.view(), &x, &b) < 1e-10);
    }

    #[test]
    fn an_indefinite_matrix_is_an_error_even_with_a_kept_factor() {
        let mut solver = ModelSolver::new();
        let b = vec![1.0; 50];
        solver.solve(cycle(&[0.5; 50]).view(), b.clone()).unwrap();
        let err = solver.solve(cycle(&[-3.0; 50]).view(), b).unwrap_err();
        assert_eq!(err, SolveError::NotPositiveDefinite);
    }
}
