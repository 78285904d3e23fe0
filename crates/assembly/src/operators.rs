//! The global operators Δ, □, ∇, ◇ of a mesh with fixed connectivity.
//!
//! Row `i` of every operator is the stencil of vertex `i` (quadfit-stencil), its columns sorted:
//! all operators share one sparsity pattern, stored once. ∇ and ◇ are vector valued; component
//! `c ∈ {x, y, z}` is an `N×N` matrix ([`Operators::grad`]), and the stacked `3N×N` form
//! `[G_x; G_y; G_z]` (row `c·N + i`) is available as a copy ([`Operators::grad_stacked`]).
//!
//! Assembly is the stencil pass itself in `quadfit_stencil::StencilLayout::SortedColumns`: each
//! stencil is written sorted by vertex index, so the stencil arrays *are* the CSR value arrays
//! (no second copy); only the column indices are widened to `usize` once. Nothing depends on the
//! thread count. [`Operators::refresh`] repeats the fit for new positions with the
//! neighbourhoods frozen, writing into the same arrays: the pattern never changes, which is what
//! the semi-implicit flows need for symbolic-factorization reuse.

use crate::CsrView;
use quadfit_mesh::{Connectivity, TriMesh};
use quadfit_stencil::{
    compute_stencils_with, FitOptions, MeshStencils, RefreshError, StencilLayout, StencilStorage,
};
use rayon::prelude::*;
use std::sync::Arc;

/// Δ, □, ∇ and ◇ of one mesh as sparse matrices with a shared pattern.
#[derive(Debug, Clone, PartialEq)]
pub struct Operators {
    stencils: MeshStencils,
    /// The column indices, widened once; shared by clones (a refresh never changes them). Empty
    /// for [`Operators::records_only`].
    col_idx: Arc<[usize]>,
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
        Self::assemble_with(mesh, conn, opts, true, true)
    }

    /// Like [`Operators::assemble`] but only Δ and □: the vector operators ∇ and ◇ are neither
    /// computed nor stored (six of the eight weight arrays), which is what the flows need.
    pub fn assemble_scalar(mesh: &TriMesh, conn: &Connectivity, opts: &FitOptions) -> Self {
        Self::assemble_with(mesh, conn, opts, true, false)
    }

    /// The fits of [`Operators::assemble`] (the per-vertex results and the stencils' pattern,
    /// [`Operators::stencils`]) without any operator's weights and without the widened `usize`
    /// column indices of the CSR views: what the curvature energies' steps use
    /// (`quadfit_flows::minimizing`, which reads the pattern from the stencils), at about a third
    /// of the memory of [`Operators::assemble_scalar`]. [`Operators::laplace`] and
    /// [`Operators::gh`] panic on it; [`Operators::refresh`] refits as for the others.
    pub fn records_only(mesh: &TriMesh, conn: &Connectivity, opts: &FitOptions) -> Self {
        Self::assemble_with(mesh, conn, opts, false, false)
    }

    fn assemble_with(
        mesh: &TriMesh,
        conn: &Connectivity,
        opts: &FitOptions,
        scalar: bool,
        vector: bool,
    ) -> Self {
        let storage = StencilStorage {
            layout: StencilLayout::SortedColumns,
            vector_operators: vector,
            scalar_operators: scalar,
        };
        let stencils = compute_stencils_with(mesh, conn, opts, storage);
        // The CSR views' column indices; records-only operators have no view.
        let col_idx: Vec<usize> = if scalar {
            stencils.indices().par_iter().map(|&j| j as usize).collect()
        } else {
            Vec::new()
        };
        Self {
            stencils,
            col_idx: col_idx.into(),
        }
    }

    /// Re-assembles the values for new positions of the same mesh; the pattern is unchanged
    /// (see `quadfit_stencil::MeshStencils::refresh`). No per-vertex or per-entry allocation.
    pub fn refresh(&mut self, mesh: &TriMesh, conn: &Connectivity) -> Result<(), RefreshError> {
        self.stencils.refresh(mesh, conn)
    }

    /// [`Operators::refresh`], returning the fits' roughness where a fit is the roughness fit,
    /// NaN elsewhere (`N`; [`MeshStencils::refresh_with_roughness`]).
    pub fn refresh_with_roughness(
        &mut self,
        mesh: &TriMesh,
        conn: &Connectivity,
    ) -> Result<Vec<f64>, RefreshError> {
        self.stencils.refresh_with_roughness(mesh, conn)
    }

    fn view<'a>(&'a self, values: &'a [f64]) -> CsrView<'a> {
        let n = self.stencils.vertex_count();
        CsrView::from_checked(n, n, self.stencils.offsets(), &self.col_idx, values)
    }

    /// Number of vertices `N`.
    pub fn vertex_count(&self) -> usize {
        self.stencils.vertex_count()
    }
    /// The Laplace–Beltrami operator Δ (N×N), eq. (3.5).
    ///
    /// # Panics
    /// After [`Operators::records_only`], which stores no weights.
    pub fn laplace(&self) -> CsrView<'_> {
        self.view(self.scalar_weights(self.stencils.laplace_weights()))
    }
    /// The Giaquinta–Hildebrandt operator □ (N×N), eq. (3.6).
    ///
    /// # Panics
    /// After [`Operators::records_only`].
    pub fn gh(&self) -> CsrView<'_> {
        self.view(self.scalar_weights(self.stencils.gh_weights()))
    }

    fn scalar_weights<'a>(&self, weights: &'a [f64]) -> &'a [f64] {
        assert!(
            self.stencils.has_scalar_operators(),
            "these operators were assembled without weights (Operators::records_only)"
        );
        weights
    }

    /// The number of stored entries of every operator (the stencils' total length).
    pub fn nnz(&self) -> usize {
        self.stencils.indices().len()
    }
    /// Whether ∇ and ◇ were assembled ([`Operators::assemble`], not
    /// [`Operators::assemble_scalar`]).
    pub fn has_vector_operators(&self) -> bool {
        self.stencils.has_vector_operators()
    }
    /// Component `c` (0 = x, 1 = y, 2 = z) of the tangential gradient ∇ (N×N), eq. (3.3);
    /// `None` after [`Operators::assemble_scalar`].
    pub fn grad(&self, c: usize) -> Option<CsrView<'_>> {
        self.has_vector_operators()
            .then(|| self.view(self.stencils.grad_weights(c)))
    }
    /// Component `c` of the second tangential operator ◇ (N×N), eq. (3.4); `None` after
    /// [`Operators::assemble_scalar`].
    pub fn diamond(&self, c: usize) -> Option<CsrView<'_>> {
        self.has_vector_operators()
            .then(|| self.view(self.stencils.diamond_weights(c)))
    }
    /// ∇ as one `3N×N` matrix `[G_x; G_y; G_z]` (row `c·N + i`); a copy. `None` after
    /// [`Operators::assemble_scalar`].
    pub fn grad_stacked(&self) -> Option<crate::CsrMatrix> {
        self.has_vector_operators()
            .then(|| self.stacked([0, 1, 2].map(|c| self.stencils.grad_weights(c))))
    }
    /// ◇ as one `3N×N` matrix `[D_x; D_y; D_z]`; a copy. `None` after
    /// [`Operators::assemble_scalar`].
    pub fn diamond_stacked(&self) -> Option<crate::CsrMatrix> {
        self.has_vector_operators()
            .then(|| self.stacked([0, 1, 2].map(|c| self.stencils.diamond_weights(c))))
    }

    fn stacked(&self, parts: [&[f64]; 3]) -> crate::CsrMatrix {
        let n = self.vertex_count();
        let nnz = self.col_idx.len();
        let offsets = self.stencils.offsets();
        let mut row_ptr = Vec::with_capacity(3 * n + 1);
        row_ptr.extend_from_slice(offsets);
        for c in 1..3 {
            row_ptr.extend(offsets[1..].iter().map(|&p| p + c * nnz));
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
