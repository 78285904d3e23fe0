//! One front for all flows, with the run options of `quadfit fair`: boundary conditions, volume
//! or area preservation, adaptive time steps, and the choice between the energy steps of
//! [`crate::minimizing`] (the default) and the semi-implicit linear schemes of
//! [`crate::MeanCurvatureFlow`] and [`crate::FourthOrderFlow`].
//!
//! Adaptive stepping: a step that fails (solver error, non-finite positions) or that produces
//! inverted or degenerate faces or raises the flow's energy (area for mean curvature flow and
//! surface diffusion, `∫H² dA` for Willmore flow) by more than a relative tolerance is undone,
//! `τ` halved and the step retried, down to a minimum `τ`; without adaptivity such a step is an
//! error and the state stays at the last good one.

pub use crate::boundary::FixBoundary;
use crate::energy::{Helfrich, TotalCurvature, Willmore};
use crate::error::{FlowError, StepReport};
use crate::fourth_order::{FourthOrderFlow, FourthOrderKind};
use crate::mcf::MeanCurvatureFlow;
use crate::minimizing::{
    EnergyFlow, LineSearch, ModelPreconditioner, Objective, DEFAULT_MODEL_REFRESH,
};
use crate::observe::Observation;
use crate::roughness_penalty::DEFAULT_ROUGHNESS_PENALTY;
use crate::solver::SolverKind;
use crate::state::{FlowState, Snapshot};
use crate::tangential::Redistribution;
use quadfit_mesh::{TriMesh, Vec3};
use quadfit_stencil::{FitOptions, Scheme};
use std::sync::Arc;

/// Which flow.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FlowKind {
    /// `x_t = Δx = 2Hn`: the area's L² gradient flow.
    MeanCurvature,
    /// `x_t = −(ΔH) n`: the area's H⁻¹ gradient flow (volume kept).
    SurfaceDiffusion,
    /// `x_t = −[ΔH + 2H(H² − K)] n`: the gradient flow of `∫H² dA`.
    Willmore,
    /// The gradient flow of `∫(H − C)² dA` ([`crate::energy::Helfrich`]).
    Helfrich {
        /// Spontaneous curvature `C` (`−1/r₀` for spheres of radius `r₀`, outward normals).
        spontaneous_curvature: f64,
    },
    /// The gradient flow of `∫(k1² + k2²) dA` ([`crate::energy::TotalCurvature`]).
    TotalCurvature,
}

impl FlowKind {
    /// Whether the flow is of fourth order.
    pub fn is_fourth_order(&self) -> bool {
        !matches!(self, FlowKind::MeanCurvature)
    }

    /// Whether the flow steps a curvature energy `Σ_i A_i f(H_i, K_i)` (Willmore, Helfrich,
    /// total curvature) rather than the area.
    pub fn is_curvature_energy(&self) -> bool {
        !matches!(self, FlowKind::MeanCurvature | FlowKind::SurfaceDiffusion)
    }

    /// The fit [`FlowOptions::new`] takes for this flow (`docs/design.md` 4.1, *Which fit the
    /// energy sees*): the cubic 2-ring fit for the curvature energies — second-order `H` and `K`
    /// on every mesh, and the smallest inconsistency of `Σ_i A_i H_i` under mesh-scale motions of
    /// the schemes here (with its cull held and the roughness penalty, which see the motions
    /// the least-squares fit leaves out); the adaptive scheme for the area flows, whose step
    /// needs no fit and whose observed `H` it gives.
    pub fn default_scheme(&self) -> Scheme {
        if self.is_curvature_energy() {
            Scheme::Cubic
        } else {
            Scheme::Adaptive
        }
    }
}

/// How a step is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Stepping {
    /// Energy-decreasing minimizing-movement steps ([`crate::minimizing`]).
    #[default]
    Energy,
    /// The semi-implicit linear schemes with the fitted operators ([`crate::MeanCurvatureFlow`],
    /// [`crate::FourthOrderFlow`]; mean curvature, surface diffusion and Willmore only). Their
    /// steps amplify the modes on which the fitted Δ is not dissipative.
    SemiImplicit,
}

/// What to restore after every step by a uniform scaling about the centroid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Preserve {
    /// The enclosed volume (closed meshes).
    Volume,
    /// The surface area.
    Area,
}

/// Options of a [`Flow`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlowOptions {
    /// The flow.
    pub kind: FlowKind,
    /// Time step `τ` (the initial one with adaptive stepping).
    pub tau: f64,
    /// Fixed vertices.
    pub fix_boundary: FixBoundary,
    /// Rescaling after every step.
    pub preserve: Option<Preserve>,
    /// Halve `τ` and retry rejected steps.
    pub adaptive: bool,
    /// Smallest `τ` adaptive stepping may use.
    pub min_tau: f64,
    /// Largest relative energy increase accepted in one step.
    pub energy_tolerance: f64,
    /// Options of the quadratic fit: the curvature energies' `E_h`, the observed `H`, the
    /// semi-implicit schemes' operators. [`FlowOptions::new`] takes
    /// [`FlowKind::default_scheme`].
    pub fit: FitOptions,
    /// Linear solver of the semi-implicit schemes; `None` chooses by size
    /// ([`crate::solver::Solver::auto`]). The energy steps always use sparse Cholesky.
    pub solver: Option<SolverKind>,
    /// Energy steps or the semi-implicit schemes.
    pub stepping: Stepping,
    /// Tangential redistribution after every energy step (`None`: off).
    pub redistribution: Option<Redistribution>,
    /// Weight `β` of the curvature energies' roughness penalty `β Σ_i A_i σ_i`
    /// ([`crate::roughness_penalty`]; `0`: off). [`FlowOptions::new`] takes
    /// [`DEFAULT_ROUGHNESS_PENALTY`] for the curvature energies and `0` otherwise; the area
    /// flows and the semi-implicit schemes ignore it.
    pub roughness_penalty: f64,
    /// Which factor preconditions a curvature energy step's solve
    /// ([`crate::minimizing::ModelPreconditioner`]; the default chooses by size).
    pub model_preconditioner: ModelPreconditioner,
    /// Steps one Gauss–Newton matrix of a curvature energy step serves
    /// ([`crate::minimizing::EnergyFlow::with_model_refresh`]; `1`: assembled every step).
    /// [`FlowOptions::new`] takes [`DEFAULT_MODEL_REFRESH`].
    pub model_refresh: usize,
}

impl FlowOptions {
    /// Fixed `τ`, no fixed vertices, no rescaling, energy tolerance `1e-6`, the fit of
    /// [`FlowKind::default_scheme`] (otherwise [`FitOptions::default`]; for the curvature
    /// energies with [`FitOptions::hold_cull`] on and the roughness penalty
    /// [`DEFAULT_ROUGHNESS_PENALTY`]), energy steps with tangential redistribution
    /// ([`Redistribution::for_curvature_energies`] for the curvature energies, the
    /// [`Redistribution::default`] otherwise).
    pub fn new(kind: FlowKind, tau: f64) -> Self {
        Self {
            kind,
            tau,
            fix_boundary: FixBoundary::None,
            preserve: None,
            adaptive: false,
            min_tau: tau / 1024.0,
            energy_tolerance: 1e-6,
            fit: FitOptions {
                hold_cull: kind.is_curvature_energy(),
                ..FitOptions::default().with_scheme(kind.default_scheme())
            },
            solver: None,
            stepping: Stepping::Energy,
            redistribution: Some(if kind.is_curvature_energy() {
                Redistribution::for_curvature_energies()
            } else {
                Redistribution::default()
            }),
            roughness_penalty: if kind.is_curvature_energy() {
                DEFAULT_ROUGHNESS_PENALTY
            } else {
                0.0
            },
            model_preconditioner: ModelPreconditioner::Auto,
            model_refresh: DEFAULT_MODEL_REFRESH,
        }
    }
}

/// What [`Flow`] needs of a time stepper: one step, the shared state, and the energy the step
/// decreases. Implemented by the energy step and the two semi-implicit schemes.
pub(crate) trait Stepper: std::fmt::Debug + Send {
    /// One step; on error the state is unchanged.
    fn step(&mut self) -> Result<StepReport, FlowError>;
    /// The shared state.
    fn state(&self) -> &FlowState;
    /// The shared state, to restore or rescale it.
    fn state_mut(&mut self) -> &mut FlowState;
    /// The energy the stepper decreases, on the current state.
    fn energy(&self, kind: FlowKind) -> f64 {
        match kind {
            FlowKind::Willmore => self.state().observe().willmore_energy,
            _ => self.state().mesh.area(),
        }
    }
    /// To be called after the state was changed from outside (restore, rescaling).
    fn sync(&mut self) {}
    /// The last step's line search, for steppers that have one.
    fn line_search(&self) -> Option<LineSearch> {
        None
    }
}

impl Stepper for MeanCurvatureFlow {
    fn step(&mut self) -> Result<StepReport, FlowError> {
        MeanCurvatureFlow::step(self)
    }
    fn state(&self) -> &FlowState {
        MeanCurvatureFlow::state(self)
    }
    fn state_mut(&mut self) -> &mut FlowState {
        MeanCurvatureFlow::state_mut(self)
    }
}

impl Stepper for FourthOrderFlow {
    fn step(&mut self) -> Result<StepReport, FlowError> {
        FourthOrderFlow::step(self)
    }
    fn state(&self) -> &FlowState {
        FourthOrderFlow::state(self)
    }
    fn state_mut(&mut self) -> &mut FlowState {
        FourthOrderFlow::state_mut(self)
    }
}

impl Stepper for EnergyFlow {
    fn step(&mut self) -> Result<StepReport, FlowError> {
        EnergyFlow::step(self)
    }
    fn state(&self) -> &FlowState {
        EnergyFlow::state(self)
    }
    fn state_mut(&mut self) -> &mut FlowState {
        EnergyFlow::state_mut(self)
    }
    fn energy(&self, _kind: FlowKind) -> f64 {
        EnergyFlow::energy(self)
    }
    fn sync(&mut self) {
        self.sync_energy();
    }
    fn line_search(&self) -> Option<LineSearch> {
        Some(self.last_line_search())
    }
}

/// A flow with its run options (see the module docs).
#[derive(Debug)]
pub struct Flow {
    stepper: Box<dyn Stepper>,
    options: FlowOptions,
    reference: Option<f64>,
    halvings: usize,
}

fn face_normals(mesh: &TriMesh) -> Vec<Vec3> {
    (0..mesh.face_count())
        .map(|f| Vec3::from(mesh.face_area_vector(f)))
        .collect()
}

impl Flow {
    /// Prepares the flow. Preserving volume needs a closed mesh; preserving volume or area is
    /// refused together with fixed vertices (the rescaling would move them).
    /// A mesh with zero-area faces is refused ([`FlowError::DegenerateInput`]): the step check
    /// below rejects any face whose normal does not keep its direction, so no step could pass.
    /// A mesh without faces is refused ([`FlowError::NoFaces`]): its energies are empty sums.
    pub fn new(mesh: TriMesh, options: FlowOptions) -> Result<Self, FlowError> {
        if mesh.face_count() == 0 {
            return Err(FlowError::NoFaces);
        }
        let degenerate: Vec<usize> = face_normals(&mesh)
            .iter()
            .enumerate()
            .filter(|(_, n)| n.dot(**n) == 0.0)
            .map(|(f, _)| f)
            .collect();
        if let Some(&first) = degenerate.first() {
            return Err(FlowError::DegenerateInput {
                count: degenerate.len(),
                first,
            });
        }
        let closed = !mesh.boundary_vertex_mask().iter().any(|&b| b);
        let reference = match options.preserve {
            None => None,
            Some(_) if options.fix_boundary != FixBoundary::None => {
                return Err(FlowError::Options(
                    "preserving volume or area cannot be combined with fixed boundary vertices"
                        .into(),
                ))
            }
            Some(Preserve::Volume) if !closed => {
                return Err(FlowError::Options(
                    "preserving the volume needs a closed mesh".into(),
                ))
            }
            Some(Preserve::Volume) => Some(mesh.signed_volume()),
            Some(Preserve::Area) => Some(mesh.area()),
        };
        let stepper = match options.stepping {
            Stepping::Energy => Box::new(energy_stepper(mesh, &options)?),
            Stepping::SemiImplicit => semi_implicit_stepper(mesh, &options)?,
        };
        Ok(Self {
            stepper,
            options,
            reference,
            halvings: 0,
        })
    }

    fn state(&self) -> &FlowState {
        self.stepper.state()
    }

    fn state_mut(&mut self) -> &mut FlowState {
        self.stepper.state_mut()
    }

    /// The current mesh.
    pub fn mesh(&self) -> &TriMesh {
        &self.state().mesh
    }
    /// The current time step.
    pub fn tau(&self) -> f64 {
        self.state().tau
    }
    /// The number of the last completed step (`0` before the first).
    pub fn step_index(&self) -> usize {
        self.state().step
    }
    /// Flow time.
    pub fn time(&self) -> f64 {
        self.state().time
    }
    /// How often adaptive stepping has halved `τ`.
    pub fn halvings(&self) -> usize {
        self.halvings
    }
    /// Vertices held fixed.
    pub fn fixed_vertices(&self) -> &[bool] {
        &self.state().fixed
    }
    /// Observers of the current state, with the flow's energy. For the area flows (mcf and
    /// surface diffusion, energy stepping) the first call after a step fits the curvature
    /// afresh, about the cost of a curvature pass: the step itself needs no fit.
    pub fn observe(&self) -> Observation {
        let mut o = self.state().observe();
        o.energy = self.energy();
        if let Some(l) = self.last_line_search().filter(|_| o.step > 0) {
            o.step_length = l.alpha;
            o.redistributed = l.redistributed;
        }
        o
    }

    /// The last energy step's line search (`None` for the semi-implicit schemes).
    pub fn last_line_search(&self) -> Option<LineSearch> {
        self.stepper.line_search()
    }

    /// The energy the flow decreases: the energy step's `E_h`; for the semi-implicit schemes
    /// `∫H² dA` for Willmore flow and the area otherwise.
    pub fn energy(&self) -> f64 {
        self.stepper.energy(self.options.kind)
    }

    /// Recomputes the energy step's cached energy after the state changed from outside.
    fn sync_energy(&mut self) {
        self.stepper.sync();
    }

    /// One step with the run options (see the module docs).
    pub fn step(&mut self) -> Result<StepReport, FlowError> {
        loop {
            let snapshot = self.state().snapshot();
            let before = self.energy();
            let attempt = self.stepper.step();
            let problem = match attempt {
                Err(e) => Some(e),
                Ok(report) => match self.check_and_rescale(report.step, before, &snapshot) {
                    Ok(()) => return Ok(report),
                    Err(e) => {
                        self.state_mut().restore(&snapshot)?;
                        self.sync_energy();
                        Some(e)
                    }
                },
            };
            let error = problem.expect("a step that is not accepted has a reason");
            let half = self.state().tau / 2.0;
            if !self.options.adaptive || half < self.options.min_tau {
                return Err(error);
            }
            self.state_mut().tau = half;
            self.halvings += 1;
        }
    }

    /// Rejects inverted or degenerate faces (w.r.t. the positions of `before_step`) and energy
    /// increases; applies the rescaling. The old area vectors are computed here from the
    /// snapshot rather than kept through the step (31 MB at 655k vertices beside the step's
    /// peak, `docs/design.md` 4.1).
    fn check_and_rescale(
        &mut self,
        step: usize,
        before: f64,
        before_step: &Snapshot,
    ) -> Result<(), FlowError> {
        let mesh = self.mesh();
        let old_positions = before_step.positions();
        for (f, face) in mesh.faces().iter().enumerate() {
            let [a, b, c] = face.map(|v| Vec3::from(old_positions[v as usize]));
            let old = (b - a).cross(c - a) * 0.5;
            let new = Vec3::from(mesh.face_area_vector(f));
            if new.dot(old) <= 0.0 {
                return Err(FlowError::Rejected {
                    step,
                    reason: format!("face {f} inverted or degenerate"),
                });
            }
        }
        let after = self.energy();
        if after > before * (1.0 + self.options.energy_tolerance) {
            return Err(FlowError::Rejected {
                step,
                reason: format!("energy increased from {before} to {after}"),
            });
        }
        if let (Some(target), Some(preserve)) = (self.reference, self.options.preserve) {
            let (current, power) = match preserve {
                Preserve::Volume => (mesh.signed_volume(), 1.0 / 3.0),
                Preserve::Area => (mesh.area(), 0.5),
            };
            let s = (target / current).powf(power);
            let n = mesh.vertex_count() as f64;
            let c = [0, 1, 2].map(|k| mesh.positions().iter().map(|p| p[k]).sum::<f64>() / n);
            let scaled: Vec<[f64; 3]> = mesh
                .positions()
                .iter()
                .map(|p| [0, 1, 2].map(|k| c[k] + s * (p[k] - c[k])))
                .collect();
            self.state_mut().set_positions(scaled, step)?;
            self.sync_energy();
        }
        Ok(())
    }
}

/// The energy step of `options.kind` ([`crate::minimizing`]).
fn energy_stepper(mesh: TriMesh, options: &FlowOptions) -> Result<EnergyFlow, FlowError> {
    let objective = match options.kind {
        FlowKind::MeanCurvature => Objective::Area,
        FlowKind::SurfaceDiffusion => Objective::AreaAtFixedVolume,
        FlowKind::Willmore => Objective::Curvature(Arc::new(Willmore)),
        FlowKind::Helfrich {
            spontaneous_curvature,
        } => Objective::Curvature(Arc::new(Helfrich {
            spontaneous_curvature,
        })),
        FlowKind::TotalCurvature => Objective::Curvature(Arc::new(TotalCurvature)),
    };
    Ok(EnergyFlow::new(
        mesh,
        objective,
        options.tau,
        options.fix_boundary,
        &options.fit,
    )?
    .with_redistribution(options.redistribution)
    .with_roughness_penalty(options.roughness_penalty)
    .with_model_preconditioner(options.model_preconditioner)
    .with_model_refresh(options.model_refresh))
}

/// The semi-implicit scheme of `options.kind`.
fn semi_implicit_stepper(
    mesh: TriMesh,
    options: &FlowOptions,
) -> Result<Box<dyn Stepper>, FlowError> {
    Ok(match options.kind {
        FlowKind::MeanCurvature => {
            let f = MeanCurvatureFlow::new(mesh, options.tau, options.fix_boundary, &options.fit)?;
            Box::new(match options.solver {
                Some(k) => f.with_solver(k),
                None => f,
            })
        }
        FlowKind::SurfaceDiffusion | FlowKind::Willmore => {
            let kind = match options.kind {
                FlowKind::Willmore => FourthOrderKind::Willmore,
                _ => FourthOrderKind::SurfaceDiffusion,
            };
            let f =
                FourthOrderFlow::new(mesh, kind, options.tau, options.fix_boundary, &options.fit)?;
            Box::new(match options.solver {
                Some(k) => f.with_solver(k),
                None => f,
            })
        }
        FlowKind::Helfrich { .. } | FlowKind::TotalCurvature => {
            return Err(FlowError::Options(
                "the Helfrich and total-curvature flows exist only as energy steps".into(),
            ))
        }
    })
}
