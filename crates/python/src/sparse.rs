//! The operators as CSR arrays for `scipy.sparse.csr_matrix((data, indices, indptr), shape)`:
//! written straight from the assembly's arrays (the stencil offsets are the row pointers, the
//! stencil indices the columns, the weight arrays the values), with 32-bit indices whenever
//! the matrix allows (as scipy prefers), 64-bit otherwise.

use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use quadfit_assembly::cotan::{cotangent_laplacian, mixed_voronoi_areas as voronoi_areas};
use quadfit_assembly::Operators;
use quadfit_mesh::TriMesh;
use quadfit_stencil::{FitOptions, MeshStencils};

use crate::guard::detached;
use crate::input;

/// Index arrays of one width.
enum Index {
    /// When the matrix fits 32-bit indices.
    I32(Vec<i32>),
    /// Otherwise.
    I64(Vec<i64>),
}

impl Index {
    /// `values` in 32 bits when `narrow`, else 64 bits.
    fn of(narrow: bool, values: impl Iterator<Item = usize>) -> Self {
        if narrow {
            Index::I32(values.map(|x| x as i32).collect())
        } else {
            Index::I64(values.map(|x| x as i64).collect())
        }
    }

    fn into_py(self, py: Python<'_>) -> Bound<'_, PyAny> {
        match self {
            Index::I32(v) => PyArray1::from_vec(py, v).into_any(),
            Index::I64(v) => PyArray1::from_vec(py, v).into_any(),
        }
    }
}

/// A CSR matrix in scipy's array layout.
struct Csr {
    shape: (usize, usize),
    data: Vec<f64>,
    indices: Index,
    indptr: Index,
}

/// What the Python layer passes to `scipy.sparse.csr_matrix`.
type CsrArrays<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    (usize, usize),
);

impl Csr {
    /// Whether a matrix of this shape and number of entries fits 32-bit indices.
    fn narrow(shape: (usize, usize), nnz: usize) -> bool {
        let max = i32::MAX as usize;
        nnz <= max && shape.0 <= max && shape.1 <= max
    }

    /// `copies` stacked copies of the stencil pattern (`copies × N` rows), with `data`.
    fn stencil_rows(stencils: &MeshStencils, copies: usize, data: Vec<f64>) -> Self {
        let n = stencils.vertex_count();
        let offsets = stencils.offsets();
        let nnz = stencils.indices().len();
        let shape = (copies * n, n);
        let narrow = Self::narrow(shape, copies * nnz);
        let indptr = std::iter::once(0)
            .chain((0..copies).flat_map(|c| offsets[1..].iter().map(move |&p| p + c * nnz)));
        let indices = (0..copies).flat_map(|_| stencils.indices().iter().map(|&j| j as usize));
        Csr {
            shape,
            data,
            indices: Index::of(narrow, indices),
            indptr: Index::of(narrow, indptr),
        }
    }

    fn into_py(self, py: Python<'_>) -> CsrArrays<'_> {
        (
            PyArray1::from_vec(py, self.data),
            self.indices.into_py(py),
            self.indptr.into_py(py),
            self.shape,
        )
    }
}

/// Which operator of the quadratic fit.
#[derive(Clone, Copy)]
enum Fitted {
    Laplace,
    Gh,
    Grad,
    Diamond,
}

/// An operator of [`operator`].
#[derive(Clone, Copy)]
enum Op {
    /// Of the quadratic fit (needs connectivity and a scheme).
    Fitted(Fitted),
    /// The cotangent Laplacian.
    Cotan,
    /// The mixed Voronoi mass matrix.
    Mass,
}

/// Assembles `op` on `mesh` with `options`.
fn fitted(mesh: &TriMesh, options: &FitOptions, op: Fitted) -> PyResult<Csr> {
    let conn = input::connectivity(mesh)?;
    Ok(match op {
        Fitted::Laplace | Fitted::Gh => {
            let ops = Operators::assemble_scalar(mesh, &conn, options);
            let s = ops.stencils();
            let w = match op {
                Fitted::Laplace => s.laplace_weights(),
                _ => s.gh_weights(),
            };
            Csr::stencil_rows(s, 1, w.to_vec())
        }
        Fitted::Grad | Fitted::Diamond => {
            let ops = Operators::assemble(mesh, &conn, options);
            let s = ops.stencils();
            let part = |c| match op {
                Fitted::Grad => s.grad_weights(c),
                _ => s.diamond_weights(c),
            };
            Csr::stencil_rows(s, 3, [part(0), part(1), part(2)].concat())
        }
    })
}

/// The cotangent Laplacian `L` (N×N).
fn cotan(mesh: &TriMesh) -> Csr {
    let (nrows, ncols, row_ptr, col_idx, data) = cotangent_laplacian(mesh).into_parts();
    let narrow = Csr::narrow((nrows, ncols), data.len());
    Csr {
        shape: (nrows, ncols),
        data,
        indices: Index::of(narrow, col_idx.into_iter()),
        indptr: Index::of(narrow, row_ptr.into_iter()),
    }
}

/// The diagonal mass matrix of the mixed Voronoi areas (N×N).
fn mass(mesh: &TriMesh) -> Csr {
    let data = voronoi_areas(mesh);
    let n = data.len();
    let narrow = Csr::narrow((n, n), n);
    Csr {
        shape: (n, n),
        data,
        indices: Index::of(narrow, 0..n),
        indptr: Index::of(narrow, 0..=n),
    }
}

/// The operator `name` of the mesh `V`, `F` in CSR arrays: `"laplace"` (Δ, N×N), `"gh"` (□,
/// N×N), `"grad"` (∇ stacked `[G_x; G_y; G_z]`, 3N×N), `"diamond"` (◇ stacked likewise) of the
/// fit with `scheme`; `"cotan"` (the cotangent Laplacian) and `"mass"` (the mixed Voronoi
/// areas as a diagonal matrix), which need no connectivity and take no scheme.
#[pyfunction]
#[pyo3(signature = (v, f, name, scheme=None))]
pub fn operator<'py>(
    py: Python<'py>,
    v: &Bound<'py, PyAny>,
    f: &Bound<'py, PyAny>,
    name: &str,
    scheme: Option<&str>,
) -> PyResult<CsrArrays<'py>> {
    let op = input::choice(
        "operator",
        name,
        &[
            ("laplace", Op::Fitted(Fitted::Laplace)),
            ("gh", Op::Fitted(Fitted::Gh)),
            ("grad", Op::Fitted(Fitted::Grad)),
            ("diamond", Op::Fitted(Fitted::Diamond)),
            ("cotan", Op::Cotan),
            ("mass", Op::Mass),
        ],
    )?;
    if matches!(op, Op::Fitted(_)) != scheme.is_some() {
        return Err(PyValueError::new_err(format!(
            "operator {name:?}: a scheme is given to the fitted operators, and only to them"
        )));
    }
    let options = FitOptions::default().with_scheme(input::scheme(scheme.unwrap_or("adaptive"))?);
    let mesh = input::mesh(v, f)?;
    let csr = detached(py, move || match op {
        Op::Fitted(which) => fitted(&mesh, &options, which),
        Op::Cotan => Ok(cotan(&mesh)),
        Op::Mass => Ok(mass(&mesh)),
    })?;
    Ok(csr.into_py(py))
}
