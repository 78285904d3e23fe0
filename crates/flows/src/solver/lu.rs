//! Sparse LU with the symbolic analysis reused (see the parent module's docs).

use super::{relative_residual, SolveError};
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::Mat;
use quadfit_assembly::CsrView;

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
        accept_direct_solutions(a, rhs.as_ref(), b)
    }
}

/// Copies the columns of `x` (the solutions of a direct solve of `A X = B`) into `b` if every
/// column is finite with relative residual at most [`DIRECT_RESIDUAL_TOLERANCE`]; returns the
/// largest residual. On error `b` is untouched. Shared by LU and Cholesky.
pub(crate) fn accept_direct_solutions(
    a: CsrView,
    x: faer::MatRef<'_, f64>,
    b: &mut [Vec<f64>],
) -> Result<f64, SolveError> {
    let n = a.nrows();
    let mut worst = 0.0f64;
    let mut solutions = Vec::with_capacity(b.len());
    for (j, col) in b.iter().enumerate() {
        let xj: Vec<f64> = (0..n).map(|i| x[(i, j)]).collect();
        let residual = relative_residual(a, &xj, col);
        // NaN must fail (f64::max would drop it), so it is tested explicitly.
        if residual.is_nan()
            || residual > DIRECT_RESIDUAL_TOLERANCE
            || xj.iter().any(|v| !v.is_finite())
        {
            return Err(SolveError::Inaccurate {
                residual,
                tolerance: DIRECT_RESIDUAL_TOLERANCE,
            });
        }
        worst = worst.max(residual);
        solutions.push(xj);
    }
    for (col, xj) in b.iter_mut().zip(solutions) {
        *col = xj;
    }
    Ok(worst)
}
