//! Block, right-preconditioned, warm-started BiCGStab (see the parent module's docs).

use super::ilu::{Prec, Preconditioner};
use super::{SolveError, SolveStats};
use quadfit_assembly::CsrView;
use rayon::prelude::*;

/// Rows per chunk of the fixed-order reductions: the partial sums of these chunks are added in
/// chunk order, so dot products do not depend on the thread count.
const REDUCTION_CHUNK_ROWS: usize = 4096;
/// Rows per task of the element-wise vector updates and matrix products.
pub(super) const UPDATE_CHUNK_ROWS: usize = 1024;
/// `|cos ∠(a, b)|` below which a BiCGStab inner product counts as a breakdown.
const BREAKDOWN_COSINE: f64 = 1e-30;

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
