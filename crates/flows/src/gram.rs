//! The Gauss–Newton matrix `B = Σ_i J_iᵀ W_i J_i` of a curvature energy, with a fixed pattern.
//!
//! `J_i = [∂H_i/∂s; ∂K_i/∂s]` (2×N) is nonzero on vertex `i`'s stencil only (the row pattern of
//! Δ), and `W_i = A_i [[f_HH, f_HK], [f_HK, f_KK]]₊` (the positive semi-definite part, see
//! [`crate::energy`]), so `B` is symmetric positive semi-definite with `B_jl ≠ 0` only where `j`
//! and `l` share a stencil. The pattern (row `j`: the union of the stencils that contain `j`) and
//! the transposed stencil lists are computed once; each step recomputes the values, rows in
//! parallel, each row summed over the stencils in increasing vertex order, so the result does not
//! depend on the thread count.

use crate::product::{split_rows, union_pattern};
use quadfit_assembly::CsrView;
use quadfit_stencil::MeshStencils;
use rayon::prelude::*;

/// A square stencil pattern (`N` rows): row `i` is the sorted `indices[offsets[i]..offsets[i +
/// 1]]`, as [`MeshStencils::offsets`] and [`MeshStencils::indices`] give it with
/// `StencilLayout::SortedColumns` (the pattern of Δ, □ and the curvature Jacobian), without a
/// widened `usize` copy of the indices.
#[derive(Debug, Clone, Copy)]
pub struct StencilPattern<'a> {
    /// Row pointers (`N + 1`).
    pub offsets: &'a [usize],
    /// Column indices, sorted within each row (`offsets[N]`).
    pub indices: &'a [u32],
}

impl<'a> StencilPattern<'a> {
    /// The pattern of the stencils `st` (stored with sorted columns).
    pub fn of(st: &'a MeshStencils) -> Self {
        Self {
            offsets: st.offsets(),
            indices: st.indices(),
        }
    }

    /// Number of rows `N`.
    pub fn nrows(&self) -> usize {
        self.offsets.len() - 1
    }

    /// The columns of row `i`.
    pub fn row(&self, i: usize) -> &'a [u32] {
        &self.indices[self.offsets[i]..self.offsets[i + 1]]
    }
}

/// The pattern of `B` and the transpose of the stencil pattern.
#[derive(Debug, Clone, PartialEq)]
pub struct GramPattern {
    /// Row pointers of `B`.
    pub row_ptr: Vec<usize>,
    /// Sorted column indices of `B`.
    pub col_idx: Vec<usize>,
    /// Values of the last [`GramPattern::assemble`].
    pub values: Vec<f64>,
    /// For column `j` of the stencil matrix: `(i, k)` with `k` the position of `j` in row `i`
    /// (vertex indices are `u32`, as the faces').
    transpose_ptr: Vec<usize>,
    transpose: Vec<(u32, u32)>,
}

impl GramPattern {
    /// The pattern of `JᵀJ` for a square `J` with the pattern `stencils`.
    pub fn new(stencils: StencilPattern) -> Self {
        let n = stencils.nrows();
        let mut counts = vec![0usize; n + 1];
        for &j in stencils.indices {
            counts[j as usize + 1] += 1;
        }
        for j in 0..n {
            counts[j + 1] += counts[j];
        }
        let transpose_ptr = counts.clone();
        let mut next = counts;
        let mut transpose = vec![(0, 0); stencils.indices.len()];
        for i in 0..n {
            for (k, &j) in stencils.row(i).iter().enumerate() {
                let j = j as usize;
                transpose[next[j]] = (i as u32, k as u32);
                next[j] += 1;
            }
        }
        // Row `j`: the union of the stencils that contain `j`, and `j`.
        let (row_ptr, col_idx) = union_pattern(n, |j, cols| {
            for &(i, _) in &transpose[transpose_ptr[j]..transpose_ptr[j + 1]] {
                cols.extend(stencils.row(i as usize).iter().map(|&l| l as usize));
            }
            cols.push(j);
        });
        let values = vec![0.0; col_idx.len()];
        Self {
            row_ptr,
            col_idx,
            values,
            transpose_ptr,
            transpose,
        }
    }

    /// `B_jl = Σ_i [jh_ij, jk_ij] W_i [jh_il, jk_il]ᵀ` into [`GramPattern::values`], with `jh`,
    /// `jk` the values of `J_H`, `J_K` on the stencil pattern and `weights[i] = [w_HH, w_HK,
    /// w_KK]` (PSD).
    pub fn assemble(
        &mut self,
        stencils: StencilPattern,
        jh: &[f64],
        jk: &[f64],
        weights: &[[f64; 3]],
    ) {
        self.values.fill(0.0);
        self.add_products(stencils, jh, jk, weights);
    }

    /// [`GramPattern::assemble`] added to the values already there (row by row, in parallel).
    pub fn add_products(
        &mut self,
        stencils: StencilPattern,
        jh: &[f64],
        jk: &[f64],
        weights: &[[f64; 3]],
    ) {
        let (row_ptr, col_idx) = (&self.row_ptr, &self.col_idx);
        let (tp, t) = (&self.transpose_ptr, &self.transpose);
        let rows = split_rows(&mut self.values, row_ptr);
        rows.into_par_iter().enumerate().for_each(|(j, out)| {
            let cols = &col_idx[row_ptr[j]..row_ptr[j + 1]];
            for &(i, k) in &t[tp[j]..tp[j + 1]] {
                let (i, e) = (i as usize, stencils.offsets[i as usize] + k as usize);
                let [whh, whk, wkk] = weights[i];
                if whh == 0.0 && whk == 0.0 && wkk == 0.0 {
                    continue;
                }
                let (a_h, a_k) = (jh[e], jk[e]);
                let left = [a_h * whh + a_k * whk, a_h * whk + a_k * wkk];
                // Both column lists are sorted: one merge finds every position.
                let mut pos = 0;
                for f in stencils.offsets[i]..stencils.offsets[i + 1] {
                    pos = position_from(cols, pos, stencils.indices[f] as usize);
                    out[pos] += left[0] * jh[f] + left[1] * jk[f];
                }
            }
        });
    }

    /// A view of `B` with the last values.
    pub fn view(&self) -> CsrView<'_> {
        let n = self.row_ptr.len() - 1;
        CsrView::try_new(n, n, &self.row_ptr, &self.col_idx, &self.values)
            .expect("the Gram pattern is a valid CSR pattern")
    }
}

/// The position of column `l` in the sorted `cols`, searched forward from `from` (a merge
/// step: callers visit their columns in increasing order). `l` must be in `cols[from..]`.
pub(crate) fn position_from(cols: &[usize], from: usize, l: usize) -> usize {
    let mut pos = from;
    while cols[pos] < l {
        pos += 1;
    }
    debug_assert_eq!(cols[pos], l, "the column lies in the pattern");
    pos
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadfit_assembly::CsrMatrix;

    #[test]
    fn gram_matrix_matches_dense_products() {
        // A 3×3 stencil pattern with a gap; J_H and J_K on it.
        let p = CsrMatrix::try_new(3, 3, vec![0, 2, 4, 6], vec![0, 1, 1, 2, 0, 2], vec![0.0; 6])
            .unwrap();
        let indices = [0, 1, 1, 2, 0, 2];
        let stencils = StencilPattern {
            offsets: &[0, 2, 4, 6],
            indices: &indices,
        };
        let jh = [2.0, -1.0, 3.0, 0.5, -2.0, 1.0];
        let jk = [0.1, 0.2, -0.3, 0.4, 0.5, -0.6];
        let w = [[1.0, 0.2, 0.5], [2.0, 0.0, 0.0], [0.5, -0.1, 0.3]];
        let mut g = GramPattern::new(stencils);
        g.assemble(stencils, &jh, &jk, &w);
        let dense = |m: &[f64], i: usize, j: usize| {
            let v = p.view();
            let (cols, _) = v.row(i);
            cols.iter()
                .position(|&c| c == j)
                .map_or(0.0, |k| m[v.row_ptr()[i] + k])
        };
        for j in 0..3 {
            for l in 0..3 {
                let expected: f64 = (0..3)
                    .map(|i| {
                        let a = [dense(&jh, i, j), dense(&jk, i, j)];
                        let b = [dense(&jh, i, l), dense(&jk, i, l)];
                        let [whh, whk, wkk] = w[i];
                        a[0] * (whh * b[0] + whk * b[1]) + a[1] * (whk * b[0] + wkk * b[1])
                    })
                    .sum();
                assert!((g.view().get(j, l) - expected).abs() < 1e-14, "({j},{l})");
            }
        }
    }
}
