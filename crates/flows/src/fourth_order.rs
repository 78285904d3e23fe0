//! Semi-implicit fourth-order flows: surface diffusion and Willmore flow, in the mixed form of the
//! starting design (`docs/design.md` §5) with unknowns `x^{k+1}` and `H^{k+1}`:
//!
//! ```text
//! x^{k+1} + τ (Δ^k H^{k+1}) ñ^k = x^k − τ g^k ñ^k,      H^{k+1} = ½ n^k · Δ^k x^{k+1},
//! ```
//!
//! with `g = 0` for surface diffusion (`x_t = −(ΔH) n`) and `g = 2H(H² − K)` for Willmore flow
//! (`x_t = −[ΔH + 2H(H² − K)] n`), `n`, `H`, `K` and `Δ` taken from the quadratic fit on `x^k`,
//! and `ñ_i = n_i` for moving vertices, `0` for fixed ones (so fixed vertices keep their
//! positions bit for bit). Eliminating `x^{k+1} = b − τ Ñ Δ H^{k+1}` (`b = x^k − τ g ñ`) leaves
//! one `N×N` system per step,
//!
//! ```text
//! (I + τ/2 M) H^{k+1} = ½ Σ_c n_c ∘ (Δ b_c),     M_ij = Σ_k Δ_ik (n_i · ñ_k) Δ_kj,
//! ```
//!
//! solved by sparse LU (pattern of `Δ Δ`, symbolic analysis reused), then `x^{k+1}` follows.
//!
//! LU is the default at every size, not [`Solver::auto`]'s size rule: `I + τ/2 M` is indefinite
//! for the τ people use (τ/h⁴ ≫ 1), and BiCGStab-ILU(1) does not converge on it (checked at
//! 164k vertices, τ = 1e-3 on the unit icosphere). Measured on 2 cores, unit icosphere,
//! τ = 1e-3 (`/usr/bin/time -v target/release/examples/flow_step_timing 8 willmore lu 2`):
//! 655 362 vertices, 87 s for the first step (with the symbolic analysis), 74 s per step after,
//! peak RSS 12.3 GB — it fits this 24 GiB machine; 164k: 7.0 s and 2.4 GB.

use crate::boundary::{fixed_vertices, FixBoundary};
use crate::error::{FlowError, StepReport};
use crate::mcf::diagonal_positions;
use crate::observe::Observation;
use crate::product::SquarePattern;
use crate::solver::{Solver, SolverKind};
use crate::state::FlowState;
use quadfit_assembly::CsrView;
use quadfit_mesh::TriMesh;
use quadfit_stencil::FitOptions;
use rayon::prelude::*;

/// Which fourth-order flow.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FourthOrderKind {
    /// `x_t = −(ΔH) n`: volume preserving, area decreasing.
    SurfaceDiffusion,
    /// `x_t = −[ΔH + 2H(H² − K)] n`: decreases `W = ∫ H² dA`.
    Willmore,
}

/// A fourth-order flow time stepper over a mesh with fixed connectivity.
#[derive(Debug)]
pub struct FourthOrderFlow {
    kind: FourthOrderKind,
    state: FlowState,
    square: SquarePattern,
    diagonal: Vec<usize>,
    matrix: Vec<f64>,
    solver: Solver,
}

impl FourthOrderFlow {
    /// Prepares the flow on `mesh` with time step `tau`.
    pub fn new(
        mesh: TriMesh,
        kind: FourthOrderKind,
        tau: f64,
        boundary: FixBoundary,
        fit: &FitOptions,
    ) -> Result<Self, FlowError> {
        let mut state = FlowState::new(mesh, tau, fit)?;
        state.fixed = fixed_vertices(&state.mesh, &state.conn, boundary);
        let square = SquarePattern::new(state.ops().laplace());
        let diagonal = diagonal_positions(square.view());
        let matrix = vec![0.0; square.col_idx.len()];
        Ok(Self {
            kind,
            state,
            square,
            diagonal,
            matrix,
            solver: Solver::new(SolverKind::Lu),
        })
    }

    /// Uses a solver of `kind` instead of the automatic choice.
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

    /// One step of the mixed scheme (module docs); on error the state is unchanged.
    pub fn step(&mut self) -> Result<StepReport, FlowError> {
        let step = self.state.step + 1;
        let tau = self.state.tau;
        let n_vertices = self.state.mesh.vertex_count();
        let info = self.state.ops().stencils().vertices();
        let normal: Vec<[f64; 3]> = info.iter().map(|v| v.normal).collect();
        let moving: Vec<[f64; 3]> = normal
            .iter()
            .zip(&self.state.fixed)
            .map(|(n, &f)| if f { [0.0; 3] } else { *n })
            .collect();
        let lower_order: Vec<f64> = match self.kind {
            FourthOrderKind::SurfaceDiffusion => vec![0.0; n_vertices],
            FourthOrderKind::Willmore => info
                .iter()
                .map(|v| {
                    let h = v.mean_curvature;
                    2.0 * h * (h * h - v.gaussian_curvature)
                })
                .collect(),
        };
        let b: Vec<Vec<f64>> = (0..3)
            .map(|c| {
                self.state
                    .mesh
                    .positions()
                    .iter()
                    .enumerate()
                    .map(|(i, p)| p[c] - tau * lower_order[i] * moving[i][c])
                    .collect()
            })
            .collect();
        let delta = self.state.ops().laplace();
        let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        self.square
            .multiply(delta, |i, k| dot(normal[i], moving[k]));
        let half_tau = 0.5 * tau;
        self.matrix
            .par_iter_mut()
            .zip(self.square.values.par_iter())
            .for_each(|(a, m)| *a = half_tau * m);
        for &d in &self.diagonal {
            self.matrix[d] += 1.0;
        }
        let delta_b: Vec<Vec<f64>> = b.iter().map(|bc| delta.mul_vec(bc)).collect();
        let rhs: Vec<f64> = (0..n_vertices)
            .map(|i| 0.5 * (0..3).map(|c| normal[i][c] * delta_b[c][i]).sum::<f64>())
            .collect();
        let a = CsrView::try_new(
            n_vertices,
            n_vertices,
            &self.square.row_ptr,
            &self.square.col_idx,
            &self.matrix,
        )
        .expect("A has the pattern of Δ Δ");
        let mut h_next = vec![rhs];
        let stats = self
            .solver
            .solve(a, &mut h_next)
            .map_err(|source| FlowError::Solve { step, source })?;
        let delta_h = delta.mul_vec(&h_next[0]);
        let positions: Vec<[f64; 3]> = (0..n_vertices)
            .map(|i| [0, 1, 2].map(|c| b[c][i] - tau * moving[i][c] * delta_h[i]))
            .collect();
        self.state
            .commit(step, positions, stats.residual, stats.iterations)
    }
}
