//! The triangular solves `L y = b`, `Lᵀ x = y` of a supernodal Cholesky factor on two cores:
//! two independent subtrees of the supernodal elimination tree at once ([`SubtreeSplit`],
//! `docs/design.md` 4.7). The preconditioner of the energy steps' PCG applies them every
//! iteration ([`crate::cholesky::CholeskySolver::apply_inverse`]); faer's supernodal solve
//! takes the supernodes one after the other.
//!
//! ## Why two subtrees are independent
//!
//! Supernode `s` holds the columns `begin(s)..begin(s + 1)` of `L`: a dense lower-triangular
//! block `L_ss` and the rows `pattern(s)` below it, all in columns of *ancestors* of `s` in the
//! supernodal elimination tree (the parent of `s` holds its first pattern row). So in
//!
//! ```text
//! forward  (s = 0, 1, …):  y_s = L_ss⁻¹ b_s,   b_pattern(s) −= L_pattern(s),s y_s
//! backward (s = …, 1, 0):  x_s = L_ssᵀ⁻¹ (y_s − L_pattern(s),sᵀ x_pattern(s))
//! ```
//!
//! supernodes of disjoint subtrees never touch each other's rows. From the root (or the roots)
//! of the tree, the chain of supernodes with a single child (the top separators of a nested
//! dissection) is followed down to the first supernode with two or more children; their
//! subtrees, when they are consecutive index ranges, are dealt into a group `A` (the first
//! ones) and a group `B` (the rest) with about equal factor entries. The chain is the top `T`:
//!
//! * forward: `A` and `B` are eliminated side by side (`rayon::join`), each updating its own rows
//!   and accumulating its updates of `T`'s rows in its own buffer `u_A`, `u_B`; then
//!   `b_T += u_A`, `b_T += u_B`, and `T` is eliminated;
//! * backward: `T` first, then `A` and `B` side by side, both reading `x_T`.
//!
//! The order of every floating-point operation is fixed by the factor's structure alone, so the
//! result is bit-identical whatever the thread count (on one thread `rayon::join` runs `A`
//! then `B`). It differs from faer's sequential solve only by rounding, in the order in which
//! `T`'s rows receive their updates. The dense kernels are faer's
//! (`faer::linalg::triangular_solve::{solve_lower_triangular_in_place,
//! solve_upper_triangular_in_place}`, `faer::linalg::matmul::matmul`, all with [`Par::Seq`]), on
//! the supernodes of `faer::sparse::linalg::cholesky::supernodal::SupernodalLltRef::supernode`
//! (faer 0.24.4), as in faer's own solve.

use std::ops::{AddAssign, SubAssign};

use faer::linalg::matmul::matmul;
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::sparse::linalg::cholesky::supernodal::{
    SupernodalLltRef, SupernodeRef, SymbolicSupernodalCholesky,
};
use faer::traits::ComplexField;
use faer::{Accum, MatMut, MatRef, Par};

/// The scalars the split solve runs in (`f32` for the kept preconditioner, `f64`).
pub trait Scalar: ComplexField + Copy + Default + AddAssign + SubAssign + Send + Sync {
    /// `−1`.
    const MINUS_ONE: Self;
    /// `1`.
    const ONE: Self;
    /// `v` rounded to this scalar.
    fn from_f64(v: f64) -> Self;
    /// This scalar as an `f64` (exact).
    fn to_f64(self) -> f64;
}

impl Scalar for f32 {
    const MINUS_ONE: Self = -1.0;
    const ONE: Self = 1.0;
    fn from_f64(v: f64) -> Self {
        v as f32
    }
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
}

impl Scalar for f64 {
    const MINUS_ONE: Self = -1.0;
    const ONE: Self = 1.0;
    fn from_f64(v: f64) -> Self {
        v
    }
    fn to_f64(self) -> f64 {
        self
    }
}

/// The two groups `A`, `B` of independent subtrees and the top `T` of a supernodal factor
/// (module docs): supernodes `0..a` are `A`, `a..b` are `B`, `b..` are `T`; in columns,
/// `A` holds `0..a_col`, `B` holds `a_col..b_col`, `T` holds `b_col..N`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SubtreeSplit {
    a: usize,
    b: usize,
    a_col: usize,
    b_col: usize,
}

/// The workspace of [`SubtreeSplit::solve_in_place`]: per group, a buffer for one supernode's
/// off-diagonal products and one for its updates of the top's rows.
#[derive(Debug, Default)]
pub struct SplitScratch<T> {
    product_a: Vec<T>,
    product_b: Vec<T>,
    top_a: Vec<T>,
    top_b: Vec<T>,
    product_top: Vec<T>,
}

/// The parent of each supernode in the supernodal elimination tree (`None` for a root): the
/// supernode holding its first off-diagonal row.
fn supernode_parents(symbolic: &SymbolicSupernodalCholesky<usize>) -> Vec<Option<usize>> {
    let begin = symbolic.supernode_begin();
    let rows = symbolic.row_idx();
    let ptr = symbolic.col_ptr_for_row_idx();
    (0..symbolic.n_supernodes())
        .map(|s| (ptr[s] < ptr[s + 1]).then(|| begin.partition_point(|&c| c <= rows[ptr[s]]) - 1))
        .collect()
}

/// The factor entries of supernode `s` (its share of a solve's work).
fn entries(symbolic: &SymbolicSupernodalCholesky<usize>, s: usize) -> usize {
    let ptr = symbolic.col_ptr_for_val();
    ptr[s + 1] - ptr[s]
}

/// The supernodal elimination tree: parents, children and roots.
struct Tree {
    parents: Vec<Option<usize>>,
    children: Vec<Vec<usize>>,
    roots: Vec<usize>,
}

impl Tree {
    /// The tree of `symbolic`, or `None` if a parent does not come after its child.
    fn of(symbolic: &SymbolicSupernodalCholesky<usize>) -> Option<Self> {
        let parents = supernode_parents(symbolic);
        let mut children = vec![Vec::new(); parents.len()];
        let mut roots = Vec::new();
        for (s, p) in parents.iter().enumerate() {
            match *p {
                Some(p) if p <= s => return None,
                Some(p) => children[p].push(s),
                None => roots.push(s),
            }
        }
        Some(Self {
            parents,
            children,
            roots,
        })
    }

    /// The top chain (root first) and the supernodes branching below it: from the root(s),
    /// down through single children.
    fn top_and_branches(mut self) -> (Vec<usize>, Vec<usize>) {
        let mut top = Vec::new();
        let mut branches = std::mem::take(&mut self.roots);
        while branches.len() == 1 {
            top.push(branches[0]);
            branches = std::mem::take(&mut self.children[branches[0]]);
        }
        (top, branches)
    }

    /// Per supernode: the smallest index in its subtree, the subtree's size and its factor
    /// entries.
    fn subtree_extents(
        &self,
        symbolic: &SymbolicSupernodalCholesky<usize>,
    ) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
        let ns = self.parents.len();
        let (mut first, mut size) = ((0..ns).collect::<Vec<_>>(), vec![1; ns]);
        let mut work: Vec<usize> = (0..ns).map(|s| entries(symbolic, s)).collect();
        for s in 0..ns {
            if let Some(p) = self.parents[s] {
                first[p] = first[p].min(first[s]);
                size[p] += size[s];
                work[p] += work[s];
            }
        }
        (first, size, work)
    }
}

/// How many of `work`'s first entries go to `A` for the most even division (at least one,
/// leaving at least one; `work.len() ≥ 2`).
fn balanced_division(work: &[usize]) -> usize {
    let total: usize = work.iter().sum();
    let mut in_a = 0;
    let mut best = (usize::MAX, 1);
    for (m, w) in work.iter().enumerate().take(work.len() - 1) {
        in_a += w;
        let imbalance = in_a.abs_diff(total - in_a);
        if imbalance < best.0 {
            best = (imbalance, m + 1);
        }
    }
    best.1
}

impl SubtreeSplit {
    /// The split of `symbolic` (module docs), or `None` when the tree has no supernode with two
    /// children below its top chain, or their subtrees are not consecutive index ranges.
    pub fn of(symbolic: &SymbolicSupernodalCholesky<usize>) -> Option<Self> {
        let ns = symbolic.n_supernodes();
        let tree = Tree::of(symbolic)?;
        let (first, size, work) = tree.subtree_extents(symbolic);
        let (top, branches) = tree.top_and_branches();
        let b = ns - top.len();
        if branches.len() < 2 || top.iter().any(|&t| t < b) {
            return None;
        }
        // Each branch's subtree is the range `first..=branch`, the branches one after the other.
        let mut next = 0;
        for &c in &branches {
            if first[c] != next || size[c] != c + 1 - next {
                return None;
            }
            next = c + 1;
        }
        if next != b {
            return None;
        }
        let branch_work: Vec<usize> = branches.iter().map(|&c| work[c]).collect();
        let a = branches[balanced_division(&branch_work) - 1] + 1;
        // `supernode_begin` has one entry per supernode.
        let column = |s: usize| symbolic.supernode_begin().get(s).copied();
        let split = Self {
            a,
            b,
            a_col: column(a)?,
            b_col: column(b).unwrap_or(symbolic.nrows()),
        };
        split.group_a_skips_b(symbolic).then_some(split)
    }

    /// Whether no supernode of `A` has a row in `B` (implied by the tree; checked once, so
    /// that the solve can hand each group its own rows).
    fn group_a_skips_b(&self, symbolic: &SymbolicSupernodalCholesky<usize>) -> bool {
        let ptr = symbolic.col_ptr_for_row_idx();
        symbolic.row_idx()[ptr[0]..ptr[self.a]]
            .iter()
            .all(|&i| i < self.a_col || i >= self.b_col)
    }

    /// The factor entries of `A`, `B` and `T` (for the tests and the docs).
    pub fn work(&self, symbolic: &SymbolicSupernodalCholesky<usize>) -> [usize; 3] {
        let ptr = symbolic.col_ptr_for_val();
        [
            ptr[self.a] - ptr[0],
            ptr[self.b] - ptr[self.a],
            ptr[symbolic.n_supernodes()] - ptr[self.b],
        ]
    }

    /// `x ← (L Lᵀ)⁻¹ x` for the factor `values` of `symbolic` (the permuted system; the
    /// fill-reducing permutation is the caller's), as in the module docs.
    ///
    /// # Panics
    ///
    /// If `x.len()` is not the factor's order or `values.len()` not its `len_val`.
    pub fn solve_in_place<T: Scalar>(
        &self,
        symbolic: &SymbolicSupernodalCholesky<usize>,
        values: &[T],
        x: &mut [T],
        scratch: &mut SplitScratch<T>,
    ) {
        assert_eq!(x.len(), symbolic.nrows(), "wrong length");
        let llt = SupernodalLltRef::new(symbolic, values);
        let top_len = x.len() - self.b_col;
        let SplitScratch {
            product_a,
            product_b,
            top_a,
            top_b,
            product_top,
        } = scratch;
        for buffer in [&mut *top_a, &mut *top_b] {
            buffer.clear();
            buffer.resize(top_len, T::default());
        }
        let (x_a, rest) = x.split_at_mut(self.a_col);
        let (x_b, x_t) = rest.split_at_mut(self.b_col - self.a_col);
        let group_a = Rows::new(0, x_a, self.b_col);
        let group_b = Rows::new(self.a_col, x_b, self.b_col);
        rayon::join(
            || forward(llt, 0..self.a, group_a, top_a, product_a),
            || forward(llt, self.a..self.b, group_b, top_b, product_b),
        );
        for ((t, &ua), &ub) in x_t.iter_mut().zip(top_a.iter()).zip(top_b.iter()) {
            *t += ua;
            *t += ub;
        }
        let n = self.b_col + top_len;
        let top = Rows::new(self.b_col, &mut *x_t, n);
        forward(
            llt,
            self.b..symbolic.n_supernodes(),
            top,
            &mut [],
            product_top,
        );
        let top = Rows::new(self.b_col, &mut *x_t, n);
        backward(llt, self.b..symbolic.n_supernodes(), top, &[], product_top);
        let x_t = &*x_t;
        rayon::join(
            || {
                backward(
                    llt,
                    0..self.a,
                    Rows::new(0, x_a, self.b_col),
                    x_t,
                    product_a,
                )
            },
            || {
                let rows = Rows::new(self.a_col, x_b, self.b_col);
                backward(llt, self.a..self.b, rows, x_t, product_b)
            },
        );
    }
}

/// The rows of `x` a group owns, `offset..offset + own.len()`, and where the top's rows begin.
struct Rows<'x, T> {
    offset: usize,
    own: &'x mut [T],
    top_begin: usize,
}

impl<'x, T> Rows<'x, T> {
    fn new(offset: usize, own: &'x mut [T], top_begin: usize) -> Self {
        Self {
            offset,
            own,
            top_begin,
        }
    }

    /// One past the last row the group owns.
    fn end(&self) -> usize {
        self.offset + self.own.len()
    }
}

/// The block `L_ss` (square) and the rows below it of supernode `sn`.
fn blocks<T>(sn: SupernodeRef<'_, usize, T>) -> (MatRef<'_, T>, MatRef<'_, T>) {
    let m = sn.val();
    m.split_at_row(m.ncols())
}

/// The forward elimination of the supernodes `range` (module docs): row `i` of a pattern is
/// updated in `rows` when the group owns it, else in `top[i − rows.top_begin]`.
fn forward<T: Scalar>(
    llt: SupernodalLltRef<'_, usize, T>,
    range: std::ops::Range<usize>,
    rows: Rows<'_, T>,
    top: &mut [T],
    product: &mut Vec<T>,
) {
    let (own_end, top_begin) = (rows.end(), rows.top_begin);
    let (offset, own) = (rows.offset, rows.own);
    for s in range {
        let sn = llt.supernode(s);
        let (diagonal, below) = blocks(sn);
        let start = sn.start() - offset;
        let width = diagonal.ncols();
        let mut y = MatMut::from_column_major_slice_mut(&mut own[start..start + width], width, 1);
        solve_lower_triangular_in_place(diagonal, y.as_mut(), Par::Seq);
        let pattern = sn.pattern();
        product.clear();
        product.resize(pattern.len(), T::default());
        let out = MatMut::from_column_major_slice_mut(product, pattern.len(), 1);
        matmul(out, Accum::Replace, below, y.as_ref(), T::ONE, Par::Seq);
        for (&i, &p) in pattern.iter().zip(product.iter()) {
            if i < own_end {
                own[i - offset] -= p;
            } else {
                top[i - top_begin] -= p;
            }
        }
    }
}

/// The backward substitution of the supernodes `range`, last first (module docs): row `i` of
/// a pattern is read from `rows` when the group owns it, else from `top[i − rows.top_begin]`.
fn backward<T: Scalar>(
    llt: SupernodalLltRef<'_, usize, T>,
    range: std::ops::Range<usize>,
    rows: Rows<'_, T>,
    top: &[T],
    product: &mut Vec<T>,
) {
    let (own_end, top_begin) = (rows.end(), rows.top_begin);
    let (offset, own) = (rows.offset, rows.own);
    for s in range.rev() {
        let sn = llt.supernode(s);
        let (diagonal, below) = blocks(sn);
        let pattern = sn.pattern();
        product.clear();
        product.extend(pattern.iter().map(|&i| {
            if i < own_end {
                own[i - offset]
            } else {
                top[i - top_begin]
            }
        }));
        let start = sn.start() - offset;
        let width = diagonal.ncols();
        let mut x = MatMut::from_column_major_slice_mut(&mut own[start..start + width], width, 1);
        let gathered = MatRef::from_column_major_slice(product, pattern.len(), 1);
        matmul(
            x.as_mut(),
            Accum::Add,
            below.transpose(),
            gathered,
            T::MINUS_ONE,
            Par::Seq,
        );
        solve_upper_triangular_in_place(diagonal.transpose(), x.as_mut(), Par::Seq);
    }
}

#[cfg(test)]
mod tests {
    use super::balanced_division;

    #[test]
    fn the_branches_are_divided_where_the_work_is_most_even() {
        assert_eq!(balanced_division(&[5, 5]), 1);
        assert_eq!(balanced_division(&[1, 1, 10]), 2);
        assert_eq!(balanced_division(&[10, 1, 1]), 1);
        assert_eq!(balanced_division(&[3, 3, 3, 3]), 2);
        assert_eq!(balanced_division(&[0, 0]), 1);
    }
}
