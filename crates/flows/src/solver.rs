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

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::Mat;
use quadfit_assembly::CsrView;
use rayon::prelude::*;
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

/// Rows per chunk of the fixed-order reductions: the partial sums of these chunks are added in
/// chunk order, so dot products do not depend on the thread count.
const REDUCTION_CHUNK_ROWS: usize = 4096;
/// Rows per task of the element-wise vector updates and matrix products.
const UPDATE_CHUNK_ROWS: usize = 1024;
/// `|cos ∠(a, b)|` below which a BiCGStab inner product counts as a breakdown.
const BREAKDOWN_COSINE: f64 = 1e-30;

/// Preconditioner of [`BiCgStabSolver`] (applied on the right, so the residual the iteration
/// tracks is the residual of `A x = b` itself).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Preconditioner {
    /// No preconditioning.
    None,
    /// Jacobi: `M = diag(A)` (rows with a zero or missing diagonal are left unscaled).
    Jacobi,
    /// Incomplete LU with level-of-fill `k`, ILU(k): `M = L U` keeping the entries of `A` (level
    /// 0) and the fill of level `≤ k` (fill from entries of levels `a`, `b` has level
    /// `a + b + 1`); ILU(0) has the pattern of `A`. Refactored on every solve, sequential
    /// triangular solves: fewer iterations than Jacobi, dearer per iteration.
    Ilu(usize),
}

impl Default for Preconditioner {
    /// [`Preconditioner::Ilu`] with fill level 1.
    fn default() -> Self {
        Preconditioner::Ilu(1)
    }
}

/// Right-preconditioned BiCGStab (van der Vorst 1992) for nonsymmetric sparse `A`.
///
/// * The columns of one [`solve`](Self::solve) call are iterated as a block, in lock step: each
///   product with `A` (and each triangular solve of ILU(0)) is one pass over the matrix for all
///   columns; every column has its own scalars and stops on its own (converged columns are
///   frozen while the others go on).
/// * Warm start: the solution of column `j` is kept and is the initial guess of column `j` in
///   the next call (if it has the right length); the first call starts from zero. A failed call
///   keeps the previous guesses.
/// * Convergence: `‖b − A x‖ / ‖b‖ ≤ tolerance` for every column, checked on the true residual
///   at the end (a column whose recursively updated residual drifted below the tolerance while
///   the true one did not is restarted from its current iterate). `b = 0` gives `x = 0`.
/// * Failure — iteration limit, breakdown, non-finite values — is [`SolveError::NotConverged`];
///   `b` is untouched on error.
/// * Deterministic: products sum each row in order, dot products add fixed chunks in a fixed
///   order, so the result is bit-identical whatever the rayon thread count.
#[derive(Debug, Clone, Default)]
pub struct BiCgStabSolver {
    /// Settings (may be changed between calls).
    pub options: BiCgStabOptions,
    previous: Vec<Vec<f64>>,
}

/// Settings of [`BiCgStabSolver`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BiCgStabOptions {
    /// Relative residual to reach (default `1e-10`).
    pub tolerance: f64,
    /// Iteration limit per call, restarts included (default 1000; an iteration is two products
    /// with `A`).
    pub max_iterations: usize,
    /// Preconditioner (default [`Preconditioner::Ilu`]`(1)`).
    pub preconditioner: Preconditioner,
    /// Start from the previous solutions (default `true`).
    pub warm_start: bool,
}

impl Default for BiCgStabOptions {
    fn default() -> Self {
        Self {
            tolerance: 1e-10,
            max_iterations: 1000,
            preconditioner: Preconditioner::default(),
            warm_start: true,
        }
    }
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

/// The preconditioner built for one solve.
enum Prec {
    None,
    Jacobi(Vec<f64>),
    /// ILU(k) factors: unit lower `L` (strictly lower part) and upper `U` (diagonal first in
    /// each row), both CSR.
    Ilu(IluFactors),
}

/// CSR factors of an incomplete LU.
struct IluFactors {
    l_ptr: Vec<usize>,
    l_col: Vec<usize>,
    l_val: Vec<f64>,
    u_ptr: Vec<usize>,
    u_col: Vec<usize>,
    u_val: Vec<f64>,
}

impl Prec {
    fn build(kind: Preconditioner, a: CsrView) -> Result<Self, SolveError> {
        let n = a.nrows();
        Ok(match kind {
            Preconditioner::None => Prec::None,
            Preconditioner::Jacobi => Prec::Jacobi(
                (0..n)
                    .map(|i| match a.get(i, i) {
                        d if d != 0.0 && d.is_finite() => 1.0 / d,
                        _ => 1.0,
                    })
                    .collect(),
            ),
            Preconditioner::Ilu(fill) => Prec::Ilu(iluk(a, fill)?),
        })
    }

    /// `z = M⁻¹ y` for the interleaved block (`k` columns).
    fn apply(&self, a: CsrView, k: usize, y: &[f64], z: &mut [f64]) {
        match self {
            Prec::None => z.copy_from_slice(y),
            Prec::Jacobi(dinv) => z
                .par_chunks_mut(k * UPDATE_CHUNK_ROWS)
                .zip(y.par_chunks(k * UPDATE_CHUNK_ROWS))
                .enumerate()
                .for_each(|(ci, (z, y))| {
                    let rows = z.chunks_mut(k).zip(y.chunks(k));
                    for (i, (zi, yi)) in rows.enumerate() {
                        let d = dinv[ci * UPDATE_CHUNK_ROWS + i];
                        for (zc, yc) in zi.iter_mut().zip(yi) {
                            *zc = yc * d;
                        }
                    }
                }),
            Prec::Ilu(f) => {
                // L w = y (unit diagonal), in place in z.
                for i in 0..a.nrows() {
                    for c in 0..k {
                        let mut acc = y[i * k + c];
                        for p in f.l_ptr[i]..f.l_ptr[i + 1] {
                            acc -= f.l_val[p] * z[f.l_col[p] * k + c];
                        }
                        z[i * k + c] = acc;
                    }
                }
                // U z = w.
                for i in (0..a.nrows()).rev() {
                    let d = f.u_ptr[i];
                    for c in 0..k {
                        let mut acc = z[i * k + c];
                        for p in d + 1..f.u_ptr[i + 1] {
                            acc -= f.u_val[p] * z[f.u_col[p] * k + c];
                        }
                        z[i * k + c] = acc / f.u_val[d];
                    }
                }
            }
        }
    }
}

/// ILU(k) of `a`, row by row (IKJ): row `i` of `A` is scattered into a dense work row, the
/// lower entries are eliminated in increasing column order with the finished rows of `U`, and
/// fill of level `> fill` is dropped.
fn iluk(a: CsrView, fill: usize) -> Result<IluFactors, SolveError> {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    let n = a.nrows();
    let mut f = IluFactors {
        l_ptr: vec![0],
        l_col: Vec::new(),
        l_val: Vec::new(),
        u_ptr: vec![0],
        u_col: Vec::new(),
        u_val: Vec::new(),
    };
    // Levels of the U entries (for the fill levels of later rows).
    let mut u_lev: Vec<usize> = Vec::new();
    let mut value = vec![0.0; n];
    let mut level = vec![usize::MAX; n];
    let mut upper: Vec<usize> = Vec::new();
    let mut lower = BinaryHeap::new();
    let mut lower_done: Vec<usize> = Vec::new();
    for i in 0..n {
        let (cols, vals) = a.row(i);
        upper.clear();
        lower_done.clear();
        for (&j, &v) in cols.iter().zip(vals) {
            value[j] = v;
            level[j] = 0;
            if j < i {
                lower.push(Reverse(j));
            } else {
                upper.push(j);
            }
        }
        if level[i] != 0 {
            level[i] = 0;
            value[i] = 0.0;
            upper.push(i);
        }
        while let Some(Reverse(kk)) = lower.pop() {
            lower_done.push(kk);
            let d = f.u_ptr[kk];
            let l = value[kk] / f.u_val[d];
            value[kk] = l;
            let lev_k = level[kk];
            let row = d + 1..f.u_ptr[kk + 1];
            for ((&j, &u), &lev_u) in f.u_col[row.clone()]
                .iter()
                .zip(&f.u_val[row.clone()])
                .zip(&u_lev[row])
            {
                let new_level = lev_k + lev_u + 1;
                if level[j] == usize::MAX {
                    if new_level > fill {
                        continue;
                    }
                    level[j] = new_level;
                    value[j] = 0.0;
                    if j < i {
                        lower.push(Reverse(j));
                    } else {
                        upper.push(j);
                    }
                } else {
                    level[j] = level[j].min(new_level);
                }
                value[j] -= l * u;
            }
        }
        for &j in &lower_done {
            f.l_col.push(j);
            f.l_val.push(value[j]);
            level[j] = usize::MAX;
        }
        f.l_ptr.push(f.l_col.len());
        let pivot = value[i];
        if pivot == 0.0 || !pivot.is_finite() {
            return Err(SolveError::Numeric(format!(
                "ILU({fill}): zero or non-finite pivot {pivot} at row {i}"
            )));
        }
        upper.sort_unstable();
        for &j in &upper {
            f.u_col.push(j);
            f.u_val.push(value[j]);
            u_lev.push(level[j]);
            level[j] = usize::MAX;
        }
        f.u_ptr.push(f.u_col.len());
    }
    Ok(f)
}

/// `y = A x` for the interleaved block (`k` columns), rows in parallel, each summed in order.
fn mul_block(a: CsrView, k: usize, x: &[f64], y: &mut [f64]) {
    y.par_chunks_mut(k * UPDATE_CHUNK_ROWS)
        .enumerate()
        .for_each(|(ci, y)| {
            for (local, yi) in y.chunks_mut(k).enumerate() {
                let (cols, vals) = a.row(ci * UPDATE_CHUNK_ROWS + local);
                for c0 in (0..k).step_by(4) {
                    let m = (k - c0).min(4);
                    let mut acc = [0.0f64; 4];
                    for (&j, &v) in cols.iter().zip(vals) {
                        let xj = &x[j * k + c0..j * k + c0 + m];
                        for (s, xv) in acc.iter_mut().zip(xj) {
                            *s += v * xv;
                        }
                    }
                    yi[c0..c0 + m].copy_from_slice(&acc[..m]);
                }
            }
        });
}

/// Per-column sums `Σ_i f(i·k + c)` (M sums at once) over the interleaved block, in fixed
/// chunks added in order.
fn block_sums<const M: usize>(
    k: usize,
    len: usize,
    f: impl Fn(usize) -> [f64; M] + Sync,
) -> Vec<[f64; M]> {
    let chunk = REDUCTION_CHUNK_ROWS * k;
    let partials: Vec<Vec<[f64; M]>> = (0..len.div_ceil(chunk))
        .into_par_iter()
        .map(|ci| {
            let mut acc = vec![[0.0; M]; k];
            for start in (ci * chunk..len.min((ci + 1) * chunk)).step_by(k) {
                for (c, s) in acc.iter_mut().enumerate() {
                    let v = f(start + c);
                    for (sm, vm) in s.iter_mut().zip(v) {
                        *sm += vm;
                    }
                }
            }
            acc
        })
        .collect();
    let mut total = vec![[0.0; M]; k];
    for part in partials {
        for (t, p) in total.iter_mut().zip(part) {
            for (tm, pm) in t.iter_mut().zip(p) {
                *tm += pm;
            }
        }
    }
    total
}

/// `f(column, index, &mut out[index])` for every entry of the active columns, rows in parallel.
fn update1(k: usize, active: &[bool], out: &mut [f64], f: impl Fn(usize, usize, &mut f64) + Sync) {
    let chunk = k * UPDATE_CHUNK_ROWS;
    out.par_chunks_mut(chunk).enumerate().for_each(|(ci, o)| {
        for (local, row) in o.chunks_mut(k).enumerate() {
            let base = ci * chunk + local * k;
            for (c, o) in row.iter_mut().enumerate().filter(|(c, _)| active[*c]) {
                f(c, base + c, o);
            }
        }
    });
}

/// [`update1`] with two outputs.
fn update2(
    k: usize,
    active: &[bool],
    out1: &mut [f64],
    out2: &mut [f64],
    f: impl Fn(usize, usize, &mut f64, &mut f64) + Sync,
) {
    let chunk = k * UPDATE_CHUNK_ROWS;
    out1.par_chunks_mut(chunk)
        .zip(out2.par_chunks_mut(chunk))
        .enumerate()
        .for_each(|(ci, (o1, o2))| {
            for (local, (r1, r2)) in o1.chunks_mut(k).zip(o2.chunks_mut(k)).enumerate() {
                let base = ci * chunk + local * k;
                for (c, (a, b)) in r1.iter_mut().zip(r2.iter_mut()).enumerate() {
                    if active[c] {
                        f(c, base + c, a, b);
                    }
                }
            }
        });
}

/// Whether `|x| ≤ BREAKDOWN_COSINE · scale` or `x` is not finite.
fn breaks_down(x: f64, scale: f64) -> bool {
    !x.is_finite() || x.abs() <= BREAKDOWN_COSINE * scale
}

impl BiCgStabSolver {
    /// A solver with the default settings and no previous solutions.
    pub fn new() -> Self {
        Self::default()
    }

    /// A solver with these settings and no previous solutions.
    pub fn with_options(options: BiCgStabOptions) -> Self {
        Self {
            options,
            previous: Vec::new(),
        }
    }

    /// Forgets the previous solutions (the next call starts from zero).
    pub fn reset(&mut self) {
        self.previous.clear();
    }

    /// Uses `guess` (one vector per right-hand-side column) as the initial guess of the next
    /// call instead of the previous solutions.
    pub fn set_initial_guess(&mut self, guess: Vec<Vec<f64>>) {
        self.previous = guess;
    }

    /// Solves `A X = B` for the columns of `b` (overwritten with `X` on success, untouched on
    /// error). Panics if `a` is not square or a column's length is not `a.nrows()`.
    pub fn solve(&mut self, a: CsrView, b: &mut [Vec<f64>]) -> Result<SolveStats, SolveError> {
        let n = a.nrows();
        assert_eq!(a.ncols(), n, "A must be square");
        assert!(b.iter().all(|col| col.len() == n), "b has the wrong length");
        let k = b.len();
        if k == 0 || n == 0 {
            return Ok(SolveStats {
                iterations: 0,
                residual: 0.0,
            });
        }
        let len = n * k;
        let prec =
            Prec::build(self.options.preconditioner, a).map_err(|_| SolveError::NotConverged {
                iterations: 0,
                residual: f64::NAN,
            })?;

        // Interleaved blocks: entry (i, c) at i·k + c.
        let bb: Vec<f64> = (0..len).map(|idx| b[idx % k][idx / k]).collect();
        let mut x = vec![0.0; len];
        if self.options.warm_start {
            for (c, prev) in self.previous.iter().enumerate().take(k) {
                if prev.len() == n {
                    for (i, &v) in prev.iter().enumerate() {
                        x[i * k + c] = v;
                    }
                }
            }
        }
        let bnorm: Vec<f64> = block_sums(k, len, |i| [bb[i] * bb[i]])
            .iter()
            .map(|s| s[0].sqrt().max(f64::MIN_POSITIVE))
            .collect();
        let tol = self.options.tolerance;
        let true_residuals = |x: &[f64], ax: &mut [f64]| -> Vec<f64> {
            mul_block(a, k, x, ax);
            block_sums(k, len, |i| [(bb[i] - ax[i]).powi(2)])
                .iter()
                .zip(&bnorm)
                .map(|(s, nb)| s[0].sqrt() / nb)
                .collect()
        };
        let fail = |x: &[f64], it: usize| {
            let mut ax = vec![0.0; len];
            let worst = true_residuals(x, &mut ax).into_iter().fold(0.0f64, |w, r| {
                if r.is_nan() {
                    r
                } else {
                    w.max(r)
                }
            });
            SolveError::NotConverged {
                iterations: it,
                residual: worst,
            }
        };
        let mut r = vec![0.0; len];
        let mut rhat = vec![0.0; len];
        let mut p = vec![0.0; len];
        let mut v = vec![0.0; len];
        let mut phat = vec![0.0; len];
        let mut shat = vec![0.0; len];
        let mut t = vec![0.0; len];
        let mut iterations = vec![0usize; k];
        let mut it = 0usize;
        // Columns still iterating; a column leaves when its recursive residual meets the
        // tolerance and is restarted from its iterate if its true residual does not.
        let mut active = vec![false; k];
        let mut restart = vec![true; k];
        let mut rho = vec![0.0; k];
        let mut rho_old = vec![1.0; k];
        let mut alpha = vec![1.0; k];
        let mut omega = vec![1.0; k];
        let mut rnorm = vec![0.0; k];
        let mut rhat_norm = vec![0.0; k];
        let mut beta = vec![0.0; k];
        let mut half = vec![false; k];
        let residual = loop {
            if restart.iter().any(|&s| s) {
                // r = r̂ = b − A x, p = v = 0 for the columns (re)starting.
                mul_block(a, k, &x, &mut t);
                update2(k, &restart, &mut r, &mut rhat, |_, i, ri, rh| {
                    *ri = bb[i] - t[i];
                    *rh = *ri;
                });
                update2(k, &restart, &mut p, &mut v, |_, _, pi, vi| {
                    *pi = 0.0;
                    *vi = 0.0;
                });
                let sums = block_sums(k, len, |i| [r[i] * r[i]]);
                for c in 0..k {
                    if !restart[c] {
                        continue;
                    }
                    rnorm[c] = sums[c][0].sqrt();
                    rhat_norm[c] = rnorm[c];
                    rho[c] = sums[c][0];
                    rho_old[c] = 1.0;
                    alpha[c] = 1.0;
                    omega[c] = 1.0;
                    restart[c] = false;
                    let res = rnorm[c] / bnorm[c];
                    if res.is_nan() {
                        return Err(fail(&x, it));
                    }
                    active[c] = res > tol;
                }
            }
            if active.iter().all(|&on| !on) {
                // Verify the true residuals; restart the columns that drifted.
                let res = true_residuals(&x, &mut t);
                for c in 0..k {
                    // NaN restarts too (and then fails).
                    restart[c] = res[c].is_nan() || res[c] > tol;
                }
                if restart.iter().all(|&s| !s) {
                    break res.into_iter().fold(0.0f64, f64::max);
                }
                continue;
            }
            if it == self.options.max_iterations {
                return Err(fail(&x, it));
            }
            it += 1;
            for c in (0..k).filter(|&c| active[c]) {
                iterations[c] += 1;
                if breaks_down(rho[c], rhat_norm[c] * rnorm[c]) {
                    return Err(fail(&x, it));
                }
                beta[c] = (rho[c] / rho_old[c]) * (alpha[c] / omega[c]);
            }
            update1(k, &active, &mut p, |c, i, pi| {
                *pi = r[i] + beta[c] * (*pi - omega[c] * v[i]);
            });
            prec.apply(a, k, &p, &mut phat);
            mul_block(a, k, &phat, &mut v);
            let rv = block_sums(k, len, |i| [rhat[i] * v[i], v[i] * v[i]]);
            for c in (0..k).filter(|&c| active[c]) {
                if breaks_down(rv[c][0], rhat_norm[c] * rv[c][1].sqrt()) {
                    return Err(fail(&x, it));
                }
                alpha[c] = rho[c] / rv[c][0];
            }
            // s = r − α v, stored in r.
            update1(k, &active, &mut r, |c, i, ri| *ri -= alpha[c] * v[i]);
            let ss = block_sums(k, len, |i| [r[i] * r[i]]);
            for c in 0..k {
                half[c] = active[c] && ss[c][0].sqrt() / bnorm[c] <= tol;
            }
            update1(k, &half, &mut x, |c, i, xi| *xi += alpha[c] * phat[i]);
            for c in 0..k {
                active[c] &= !half[c];
            }
            if active.iter().all(|&on| !on) {
                continue;
            }
            prec.apply(a, k, &r, &mut shat);
            mul_block(a, k, &shat, &mut t);
            let ts = block_sums(k, len, |i| [t[i] * r[i], t[i] * t[i], r[i] * r[i]]);
            for c in (0..k).filter(|&c| active[c]) {
                if ts[c][1].is_nan()
                    || ts[c][1] <= 0.0
                    || breaks_down(ts[c][0], (ts[c][1] * ts[c][2]).sqrt())
                {
                    return Err(fail(&x, it));
                }
                omega[c] = ts[c][0] / ts[c][1];
            }
            update2(k, &active, &mut x, &mut r, |c, i, xi, ri| {
                *xi += alpha[c] * phat[i] + omega[c] * shat[i];
                *ri -= omega[c] * t[i];
            });
            let sums = block_sums(k, len, |i| [rhat[i] * r[i], r[i] * r[i]]);
            for c in 0..k {
                if !active[c] {
                    continue;
                }
                rho_old[c] = rho[c];
                rho[c] = sums[c][0];
                rnorm[c] = sums[c][1].sqrt();
                let res = rnorm[c] / bnorm[c];
                if res.is_nan() {
                    return Err(fail(&x, it));
                }
                active[c] = res > tol;
            }
        };
        if x.iter().any(|v| !v.is_finite()) {
            return Err(fail(&x, it));
        }
        for (c, col) in b.iter_mut().enumerate() {
            for (i, out) in col.iter_mut().enumerate() {
                *out = x[i * k + c];
            }
        }
        self.previous = b.to_vec();
        Ok(SolveStats {
            iterations: iterations.into_iter().max().unwrap_or(0),
            residual,
        })
    }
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
