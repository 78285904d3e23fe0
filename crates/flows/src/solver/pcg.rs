//! Preconditioned conjugate gradients for symmetric positive definite systems ([`pcg`]).
//!
//! For `A s = b` (`A`: `N×N` SPD CSR, `b`: `N`) and an SPD preconditioner `P⁻¹` (any map
//! `r ↦ z = P⁻¹ r`), from `s₀ = 0`:
//!
//! ```text
//! r₀ = b, z₀ = P⁻¹r₀, p₀ = z₀;
//! αₖ = rₖᵀzₖ / pₖᵀA pₖ,  sₖ₊₁ = sₖ + αₖpₖ,  rₖ₊₁ = rₖ − αₖA pₖ,
//! zₖ₊₁ = P⁻¹rₖ₊₁,  βₖ = rₖ₊₁ᵀzₖ₊₁ / rₖᵀzₖ,  pₖ₊₁ = zₖ₊₁ + βₖpₖ,
//! ```
//!
//! until `‖rₖ‖ ≤ tolerance · ‖b‖`. Every iterate from zero lowers the quadratic
//! `q(s) = ½ sᵀA s − bᵀs` below `q(0) = 0`, so `bᵀsₖ > ½ sₖᵀA sₖ > 0`: for a model step
//! `A s = −g` even an unconverged iterate is a descent direction (`gᵀsₖ < 0`).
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
    mut precondition: impl FnMut(&[f64], &mut [f64]),
    tolerance: f64,
    max_iterations: usize,
) -> Result<(Vec<f64>, PcgStats), SolveError> {
    let n = a.nrows();
    assert_eq!(a.ncols(), n, "A must be square");
    assert_eq!(b.len(), n, "b has the wrong length");
    let mut s = vec![0.0; n];
    let b_norm = dot(b, b).sqrt();
    if b_norm == 0.0 {
        return Ok((
            s,
            PcgStats {
                iterations: 0,
                residual: 0.0,
                converged: true,
            },
        ));
    }
    let mut r = b.to_vec();
    let mut z = vec![0.0; n];
    precondition(&r, &mut z);
    let mut p = z.clone();
    let mut rz = dot(&r, &z);
    for k in 0..max_iterations {
        let residual = dot(&r, &r).sqrt() / b_norm;
        let stats = PcgStats {
            iterations: k,
            residual,
            converged: true,
        };
        if residual <= tolerance {
            return Ok((s, stats));
        }
        let ap = a.mul_vec(&p);
        let pap = dot(&p, &ap);
        if !(pap > 0.0 && rz > 0.0) {
            return Err(SolveError::NotConverged {
                iterations: k,
                residual,
            });
        }
        let alpha = rz / pap;
        for i in 0..n {
            s[i] += alpha * p[i];
            r[i] -= alpha * ap[i];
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
}
