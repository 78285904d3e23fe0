//! The global operators Δ, □, ∇, ◇ of a mesh with fixed connectivity.
//!
//! Row `i` of every operator is the stencil of vertex `i` (quadfit-stencil), its columns sorted:
//! all operators share one sparsity pattern, stored once. ∇ and ◇ are vector valued; component
//! `c ∈ {x, y, z}` is an `N×N` matrix ([`Operators::grad`]), and the stacked `3N×N` form
//! `[G_x; G_y; G_z]` (row `c·N + i`) is available as a copy ([`Operators::grad_stacked`]).
//!
//! Assembly runs the stencil pass, then fills the CSR arrays by a gather through a fixed
//! permutation (stencil position of every CSR entry), rows in parallel; nothing depends on the
//! thread count. [`Operators::refresh`] repeats the fit for new positions with the
//! neighbourhoods frozen and gathers into the existing arrays: the pattern never changes, which
//! is what the semi-implicit flows need for symbolic-factorization reuse.

use crate::CsrView;
use quadfit_mesh::{Connectivity, TriMesh};
use quadfit_stencil::{compute_stencils, FitOptions, MeshStencils, RefreshError};
use rayon::prelude::*;

/// Δ, □, ∇ and ◇ of one mesh as sparse matrices with a shared pattern.
#[derive(Debug, Clone, PartialEq)]
pub struct Operators {
    stencils: MeshStencils,
    row_ptr: Vec<usize>,
    col_idx: Vec<usize>,
    /// Stencil-array position of every CSR entry.
    gather: Vec<usize>,
    laplace: Vec<f64>,
    gh: Vec<f64>,
    grad: [Vec<f64>; 3],
    diamond: [Vec<f64>; 3],
}

/// The sorted pattern of the stencils and the gather permutation into stencil positions.
fn sorted_pattern(st: &MeshStencils) -> (Vec<usize>, Vec<usize>) {
    let offsets = st.offsets();
    let entries: Vec<(usize, usize)> = (0..st.vertex_count())
        .into_par_iter()
        .flat_map_iter(|i| {
            let base = offsets[i];
            let mut row: Vec<(usize, usize)> = st.indices()[base..offsets[i + 1]]
                .iter()
                .enumerate()
                .map(|(k, &j)| (j as usize, base + k))
                .collect();
            row.sort_unstable();
            row
        })
        .collect();
    entries.into_iter().unzip()
}

impl Operators {
    /// Fits every vertex (see `quadfit_stencil::compute_stencils`) and assembles the operators.
    ///
    /// ```
    /// use quadfit_assembly::Operators;
    /// use quadfit_mesh::{shapes::icosphere, Connectivity};
    /// use quadfit_stencil::FitOptions;
    /// let mesh = icosphere(3, 1.0);
    /// let ops = Operators::assemble(&mesh, &Connectivity::build(&mesh).unwrap(), &FitOptions::default());
    /// // Δ z = 2 H n_z = −2 z on the unit sphere.
    /// let z: Vec<f64> = mesh.positions().iter().map(|p| p[2]).collect();
    /// let lz = ops.laplace().mul_vec(&z);
    /// assert!(lz.iter().zip(&z).all(|(l, z)| (l + 2.0 * z).abs() < 0.1));
    /// ```
    pub fn assemble(mesh: &TriMesh, conn: &Connectivity, opts: &FitOptions) -> Self {
        let stencils = compute_stencils(mesh, conn, opts);
        let (col_idx, gather) = sorted_pattern(&stencils);
        let nnz = col_idx.len();
        let mut ops = Self {
            row_ptr: stencils.offsets().to_vec(),
            stencils,
            col_idx,
            gather,
            laplace: vec![0.0; nnz],
            gh: vec![0.0; nnz],
            grad: std::array::from_fn(|_| vec![0.0; nnz]),
            diamond: std::array::from_fn(|_| vec![0.0; nnz]),
        };
        ops.gather_values();
        ops
    }

    /// Re-assembles the values for new positions of the same mesh; the pattern is unchanged
    /// (see `quadfit_stencil::MeshStencils::refresh`). No per-vertex or per-entry allocation.
    pub fn refresh(&mut self, mesh: &TriMesh, conn: &Connectivity) -> Result<(), RefreshError> {
        self.stencils.refresh(mesh, conn)?;
        self.gather_values();
        Ok(())
    }

    /// Copies the stencil weights into the CSR value arrays through the gather permutation.
    fn gather_values(&mut self) {
        let st = &self.stencils;
        let gather = &self.gather;
        let scalar = |out: &mut Vec<f64>, w: &[f64]| {
            out.par_iter_mut()
                .zip(gather.par_iter())
                .for_each(|(v, &p)| *v = w[p]);
        };
        scalar(&mut self.laplace, st.laplace_weights());
        scalar(&mut self.gh, st.gh_weights());
        let vector = |out: &mut [Vec<f64>; 3], w: &[[f64; 3]]| {
            for (c, values) in out.iter_mut().enumerate() {
                values
                    .par_iter_mut()
                    .zip(gather.par_iter())
                    .for_each(|(v, &p)| *v = w[p][c]);
            }
        };
        vector(&mut self.grad, st.grad_weights());
        vector(&mut self.diamond, st.diamond_weights());
    }

    fn view<'a>(&'a self, values: &'a [f64]) -> CsrView<'a> {
        let n = self.stencils.vertex_count();
        CsrView::from_checked(n, n, &self.row_ptr, &self.col_idx, values)
    }

    /// Number of vertices `N`.
    pub fn vertex_count(&self) -> usize {
        self.stencils.vertex_count()
    }
    /// The Laplace–Beltrami operator Δ (N×N), eq. (3.5).
    pub fn laplace(&self) -> CsrView<'_> {
        self.view(&self.laplace)
    }
    /// The Giaquinta–Hildebrandt operator □ (N×N), eq. (3.6).
    pub fn gh(&self) -> CsrView<'_> {
        self.view(&self.gh)
    }
    /// Component `c` (0 = x, 1 = y, 2 = z) of the tangential gradient ∇ (N×N), eq. (3.3).
    pub fn grad(&self, c: usize) -> CsrView<'_> {
        self.view(&self.grad[c])
    }
    /// Component `c` of the second tangential operator ◇ (N×N), eq. (3.4).
    pub fn diamond(&self, c: usize) -> CsrView<'_> {
        self.view(&self.diamond[c])
    }
    /// ∇ as one `3N×N` matrix `[G_x; G_y; G_z]` (row `c·N + i`); a copy.
    pub fn grad_stacked(&self) -> crate::CsrMatrix {
        self.stacked(&self.grad)
    }
    /// ◇ as one `3N×N` matrix `[D_x; D_y; D_z]`; a copy.
    pub fn diamond_stacked(&self) -> crate::CsrMatrix {
        self.stacked(&self.diamond)
    }

    fn stacked(&self, parts: &[Vec<f64>; 3]) -> crate::CsrMatrix {
        let n = self.vertex_count();
        let nnz = self.col_idx.len();
        let mut row_ptr = Vec::with_capacity(3 * n + 1);
        row_ptr.extend_from_slice(&self.row_ptr);
        for c in 1..3 {
            row_ptr.extend(self.row_ptr[1..].iter().map(|&p| p + c * nnz));
        }
        let col_idx = self.col_idx.repeat(3);
        let values = parts.concat();
        crate::CsrMatrix::try_new(3 * n, n, row_ptr, col_idx, values)
            .expect("stacking rows of valid CSR matrices keeps them valid")
    }

    /// The per-vertex stencils and curvatures behind the matrices.
    pub fn stencils(&self) -> &MeshStencils {
        &self.stencils
    }
}
