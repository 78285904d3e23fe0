//! Sparse linear solves for the flows: a direct LU with the symbolic factorization reused across
//! time steps ([`LuSolver`]), a preconditioned, warm-started BiCGStab ([`BiCgStabSolver`]) for
//! large systems, and a front [`Solver`] choosing between them ([`Solver::auto`]).
//!
//! ## Direct solves
//!
//! The flows' matrices keep one sparsity pattern for the whole run (the operators' pattern is
//! fixed by `quadfit_assembly::Operators::refresh`), so the symbolic LU analysis is done once and
//! each step only refactors numerically. faer's LU takes column-major matrices; a CSR matrix `A`
//! is, without a copy, the column-major `Aᵀ`, so `Aᵀ` is factored and `A x = b` is solved as the
//! transposed system.
//!
//! Files: `lu.rs` (direct), `bicgstab.rs` (iterative, with its deterministic block kernels),
//! `ilu.rs` (its ILU(k) preconditioner), `pcg.rs` (conjugate gradients with a given
//! preconditioner, for the energy steps' SPD models), and here the errors and the front
//! [`Solver`].
//! The BiCGStab is this crate's own rather than `faer::matrix_free::bicgstab`: faer's reports
//! success from a zero initial guess with a wrong answer (checked on faer 0.24), solves one
//! column at a time, and has no ILU; ours iterates all right-hand sides as one block and sums in a
//! fixed order, so results do not depend on the thread count.

mod bicgstab;
mod ilu;
mod lu;
mod pcg;

pub use bicgstab::{BiCgStabOptions, BiCgStabSolver};
pub use ilu::Preconditioner;
pub(crate) use lu::accept_direct_solutions;
pub use lu::{LuSolver, DIRECT_RESIDUAL_TOLERANCE};
pub use pcg::{pcg, pcg_from, PcgStats};

use quadfit_assembly::CsrView;
use thiserror::Error;

/// A linear solve failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SolveError {
    /// The symbolic analysis of an LU or Cholesky factorization failed (index overflow; LU also
    /// out of memory).
    #[error("symbolic analysis failed: {0}")]
    Symbolic(String),
    /// The numeric factorization failed (a zero pivot: the matrix is singular).
    #[error("LU factorization failed: {0}")]
    Numeric(String),
    /// A factorization's storage could not be allocated (`what` it was for): the matrix's
    /// factor does not fit in memory.
    #[error("out of memory: {0}")]
    OutOfMemory(String),
    /// A Cholesky factorization met a pivot that is not positive (zero, negative or NaN): the
    /// matrix is not symmetric positive definite (indefinite, singular, or its diagonal is
    /// missing an entry).
    #[error("Cholesky factorization failed: the matrix is not positive definite")]
    NotPositiveDefinite,
    /// The solution is not finite, or its residual `‖A x − b‖ / ‖b‖` is above the tolerance.
    #[error(
        "the solve did not converge: relative residual {residual:e} (tolerance {tolerance:e})"
    )]
    Inaccurate {
        /// Relative residual reached.
        residual: f64,
        /// Tolerance asked for.
        tolerance: f64,
    },
    /// An iterative solve stopped before reaching its tolerance: the iteration limit was hit,
    /// the method broke down (`ρ = (r̂, r)`, `(r̂, v)` or `ω` ≈ 0, a non-finite value), or the
    /// ILU(0) preconditioner met a zero pivot (`iterations = 0`, `residual = NaN`).
    #[error(
        "the iterative solve did not converge after {iterations} iterations: relative residual {residual:e}"
    )]
    NotConverged {
        /// Iterations done when it stopped.
        iterations: usize,
        /// Relative residual `‖b − A x‖ / ‖b‖` of the worst column at that point (true
        /// residual, not the recursively updated one; NaN where it could not be formed).
        residual: f64,
    },
}

/// `‖A x − b‖ / max(‖b‖, tiny)` (NaN-propagating).
pub fn relative_residual(a: CsrView, x: &[f64], b: &[f64]) -> f64 {
    let ax = a.mul_vec(x);
    let r: f64 = ax
        .iter()
        .zip(b)
        .map(|(p, q)| (p - q) * (p - q))
        .sum::<f64>()
        .sqrt();
    let nb: f64 = b.iter().map(|v| v * v).sum::<f64>().sqrt();
    r / nb.max(f64::MIN_POSITIVE)
}

/// What a successful solve reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveStats {
    /// Iterations: 1 for LU; for BiCGStab the largest count over the columns (0 when the
    /// initial guess already met the tolerance).
    pub iterations: usize,
    /// Largest relative residual `‖b − A x‖ / ‖b‖` over the columns.
    pub residual: f64,
}

/// Which solver a [`Solver`] uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolverKind {
    /// Sparse LU ([`LuSolver`]).
    Lu,
    /// Preconditioned BiCGStab ([`BiCgStabSolver`]).
    BiCgStab,
}

/// Unknowns from which [`Solver::auto`] picks BiCGStab rather than LU.
///
/// Measured on `I − τΔ` of regular icospheres, three right-hand sides, 2 cores (LU
/// refactorization + solve / BiCGStab-ILU(1) warm-started): 10k unknowns 40 / 10–33 ms, 41k
/// 260–320 / 52–128 ms, 164k 1.6 / 0.43–0.51 s — BiCGStab is faster from about 10k unknowns
/// on. But on valence-irregular meshes the fitting Laplacian has eigenvalues of positive real
/// part and `I − τΔ` is indefinite from τ ≈ 0.3 h² on, where BiCGStab does not converge (it
/// reports [`SolveError::NotConverged`]); LU stays robust and takes under 2 s up to 164k
/// unknowns, so it is kept up to 200 000 unknowns, beyond which its time and memory grow
/// faster than the iterative solver's.
pub const AUTO_BICGSTAB_THRESHOLD: usize = 200_000;

/// A linear solver of either kind behind one interface.
#[derive(Debug)]
pub enum Solver {
    /// Sparse LU.
    Lu(LuSolver),
    /// Preconditioned BiCGStab.
    BiCgStab(BiCgStabSolver),
    /// BiCGStab, switching to LU for good the first time it does not converge (what
    /// [`Solver::auto`] uses for large systems: BiCGStab does not converge on indefinite
    /// systems — large τ on valence-irregular meshes, the fourth-order flows' `I + τ/2 M` —
    /// where LU still works).
    BiCgStabThenLu {
        /// The iterative solver, while it works.
        iterative: BiCgStabSolver,
        /// The fallback.
        lu: LuSolver,
        /// Whether BiCGStab has failed once.
        switched: bool,
    },
}

impl Solver {
    /// A solver of `kind` with its default settings.
    pub fn new(kind: SolverKind) -> Self {
        match kind {
            SolverKind::Lu => Solver::Lu(LuSolver::new()),
            SolverKind::BiCgStab => Solver::BiCgStab(BiCgStabSolver::new()),
        }
    }

    /// LU below [`AUTO_BICGSTAB_THRESHOLD`] unknowns; from there on BiCGStab with LU as the
    /// fallback ([`Solver::BiCgStabThenLu`]).
    pub fn auto(n_unknowns: usize) -> Self {
        if n_unknowns < AUTO_BICGSTAB_THRESHOLD {
            Self::new(SolverKind::Lu)
        } else {
            Solver::BiCgStabThenLu {
                iterative: BiCgStabSolver::new(),
                lu: LuSolver::new(),
                switched: false,
            }
        }
    }

    /// Initial guess of the next solve for the iterative solvers (ignored by LU).
    pub fn set_initial_guess(&mut self, guess: Vec<Vec<f64>>) {
        match self {
            Solver::Lu(_) => {}
            Solver::BiCgStab(it) | Solver::BiCgStabThenLu { iterative: it, .. } => {
                it.set_initial_guess(guess)
            }
        }
    }

    /// The kind in use.
    pub fn kind(&self) -> SolverKind {
        match self {
            Solver::Lu(_) => SolverKind::Lu,
            Solver::BiCgStab(_) => SolverKind::BiCgStab,
            Solver::BiCgStabThenLu { switched, .. } => {
                if *switched {
                    SolverKind::Lu
                } else {
                    SolverKind::BiCgStab
                }
            }
        }
    }

    /// Solves `A X = B` for the columns of `b` (overwritten with `X` on success, untouched on
    /// error); see [`LuSolver::solve`] and [`BiCgStabSolver::solve`].
    pub fn solve(&mut self, a: CsrView, b: &mut [Vec<f64>]) -> Result<SolveStats, SolveError> {
        let lu_solve = |lu: &mut LuSolver, b: &mut [Vec<f64>]| {
            lu.solve(a, b).map(|residual| SolveStats {
                iterations: 1,
                residual,
            })
        };
        match self {
            Solver::Lu(lu) => lu_solve(lu, b),
            Solver::BiCgStab(it) => it.solve(a, b),
            Solver::BiCgStabThenLu {
                iterative,
                lu,
                switched,
            } => {
                if !*switched {
                    match iterative.solve(a, b) {
                        Err(SolveError::NotConverged { .. }) => *switched = true,
                        other => return other,
                    }
                }
                lu_solve(lu, b)
            }
        }
    }
}

impl From<LuSolver> for Solver {
    fn from(s: LuSolver) -> Self {
        Solver::Lu(s)
    }
}

impl From<BiCgStabSolver> for Solver {
    fn from(s: BiCgStabSolver) -> Self {
        Solver::BiCgStab(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadfit_assembly::CsrMatrix;

    #[test]
    fn bicgstab_then_lu_switches_when_bicgstab_fails() {
        // A diagonal, indefinite 5×5 system: one BiCGStab iteration spans two Krylov
        // directions, not enough for five distinct eigenvalues.
        let d = [1.0, -2.0, 3.0, -4.0, 5.0];
        let a = CsrMatrix::try_new(5, 5, (0..=5).collect(), (0..5).collect(), d.to_vec()).unwrap();
        let mut iterative = BiCgStabSolver::new();
        iterative.options.max_iterations = 1;
        iterative.options.tolerance = 1e-300;
        iterative.options.preconditioner = Preconditioner::None;
        let mut s = Solver::BiCgStabThenLu {
            iterative,
            lu: LuSolver::new(),
            switched: false,
        };
        assert_eq!(s.kind(), SolverKind::BiCgStab);
        let mut b = vec![d.to_vec()];
        let stats = s.solve(a.view(), &mut b).unwrap();
        assert_eq!(s.kind(), SolverKind::Lu);
        assert_eq!(stats.iterations, 1);
        assert!(b[0].iter().all(|x| (x - 1.0).abs() < 1e-14), "{:?}", b[0]);
    }

    #[test]
    fn solves_a_nonsymmetric_system_and_reuses_the_analysis() {
        // [[4, 1, 0], [2, 5, 1], [0, 3, 6]]
        let a = CsrMatrix::try_new(
            3,
            3,
            vec![0, 2, 5, 7],
            vec![0, 1, 0, 1, 2, 1, 2],
            vec![4.0, 1.0, 2.0, 5.0, 1.0, 3.0, 6.0],
        )
        .unwrap();
        let mut solver = LuSolver::new();
        let mut b = vec![vec![5.0, 8.0, 9.0]];
        let r = solver.solve(a.view(), &mut b).unwrap();
        assert!(r < 1e-14);
        for (x, e) in b[0].iter().zip([1.0, 1.0, 1.0]) {
            assert!((x - e).abs() < 1e-14);
        }
        // Same pattern, new values: the stored analysis is reused.
        let a2 = CsrMatrix::try_new(
            3,
            3,
            vec![0, 2, 5, 7],
            vec![0, 1, 0, 1, 2, 1, 2],
            vec![2.0, 1.0, 1.0, 3.0, 1.0, 1.0, 2.0],
        )
        .unwrap();
        let mut b = vec![vec![3.0, 5.0, 3.0], vec![2.0, 1.0, 1.0]];
        solver.solve(a2.view(), &mut b).unwrap();
        assert!(b[0].iter().all(|x| (x - 1.0).abs() < 1e-14));
        assert!(relative_residual(a2.view(), &b[1], &[2.0, 1.0, 1.0]) < 1e-14);
    }

    #[test]
    fn singular_matrix_is_an_error() {
        let a = CsrMatrix::try_new(
            2,
            2,
            vec![0, 2, 4],
            vec![0, 1, 0, 1],
            vec![1.0, 2.0, 2.0, 4.0],
        )
        .unwrap();
        let mut b = vec![vec![1.0, 1.0]];
        assert!(matches!(
            LuSolver::new().solve(a.view(), &mut b),
            Err(SolveError::Inaccurate { .. })
        ));
        assert_eq!(
            b,
            vec![vec![1.0, 1.0]],
            "the right-hand side is kept on error"
        );
    }
}
