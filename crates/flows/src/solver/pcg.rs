//! Preconditioned conjugate gradients for symmetric positive definite systems ([`pcg`]).
//!
//! For `A s = b` (`A`: `N×N` SPD CSR, `b`: `N`) and an SPD preconditioner `P⁻¹` (any map
//! `r ↦ z = P⁻¹ r`), from `s₀ = 0` ([`pcg`]) or a guess ([`pcg_from`]):
//!
//! ```text
//! r₀ = b − A s₀, z₀ = P⁻¹r₀, p₀ = z₀;
//! αₖ = rₖᵀzₖ / pₖᵀA pₖ,  sₖ₊₁ = sₖ + αₖpₖ,  rₖ₊₁ = rₖ − αₖA pₖ,
//! zₖ₊₁ = P⁻¹rₖ₊₁,  βₖ = rₖ₊₁ᵀzₖ₊₁ / rₖᵀzₖ,  pₖ₊₁ = zₖ₊₁ + βₖpₖ,
//! ```
//!
//! until `‖rₖ‖ ≤ tolerance · ‖b‖`. Every iterate lowers the quadratic
//! `q(s) = ½ sᵀA s − bᵀs` below `q(s₀)`; with `q(s₀) ≤ q(0) = 0` that gives
//! `bᵀsₖ > ½ sₖᵀA sₖ > 0`: for a model step `A s = −g` even an unconverged iterate is a descent
//! direction (`gᵀsₖ < 0`). [`pcg_from`] therefore starts from zero instead of a guess with
//! `q(s₀) = −½ s₀ᵀ(b + r₀) ≥ 0`.
//!
//! Hand-written rather than `faer::matrix_free::conjugate_gradient` because the preconditioner
//! here is a sparse Cholesky factor applied by [`crate::cholesky`], which faer's `Precond` trait
//! would have to wrap together with its `MemStack` plumbing, for a loop of a dozen lines; the
//! dot products are sequential sums in index order, so the result does not depend on the thread
//! count.

use super::SolveError;
use quadfit_assembly::CsrView;

/// What a [`pcg`] call did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PcgStats {
    /// Iterations (products with `A`).
    pub iterations: usize,
    /// `‖b − A s‖ / ‖b‖` of the recursively updated residual at exit.
    pub residual: f64,
    /// Whether the residual reached the tolerance (otherwise the iteration limit stopped it).
    pub converged: bool,
}

/// `Σ_i x_i y_i` in index order.
fn dot(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).map(|(a, b)| a * b).sum()
}

/// Solves `A s = b` by conjugate gradients preconditioned with `precondition(r, z)`:
/// `z = P⁻¹ r` (module docs), from `s = 0`, to `‖r‖ ≤ tolerance · ‖b‖` within `max_iterations`.
///
/// Returns the last iterate also when the limit stops it (`converged: false`): it is still a
/// descent direction of the model (module docs). `b = 0` gives `s = 0`. A breakdown
/// (`pᵀA p ≤ 0` or `rᵀz ≤ 0`: `A` or `P` not positive definite, or a non-finite value) is
/// [`SolveError::NotConverged`].
///
/// # Panics
///
/// If `a` is not square or `b.len() != a.nrows()`.
pub fn pcg(
    a: CsrView,
    b: &[f64],
    precondition: impl FnMut(&[f64], &mut [f64]),
    tolerance: f64,
    max_iterations: usize,
) -> Result<(Vec<f64>, PcgStats), SolveError> {
    pcg_from(a, b, None, precondition, tolerance, max_iterations)
}

/// [`pcg`] from the guess `initial` (`N`; `None`: zero), or from zero where the guess's model
/// value `q(s₀)` is not below `q(0) = 0` (module docs: so every iterate stays a descent direction
/// of the model). One product with `A` more than [`pcg`] for the initial residual.
///
/// # Panics
///
/// If `a` is not square, or `b` or `initial` does not have `a.nrows()` entries.
pub fn pcg_from(
    a: CsrView,
    b: &[f64],
    initial: Option<&[f64]>,
    mut precondition: impl FnMut(&[f64], &mut [f64]),
    tolerance: f64,
    max_iterations: usize,
) -> Result<(Vec<f64>, PcgStats), SolveError> {
    let n = a.nrows();
    assert_eq!(a.ncols(), n, "A must be square");
    assert_eq!(b.len(), n, "b has the wrong length");
    let b_norm = dot(b, b).sqrt();
    if b_norm == 0.0 {
        return Ok((
            vec![0.0; n],
            PcgStats {
                iterations: 0,
                residual: 0.0,
                converged: true,
            },
        ));
    }
    let (mut s, mut r) = start(a, b, initial);
    let relative_residual = |r: &[f64]| dot(r, r).sqrt() / b_norm;
    let converged = |iterations: usize, residual: f64| PcgStats {
        iterations,
        residual,
        converged: true,
    };
    let residual = relative_residual(&r);
    if residual <= tolerance {
        return Ok((s, converged(0, residual)));
    }
    let mut z = vec![0.0; n];
    precondition(&r, &mut z);
    let mut p = z.clone();
    let mut rz = dot(&r, &z);
    for k in 0..max_iterations {
        let ap = a.mul_vec(&p);
        let pap = dot(&p, &ap);
        if !(pap > 0.0 && rz > 0.0) {
            return Err(SolveError::NotConverged {
                iterations: k,
                residual: relative_residual(&r),
            });
        }
        let alpha = rz / pap;
        for i in 0..n {
            s[i] += alpha * p[i];
            r[i] -= alpha * ap[i];
        }
        // Checked before preconditioning: a converged iterate needs no further `z`.
        let residual = relative_residual(&r);
        if residual <= tolerance {
            return Ok((s, converged(k + 1, residual)));
        }
        precondition(&r, &mut z);
        let rz_next = dot(&r, &z);
        let beta = rz_next / rz;
        rz = rz_next;
        for i in 0..n {
            p[i] = z[i] + beta * p[i];
        }
    }
    let residual = dot(&r, &r).sqrt() / b_norm;
    if !residual.is_finite() {
        return Err(SolveError::NotConverged {
            iterations: max_iterations,
            residual,
        });
    }
    let stats = PcgStats {
        iterations: max_iterations,
        residual,
        converged: residual <= tolerance,
    };
    Ok((s, stats))
}

/// `(s₀, b − A s₀)`: the guess if its model value `q(s₀) = −½ s₀ᵀ(b + r₀)` is below zero, else
/// `(0, b)` (module docs).
fn start(a: CsrView, b: &[f64], initial: Option<&[f64]>) -> (Vec<f64>, Vec<f64>) {
    let n = b.len();
    if let Some(s0) = initial {
        assert_eq!(s0.len(), n, "the initial guess has the wrong length");
        let a_s0 = a.mul_vec(s0);
        let r0: Vec<f64> = b.iter().zip(&a_s0).map(|(b, x)| b - x).collect();
        let q0 = -0.5
            * s0.iter()
                .zip(b.iter().zip(&r0))
                .map(|(s, (b, r))| s * (b + r))
                .sum::<f64>();
        if q0 < 0.0 {
            return (s0.to_vec(), r0);
        }
    }
    (vec![0.0; n], b.to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadfit_assembly::CsrMatrix;

    /// `c I + graph Laplacian` of a path of `n` vertices (SPD, tridiagonal).
    fn path(n: usize, c: f64) -> CsrMatrix {
        let (mut rp, mut ci, mut v) = (vec![0], Vec::new(), Vec::new());
        for i in 0..n {
            let mut deg = 0.0;
            if i > 0 {
                ci.push(i - 1);
                v.push(-1.0);
                deg += 1.0;
            }
            ci.push(i);
            v.push(0.0);
            let diag = v.len() - 1;
            if i + 1 < n {
                ci.push(i + 1);
                v.push(-1.0);
                deg += 1.0;
            }
            v[diag] = c + deg;
            rp.push(ci.len());
        }
        CsrMatrix::try_new(n, n, rp, ci, v).unwrap()
    }

    #[test]
    fn converges_to_the_solution_and_stops_on_the_tolerance() {
        let a = path(200, 0.01);
        let x: Vec<f64> = (0..200).map(|i| (i as f64 * 0.37).sin()).collect();
        let b = a.view().mul_vec(&x);
        let jacobi: Vec<f64> = (0..200)
            .map(|i| 1.0 / a.view().row(i).1[1.min(i)])
            .collect();
        let (s, stats) = pcg(
            a.view(),
            &b,
            |r, z| {
                z.iter_mut()
                    .zip(r)
                    .zip(&jacobi)
                    .for_each(|((z, r), d)| *z = r * d)
            },
            1e-12,
            1000,
        )
        .unwrap();
        assert!(
            stats.converged && stats.residual <= 1e-12 && stats.iterations > 1,
            "{stats:?}"
        );
        let err = s
            .iter()
            .zip(&x)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-6, "max error {err}");
    }

    #[test]
    fn an_exact_preconditioner_converges_in_one_iteration() {
        // P = A for the diagonal A = 3 I.
        let a = path(1, 3.0);
        let (s, stats) = pcg(a.view(), &[6.0], |r, z| z[0] = r[0] / 3.0, 1e-14, 10).unwrap();
        assert_eq!((s[0], stats.iterations), (2.0, 1));
    }

    #[test]
    fn unconverged_iterates_are_descent_directions_and_breakdowns_are_errors() {
        let a = path(100, 1e-3);
        let b: Vec<f64> = (0..100).map(|i| ((i * 31) % 7) as f64 - 3.0).collect();
        for iterations in 1..5 {
            let (s, stats) =
                pcg(a.view(), &b, |r, z| z.copy_from_slice(r), 1e-14, iterations).unwrap();
            assert!(!stats.converged);
            let sas: f64 = dot(&s, &a.view().mul_vec(&s));
            assert!(dot(&b, &s) > 0.5 * sas && sas > 0.0, "iterate {iterations}");
        }
        // An indefinite preconditioner breaks down with an error, not a wrong answer.
        let negate = |r: &[f64], z: &mut [f64]| z.iter_mut().zip(r).for_each(|(z, r)| *z = -r);
        let err = pcg(a.view(), &b, negate, 1e-10, 50);
        assert!(matches!(
            err,
            Err(SolveError::NotConverged { iterations: 0, .. })
        ));
        let (zero, _) = pcg(a.view(), &[0.0; 100], |_, _| {}, 1e-10, 5).unwrap();
        assert_eq!(zero, vec![0.0; 100]);
    }

    #[test]
    fn a_good_guess_saves_iterations_and_a_bad_one_is_replaced_by_zero() {
        let a = path(300, 0.05);
        let x: Vec<f64> = (0..300).map(|i| (i as f64 * 0.11).cos()).collect();
        let b = a.view().mul_vec(&x);
        let identity = |r: &[f64], z: &mut [f64]| z.copy_from_slice(r);
        let (_, cold) = pcg(a.view(), &b, identity, 1e-8, 1000).unwrap();
        let near: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(i, v)| v + 1e-4 * (i as f64).sin())
            .collect();
        let (s, warm) = pcg_from(a.view(), &b, Some(&near), identity, 1e-8, 1000).unwrap();
        assert!(
            warm.converged && warm.iterations < cold.iterations,
            "{warm:?} {cold:?}"
        );
        assert!(relative(&a, &s, &b) <= 1e-8);
        // −x has q(−x) = ½xᵀAx + xᵀAx > 0: the iteration starts from zero, as pcg does, and
        // its first iterate is the same.
        let bad: Vec<f64> = x.iter().map(|v| -v).collect();
        let (from_bad, _) = pcg_from(a.view(), &b, Some(&bad), identity, 1e-14, 1).unwrap();
        let (from_zero, _) = pcg(a.view(), &b, identity, 1e-14, 1).unwrap();
        assert_eq!(from_bad, from_zero);
    }

    /// `‖A s − b‖ / ‖b‖`.
    fn relative(a: &CsrMatrix, s: &[f64], b: &[f64]) -> f64 {
        let r: Vec<f64> = a
            .view()
            .mul_vec(s)
            .iter()
            .zip(b)
            .map(|(x, y)| x - y)
            .collect();
        dot(&r, &r).sqrt() / dot(b, b).sqrt()
    }
}
