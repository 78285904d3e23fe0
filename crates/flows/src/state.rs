//! The state every flow stepper shares: mesh, connectivity, operators on the current positions,
//! fixed vertices, time step and clock.

use crate::error::{FlowError, StepReport};
use crate::observe::{observation, Observation};
use quadfit_assembly::Operators;
use quadfit_mesh::{Connectivity, TriMesh};
use quadfit_stencil::FitOptions;
use std::sync::OnceLock;

/// Mesh, operators and clock of a flow; the operators ([`FlowState::ops`]) always match the
/// current positions.
#[derive(Debug, Clone)]
pub(crate) struct FlowState {
    pub mesh: TriMesh,
    pub conn: Connectivity,
    /// Δ, □ on the current positions; empty until asked for when `replan` fits them afresh.
    ops: OnceLock<Operators>,
    pub fixed: Vec<bool>,
    pub tau: f64,
    pub time: f64,
    pub step: usize,
    pub last_residual: f64,
    pub last_iterations: usize,
    /// How `ops` follow new positions: `None` refreshes them on the plans of step 0 (the
    /// pattern the solvers and the curvature energies rely on); `Some(fit)` fits them afresh
    /// when they are next asked for (the area objectives, whose `ops` only give the observed
    /// `H`, so a step nobody observes costs no fit; `docs/design.md` 4.4).
    pub replan: Option<FitOptions>,
    /// Whether `ops` keep the fits' results and pattern only, no weights
    /// ([`Operators::records_only`]): for steppers that never apply Δ or □.
    records_only: bool,
}

/// A copy of the movable part of a state, to undo a step (adaptive time stepping).
#[derive(Debug, Clone)]
pub(crate) struct Snapshot {
    positions: Vec<[f64; 3]>,
    time: f64,
    step: usize,
}

impl Snapshot {
    /// The positions (`N`) at the snapshot.
    pub(crate) fn positions(&self) -> &[[f64; 3]] {
        &self.positions
    }
}

impl FlowState {
    /// Connectivity and Δ, □ on the initial positions.
    pub fn new(mesh: TriMesh, tau: f64, fit: &FitOptions) -> Result<Self, FlowError> {
        Self::with_storage(mesh, tau, fit, false)
    }

    /// [`FlowState::new`] with operators that keep the fits' results and pattern but no weights
    /// ([`Operators::records_only`]; `ops().laplace()` panics): the energy steps, which
    /// differentiate the fits themselves.
    pub fn records_only(mesh: TriMesh, tau: f64, fit: &FitOptions) -> Result<Self, FlowError> {
        Self::with_storage(mesh, tau, fit, true)
    }

    fn with_storage(
        mesh: TriMesh,
        tau: f64,
        fit: &FitOptions,
        records_only: bool,
    ) -> Result<Self, FlowError> {
        if !(tau > 0.0 && tau.is_finite()) {
            return Err(FlowError::TimeStep(tau));
        }
        let conn = Connectivity::build(&mesh)?;
        let ops = OnceLock::from(assemble(&mesh, &conn, fit, records_only));
        let fixed = vec![false; mesh.vertex_count()];
        Ok(Self {
            mesh,
            conn,
            ops,
            fixed,
            tau,
            time: 0.0,
            step: 0,
            last_residual: 0.0,
            last_iterations: 0,
            replan: None,
            records_only,
        })
    }

    /// Accepts new positions as step `step`: fixed vertices are copied from the current ones
    /// (bit-identical by construction), the operators refreshed, the clock advanced.
    pub fn commit(
        &mut self,
        step: usize,
        mut positions: Vec<[f64; 3]>,
        residual: f64,
        iterations: usize,
    ) -> Result<StepReport, FlowError> {
        for ((p, &fixed), old) in positions
            .iter_mut()
            .zip(&self.fixed)
            .zip(self.mesh.positions())
        {
            if fixed {
                *p = *old;
            }
        }
        if positions.iter().flatten().any(|c| !c.is_finite()) {
            return Err(FlowError::NonFinite { step });
        }
        self.set_positions(positions, step)?;
        self.time += self.tau;
        self.step = step;
        self.last_residual = residual;
        self.last_iterations = iterations;
        Ok(StepReport {
            step,
            time: self.time,
            residual,
        })
    }

    /// Moves the vertices (same connectivity) and updates the operators
    /// ([`FlowState::update_operators`]).
    pub fn set_positions(
        &mut self,
        positions: Vec<[f64; 3]>,
        step: usize,
    ) -> Result<(), FlowError> {
        let mut mesh = self.mesh.clone();
        mesh.set_positions(positions)
            .map_err(|source| FlowError::Mesh { step, source })?;
        self.mesh = mesh;
        self.update_operators();
        Ok(())
    }

    /// Δ and □ on the current positions (fitted now if [`FlowState::replan`] left them to be).
    pub fn ops(&self) -> &Operators {
        self.ops.get_or_init(|| {
            let fit = self
                .replan
                .as_ref()
                .expect("only fresh fits are left to be done");
            assemble(&self.mesh, &self.conn, fit, self.records_only)
        })
    }

    /// Whether `ops` are present (not left to be fitted when next asked for).
    #[cfg(test)]
    pub fn operators_are_fitted(&self) -> bool {
        self.ops.get().is_some()
    }

    /// [`FlowState::ops`], mutably.
    pub fn ops_mut(&mut self) -> &mut Operators {
        self.ops();
        self.ops.get_mut().expect("just initialised")
    }

    /// Brings `ops` to the current positions, as [`FlowState::replan`] says: refreshed now on
    /// the frozen plans, or dropped, to be fitted afresh when next asked for.
    pub fn update_operators(&mut self) {
        if self.replan.is_some() {
            self.ops = OnceLock::new();
        } else {
            let (mesh, conn) = (&self.mesh, &self.conn);
            self.ops
                .get_mut()
                .expect("frozen plans are always present")
                .refresh(mesh, conn)
                .expect("same mesh, same connectivity");
        }
    }

    /// The current positions and clock.
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            positions: self.mesh.positions().to_vec(),
            time: self.time,
            step: self.step,
        }
    }

    /// Returns to a snapshot of this state.
    pub fn restore(&mut self, s: &Snapshot) -> Result<(), FlowError> {
        self.set_positions(s.positions.clone(), s.step)?;
        self.time = s.time;
        self.step = s.step;
        Ok(())
    }

    /// The observers of the current state.
    pub fn observe(&self) -> Observation {
        let mut o = observation(
            self.step,
            self.time,
            &self.mesh,
            &self.conn,
            self.ops(),
            self.last_residual,
        );
        o.solver_iterations = self.last_iterations;
        o
    }

    /// The current x, y, z coordinate arrays.
    pub fn coordinates(&self) -> Vec<Vec<f64>> {
        (0..3)
            .map(|c| self.mesh.positions().iter().map(|p| p[c]).collect())
            .collect()
    }
}

/// Δ and □ of `mesh` ([`Operators::assemble_scalar`]), or only the fits' results and pattern.
fn assemble(
    mesh: &TriMesh,
    conn: &Connectivity,
    fit: &FitOptions,
    records_only: bool,
) -> Operators {
    match records_only {
        true => Operators::records_only(mesh, conn, fit),
        false => Operators::assemble_scalar(mesh, conn, fit),
    }
}
