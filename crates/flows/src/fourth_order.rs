//! Semi-implicit fourth-order flows: surface diffusion and Willmore flow, in the mixed form of
//! DESIGN.md with unknowns `x^{k+1}` and `H^{k+1}`:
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

use crate::mcf::{diagonal_positions, FlowError, StepReport};
use crate::observe::{observation, Observation};
use crate::product::SquarePattern;
use crate::solver::LuSolver;
use quadfit_assembly::{CsrView, Operators};
use quadfit_mesh::{Connectivity, TriMesh};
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

/// Fixed vertices of a fourth-order flow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FourthOrderBoundary {
    /// Every vertex moves.
    #[default]
    Free,
    /// Boundary vertices fixed (C0).
    FixedPositions,
    /// Boundary vertices and their neighbours fixed (C1: blending, hole filling).
    FixedRing,
}

/// A fourth-order flow time stepper over a mesh with fixed connectivity.
#[derive(Debug)]
pub struct FourthOrderFlow {
    kind: FourthOrderKind,
    mesh: TriMesh,
    conn: Connectivity,
    ops: Operators,
    square: SquarePattern,
    diagonal: Vec<usize>,
    matrix: Vec<f64>,
    solver: LuSolver,
    fixed: Vec<bool>,
    tau: f64,
    time: f64,
    step: usize,
    last_residual: f64,
}

/// Boundary vertices, plus their neighbours for C1.
fn fixed_vertices(mesh: &TriMesh, conn: &Connectivity, boundary: FourthOrderBoundary) -> Vec<bool> {
    let on_boundary = mesh.boundary_vertex_mask();
    match boundary {
        FourthOrderBoundary::Free => vec![false; mesh.vertex_count()],
        FourthOrderBoundary::FixedPositions => on_boundary,
        FourthOrderBoundary::FixedRing => (0..mesh.vertex_count())
            .map(|v| {
                on_boundary[v]
                    || conn
                        .one_ring(v)
                        .neighbors()
                        .iter()
                        .any(|&j| on_boundary[j as usize])
            })
            .collect(),
    }
}

impl FourthOrderFlow {
    /// Prepares the flow on `mesh` with time step `tau`.
    pub fn new(
        mesh: TriMesh,
        kind: FourthOrderKind,
        tau: f64,
        boundary: FourthOrderBoundary,
        fit: &FitOptions,
    ) -> Result<Self, FlowError> {
        if !(tau > 0.0 && tau.is_finite()) {
            return Err(FlowError::TimeStep(tau));
        }
        let conn = Connectivity::build(&mesh)?;
        let ops = Operators::assemble_scalar(&mesh, &conn, fit);
        let square = SquarePattern::new(ops.laplace());
        let diagonal = diagonal_positions(square.view());
        let matrix = vec![0.0; square.col_idx.len()];
        let fixed = fixed_vertices(&mesh, &conn, boundary);
        Ok(Self {
            kind,
            mesh,
            conn,
            ops,
            square,
            diagonal,
            matrix,
            solver: LuSolver::new(),
            fixed,
            tau,
            time: 0.0,
            step: 0,
            last_residual: 0.0,
        })
    }

    /// The current mesh.
    pub fn mesh(&self) -> &TriMesh {
        &self.mesh
    }
    /// Flow time.
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Vertices held fixed.
    pub fn fixed_vertices(&self) -> &[bool] {
        &self.fixed
    }
    /// Observers of the current state.
    pub fn observe(&self) -> Observation {
        observation(
            self.step,
            self.time,
            &self.mesh,
            &self.conn,
            &self.ops,
            self.last_residual,
        )
    }

    /// One step of the mixed scheme (module docs); on error the state is unchanged.
    pub fn step(&mut self) -> Result<StepReport, FlowError> {
        let step = self.step + 1;
        let tau = self.tau;
        let n_vertices = self.mesh.vertex_count();
        let info = self.ops.stencils().vertices();
        let normal: Vec<[f64; 3]> = info.iter().map(|v| v.normal).collect();
        let moving: Vec<[f64; 3]> = normal
            .iter()
            .zip(&self.fixed)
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
                self.mesh
                    .positions()
                    .iter()
                    .enumerate()
                    .map(|(i, p)| p[c] - tau * lower_order[i] * moving[i][c])
                    .collect()
            })
            .collect();
        let delta = self.ops.laplace();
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
        let residual = self
            .solver
            .solve(a, &mut h_next)
            .map_err(|source| FlowError::Solve { step, source })?;
        let delta_h = delta.mul_vec(&h_next[0]);
        // Fixed vertices are copied, not recomputed: x − 0·y can turn −0.0 into 0.0.
        let old = self.mesh.positions();
        let positions: Vec<[f64; 3]> = (0..n_vertices)
            .map(|i| match self.fixed[i] {
                true => old[i],
                false => [0, 1, 2].map(|c| b[c][i] - tau * moving[i][c] * delta_h[i]),
            })
            .collect();
        if positions.iter().flatten().any(|c| !c.is_finite()) {
            return Err(FlowError::NonFinite { step });
        }
        let mut mesh = self.mesh.clone();
        mesh.set_positions(positions)
            .map_err(|source| FlowError::Mesh { step, source })?;
        self.ops
            .refresh(&mesh, &self.conn)
            .expect("same mesh, same vertex count");
        self.mesh = mesh;
        self.time += tau;
        self.step = step;
        self.last_residual = residual;
        Ok(StepReport {
            step,
            time: self.time,
            residual,
        })
    }
}
