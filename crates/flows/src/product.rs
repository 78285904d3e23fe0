//! The fourth-order operator `M = Δ W Δ` of the mixed flows, with a fixed pattern.
//!
//! `M_ij = Σ_k Δ_ik w_ik Δ_kj`, where the weight `w_ik` may depend on both the row and the middle
//! index (the flows use `w_ik = n_i · ñ_k`). The pattern — row `i` holds the union of the patterns
//! of the rows `k` of Δ that row `i` touches — is computed once (the pattern of Δ never changes);
//! each step only recomputes the values, rows in parallel, each row summed in a fixed order, so
//! the result does not depend on the thread count.

use quadfit_assembly::CsrView;
use rayon::prelude::*;

/// The pattern of `Δ Δ` and the values of the last product.
#[derive(Debug, Clone, PartialEq)]
pub struct SquarePattern {
    /// Row pointers of `M`.
    pub row_ptr: Vec<usize>,
    /// Sorted column indices of `M`.
    pub col_idx: Vec<usize>,
    /// Values of `M` (of the last [`SquarePattern::multiply`]).
    pub values: Vec<f64>,
}

impl SquarePattern {
    /// The pattern of `Δ Δ` for the pattern of `delta` (values zero).
    pub fn new(delta: CsrView) -> Self {
        let (row_ptr, col_idx) = union_pattern(delta.nrows(), |i, cols| {
            for &k in delta.row(i).0 {
                cols.extend_from_slice(delta.row(k).0);
            }
        });
        let values = vec![0.0; col_idx.len()];
        Self {
            row_ptr,
            col_idx,
            values,
        }
    }

    /// Recomputes `M_ij = Σ_k Δ_ik w(i, k) Δ_kj` into [`SquarePattern::values`]. `delta` must
    /// have the pattern this was built from.
    pub fn multiply(&mut self, delta: CsrView, weight: impl Fn(usize, usize) -> f64 + Sync) {
        let (row_ptr, col_idx) = (&self.row_ptr, &self.col_idx);
        let rows = split_rows(&mut self.values, row_ptr);
        rows.into_par_iter().enumerate().for_each(|(i, out)| {
            out.fill(0.0);
            let cols = &col_idx[row_ptr[i]..row_ptr[i + 1]];
            let (ks, dik) = delta.row(i);
            for (&k, &d) in ks.iter().zip(dik) {
                let a = d * weight(i, k);
                let (js, dkj) = delta.row(k);
                for (&j, &b) in js.iter().zip(dkj) {
                    let pos = cols
                        .binary_search(&j)
                        .expect("j is in the pattern of row i");
                    out[pos] += a * b;
                }
            }
        });
    }

    /// A view of `M` with the last values.
    pub fn view(&self) -> CsrView<'_> {
        let n = self.row_ptr.len() - 1;
        CsrView::try_new(n, n, &self.row_ptr, &self.col_idx, &self.values)
            .expect("the product pattern is a valid CSR pattern")
    }
}

/// Rows per parallel task of [`union_pattern`].
const PATTERN_ROWS: usize = 4096;

/// The CSR pattern (`row_ptr`, sorted `col_idx`) of `n` rows, row `i` the sorted and
/// deduplicated columns that `row_cols(i, cols)` appends to the empty `cols`. Blocks of
/// [`PATTERN_ROWS`] rows in parallel, each keeping only its deduplicated rows, then joined: a
/// product pattern's rows hold many repeats before the dedup (361 columns for 61 in a 4-ring
/// row), which are never stored beyond the row at hand; the joined pattern and the blocks'
/// copies of it are the transient.
pub(crate) fn union_pattern(
    n: usize,
    row_cols: impl Fn(usize, &mut Vec<usize>) + Sync,
) -> (Vec<usize>, Vec<usize>) {
    let blocks: Vec<(Vec<usize>, Vec<usize>)> = (0..n.div_ceil(PATTERN_ROWS))
        .into_par_iter()
        .map(|b| {
            let rows = b * PATTERN_ROWS..n.min((b + 1) * PATTERN_ROWS);
            let mut lengths = Vec::with_capacity(rows.len());
            let (mut entries, mut cols) = (Vec::new(), Vec::new());
            for i in rows {
                cols.clear();
                row_cols(i, &mut cols);
                cols.sort_unstable();
                cols.dedup();
                lengths.push(cols.len());
                entries.extend_from_slice(&cols);
            }
            (lengths, entries)
        })
        .collect();
    let mut row_ptr = Vec::with_capacity(n + 1);
    row_ptr.push(0);
    for &len in blocks.iter().flat_map(|(lengths, _)| lengths) {
        row_ptr.push(row_ptr[row_ptr.len() - 1] + len);
    }
    let mut col_idx = Vec::with_capacity(row_ptr[n]);
    for (_, entries) in blocks {
        col_idx.extend_from_slice(&entries);
    }
    (row_ptr, col_idx)
}

/// The rows of a CSR value array as disjoint mutable slices (for filling rows in parallel).
pub(crate) fn split_rows<'a, T>(values: &'a mut [T], row_ptr: &[usize]) -> Vec<&'a mut [T]> {
    let mut rows = Vec::with_capacity(row_ptr.len().saturating_sub(1));
    let mut rest = values;
    for w in row_ptr.windows(2) {
        let (head, tail) = std::mem::take(&mut rest).split_at_mut(w[1] - w[0]);
        rows.push(head);
        rest = tail;
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadfit_assembly::CsrMatrix;

    #[test]
    fn product_matches_dense_multiplication() {
        // A 3×3 matrix with a zero pattern gap.
        let a = CsrMatrix::try_new(
            3,
            3,
            vec![0, 2, 4, 6],
            vec![0, 1, 1, 2, 0, 2],
            vec![2.0, -1.0, 3.0, 0.5, -2.0, 1.0],
        )
        .unwrap();
        let dense = |i: usize, j: usize| a.view().get(i, j);
        let w = |i: usize, k: usize| 1.0 + (i * 3 + k) as f64 * 0.1;
        let mut p = SquarePattern::new(a.view());
        p.multiply(a.view(), w);
        for i in 0..3 {
            for j in 0..3 {
                let expected: f64 = (0..3).map(|k| dense(i, k) * w(i, k) * dense(k, j)).sum();
                assert!((p.view().get(i, j) - expected).abs() < 1e-14, "({i},{j})");
            }
        }
    }
}
