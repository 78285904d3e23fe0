//! Sparse direct solves with the symbolic factorization reused across time steps.
//!
//! The flows' matrices keep one sparsity pattern for the whole run (the operators' pattern is
//! fixed by `quadfit_assembly::Operators::refresh`), so the symbolic LU analysis is done once and
//! each step only refactors numerically. faer's LU takes column-major matrices; a CSR matrix `A`
//! is, without a copy, the column-major `Aᵀ`, so `Aᵀ` is factored and `A x = b` is solved as the
//! transposed system.

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::Mat;
use quadfit_assembly::CsrView;
use thiserror::Error;

/// A linear solve failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SolveError {
    /// The symbolic analysis failed (out of memory, index overflow).
    #[error("symbolic LU analysis failed: {0}")]
    Symbolic(String),
    /// The numeric factorization failed (a zero pivot: the matrix is singular).
    #[error("LU factorization failed: {0}")]
    Numeric(String),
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
}

/// Sparse LU of matrices with one fixed pattern; the symbolic analysis of the first
/// factorization is reused by every later one.
#[derive(Debug, Default)]
pub struct LuSolver {
    symbolic: Option<SymbolicLu<usize>>,
}

/// Largest relative residual accepted from a direct solve.
pub const DIRECT_RESIDUAL_TOLERANCE: f64 = 1e-8;

impl LuSolver {
    /// A solver without a symbolic analysis yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Solves `A X = B` for the columns of `b` (overwritten with `X` on success, untouched on
    /// error), returning the largest relative residual over the columns. `a` must keep the
    /// pattern of the first call. A singular matrix shows up as a non-finite or inaccurate
    /// solution and is reported as [`SolveError::Inaccurate`].
    pub fn solve(&mut self, a: CsrView, b: &mut [Vec<f64>]) -> Result<f64, SolveError> {
        let at = a.as_faer().transpose();
        let symbolic = match &self.symbolic {
            Some(s) => s.clone(),
            None => {
                let s = SymbolicLu::try_new(at.symbolic())
                    .map_err(|e| SolveError::Symbolic(format!("{e:?}")))?;
                self.symbolic = Some(s.clone());
                s
            }
        };
        let lu = Lu::try_new_with_symbolic(symbolic, at)
            .map_err(|e| SolveError::Numeric(format!("{e:?}")))?;
        let n = a.nrows();
        let mut rhs = Mat::from_fn(n, b.len(), |i, j| b[j][i]);
        lu.solve_transpose_in_place(rhs.as_mut());
        let mut worst = 0.0f64;
        let mut solutions = Vec::with_capacity(b.len());
        for (j, col) in b.iter().enumerate() {
            let x: Vec<f64> = (0..n).map(|i| rhs[(i, j)]).collect();
            let residual = relative_residual(a, &x, col);
            // NaN must fail (f64::max would drop it), so it is tested explicitly.
            if residual.is_nan()
                || residual > DIRECT_RESIDUAL_TOLERANCE
                || x.iter().any(|v| !v.is_finite())
            {
                return Err(SolveError::Inaccurate {
                    residual,
                    tolerance: DIRECT_RESIDUAL_TOLERANCE,
                });
            }
            worst = worst.max(residual);
            solutions.push(x);
        }
        for (col, x) in b.iter_mut().zip(solutions) {
            *col = x;
        }
        Ok(worst)
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use quadfit_assembly::CsrMatrix;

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
