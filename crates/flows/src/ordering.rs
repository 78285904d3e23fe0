//! Fill-reducing nested-dissection ordering of a sparse symmetric pattern, from the graph alone
//! (no coordinates; [`nested_dissection`]), for the sparse Cholesky of [`crate::cholesky`].
//!
//! ## Algorithm
//!
//! The pattern of an `N×N` symmetric matrix is read as the graph on the vertices `0..N` with an
//! edge `i — j` for every off-diagonal entry. Eliminating a vertex separator `S` (a set whose
//! removal leaves two parts `P₁`, `P₂` with no edge between them) *last* keeps the Cholesky
//! factor block-structured,
//!
//! ```text
//!         ⎡ A₁₁   0   A₁S ⎤            ⎡ L₁₁            ⎤
//! P A Pᵀ = ⎢  0   A₂₂  A₂S ⎥,   L = ⎢  0   L₂₂        ⎥,
//!         ⎣ AS₁  AS₂  ASS ⎦            ⎣ LS₁  LS₂  LSS  ⎦
//! ```
//!
//! with no fill in the zero blocks; ordering `P₁` and `P₂` the same way, recursively, is nested
//! dissection (George 1973). On a surface mesh with `N` vertices, balanced separators of
//! `O(√N)` vertices give a factor with `O(N log N)` entries and `O(N^{3/2})` flops, against
//! the larger, superlinear-in-practice fill of minimum-degree orderings on the big meshes.
//!
//! One dissection of a connected (sub)graph of `m` vertices:
//!
//! 1. breadth-first searches, first from the subgraph's first vertex, then from a vertex of
//!    minimum degree in the last level of the previous search, while the number of levels grows
//!    (George–Liu's pseudo-peripheral root search), at most [`PERIPHERAL_SEARCHES`] of them;
//! 2. the *level structure* `L₀ = {r}, L₁, …, L_h` of a search from `r`: every edge joins
//!    vertices of the same or of adjacent levels, so every level `L_k`, `0 < k < h`, separates
//!    `L₀ ∪ … ∪ L_{k−1}` from `L_{k+1} ∪ … ∪ L_h`;
//! 3. the separator level: in each search, the middle level (the first `k` at which the levels
//!    up to `L_k` hold half of the vertices, kept in `1..h`) or, if smaller, the smallest level
//!    whose two sides each hold at least [`BALANCE`] of the vertices not in it; of all the
//!    searches, the one with the smallest such level gives the separator;
//! 4. a refinement: a vertex of `L_k` with no neighbour in `L_{k+1}` is moved to the first part
//!    (its neighbours are then in `L_{k−1} ∪ L_k`, so `S` still separates);
//! 5. positions: of the `m` positions of the subgraph, the first part takes the first ones, the
//!    second part the next ones, the separator the last `|S|`; both parts are dissected in turn.
//!
//! A subgraph with several connected components is split into its components (each ordered on
//! its own, no separator). A subgraph of at most [`LEAF_SIZE`] vertices, or one whose level
//! structures have fewer than three levels (nearly complete, no level strictly inside), is a
//! *leaf*, ordered by faer's approximate minimum degree (`faer::sparse::linalg::amd::order`) on
//! the subgraph it induces.
//!
//! On the 2-ring patterns of the energy steps (icospheres, 164k and 655k vertices), the factor
//! has 0.69× and 0.61× the entries and 0.38× and 0.28× the flops of faer's AMD ordering; METIS
//! 5.1's `METIS_NodeND` gives 2% fewer entries and the same flops (`docs/design.md` 4.7).
//!
//! Everything is sequential, with ties broken by position in the vertex lists: the ordering
//! depends only on the pattern. The work is `O(|E| log N)` (each dissection level visits every
//! edge a few times), the memory `O(N)` besides the pattern.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::amd;
use faer::sparse::SymbolicSparseColMatRef;

/// Subgraphs of at most this many vertices are not dissected further (leaves, module docs).
pub const LEAF_SIZE: usize = 64;

/// The most breadth-first searches per dissection (step 1 of the module docs).
pub const PERIPHERAL_SEARCHES: usize = 4;

/// Least fraction of the vertices outside a separator level on each of its sides, for a level
/// other than the middle one (step 3 of the module docs).
pub const BALANCE: f64 = 0.4;

/// A nested-dissection ordering of the symmetric pattern `(row_ptr, col_idx)` (module docs).
///
/// * `row_ptr`: `N + 1` offsets (`row_ptr[0] = 0`, nondecreasing); `N = 0` for an empty slice;
/// * `col_idx`: the column indices of the rows, `col_idx[row_ptr[i]..row_ptr[i + 1]]` for row
///   `i`, each `< N`, in any order; diagonal entries and duplicates are ignored. The pattern
///   should be symmetric (CSR or CSC with both triangles); an unsymmetric one still gives a
///   valid permutation, only a worse one.
///
/// Returns `perm` of length `N` with `perm[k]` = the vertex eliminated `k`-th (the "new → old"
/// array, faer's forward array of `PermRef::new_checked`): a permutation of `0..N`.
///
/// # Panics
///
/// If `row_ptr` is not a valid offset array for `col_idx`, or an index is `≥ N`.
pub fn nested_dissection(row_ptr: &[usize], col_idx: &[usize]) -> Vec<usize> {
    let n = row_ptr.len().saturating_sub(1);
    if n > 0 {
        assert!(
            row_ptr[0] == 0 && row_ptr[n] <= col_idx.len(),
            "invalid row offsets"
        );
        assert!(
            row_ptr.windows(2).all(|w| w[0] <= w[1]),
            "row offsets must be nondecreasing"
        );
        assert!(
            col_idx[..row_ptr[n]].iter().all(|&j| j < n),
            "column index out of range"
        );
    }
    let mut ws = Workspace::new(row_ptr, col_idx);
    let mut perm = vec![usize::MAX; n];
    // Subgraphs still to order: their vertices, and the first of their positions.
    let mut pending: Vec<(Vec<usize>, usize)> = vec![((0..n).collect(), 0)];
    while let Some((vertices, first)) = pending.pop() {
        ws.dissect(vertices, first, &mut perm, &mut pending);
    }
    debug_assert!(is_permutation(&perm));
    perm
}

/// The inverse of the permutation `perm` (`inverse[perm[k]] = k`).
///
/// # Panics
///
/// If `perm` is not a permutation of `0..perm.len()`.
pub fn inverse_permutation(perm: &[usize]) -> Vec<usize> {
    let mut inverse = vec![usize::MAX; perm.len()];
    for (k, &v) in perm.iter().enumerate() {
        assert!(
            v < perm.len() && inverse[v] == usize::MAX,
            "not a permutation"
        );
        inverse[v] = k;
    }
    inverse
}

/// Whether `perm` is a permutation of `0..perm.len()`.
pub fn is_permutation(perm: &[usize]) -> bool {
    let mut seen = vec![false; perm.len()];
    perm.iter()
        .all(|&v| v < perm.len() && !std::mem::replace(&mut seen[v], true))
}

/// The graph and the per-vertex scratch of the dissection.
struct Workspace<'a> {
    row_ptr: &'a [usize],
    col_idx: &'a [usize],
    /// `owner[v] == subgraph` while `v` belongs to the subgraph being dissected.
    owner: Vec<usize>,
    subgraph: usize,
    /// `visited[v] == search` once the current breadth-first search reached `v`.
    visited: Vec<usize>,
    search: usize,
    /// The level of `v` in the last search that reached it.
    level: Vec<usize>,
    /// The vertices of the last search, in the order reached (levels contiguous).
    queue: Vec<usize>,
    /// Level `k` of the last search is `queue[level_ptr[k]..level_ptr[k + 1]]`.
    level_ptr: Vec<usize>,
}

impl<'a> Workspace<'a> {
    fn new(row_ptr: &'a [usize], col_idx: &'a [usize]) -> Self {
        let n = row_ptr.len().saturating_sub(1);
        Self {
            row_ptr,
            col_idx,
            owner: vec![0; n],
            subgraph: 0,
            visited: vec![0; n],
            search: 0,
            level: vec![0; n],
            queue: Vec::new(),
            level_ptr: Vec::new(),
        }
    }

    /// The neighbours of `v` inside the current subgraph (`v` itself excluded).
    fn neighbours(&self, v: usize) -> impl Iterator<Item = usize> + '_ {
        let owner = &self.owner;
        let subgraph = self.subgraph;
        self.col_idx[self.row_ptr[v]..self.row_ptr[v + 1]]
            .iter()
            .copied()
            .filter(move |&u| u != v && owner[u] == subgraph)
    }

    /// Breadth-first search from `root` inside the current subgraph, filling `queue`,
    /// `level_ptr` and `level`; returns the number of levels.
    fn search_from(&mut self, root: usize) -> usize {
        self.search += 1;
        let search = self.search;
        let subgraph = self.subgraph;
        self.queue.clear();
        self.level_ptr.clear();
        self.level_ptr.push(0);
        self.queue.push(root);
        self.visited[root] = search;
        self.level[root] = 0;
        let mut head = 0;
        while head < self.queue.len() {
            let end = self.queue.len();
            let depth = self.level_ptr.len() - 1;
            while head < end {
                let v = self.queue[head];
                head += 1;
                for k in self.row_ptr[v]..self.row_ptr[v + 1] {
                    let u = self.col_idx[k];
                    if self.owner[u] == subgraph && self.visited[u] != search {
                        self.visited[u] = search;
                        self.level[u] = depth + 1;
                        self.queue.push(u);
                    }
                }
            }
            self.level_ptr.push(end);
        }
        self.level_ptr.len() - 1
    }

    /// Steps 1–3 of the module docs on the connected current subgraph, starting from the search
    /// from `start` (already done, with `levels` levels): leaves the chosen search in `queue`,
    /// `level_ptr`, `level` and returns its level count and separator level (level count `< 3`:
    /// no separator level).
    fn peripheral_search(&mut self, start: usize, mut levels: usize) -> (usize, usize) {
        let m = self.queue.len();
        let (mut k, mut size) = self.choose_level(levels, m);
        let mut best = (size, start, k, levels);
        let mut last_root = start;
        for _ in 1..PERIPHERAL_SEARCHES {
            let last = &self.queue[self.level_ptr[levels - 1]..];
            let candidate = last
                .iter()
                .copied()
                .min_by_key(|&v| self.neighbours(v).count())
                .expect("levels are non-empty");
            let candidate_levels = self.search_from(candidate);
            last_root = candidate;
            (k, size) = self.choose_level(candidate_levels, m);
            if size < best.0 {
                best = (size, candidate, k, candidate_levels);
            }
            if candidate_levels <= levels {
                break;
            }
            levels = candidate_levels;
        }
        if last_root != best.1 {
            self.search_from(best.1);
        }
        (best.3, best.2)
    }

    /// The separator level `k` of the last search (`levels` levels, `m` vertices) and its size
    /// (step 3 of the module docs); size `usize::MAX` when there are fewer than three levels.
    fn choose_level(&self, levels: usize, m: usize) -> (usize, usize) {
        if levels < 3 {
            return (0, usize::MAX);
        }
        let mid = (1..levels)
            .find(|&k| 2 * self.level_ptr[k + 1] >= m)
            .unwrap_or(levels - 1)
            .clamp(1, levels - 2);
        let mut best = (self.level_ptr[mid + 1] - self.level_ptr[mid], mid);
        for k in 1..levels - 1 {
            let a = self.level_ptr[k];
            let b = m - self.level_ptr[k + 1];
            let s = self.level_ptr[k + 1] - a;
            if (a.min(b) as f64) >= BALANCE * (a + b) as f64 && s < best.0 {
                best = (s, k);
            }
        }
        (best.1, best.0)
    }

    /// The vertices of a leaf in faer's approximate-minimum-degree order of the subgraph they
    /// induce (the edges to the rest of the graph are not seen); their given order if AMD
    /// fails (it can only fail on an index overflow or out of memory).
    fn leaf_order(&mut self, vertices: Vec<usize>) -> Vec<usize> {
        let m = vertices.len();
        if m <= 2 {
            return vertices;
        }
        self.subgraph += 1;
        for (k, &v) in vertices.iter().enumerate() {
            self.owner[v] = self.subgraph;
            self.level[v] = k;
        }
        // The induced pattern, CSC with sorted rows and the diagonal.
        let mut col_ptr = Vec::with_capacity(m + 1);
        col_ptr.push(0);
        let mut row_idx = Vec::new();
        for &v in &vertices {
            let start = row_idx.len();
            row_idx.extend(self.neighbours(v).map(|u| self.level[u]));
            row_idx.push(self.level[v]);
            row_idx[start..].sort_unstable();
            row_idx.dedup();
            col_ptr.push(row_idx.len());
        }
        let pattern = SymbolicSparseColMatRef::new_checked(m, m, &col_ptr, None, &row_idx);
        let (mut order, mut inverse) = (vec![0; m], vec![0; m]);
        let ordered = MemBuffer::try_new(amd::order_scratch::<usize>(m, row_idx.len()))
            .ok()
            .and_then(|mut mem| {
                let stack = MemStack::new(&mut mem);
                amd::order(&mut order, &mut inverse, pattern, Default::default(), stack).ok()
            });
        match ordered {
            Some(_) => order.iter().map(|&k| vertices[k]).collect(),
            None => vertices,
        }
    }

    /// Orders `vertices` into `perm[first..first + vertices.len()]`, pushing the parts still to
    /// dissect onto `pending`.
    fn dissect(
        &mut self,
        vertices: Vec<usize>,
        first: usize,
        perm: &mut [usize],
        pending: &mut Vec<(Vec<usize>, usize)>,
    ) {
        let m = vertices.len();
        let place = |perm: &mut [usize], at: usize, vs: &[usize]| {
            perm[at..at + vs.len()].copy_from_slice(vs);
        };
        if m <= LEAF_SIZE {
            let order = self.leaf_order(vertices);
            place(perm, first, &order);
            return;
        }
        self.subgraph += 1;
        for &v in &vertices {
            self.owner[v] = self.subgraph;
        }

        let levels = self.search_from(vertices[0]);
        if self.queue.len() < m {
            // Disconnected: one subgraph per component, in the order of their first vertex.
            // Each component found leaves the current subgraph (its owner mark is cleared), so
            // the next search from a remaining vertex finds the next component.
            let mut at = first;
            let mut start = 0;
            loop {
                let component = std::mem::take(&mut self.queue);
                for &v in &component {
                    self.owner[v] = 0;
                }
                let size = component.len();
                pending.push((component, at));
                at += size;
                match vertices[start..]
                    .iter()
                    .position(|&v| self.owner[v] == self.subgraph)
                {
                    None => break,
                    Some(k) => {
                        start += k;
                        self.search_from(vertices[start]);
                    }
                }
            }
            debug_assert_eq!(at, first + m);
            return;
        }

        let (levels, k) = self.peripheral_search(vertices[0], levels);
        if levels < 3 {
            let order = self.leaf_order(vertices);
            place(perm, first, &order);
            return;
        }
        let (sep_begin, sep_end) = (self.level_ptr[k], self.level_ptr[k + 1]);
        let mut part_1 = self.queue[..sep_begin].to_vec();
        let part_2 = self.queue[sep_end..].to_vec();
        let mut separator = Vec::with_capacity(sep_end - sep_begin);
        for i in sep_begin..sep_end {
            let v = self.queue[i];
            if self.neighbours(v).any(|u| self.level[u] == k + 1) {
                separator.push(v);
            } else {
                part_1.push(v);
            }
        }
        place(perm, first + m - separator.len(), &separator);
        let second = first + part_1.len();
        pending.push((part_2, second));
        pending.push((part_1, first));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Symmetric CSR pattern (diagonal included) of the undirected `edges` on `n` vertices.
    fn pattern(n: usize, edges: &[(usize, usize)]) -> (Vec<usize>, Vec<usize>) {
        let mut rows: Vec<Vec<usize>> = (0..n).map(|i| vec![i]).collect();
        for &(i, j) in edges {
            rows[i].push(j);
            rows[j].push(i);
        }
        let mut row_ptr = vec![0];
        let mut col_idx = Vec::new();
        for mut r in rows {
            r.sort_unstable();
            r.dedup();
            col_idx.extend(r);
            row_ptr.push(col_idx.len());
        }
        (row_ptr, col_idx)
    }

    /// The `nx × ny` grid with the 5-point (`diagonals = false`) or 9-point stencil.
    fn grid(nx: usize, ny: usize, diagonals: bool) -> (Vec<usize>, Vec<usize>) {
        let id = |x: usize, y: usize| x + nx * y;
        let mut edges = Vec::new();
        for y in 0..ny {
            for x in 0..nx {
                if x + 1 < nx {
                    edges.push((id(x, y), id(x + 1, y)));
                }
                if y + 1 < ny {
                    edges.push((id(x, y), id(x, y + 1)));
                }
                if diagonals && x + 1 < nx && y + 1 < ny {
                    edges.push((id(x, y), id(x + 1, y + 1)));
                    edges.push((id(x + 1, y), id(x, y + 1)));
                }
            }
        }
        pattern(nx * ny, &edges)
    }

    /// Entries of the Cholesky factor (diagonal included) of the pattern eliminated in the
    /// order `perm`, by symbolic elimination with row-structure sets.
    fn factor_nnz(row_ptr: &[usize], col_idx: &[usize], perm: &[usize]) -> usize {
        let n = perm.len();
        let inv = inverse_permutation(perm);
        // Column structures of L in the new numbering, merged along the elimination tree.
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
        let mut total = 0;
        let mut structs: Vec<Vec<usize>> = vec![Vec::new(); n];
        for j in 0..n {
            let v = perm[j];
            let mut s: Vec<usize> = col_idx[row_ptr[v]..row_ptr[v + 1]]
                .iter()
                .map(|&u| inv[u])
                .filter(|&i| i > j)
                .collect();
            for &c in &children[j] {
                s.extend(structs[c].iter().copied().filter(|&i| i > j));
            }
            s.sort_unstable();
            s.dedup();
            total += 1 + s.len();
            if let Some(&parent) = s.first() {
                children[parent].push(j);
            }
            structs[j] = s;
        }
        total
    }

    #[test]
    fn valid_permutations_of_small_empty_and_dense_patterns() {
        assert_eq!(nested_dissection(&[], &[]), Vec::<usize>::new());
        assert_eq!(nested_dissection(&[0], &[]), Vec::<usize>::new());
        let (p, c) = pattern(1, &[]);
        assert_eq!(nested_dissection(&p, &c), vec![0]);
        // A complete graph above the leaf size: fewer than three levels, one leaf.
        let n = LEAF_SIZE + 50;
        let edges: Vec<_> = (0..n)
            .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
            .collect();
        let (p, c) = pattern(n, &edges);
        assert!(is_permutation(&nested_dissection(&p, &c)));
        // A path and a star, without the diagonal entries.
        let path: Vec<_> = (1..5000).map(|i| (i - 1, i)).collect();
        let star: Vec<_> = (1..5000).map(|i| (0, i)).collect();
        for edges in [path, star] {
            let (p, c) = pattern(5000, &edges);
            let (p2, c2) = strip_diagonal(&p, &c);
            for (p, c) in [(&p, &c), (&p2, &c2)] {
                assert!(is_permutation(&nested_dissection(p, c)));
            }
        }
    }

    fn strip_diagonal(row_ptr: &[usize], col_idx: &[usize]) -> (Vec<usize>, Vec<usize>) {
        let mut p = vec![0];
        let mut c = Vec::new();
        for i in 0..row_ptr.len() - 1 {
            c.extend(
                col_idx[row_ptr[i]..row_ptr[i + 1]]
                    .iter()
                    .filter(|&&j| j != i),
            );
            p.push(c.len());
        }
        (p, c)
    }

    #[test]
    fn disconnected_graphs_are_ordered_by_component() {
        // Two grids side by side (vertex numbers interleaved), isolated vertices, and a
        // diagonal matrix.
        let (gp, gc) = grid(40, 40, false);
        let m = 1600;
        let mut edges = Vec::new();
        for i in 0..m {
            for &j in &gc[gp[i]..gp[i + 1]] {
                if j > i {
                    edges.push((2 * i, 2 * j));
                    edges.push((2 * i + 1, 2 * j + 1));
                }
            }
        }
        let (p, c) = pattern(2 * m + 300, &edges);
        let perm = nested_dissection(&p, &c);
        assert!(is_permutation(&perm));
        let natural: Vec<usize> = (0..perm.len()).collect();
        assert!(factor_nnz(&p, &c, &perm) < factor_nnz(&p, &c, &natural));
        let (p, c) = pattern(10_000, &[]);
        assert!(is_permutation(&nested_dissection(&p, &c)));
    }

    #[test]
    fn less_fill_than_the_natural_order_on_grids() {
        for (nx, ny, diagonals) in [(60, 60, false), (100, 30, true), (25, 25, true)] {
            let (p, c) = grid(nx, ny, diagonals);
            let perm = nested_dissection(&p, &c);
            assert!(is_permutation(&perm));
            let natural: Vec<usize> = (0..nx * ny).collect();
            let (nd, nat) = (factor_nnz(&p, &c, &perm), factor_nnz(&p, &c, &natural));
            assert!(nd <= nat, "{nx}×{ny}: {nd} > {nat}");
        }
        // On the 60×60 grid, clearly less than the banded natural order (60 per row).
        let (p, c) = grid(60, 60, false);
        let nd = factor_nnz(&p, &c, &nested_dissection(&p, &c));
        let nat = factor_nnz(&p, &c, &(0..3600).collect::<Vec<_>>());
        assert!(2 * nd < nat, "{nd} vs {nat}");
    }

    #[test]
    fn deterministic_and_independent_of_the_thread_count() {
        let (p, c) = grid(80, 50, true);
        let reference = nested_dissection(&p, &c);
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            assert_eq!(pool.install(|| nested_dissection(&p, &c)), reference);
        }
        // Unsorted rows give the same permutation only up to ties; still a permutation.
        let mut c2 = c.clone();
        for i in 0..p.len() - 1 {
            c2[p[i]..p[i + 1]].reverse();
        }
        assert!(is_permutation(&nested_dissection(&p, &c2)));
    }

    #[test]
    #[should_panic(expected = "out of range")]
    fn out_of_range_indices_panic() {
        nested_dissection(&[0, 1, 2], &[0, 2]);
    }

    #[test]
    fn inverse_of_a_permutation() {
        assert_eq!(inverse_permutation(&[2, 0, 1]), vec![1, 2, 0]);
        assert!(!is_permutation(&[0, 0]));
        assert!(!is_permutation(&[1, 2]));
    }
}
