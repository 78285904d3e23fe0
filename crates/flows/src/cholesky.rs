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
//! * Symbolic analysis, once per pattern, for two fill-reducing orderings:
//!   `faer::sparse::linalg::cholesky::factorize_symbolic_cholesky(A, Side::Lower, ordering,
//!   CholeskySymbolicParams { supernodal_flop_ratio_threshold:
//!   faer::sparse::linalg::SupernodalThreshold::AUTO, .. })` with `ordering` =
//!   `SymmetricOrdering::Amd` (faer's AMD) and `SymmetricOrdering::Custom(faer::perm::PermRef::
//!   new_checked(&perm, &inverse, N))` (`perm` from [`crate::ordering::nested_dissection`],
//!   faer's forward array: `perm[k]` = the vertex eliminated `k`-th), each returning a
//!   `faer::sparse::linalg::cholesky::SymbolicCholesky<usize>` (permutation, elimination tree,
//!   column counts, and the simplicial or supernodal structure — faer picks supernodal when the
//!   flop count per factor entry is high, as for the 2-ring patterns of the fourth-order flows).
//!   The two run side by side (`rayon::join`; each is sequential) and the one with the smaller
//!   factor storage `SymbolicCholesky::len_val()` is kept, AMD on a tie. On the 2-ring patterns
//!   of icospheres from 2562 to 655k vertices nested dissection wins (at 655k: 0.61× the storage
//!   and 0.28× the flops of AMD); below its leaf size (64) it is AMD itself and the two tie; on
//!   other patterns the comparison keeps whichever is better.
//! * Numeric factorization, every call, on the triangle of `P A Pᵀ` that faer reads, which is
//!   built here (its pattern once per analysis, its values each call, see `Triangle`) instead
//!   of faer's permuted copy of `A` that `SymbolicCholesky::factorize_numeric_llt` would make
//!   (`A_nnz` values and indices, 0.1 GB at 655k vertices):
//!   `faer::sparse::linalg::cholesky::supernodal::factorize_supernodal_numeric_llt(L_values,
//!   A_lower, faer::linalg::cholesky::llt::factor::LltRegularization::default(), symbolic, par,
//!   &mut faer::dyn_stack::MemStack, Spec::<LltParams, f64>::default())` with the workspace
//!   `supernodal::factorize_supernodal_numeric_llt_scratch::<usize, f64>(symbolic, par, ..)`,
//!   or `simplicial::factorize_simplicial_numeric_llt(L_values, A_upper, regularization,
//!   symbolic, stack)` with `simplicial::factorize_simplicial_numeric_llt_scratch::<usize,
//!   f64>(N)` (the structures of `SymbolicCholesky::raw()`). With the default (zero)
//!   regularization, a pivot that is not `> 0` (negative, zero or NaN) is
//!   `faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot`, reported as
//!   [`SolveError::NotPositiveDefinite`].
//! * A preconditioner's factor is computed in `f32` where it can be
//!   ([`CholeskySolver::factor_in_single_precision`]): the same two calls with `T = f32`
//!   (`factorize_supernodal_numeric_llt_scratch::<usize, f32>`, `&mut [f32]` values viewed
//!   with `bytemuck::cast_slice_mut` in the `Vec<f64>` storage), falling back to `f64` and
//!   rounding when that meets a non-positive pivot or a non-finite value.
//! * Solve: `faer::sparse::linalg::cholesky::LltRef::new(&symbolic, &L_values)
//!   .solve_in_place_with_conj(Conj::No, rhs, Par::Seq, stack)` (it applies the permutation),
//!   workspace from `SymbolicCholesky::solve_in_place_scratch::<f64>(k, Par::Seq)`. The kept
//!   factor's preconditioner solves ([`CholeskySolver::apply_inverse`]) instead run the two
//!   independent subtrees of a supernodal factor side by side ([`crate::subtree_solve`]), on
//!   `faer::sparse::linalg::cholesky::supernodal::SupernodalLltRef::supernode` blocks.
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
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, simplicial, supernodal, CholeskySymbolicParams, LltRef,
    SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, Mat, Par, Side};
use quadfit_assembly::{CsrMatrix, CsrView};

use crate::ordering::{inverse_permutation, nested_dissection};
#[cfg(doc)]
use crate::solver::DIRECT_RESIDUAL_TOLERANCE;
use crate::solver::{accept_direct_solutions, SolveError};
use crate::subtree_solve::{Scalar, SplitScratch, SubtreeSplit};

/// Sparse Cholesky of SPD matrices with one fixed pattern; symbolic analysis (ordering + etree) done once and reused.
///
/// * The analysis (AMD or nested-dissection ordering, elimination tree, supernodes) of the
///   first call is kept with its row offsets and the pattern of the triangle faer reads; a
///   later call whose row offsets and triangle entries (the CSR entries with column ≥ row) are
///   the same only refactors numerically. A call with a different pattern redoes the analysis
///   (so a wrong pattern can never reach faer's numeric factorization, which would panic or
///   read out of bounds of its structure). Entries below the diagonal are not read by faer and
///   not compared: an unsymmetric `A` is caught by the residual check.
/// * The factor storage is kept between calls (no reallocation per time step).
/// * Threading: see [`with_par`](Self::with_par); [`new`](Self::new) is sequential, and the
///   result is bit-identical whatever the rayon thread count.
pub struct CholeskySolver {
    par: Par,
    threshold: SupernodalThreshold,
    analysis: Option<Analysis>,
    /// Symbolic analyses done so far (for the tests).
    analyses: usize,
    /// Whether `analysis` holds the factor of the last successful [`solve`](Self::solve).
    factored: bool,
    /// Workspace of [`apply_inverse`](Self::apply_inverse), for the current analysis.
    solve_buffer: Option<MemBuffer>,
    /// Its `f32` workspace and right-hand side, for a factor kept in single precision.
    single_buffer: Option<(MemBuffer, Vec<f32>)>,
    /// The workspaces and permuted right-hand sides of the split solve, `f32` and `f64`.
    split_buffers: (SplitBuffer<f32>, SplitBuffer<f64>),
}

/// The workspace and the permuted right-hand side of [`SubtreeSplit::solve_in_place`].
type SplitBuffer<T> = (SplitScratch<T>, Vec<T>);

/// The symbolic analysis of one pattern, the pattern of the triangle that faer factors, and the
/// storage of the factor.
struct Analysis {
    /// The analysed CSR row offsets (`N + 1`).
    row_ptr: Vec<usize>,
    /// The triangle of `P A Pᵀ` read by faer's numeric factorization ([`Triangle`]).
    triangle: Triangle,
    symbolic: SymbolicCholesky<usize>,
    ordering: Ordering,
    /// The factor's values (`len_val`), or, when `single`, the factor rounded to `f32` in the
    /// first half of the same bytes, the storage then shrunk to that half
    /// ([`CholeskySolver::keep_in_single_precision`]) and grown again before the next numeric
    /// factorization.
    l_values: Vec<f64>,
    /// Whether `l_values` holds the `f32` factor.
    single: bool,
    /// The two independent subtrees of a supernodal factor, for
    /// [`CholeskySolver::apply_inverse`] (`None`: simplicial, or no such split).
    split: Option<SubtreeSplit>,
}

impl Analysis {
    /// The factor rounded to `f32` (when `single`).
    fn single_values(&self) -> &[f32] {
        &bytemuck::cast_slice::<f64, f32>(&self.l_values)[..self.symbolic.len_val()]
    }
}

/// Rounds `values` to `f32` in place: afterwards the first `values.len()` `f32` words of its
/// bytes hold them, in order. Going forward, word `k` is written after the `f64` that held it
/// (number `k / 2 ≤ k`) was read, so nothing is overwritten before it is read.
fn round_to_f32_in_place(values: &mut [f64]) {
    let words: &mut [u32] = bytemuck::cast_slice_mut(values);
    for k in 0..words.len() / 2 {
        let x: f64 = bytemuck::cast([words[2 * k], words[2 * k + 1]]);
        words[k] = (x as f32).to_bits();
    }
}

/// The pattern of the triangle of `P A Pᵀ` that faer's numeric factorization reads: the lower
/// one (row ≥ column) for the supernodal kind, the upper one for the simplicial kind. CSC, `N`
/// columns: column `j` has the row indices `idx[ptr[j]..ptr[j + 1]]` (unsorted, as faer's own
/// permuted copy).
///
/// It holds the CSR entries `(r, c)` of `A` with `c ≥ r` (the triangle faer analyses, see the
/// module docs), entry `(r, c)` going to `(i, j) = (inv[r], inv[c])` (`inv` the inverse of the
/// fill-reducing permutation), in column `min(i, j)` (lower) or `max(i, j)` (upper) and at the
/// next free position of that column, the entries taken in CSR order. [`Triangle::scatter`]
/// repeats that walk, so it both checks a matrix's pattern against the analysed one and places
/// its values; no copy of the whole pattern of `A` is kept, and faer's own permuted copy of `A`
/// (`A_nnz` values and indices) is not made.
struct Triangle {
    lower: bool,
    ptr: Vec<usize>,
    idx: Vec<usize>,
}

impl Triangle {
    /// Column and row of the CSR entry `(r, c)` in the triangle.
    #[inline]
    fn place(&self, inv: &[usize], r: usize, c: usize) -> (usize, usize) {
        let (i, j) = (inv[r], inv[c]);
        let (lo, hi) = if i < j { (i, j) } else { (j, i) };
        if self.lower {
            (lo, hi)
        } else {
            (hi, lo)
        }
    }

    /// The triangle of the CSR pattern `a` for the permutation with inverse `inv`.
    fn new(a: CsrView, inv: &[usize], lower: bool) -> Self {
        let n = a.nrows();
        let mut this = Self {
            lower,
            ptr: vec![0; n + 1],
            idx: Vec::new(),
        };
        let used = |r: usize| {
            let cols = &a.col_idx()[a.row_ptr()[r]..a.row_ptr()[r + 1]];
            cols.iter().copied().filter(move |&c| c >= r)
        };
        for r in 0..n {
            for c in used(r) {
                let (col, _) = this.place(inv, r, c);
                this.ptr[col + 1] += 1;
            }
        }
        for j in 0..n {
            this.ptr[j + 1] += this.ptr[j];
        }
        let mut next = this.ptr[..n].to_vec();
        this.idx = vec![0; this.ptr[n]];
        for r in 0..n {
            for c in used(r) {
                let (col, row) = this.place(inv, r, c);
                this.idx[next[col]] = row;
                next[col] += 1;
            }
        }
        this
    }

    /// Whether the used entries of `a` (row offsets already checked equal) have the analysed
    /// pattern; with `values`, also writes their values at their triangle positions.
    fn scatter(&self, a: CsrView, inv: &[usize], mut values: Option<&mut [f64]>) -> bool {
        let n = a.nrows();
        let mut next = self.ptr[..n].to_vec();
        let mut count = 0;
        for r in 0..n {
            for k in a.row_ptr()[r]..a.row_ptr()[r + 1] {
                let c = a.col_idx()[k];
                if c < r {
                    continue;
                }
                let (col, row) = self.place(inv, r, c);
                let at = next[col];
                if at == self.ptr[col + 1] || self.idx[at] != row {
                    return false;
                }
                next[col] += 1;
                count += 1;
                if let Some(v) = values.as_deref_mut() {
                    v[at] = a.values()[k];
                }
            }
        }
        // No column overflowed and the totals agree: every column is complete.
        count == self.idx.len()
    }
}

impl Analysis {
    /// The inverse of the fill-reducing permutation (`None`: the identity, never chosen here).
    fn inverse_permutation(&self) -> Option<&[usize]> {
        self.symbolic.perm().map(|p| p.arrays().1)
    }

    /// Whether `a` (square, of the analysed order) has the analysed pattern (of the entries
    /// faer reads); with `values`, also scatters its values into the triangle.
    fn matches(&self, a: CsrView, values: Option<&mut [f64]>) -> bool {
        if a.nrows() != self.symbolic.nrows() || a.row_ptr() != self.row_ptr {
            return false;
        }
        match self.inverse_permutation() {
            Some(inv) => self.triangle.scatter(a, inv, values),
            None => {
                let identity: Vec<usize> = (0..a.nrows()).collect();
                self.triangle.scatter(a, &identity, values)
            }
        }
    }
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
                .field("triangle_nnz", &a.triangle.idx.len())
                .field("l_nnz", &a.symbolic.len_val())
                .field("kind", &kind)
                .field("ordering", &a.ordering);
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
    /// Only the numeric factorization uses `par`; faer's triangular solves run with
    /// [`Par::Seq`]: faer's dense matrix × vector product splits its inner dimension between
    /// the threads, so a one-column solve with `Par::Rayon(n)` depends on `n` (and differs from
    /// `Par::Seq` even for `n = 1`). (The preconditioner's solves of
    /// [`apply_inverse`](Self::apply_inverse) get their two threads from the factor's tree
    /// instead, [`crate::subtree_solve`], in an order that does not depend on the thread count.) With faer's `rayon` feature the numeric factorization was measured
    /// bit-identical for `Par::Seq`, `Par::rayon(1)` and `Par::rayon(2)` on `(I + τG)²`
    /// (G a graph Laplacian of icospheres with 41k and 164k vertices), but that feature is off
    /// in this workspace, so `Par::Seq` is the only value available: enabling it makes faer's
    /// global parallelism — which the high-level LU of [`crate::solver::LuSolver`] reads —
    /// follow the rayon pool (the one-column LU solves then depend on the thread count), and
    /// it does not pay here: on the nested-dissection factor of the 2-ring pattern of 655k
    /// vertices `Par::rayon(2)` took 4.2–4.4 s against 3.8–3.9 s for `Par::Seq` (0.82–0.95 s
    /// against 0.59–0.63 s at 164k; 2 cores). faer's supernodal factorization is left-looking,
    /// one supernode after the other, and parallelises only inside each dense update, most of
    /// which have a few columns.
    pub fn with_par(par: Par) -> Self {
        Self {
            par,
            threshold: SupernodalThreshold::AUTO,
            analysis: None,
            analyses: 0,
            factored: false,
            solve_buffer: None,
            single_buffer: None,
            split_buffers: Default::default(),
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
    ///   analysis (index overflow) [`SolveError::Symbolic`];
    /// * a factor (or its workspace) that cannot be allocated is [`SolveError::OutOfMemory`], not
    ///   an abort of the process;
    /// * a non-finite solution, or a residual above [`DIRECT_RESIDUAL_TOLERANCE`] (an
    ///   ill-conditioned or unsymmetric `a`), is [`SolveError::Inaccurate`].
    ///
    /// # Panics
    ///
    /// If a column of `b` does not have `N` entries.
    pub fn solve(&mut self, a: CsrView, b: &mut [Vec<f64>]) -> Result<f64, SolveError> {
        let n = a.nrows();
        for (j, col) in b.iter().enumerate() {
            assert_eq!(col.len(), n, "right-hand side {j} has the wrong length");
        }
        let Some(tri_values) = self.place(a)? else {
            return Ok(0.0);
        };
        self.factor_placed(tri_values)?;
        let analysis = self.analysis.as_ref().expect("factored above");
        let llt = LltRef::new(&analysis.symbolic, &analysis.l_values);

        let mut rhs = Mat::from_fn(n, b.len(), |i, j| b[j][i]);
        let mut mem = MemBuffer::try_new(
            analysis
                .symbolic
                .solve_in_place_scratch::<f64>(b.len(), Par::Seq),
        )
        .map_err(|_| out_of_memory("solve workspace"))?;
        llt.solve_in_place_with_conj(Conj::No, rhs.as_mut(), Par::Seq, MemStack::new(&mut mem));

        let accepted = accept_direct_solutions(a, rhs.as_ref(), b);
        self.factored = accepted.is_ok();
        accepted
    }

    /// Factors `a` (as [`CholeskySolver::solve`] requires it, same errors) without solving: the
    /// factor preconditions [`CholeskySolver::apply_inverse`]. `a` is given up: it is dropped as
    /// soon as its values are placed in the factor's triangle, before the numeric factorization
    /// (at 655k vertices the cotangent preconditioner's matrix is 0.2 GB beside a 1.27 GB factor,
    /// `docs/design.md` 4.1).
    pub fn factor(&mut self, a: CsrMatrix) -> Result<(), SolveError> {
        let placed = self.place(a.view())?;
        drop(a);
        if let Some(tri_values) = placed {
            self.factor_placed(tri_values)?;
            self.factored = true;
        }
        Ok(())
    }

    /// [`CholeskySolver::factor`] in `f32`: the factor is computed in single precision into
    /// storage of half the `f64` factor's bytes, and kept as
    /// [`keep_in_single_precision`](Self::keep_in_single_precision) keeps a rounded one, so the
    /// `f64` factor never exists (at 655k vertices the cotangent preconditioner's factor is
    /// 0.64 GB instead of 1.27 GB at the peak of the step that factors it, `docs/design.md`
    /// 4.1). Where the `f32` factorization meets a pivot that is not `> 0` or a non-finite
    /// value (a matrix too ill-conditioned for single precision, or with entries beyond its
    /// range), `a` is factored in `f64` instead and the factor rounded to `f32` where it fits
    /// (as [`factor`](Self::factor) followed by
    /// [`keep_in_single_precision`](Self::keep_in_single_precision)). Errors as
    /// [`factor`](Self::factor).
    pub fn factor_in_single_precision(&mut self, a: CsrMatrix) -> Result<(), SolveError> {
        let placed = self.place(a.view())?;
        drop(a);
        let Some(tri_values) = placed else {
            return Ok(());
        };
        match self.factor_placed_single(&tri_values) {
            Ok(()) => {
                self.factored = true;
                return Ok(());
            }
            Err(e @ SolveError::OutOfMemory(_)) => return Err(e),
            Err(_) => {}
        }
        self.factor_placed(tri_values)?;
        self.factored = true;
        self.keep_in_single_precision();
        Ok(())
    }

    /// The numeric factorization of the analysed pattern in `f32` ([`CholeskySolver::place`]'s
    /// `tri_values` rounded), into `l_values` sized to the `f32` words; an error for a pivot
    /// that is not `> 0`, a non-finite value, or storage that cannot be allocated.
    fn factor_placed_single(&mut self, tri_values: &[f64]) -> Result<(), SolveError> {
        self.factored = false;
        let analysis = self.analysis.as_mut().expect("analysed above");
        analysis.single = false;
        let len_val = analysis.symbolic.len_val();
        resize_storage(&mut analysis.l_values, len_val.div_ceil(2))?;
        let single: Vec<f32> = tri_values.iter().map(|&x| x as f32).collect();
        if single.iter().any(|x| !x.is_finite()) {
            return Err(SolveError::Numeric(
                "Cholesky: a matrix entry overflows f32".into(),
            ));
        }
        let l_values = &mut bytemuck::cast_slice_mut::<f64, f32>(&mut analysis.l_values)[..len_val];
        numeric_llt(
            &analysis.symbolic,
            &analysis.triangle,
            &single,
            l_values,
            self.par,
        )?;
        if l_values.iter().any(|x| !x.is_finite()) {
            return Err(SolveError::Numeric(
                "Cholesky: the f32 factor is not finite".into(),
            ));
        }
        analysis.single = true;
        Ok(())
    }

    /// Checks `a` (`N×N`), analyses its pattern unless it is the analysed one, and returns its
    /// values placed in the triangle faer factors (`None` when `N = 0`).
    fn place(&mut self, a: CsrView) -> Result<Option<Vec<f64>>, SolveError> {
        let n = a.nrows();
        if a.ncols() != n {
            return Err(SolveError::Symbolic(format!(
                "Cholesky of a non-square {n}×{} matrix",
                a.ncols()
            )));
        }
        if let Some(p) = a.values().iter().position(|v| !v.is_finite()) {
            let row = a.row_ptr().partition_point(|&s| s <= p) - 1;
            return Err(SolveError::Numeric(format!(
                "Cholesky: non-finite matrix entry in row {row}"
            )));
        }
        if n == 0 {
            return Ok(None);
        }

        // The values of the triangle faer factors, placed while the pattern is checked.
        let mut tri_values = Vec::new();
        let same_pattern = match &self.analysis {
            Some(s) => {
                tri_values = zeros(s.triangle.idx.len(), "matrix triangle")?;
                s.matches(a, Some(&mut tri_values))
            }
            None => false,
        };
        if !same_pattern {
            self.analysis = None;
            self.solve_buffer = None;
            self.single_buffer = None;
            // Column-major view of Aᵀ = A.
            let at = a.as_faer().transpose();
            let (symbolic, ordering) =
                analyse(at.symbolic(), a.row_ptr(), a.col_idx(), self.threshold)?;
            let lower = matches!(symbolic.raw(), SymbolicCholeskyRaw::Supernodal(_));
            let triangle = match symbolic.perm() {
                Some(p) => Triangle::new(a, p.arrays().1, lower),
                None => Triangle::new(a, &(0..n).collect::<Vec<_>>(), lower),
            };
            let split = match symbolic.raw() {
                SymbolicCholeskyRaw::Supernodal(sn) => SubtreeSplit::of(sn),
                SymbolicCholeskyRaw::Simplicial(_) => None,
            };
            let analysis = Analysis {
                row_ptr: a.row_ptr().to_vec(),
                triangle,
                symbolic,
                ordering,
                // Allocated by the numeric factorization, at the size of its precision.
                l_values: Vec::new(),
                single: false,
                split,
            };
            tri_values = zeros(analysis.triangle.idx.len(), "matrix triangle")?;
            let placed = analysis.matches(a, Some(&mut tri_values));
            debug_assert!(placed, "a matrix has its own pattern");
            self.analysis = Some(analysis);
            self.analyses += 1;
        }
        Ok(Some(tri_values))
    }

    /// The numeric factorization of the analysed pattern with the triangle values `tri_values`
    /// ([`CholeskySolver::place`]).
    fn factor_placed(&mut self, tri_values: Vec<f64>) -> Result<(), SolveError> {
        self.factored = false;
        let analysis = self.analysis.as_mut().expect("analysed above");
        // The numeric factorization overwrites every value: a factor kept in f32 is gone, and
        // its shrunk storage grows back to `len_val` (in place where the allocator can).
        analysis.single = false;
        resize_storage(&mut analysis.l_values, analysis.symbolic.len_val())?;
        let factored = numeric_llt(
            &analysis.symbolic,
            &analysis.triangle,
            &tri_values,
            &mut analysis.l_values,
            self.par,
        );
        drop(tri_values);
        factored
    }
}

/// faer's numeric factorization `P A Pᵀ = L Lᵀ` in the scalar `T` (`f64`, or `f32` for
/// [`CholeskySolver::factor_in_single_precision`]), supernodal or simplicial as `symbolic` is:
/// `values` are those of `triangle` (the triangle of `P A Pᵀ` faer reads, [`Triangle`]), the
/// factor goes into `l_values` (`symbolic.len_val()`). A pivot that is not `> 0` is
/// [`SolveError::NotPositiveDefinite`].
fn numeric_llt<T: faer::traits::ComplexField>(
    symbolic: &SymbolicCholesky<usize>,
    triangle: &Triangle,
    values: &[T],
    l_values: &mut [T],
    par: Par,
) -> Result<(), SolveError> {
    let n = symbolic.nrows();
    let a_tri = SparseColMatRef::new(
        SymbolicSparseColMatRef::new_unsorted_checked(n, n, &triangle.ptr, None, &triangle.idx),
        values,
    );
    let regularization = LltRegularization::default();
    let factored = match symbolic.raw() {
        SymbolicCholeskyRaw::Supernodal(sn) => {
            let scratch = supernodal::factorize_supernodal_numeric_llt_scratch::<usize, T>(
                sn,
                par,
                Default::default(),
            );
            let mut mem = MemBuffer::try_new(scratch)
                .map_err(|_| out_of_memory("factorization workspace"))?;
            supernodal::factorize_supernodal_numeric_llt(
                l_values,
                a_tri,
                regularization,
                sn,
                par,
                MemStack::new(&mut mem),
                Default::default(),
            )
        }
        SymbolicCholeskyRaw::Simplicial(sp) => {
            let scratch = simplicial::factorize_simplicial_numeric_llt_scratch::<usize, T>(n);
            let mut mem = MemBuffer::try_new(scratch)
                .map_err(|_| out_of_memory("factorization workspace"))?;
            simplicial::factorize_simplicial_numeric_llt(
                l_values,
                a_tri,
                regularization,
                sp,
                MemStack::new(&mut mem),
            )
        }
    };
    factored.map(|_| ()).map_err(|e| match e {
        LltError::NonPositivePivot { .. } => SolveError::NotPositiveDefinite,
    })
}

/// Which fill-reducing ordering [`analyse`] keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Ordering {
    Amd,
    NestedDissection,
}

/// The symbolic analysis of `at` (= `A`, column-major, pattern `row_ptr`/`col_idx` of the CSR
/// `A`): faer's AMD and [`nested_dissection`] are both analysed (in parallel when the pool has
/// two threads; each is sequential, so the choice does not depend on the thread count), and the
/// one with the smaller factor storage `len_val` is kept, AMD on a tie.
fn analyse(
    at: faer::sparse::SymbolicSparseColMatRef<'_, usize>,
    row_ptr: &[usize],
    col_idx: &[usize],
    threshold: SupernodalThreshold,
) -> Result<(SymbolicCholesky<usize>, Ordering), SolveError> {
    let params = CholeskySymbolicParams {
        supernodal_flop_ratio_threshold: threshold,
        ..Default::default()
    };
    let symbolic = |ord: SymmetricOrdering<'_, usize>| {
        factorize_symbolic_cholesky(at, Side::Lower, ord, params).map_err(|e| match e {
            faer::sparse::FaerError::OutOfMemory => out_of_memory("symbolic analysis"),
            e => SolveError::Symbolic(format!("Cholesky: {e:?}")),
        })
    };
    let (amd, nd) = rayon::join(
        || symbolic(SymmetricOrdering::Amd),
        || {
            let perm = nested_dissection(row_ptr, col_idx);
            let inverse = inverse_permutation(&perm);
            symbolic(SymmetricOrdering::Custom(PermRef::new_checked(
                &perm,
                &inverse,
                perm.len(),
            )))
        },
    );
    let (amd, nd) = (amd?, nd?);
    Ok(if nd.len_val() < amd.len_val() {
        (nd, Ordering::NestedDissection)
    } else {
        (amd, Ordering::Amd)
    })
}

/// The kept factor as a preconditioner ([`crate::model_solver`]).
impl CholeskySolver {
    /// Whether a factor of a matrix with the pattern of `a` is kept (from a successful
    /// [`solve`](Self::solve)).
    pub fn has_factor_for(&self, a: CsrView) -> bool {
        self.factored && self.analysis.as_ref().is_some_and(|s| s.matches(a, None))
    }

    /// The order of the kept factor, `None` without one: what
    /// [`apply_inverse`](Self::apply_inverse) needs. Checks no pattern (one comparison, where
    /// [`has_factor_for`](Self::has_factor_for) reads the whole pattern).
    pub fn factor_order(&self) -> Option<usize> {
        self.analysis
            .as_ref()
            .filter(|_| self.factored)
            .map(|a| a.symbolic.nrows())
    }

    /// Keeps the factor of the last successful [`solve`](Self::solve) rounded to `f32`, in place
    /// (no second buffer): each [`apply_inverse`](Self::apply_inverse) then solves in `f32` and
    /// reads half the bytes (a preconditioner, not a solution: the next [`solve`](Self::solve)
    /// factors in `f64` again into the same storage). Returns `false` and keeps the `f64` factor
    /// if no factor is kept or a value overflows `f32`. (Values that underflow, like the fill's
    /// tiny entries, only perturb the preconditioner; a non-finite `z` breaks PCG down, and
    /// [`crate::model_solver`] then factors again.)
    pub fn keep_in_single_precision(&mut self) -> bool {
        let Some(analysis) = self.analysis.as_mut().filter(|_| self.factored) else {
            return false;
        };
        if analysis.single {
            return true;
        }
        if analysis.l_values.iter().any(|x| !(*x as f32).is_finite()) {
            return false;
        }
        round_to_f32_in_place(&mut analysis.l_values);
        // The f32 words fill the first half of the bytes: the rest is given back (a 655k
        // Willmore step's kept factor: 1.27 → 0.64 GB, `docs/design.md` 4.1).
        let words = analysis.l_values.len();
        analysis.l_values.truncate(words.div_ceil(2));
        analysis.l_values.shrink_to_fit();
        analysis.single = true;
        true
    }

    /// `z = (P L Lᵀ Pᵀ)⁻¹ r` with the kept factor, in `f32` after
    /// [`keep_in_single_precision`](Self::keep_in_single_precision). A supernodal factor with two
    /// independent subtrees is solved on both at once ([`crate::subtree_solve`]; the result does
    /// not depend on the thread count); otherwise faer's sequential solve ([`Par::Seq`]).
    ///
    /// # Panics
    ///
    /// If no factor is kept ([`has_factor_for`](Self::has_factor_for)) or the lengths differ
    /// from its order.
    pub fn apply_inverse(&mut self, r: &[f64], z: &mut [f64]) {
        assert!(self.factored, "no Cholesky factor kept");
        let analysis = self.analysis.as_ref().expect("a factor is kept");
        let symbolic = &analysis.symbolic;
        let n = symbolic.nrows();
        assert!(r.len() == n && z.len() == n, "wrong length");
        if let (Some(split), SymbolicCholeskyRaw::Supernodal(sn)) = (analysis.split, symbolic.raw())
        {
            let perm = symbolic.perm().map(|p| p.arrays());
            let (f32s, f64s) = &mut self.split_buffers;
            if analysis.single {
                split_solve(&split, sn, perm, analysis.single_values(), f32s, r, z);
            } else {
                split_solve(&split, sn, perm, &analysis.l_values, f64s, r, z);
            }
            return;
        }
        if analysis.single {
            let (mem, rhs) = self.single_buffer.get_or_insert_with(|| {
                let scratch = symbolic.solve_in_place_scratch::<f32>(1, Par::Seq);
                (MemBuffer::new(scratch), vec![0.0; n])
            });
            for (x, &y) in rhs.iter_mut().zip(r) {
                *x = y as f32;
            }
            LltRef::new(symbolic, analysis.single_values()).solve_in_place_with_conj(
                Conj::No,
                faer::MatMut::from_column_major_slice_mut(rhs, n, 1),
                Par::Seq,
                MemStack::new(mem),
            );
            for (x, &y) in z.iter_mut().zip(rhs.iter()) {
                *x = f64::from(y);
            }
            return;
        }
        let mem = self.solve_buffer.get_or_insert_with(|| {
            MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq))
        });
        let mut rhs = faer::MatMut::from_column_major_slice_mut(z, n, 1);
        rhs.copy_from(faer::MatRef::from_column_major_slice(r, n, 1));
        faer::sparse::linalg::cholesky::LltRef::new(symbolic, &analysis.l_values)
            .solve_in_place_with_conj(Conj::No, rhs, Par::Seq, MemStack::new(mem));
    }
}

/// `z = (P L Lᵀ Pᵀ)⁻¹ r` by the split solve in the scalar `T`: `y = Pᵀ r` (`y_k = r_{perm[k]}`,
/// `perm` faer's forward and inverse arrays, `None` the identity), `y ← (L Lᵀ)⁻¹ y`, `z = P y`.
fn split_solve<T: Scalar>(
    split: &SubtreeSplit,
    symbolic: &supernodal::SymbolicSupernodalCholesky<usize>,
    perm: Option<(&[usize], &[usize])>,
    values: &[T],
    (scratch, y): &mut SplitBuffer<T>,
    r: &[f64],
    z: &mut [f64],
) {
    y.clear();
    match perm {
        Some((forward, _)) => y.extend(forward.iter().map(|&i| T::from_f64(r[i]))),
        None => y.extend(r.iter().map(|&v| T::from_f64(v))),
    }
    split.solve_in_place(symbolic, values, y, scratch);
    match perm {
        Some((_, inverse)) => {
            for (zi, &k) in z.iter_mut().zip(inverse) {
                *zi = y[k].to_f64();
            }
        }
        None => {
            for (zi, yi) in z.iter_mut().zip(y.iter()) {
                *zi = yi.to_f64();
            }
        }
    }
}

/// Sets the factor storage `values` to exactly `len` words (new ones zero): grown with
/// `try_reserve_exact` ([`SolveError::OutOfMemory`] when that fails), or truncated and the rest
/// given back (`shrink_to_fit`, in place for glibc's mapped blocks).
fn resize_storage(values: &mut Vec<f64>, len: usize) -> Result<(), SolveError> {
    if values.len() > len {
        values.truncate(len);
        values.shrink_to_fit();
    } else if values.len() < len {
        values
            .try_reserve_exact(len - values.len())
            .map_err(|_| out_of_memory("factor values"))?;
        values.resize(len, 0.0);
    }
    Ok(())
}

/// `n` zeros, or [`SolveError::OutOfMemory`] naming `what` they were for when they cannot be
/// allocated (instead of aborting the process).
fn zeros(n: usize, what: &str) -> Result<Vec<f64>, SolveError> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| out_of_memory(what))?;
    v.resize(n, 0.0);
    Ok(v)
}

/// [`SolveError::OutOfMemory`] for the Cholesky storage `what` was for.
fn out_of_memory(what: &str) -> SolveError {
    SolveError::OutOfMemory(format!("Cholesky {what}"))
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

    /// The bits of every entry of the columns `x`, in order.
    fn bits(x: &[Vec<f64>]) -> Vec<u64> {
        x.iter().flatten().map(|v| v.to_bits()).collect()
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

    /// `I + ½ G` on a small weighted graph (1-ring pattern) and its square (2-ring pattern).
    fn one_and_two_ring() -> [CsrMatrix; 2] {
        let one_ring = shifted_laplacian(&weighted_graph(3), 0.5, 1.0);
        let two_ring = square(&one_ring);
        [one_ring, two_ring]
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

    /// `P⁻¹r` with `solver`'s kept factor, then with that factor rounded to `f32` in place
    /// (asserting that there was one to round): `(f64 result, f32 result)`.
    fn inverse_before_and_after_rounding(
        solver: &mut CholeskySolver,
        r: &[f64],
    ) -> (Vec<f64>, Vec<f64>) {
        let (mut double, mut single) = (vec![0.0; r.len()], vec![0.0; r.len()]);
        solver.apply_inverse(r, &mut double);
        assert!(solver.keep_in_single_precision());
        solver.apply_inverse(r, &mut single);
        (double, single)
    }

    #[test]
    fn a_factor_kept_in_single_precision_applies_to_f32_accuracy_and_refactors_in_f64() {
        for a in &one_and_two_ring() {
            for threshold in THRESHOLDS {
                let mut solver = CholeskySolver::with_threshold(threshold);
                assert!(!solver.keep_in_single_precision(), "no factor yet");
                let n = a.view().nrows();
                let mut x = rhs(n);
                solver.solve(a.view(), &mut x).unwrap();
                let r = &rhs(n)[0];
                let (double, single) = inverse_before_and_after_rounding(&mut solver, r);
                assert_ne!(single, double, "the f32 factor is in use");
                assert_close(&[single], std::slice::from_ref(&double), 1e-5);
                // The f32 factor's storage is half the f64 one's.
                let analysis = solver.analysis.as_ref().unwrap();
                let len_val = analysis.symbolic.len_val();
                assert_eq!(analysis.l_values.len(), len_val.div_ceil(2));
                assert!(analysis.l_values.capacity() < len_val);
                // The next solve factors in f64 again into storage grown back: the same bits.
                let mut again = rhs(n);
                let residual = solver.solve(a.view(), &mut again).unwrap();
                assert!(residual < 1e-12, "{residual:e}");
                assert_eq!(bits(&again), bits(&x));
                let mut refactored = vec![0.0; n];
                solver.apply_inverse(r, &mut refactored);
                assert_eq!(bits(&[refactored]), bits(&[double]));
            }
        }
    }

    #[test]
    fn factoring_a_given_up_matrix_keeps_the_factor_a_solve_would() {
        for a in &one_and_two_ring() {
            for threshold in THRESHOLDS {
                let n = a.view().nrows();
                let r = &rhs(n)[0];
                let mut solving = CholeskySolver::with_threshold(threshold);
                solving.solve(a.view(), &mut rhs(n)).unwrap();
                let mut expected = vec![0.0; n];
                solving.apply_inverse(r, &mut expected);
                let mut factoring = CholeskySolver::with_threshold(threshold);
                factoring.factor(a.clone()).unwrap();
                assert_eq!(factoring.factor_order(), Some(n));
                let mut z = vec![0.0; n];
                factoring.apply_inverse(r, &mut z);
                assert_eq!(bits(&[z]), bits(&[expected]));
                // An indefinite matrix is refused as by solve.
                let negated = shifted_laplacian(&weighted_graph(3), -50.0, 1.0);
                assert!(matches!(
                    CholeskySolver::with_threshold(threshold).factor(negated),
                    Err(SolveError::NotPositiveDefinite)
                ));
            }
        }
    }

    #[test]
    fn a_factor_computed_in_single_precision_preconditions_as_the_rounded_one() {
        for a in &one_and_two_ring() {
            for threshold in THRESHOLDS {
                let n = a.view().nrows();
                let r = &rhs(n)[0];
                let mut rounding = CholeskySolver::with_threshold(threshold);
                rounding.factor(a.clone()).unwrap();
                let (double, rounded) = inverse_before_and_after_rounding(&mut rounding, r);
                let mut single = CholeskySolver::with_threshold(threshold);
                single.factor_in_single_precision(a.clone()).unwrap();
                let analysis = single.analysis.as_ref().unwrap();
                assert!(analysis.single, "kept in f32");
                let len_val = analysis.symbolic.len_val();
                assert_eq!(analysis.l_values.len(), len_val.div_ceil(2));
                assert!(
                    analysis.l_values.capacity() < len_val,
                    "never the f64 factor"
                );
                let mut z = vec![0.0; n];
                single.apply_inverse(r, &mut z);
                assert_ne!(
                    bits(&[z.clone()]),
                    bits(std::slice::from_ref(&rounded)),
                    "factored in f32"
                );
                // The f32 factorization's own rounding errors add to those of rounding the
                // f64 factor (measured 1.7e-5 of the largest entry here, against < 1e-5).
                assert_close(&[z.clone()], std::slice::from_ref(&double), 1e-4);
                assert_close(&[z], &[rounded], 1e-4);
                // A later solve factors in f64 again: the bits of a fresh solver.
                let (mut again, mut fresh) = (rhs(n), rhs(n));
                single.solve(a.view(), &mut again).unwrap();
                CholeskySolver::with_threshold(threshold)
                    .solve(a.view(), &mut fresh)
                    .unwrap();
                assert_eq!(bits(&again), bits(&fresh));
                // An indefinite matrix is refused in f32 and then in f64.
                let negated = shifted_laplacian(&weighted_graph(3), -50.0, 1.0);
                assert!(matches!(
                    CholeskySolver::with_threshold(threshold).factor_in_single_precision(negated),
                    Err(SolveError::NotPositiveDefinite)
                ));
            }
        }
    }

    #[test]
    fn a_matrix_too_ill_conditioned_for_f32_is_factored_in_f64_and_rounded() {
        // [[1, c], [c, 1]] with c = 1 − 1e-10: SPD (pivot 2e-10 in f64), singular once c is
        // rounded to f32 (c = 1).
        let c = 1.0 - 1e-10;
        assert_eq!(c as f32, 1.0);
        let a = CsrMatrix::try_new(2, 2, vec![0, 2, 4], vec![0, 1, 0, 1], vec![1.0, c, c, 1.0])
            .unwrap();
        for threshold in THRESHOLDS {
            let r = [1.0, -1.0];
            let mut expected = CholeskySolver::with_threshold(threshold);
            expected.factor(a.clone()).unwrap();
            let (_, z_expected) = inverse_before_and_after_rounding(&mut expected, &r);
            let mut single = CholeskySolver::with_threshold(threshold);
            single.factor_in_single_precision(a.clone()).unwrap();
            assert!(single.analysis.as_ref().unwrap().single);
            let mut z = vec![0.0; 2];
            single.apply_inverse(&r, &mut z);
            assert!(z.iter().all(|x| x.is_finite()));
            assert_eq!(bits(&[z]), bits(&[z_expected]));
        }
    }

    #[test]
    fn agrees_with_lu_on_both_factorization_kinds_and_by_default() {
        for a in &one_and_two_ring() {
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
    fn storage_that_cannot_be_allocated_is_an_error_not_an_abort() {
        assert_eq!(zeros(5, "x"), Ok(vec![0.0; 5]));
        assert_eq!(zeros(0, "x"), Ok(Vec::new()));
        // More than any address space: try_reserve fails.
        let e = zeros(usize::MAX / 4, "factor values").unwrap_err();
        assert_eq!(e, SolveError::OutOfMemory("Cholesky factor values".into()));
        assert_eq!(e.to_string(), "out of memory: Cholesky factor values");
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
    fn keeps_the_ordering_with_less_storage() {
        // 2-ring pattern of 2562 vertices: nested dissection needs less storage than AMD.
        let a = square(&shifted_laplacian(&weighted_graph(4), 1.0, 1.0));
        let mut solver = CholeskySolver::new();
        let mut x = rhs(a.view().nrows());
        let mut expected = x.clone();
        solver.solve(a.view(), &mut x).unwrap();
        LuSolver::new().solve(a.view(), &mut expected).unwrap();
        assert_close(&x, &expected, 1e-10);
        let debug = format!("{solver:?}");
        assert!(debug.contains("NestedDissection"), "{debug}");
        // 42 vertices: below the leaf size nested dissection is AMD itself; a tie keeps AMD.
        let a = shifted_laplacian(&weighted_graph(1), 1.0, 1.0);
        let mut x = rhs(a.view().nrows());
        solver.solve(a.view(), &mut x).unwrap();
        assert!(format!("{solver:?}").contains("Amd"));
    }

    /// `P₄` with the edges `e` (`i < j`), `4` on the diagonal and `−1` off it: SPD.
    fn path(edges: [(usize, usize); 3]) -> CsrMatrix {
        let mut rows: Vec<Vec<(usize, f64)>> = (0..4).map(|i| vec![(i, 4.0)]).collect();
        for (i, j) in edges {
            rows[i].push((j, -1.0));
            rows[j].push((i, -1.0));
        }
        let (mut row_ptr, mut col_idx, mut values) = (vec![0], Vec::new(), Vec::new());
        for mut r in rows {
            r.sort_by_key(|e| e.0);
            col_idx.extend(r.iter().map(|e| e.0));
            values.extend(r.iter().map(|e| e.1));
            row_ptr.push(col_idx.len());
        }
        CsrMatrix::try_new(4, 4, row_ptr, col_idx, values).unwrap()
    }

    #[test]
    fn a_new_pattern_with_the_same_row_offsets_is_analysed_again() {
        // Paths 0–1–2–3 and 0–2–1–3: the same row lengths, different columns.
        let (first, second) = (
            path([(0, 1), (1, 2), (2, 3)]),
            path([(0, 2), (1, 2), (1, 3)]),
        );
        assert_eq!(first.view().row_ptr(), second.view().row_ptr());
        for threshold in THRESHOLDS {
            let mut solver = CholeskySolver::with_threshold(threshold);
            for (k, a) in [&first, &second, &first].into_iter().enumerate() {
                let mut x = vec![vec![1.0, 2.0, 3.0, 4.0]];
                let mut expected = x.clone();
                solver.solve(a.view(), &mut x).unwrap();
                LuSolver::new().solve(a.view(), &mut expected).unwrap();
                assert_close(&x, &expected, 1e-12);
                assert_eq!(solver.analyses, k + 1, "{threshold:?}");
                assert!(solver.has_factor_for(a.view()));
                let other = if k == 1 { &first } else { &second };
                assert!(!solver.has_factor_for(other.view()));
            }
        }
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
                    // The preconditioner's split solve, in f64 and in f32.
                    assert!(split_of(&solver).is_some(), "the split solve is tested");
                    let (double, single) =
                        inverse_before_and_after_rounding(&mut solver, &three[0]);
                    // A factor computed in f32 (faer's numeric factorization in f32).
                    let mut direct = vec![0.0; n];
                    solver.factor_in_single_precision(a.clone()).unwrap();
                    solver.apply_inverse(&three[0], &mut direct);
                    (bits(&one), bits(&three), bits(&[double, single, direct]))
                })
        };
        assert_eq!(run(1), run(2));
    }

    /// The kept split of `solver`'s analysis and its `A`, `B`, `T` factor entries.
    fn split_of(solver: &CholeskySolver) -> Option<(SubtreeSplit, [usize; 3])> {
        let analysis = solver.analysis.as_ref()?;
        match analysis.symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(sn) => analysis.split.map(|sp| (sp, sp.work(sn))),
            SymbolicCholeskyRaw::Simplicial(_) => None,
        }
    }

    /// `(P L Lᵀ Pᵀ)⁻¹ r` by faer's sequential solve of the kept `f64` factor.
    fn faer_solve(solver: &CholeskySolver, r: &[f64]) -> Vec<f64> {
        let analysis = solver.analysis.as_ref().unwrap();
        let n = r.len();
        let mut z = r.to_vec();
        let mut mem = MemBuffer::new(analysis.symbolic.solve_in_place_scratch::<f64>(1, Par::Seq));
        LltRef::new(&analysis.symbolic, &analysis.l_values).solve_in_place_with_conj(
            Conj::No,
            faer::MatMut::from_column_major_slice_mut(&mut z, n, 1),
            Par::Seq,
            MemStack::new(&mut mem),
        );
        z
    }

    /// The neighbour lists of two disjoint copies of `nb` (a two-block matrix).
    fn two_copies(nb: &[Vec<(usize, f64)>]) -> Vec<Vec<(usize, f64)>> {
        let n = nb.len();
        let shifted = nb
            .iter()
            .map(|row| row.iter().map(|&(j, w)| (j + n, w)).collect());
        nb.iter().cloned().chain(shifted).collect()
    }

    #[test]
    fn the_preconditioner_solves_two_subtrees_apart_as_accurately_as_faer() {
        let one_ring = shifted_laplacian(&weighted_graph(4), 0.5, 1.0);
        let blocks = shifted_laplacian(&two_copies(&weighted_graph(3)), 0.5, 1.0);
        let complete: Vec<Vec<(usize, f64)>> = (0..12)
            .map(|i| (0..12).filter(|&j| j != i).map(|j| (j, 1.0)).collect())
            .collect();
        let dense = shifted_laplacian(&complete, 0.5, 1.0);
        for (a, splits) in [(square(&one_ring), true), (blocks, true), (dense, false)] {
            let mut solver = CholeskySolver::with_threshold(SupernodalThreshold::FORCE_SUPERNODAL);
            let n = a.view().nrows();
            solver.solve(a.view(), &mut rhs(n)).unwrap();
            let split = split_of(&solver);
            assert_eq!(split.is_some(), splits, "{split:?}");
            if let Some((_, [in_a, in_b, _])) = split {
                // Two halves of comparable work (a nested dissection's two sides).
                assert!(in_a.min(in_b) * 3 > in_a.max(in_b), "{split:?}");
            }
            for r in &rhs(n)[..2] {
                let expected = faer_solve(&solver, r);
                let (double, single) = inverse_before_and_after_rounding(&mut solver, r);
                assert_close(std::slice::from_ref(&double), &[expected], 1e-12);
                assert_ne!(single, double, "the f32 factor is in use");
                assert_close(&[single], &[double], 1e-5);
                solver.solve(a.view(), &mut rhs(n)).unwrap();
            }
        }
    }
}
