//! ILU(k) preconditioning of the BiCGStab solver.

use super::bicgstab::UPDATE_CHUNK_ROWS;
use super::SolveError;
use quadfit_assembly::CsrView;
use rayon::prelude::*;

/// Preconditioner of [`BiCgStabSolver`](super::BiCgStabSolver) (applied on the right, so the residual the iteration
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

/// The preconditioner built for one solve.
pub(super) enum Prec {
    None,
    Jacobi(Vec<f64>),
    /// ILU(k) factors: unit lower `L` (strictly lower part) and upper `U` (diagonal first in
    /// each row), both CSR.
    Ilu(IluFactors),
}

/// CSR factors of an incomplete LU.
pub(super) struct IluFactors {
    l_ptr: Vec<usize>,
    l_col: Vec<usize>,
    l_val: Vec<f64>,
    u_ptr: Vec<usize>,
    u_col: Vec<usize>,
    u_val: Vec<f64>,
}

impl Prec {
    pub(super) fn build(kind: Preconditioner, a: CsrView) -> Result<Self, SolveError> {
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
    pub(super) fn apply(&self, a: CsrView, k: usize, y: &[f64], z: &mut [f64]) {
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
pub(super) fn iluk(a: CsrView, fill: usize) -> Result<IluFactors, SolveError> {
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
