//! Conversions to the sparse types of faer (what the flows solve with), nalgebra-sparse and
//! sprs. Matrix Market files: [`crate::matrix_market`].
//!
//! | target | cost |
//! |---|---|
//! | `faer::sparse::SparseRowMatRef<usize, f64>` | zero copy ([`CsrView::as_faer`]) |
//! | `sprs::CsMatView<f64>` | zero copy ([`CsrView::as_sprs`]) |
//! | `nalgebra_sparse::CsrMatrix<f64>` | one copy ([`CsrView::to_nalgebra`]) |
//! | from `sprs::CsMat<f64>` | one copy ([`CsrMatrix::from_sprs`]) |
//!
//! The sprs and nalgebra-sparse conversions are behind the cargo features `sprs` and
//! `nalgebra-sparse` (both default); faer's is always there (the flows solve with it).

use crate::CsrView;
#[cfg(feature = "sprs")]
use crate::{CsrError, CsrMatrix};
use faer::sparse::{SparseRowMatRef, SymbolicSparseRowMatRef};

impl<'a> CsrView<'a> {
    /// A faer view of the same arrays (no copy).
    pub fn as_faer(&self) -> SparseRowMatRef<'a, usize, f64> {
        let symbolic = SymbolicSparseRowMatRef::new_checked(
            self.nrows(),
            self.ncols(),
            self.row_ptr(),
            None,
            self.col_idx(),
        );
        SparseRowMatRef::new(symbolic, self.values())
    }

    /// An sprs view of the same arrays (no copy).
    #[cfg(feature = "sprs")]
    pub fn as_sprs(&self) -> sprs::CsMatView<'a, f64> {
        sprs::CsMatView::new(
            (self.nrows(), self.ncols()),
            self.row_ptr(),
            self.col_idx(),
            self.values(),
        )
    }

    /// A nalgebra-sparse copy.
    #[cfg(feature = "nalgebra-sparse")]
    pub fn to_nalgebra(&self) -> nalgebra_sparse::CsrMatrix<f64> {
        nalgebra_sparse::CsrMatrix::try_from_csr_data(
            self.nrows(),
            self.ncols(),
            self.row_ptr().to_vec(),
            self.col_idx().to_vec(),
            self.values().to_vec(),
        )
        .expect("a CsrView satisfies nalgebra-sparse's CSR invariants")
    }
}

#[cfg(feature = "sprs")]
impl CsrMatrix {
    /// A copy of an sprs matrix (CSC input is converted to CSR).
    pub fn from_sprs(m: &sprs::CsMat<f64>) -> Result<Self, CsrError> {
        let csr = if m.is_csr() { m.clone() } else { m.to_csr() };
        let (nrows, ncols) = csr.shape();
        let (indptr, indices, data) = csr.into_raw_storage();
        CsrMatrix::try_new(nrows, ncols, indptr, indices, data)
    }
}
