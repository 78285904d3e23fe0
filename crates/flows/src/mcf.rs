//! Semi-implicit mean curvature flow.
//!
//! `x_t = Δx = 2Hn` (`docs/design.md` §2), discretized as `(I − τΔ^k) x^{k+1} = x^k` with `Δ^k` the
//! quadratic-fitting Laplace–Beltrami matrix assembled on `x^k`: one factorization, three
//! right-hand sides (the coordinates) per step. A sphere of radius `r0` shrinks as
//! `r(t)² = r0² − 4t`. Boundary vertices are either free (closed meshes, or open meshes whose
//! boundary moves with its fitted curvature) or fixed (C0: their rows become identity rows, so
//! they stay bit-identical).

use crate::boundary::FixBoundary;
use crate::error::{FlowError, StepReport};
use crate::observe::Observation;
use crate::solver::{Solver, SolverKind};
use crate::state::FlowState;
use quadfit_assembly::{CsrView, Operators};
use quadfit_mesh::TriMesh;
use quadfit_stencil::FitOptions;

/// A mean-curvature-flow time stepper over a mesh with fixed connectivity.
#[derive(Debug)]
pub struct MeanCurvatureFlow {
    state: FlowState,
    solver: Solver,
    /// Coordinates before the last accepted step (for the extrapolated initial guess).
    previous: Option<Vec<Vec<f64>>>,
    diagonal: Vec<usize>,
    matrix: Vec<f64>,
}

impl MeanCurvatureFlow {
    /// Prepares the flow: connectivity, operators on the initial positions, boundary rows.
    pub fn new(
        mesh: TriMesh,
        tau: f64,
        boundary: FixBoundary,
        fit: &FitOptions,
    ) -> Result<Self, FlowError> {
        let mut state = FlowState::new(mesh, tau, fit)?;
        match boundary {
            FixBoundary::None => {}
            FixBoundary::C0 => state.fixed = state.conn.boundary_vertex_mask(),
            FixBoundary::C1 => {
                return Err(FlowError::Options(
                    "the semi-implicit mean curvature flow has no C1 boundary".into(),
                ))
            }
        }
        let diagonal = diagonal_positions(state.ops().laplace());
        let nnz = state.ops().laplace().nnz();
        let n_unknowns = state.mesh.vertex_count();
        Ok(Self {
            state,
            previous: None,
            solver: Solver::auto(n_unknowns),
            diagonal,
            matrix: vec![0.0; nnz],
        })
    }

    /// Uses a solver of `kind` instead of the automatic choice (LU below
    /// [`crate::solver::AUTO_BICGSTAB_THRESHOLD`] unknowns).
    pub fn with_solver(mut self, kind: SolverKind) -> Self {
        self.solver = Solver::new(kind);
        self
    }
    /// The solver in use.
    pub fn solver_kind(&self) -> SolverKind {
        self.solver.kind()
    }
    /// The current mesh.
    pub fn mesh(&self) -> &TriMesh {
        &self.state.mesh
    }
    /// The operators on the current positions.
    pub fn operators(&self) -> &Operators {
        self.state.ops()
    }
    /// Flow time.
    pub fn time(&self) -> f64 {
        self.state.time
    }
    /// Vertices held fixed.
    pub fn fixed_vertices(&self) -> &[bool] {
        &self.state.fixed
    }
    /// Observers of the current state.
    pub fn observe(&self) -> Observation {
        self.state.observe()
    }
    pub(crate) fn state(&self) -> &FlowState {
        &self.state
    }
    pub(crate) fn state_mut(&mut self) -> &mut FlowState {
        &mut self.state
    }

    /// Writes `A = I − τΔ` into `self.matrix`, identity rows for fixed vertices.
    fn build_matrix(&mut self) {
        let l = self.state.ops().laplace();
        let row_ptr = l.row_ptr();
        let tau = self.state.tau;
        for (i, (&fixed, &d)) in self.state.fixed.iter().zip(&self.diagonal).enumerate() {
            let r = row_ptr[i]..row_ptr[i + 1];
            let row = &mut self.matrix[r.clone()];
            if fixed {
                row.fill(0.0);
            } else {
                for (a, &w) in row.iter_mut().zip(&l.values()[r]) {
                    *a = -tau * w;
                }
            }
            self.matrix[d] += 1.0;
        }
    }

    /// One step `(I − τΔ^k) x^{k+1} = x^k`; on error the state is unchanged.
    pub fn step(&mut self) -> Result<StepReport, FlowError> {
        let step = self.state.step + 1;
        self.build_matrix();
        let l = self.state.ops().laplace();
        let n = self.state.mesh.vertex_count();
        let a = CsrView::try_new(n, n, l.row_ptr(), l.col_idx(), &self.matrix)
            .expect("A has the pattern of Δ");
        let mut rhs = self.state.coordinates();
        if let Some(previous) = &self.previous {
            // Linear extrapolation x^k + (x^k − x^{k−1}) as the iterative solver's first guess.
            let guess = rhs
                .iter()
                .zip(previous)
                .map(|(now, before)| now.iter().zip(before).map(|(a, b)| 2.0 * a - b).collect())
                .collect();
            self.solver.set_initial_guess(guess);
        }
        let before = rhs.clone();
        let stats = self
            .solver
            .solve(a, &mut rhs)
            .map_err(|source| FlowError::Solve { step, source })?;
        let positions: Vec<[f64; 3]> = (0..n).map(|i| [rhs[0][i], rhs[1][i], rhs[2][i]]).collect();
        let report = self
            .state
            .commit(step, positions, stats.residual, stats.iterations)?;
        self.previous = Some(before);
        Ok(report)
    }
}

/// Position of the diagonal entry of every row (stencils contain their centre).
pub(crate) fn diagonal_positions(l: CsrView) -> Vec<usize> {
    (0..l.nrows())
        .map(|i| {
            let (cols, _) = l.row(i);
            l.row_ptr()[i]
                + cols
                    .binary_search(&i)
                    .expect("every stencil contains its centre vertex")
        })
        .collect()
}
