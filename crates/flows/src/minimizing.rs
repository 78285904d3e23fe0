//! Energy-decreasing flows: one linearised minimizing-movement step per time step
//! (`docs/design.md`, "Energy steps").
//!
//! The unknowns are normal displacements `s` (`N`), `x_j ← x_j + s_j n_j` with `n_j` the fitted
//! normal at `x^k` for the curvature energies and the area-weighted vertex normal for the area
//! objectives (zero for fixed vertices). One step minimises a quadratic model of
//!
//! ```text
//! E_h(x^k + s n) + ½ |s|²_G / τ
//! ```
//!
//! and then searches along the minimiser on the true `E_h`:
//!
//! 1. the exact gradient `g = ∂E_h/∂s` at `s = 0`;
//! 2. the step `s*` from the SPD system `(G/τ + B) s* = −g` (sparse Cholesky), with `B` a
//!    positive semi-definite model of the Hessian of `E_h`;
//! 3. backtracking `α = 1, ½, ¼, …` until the Armijo condition
//!    `E_h(x^k + α s* n) ≤ E_h(x^k) + 10⁻⁴ α gᵀs*` holds, no face inverts and no angle closes
//!    below the floor (such candidates count as an infinite energy); if constraints blocked the
//!    search, the vertices of the blocking faces are held and the model is re-solved (an active
//!    set, up to 8 rounds);
//! 4. with tangential redistribution ([`crate::tangential`]) on, each length is tried first with
//!    the displaced positions redistributed, then without; the first candidate that passes is
//!    the step. Where the sweep moves no vertex (every vertex well shaped, or every move
//!    refused) the two are the same candidate, evaluated once.
//!
//! Since `G/τ + B` is positive definite, `gᵀs* < 0` whenever `g ≠ 0`, so step 3 terminates and
//! **an accepted step never raises `E_h`**; there is no explicit stiff term. When no step length
//! down to `2⁻⁴⁰` passes, the step fails with [`FlowError::Stalled`] and the state is unchanged.
//!
//! The three objectives:
//!
//! | objective | `E_h` | metric `G` | model `B` | PDE (`x_t = V n`) |
//! |---|---|---|---|---|
//! | [`Objective::Curvature`] | `Σ_i A_i f(H_i, K_i)` (+ `P`) | `diag(A)` | `Σ_i J_iᵀ W_i J_i` ([`crate::gram`]) (+ `P`'s Gauss–Newton matrix) | `V = −δE/δV` ([`crate::energy`]) |
//! | [`Objective::Area`] | `Σ_f |f|` | `diag(A)` | `−L` (cotangent) | `V = 2H` (mean curvature flow) |
//! | [`Objective::AreaAtFixedVolume`] | `Σ_f |f|` | `H⁻¹`: `(½ A⁻¹(−L)A⁻¹)⁺` | `−L` | `V = −ΔH` (surface diffusion) |
//!
//! For the curvature energies `B` may serve several steps (a modified Gauss–Newton method, off
//! by default: [`EnergyFlow::with_model_refresh`], `docs/design.md` 4.1, *Fourteenth
//! session*): a step whose predecessor was accepted at `α = 1` in its first round reuses the
//! `B` of up to `refresh − 1` steps before it and computes only the exact gradient, which is
//! most of the model's work but not all (no Gauss–Newton blocks and no scatter into `B`).
//! `G/τ + B` stays SPD, so the guarantee above holds unchanged; only the step's direction
//! differs.
//!
//! Step 2's solve is PCG with a kept Cholesky factor ([`crate::model_solver`]): of an earlier
//! step's model matrix, or for the curvature energies on meshes above
//! [`COTANGENT_PRECONDITIONER_ABOVE`] vertices (or by [`EnergyFlow::with_model_preconditioner`])
//! of the narrower cotangent matrix `A/τ + L diag(w) L` (`docs/design.md` 4.7, *Cotangent
//! preconditioner*), so that the 4-ring pattern of `B` is never factored there.
//!
//! `P` is the optional roughness penalty of the curvature energies ([`crate::roughness_penalty`],
//! [`EnergyFlow::with_roughness_penalty`]; on by default in [`crate::FlowOptions::new`]).
//! `A` are the barycentric vertex areas, `J_i = [∂H_i/∂s; ∂K_i/∂s]` the exact derivatives of the
//! fitted curvatures (`quadfit_stencil::MeshStencils::curvature_jacobian`; with the penalty,
//! `curvature_jacobian_with_roughness`, one pass for both), `L` the cotangent
//! Laplacian (only as a positive semi-definite model and metric: the energy and its gradient are
//! exact). For surface diffusion the step solves `(A/τ + ½ L A⁻¹ L) s* = ½ L A⁻¹ g`, projected in
//! the `diag(A)` metric onto the exact linearised volume constraints `Σ_{j ∈ c} (∂V_c/∂s_j) s_j = 0`
//! of every component `c` that is closed or has its whole boundary fixed
//! (`kept_volume.rs`); every candidate's free vertices are then moved by `c ∇V_c` to the
//! component's initial volume (two Newton steps per component) before its area is compared.

use crate::boundary::{fixed_vertices, FixBoundary};
use crate::cotangent_preconditioner::cotangent_preconditioner;
use crate::defect_caps::{angle_defects, DefectCaps};
use crate::energy::{psd_part, Energy};
use crate::error::{FlowError, StepReport};
use crate::gram::{GramPattern, StencilPattern};
use crate::kept_volume::KeptVolumes;
use crate::model_solver::ModelSolver;
use crate::observe::barycentric_areas;
use crate::product::SquarePattern;
use crate::roughness_penalty::{PenaltyModel, RoughnessPenalty};
use crate::state::FlowState;
use crate::surface::{
    area_gradient, area_vector_and_smallest_angle_cosine, area_weighted_normals,
    area_weighted_normals_at, degrees_from_cosine, face_normals, min_angle_degrees,
    volume_gradient,
};
use crate::tangential::{
    smooth_tangentially, Redistribution, SmoothingFrame, SweepFaces, SweepScratch,
};
use quadfit_assembly::cotan::CotanLaplacian;
use quadfit_assembly::{CsrView, Operators};
use quadfit_mesh::{TriMesh, Vec3};
use quadfit_stencil::{FitOptions, RoughnessParts};
use rayon::prelude::*;
use std::sync::Arc;

/// What an energy flow decreases, and in which metric (module docs).
#[derive(Debug, Clone)]
pub enum Objective {
    /// `E = Σ_i A_i f(H_i, K_i)` in the L² metric: Willmore, Helfrich, total curvature.
    Curvature(Arc<dyn Energy>),
    /// The area in the L² metric: mean curvature flow.
    Area,
    /// The area in the H⁻¹ metric, volume kept: surface diffusion.
    AreaAtFixedVolume,
}

/// Where a step's positive semi-definite Hessian model `B` is (module docs); each is assembled
/// in place in its `EnergyFlow` field, not copied (at 655k vertices the Gram matrix has 12M
/// entries).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Hessian {
    /// `Σ_i J_iᵀ W_i J_i` in `EnergyFlow::gram`.
    Gram,
    /// `−L`, the cotangent Laplacian in `EnergyFlow::cotan` negated.
    NegatedCotan,
    /// `½ L A⁻¹ L` in `EnergyFlow::square` (surface diffusion, its metric folded in).
    Square,
}

/// The quadratic model of one step (module docs).
struct Model {
    /// `g = ∂E_h/∂s` at `s = 0`.
    gradient: Vec<f64>,
    /// The Hessian model `B`.
    hessian: Hessian,
    /// Whether the right-hand side is surface diffusion's `½ L A⁻¹ g` (with the cotangent `L`
    /// in `EnergyFlow::cotan`) instead of `−g`.
    h_minus_one: bool,
    /// `a_j = ∂V/∂s_j` where the volume is kept: steps are projected onto `aᵀs = 0`.
    volume_gradient: Option<Vec<f64>>,
    /// The Gauss–Newton weights `W_i` (`[w_HH, w_HK, w_KK]`, `N`) of a curvature energy, which
    /// the cotangent preconditioner also takes; empty for the area objectives.
    weights: Vec<[f64; 3]>,
    /// Whether `B` is an earlier step's ([`EnergyFlow::with_model_refresh`]).
    reused: bool,
}

/// The default of [`EnergyFlow::with_model_refresh`]: the curvature energies' Gauss–Newton
/// matrix is assembled at every step. Reusing it pays on large smooth meshes and costs time on
/// the shared real meshes, whose reusing steps backtrack (`docs/design.md` 4.1, *Fourteenth
/// session*).
pub const DEFAULT_MODEL_REFRESH: usize = 1;

/// Vertex count above which [`ModelPreconditioner::Auto`] preconditions the curvature energies'
/// solves with the cotangent matrix (`docs/design.md` 4.7, *Cotangent preconditioner*): the
/// factor of the 4-ring model took 8.8 GB at 655k vertices, that of the 2-ring cotangent matrix
/// 1.3 GB.
pub const COTANGENT_PRECONDITIONER_ABOVE: usize = 200_000;

/// Which matrix's Cholesky factor preconditions the curvature energies' model solves (module
/// docs; the area objectives always use their own model's).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ModelPreconditioner {
    /// [`ModelPreconditioner::Cotangent`] above [`COTANGENT_PRECONDITIONER_ABOVE`] vertices,
    /// [`ModelPreconditioner::Model`] otherwise.
    #[default]
    Auto,
    /// The model matrix of an earlier step (4-ring pattern with the cubic fit).
    Model,
    /// `A/τ + L diag(w) L` with the cotangent `L` (2-ring pattern); the model's own factor if
    /// PCG does not converge with it.
    Cotangent,
}

impl ModelPreconditioner {
    /// Whether a curvature energy on a mesh of `vertices` vertices is preconditioned by the
    /// cotangent matrix.
    pub fn is_cotangent_for(self, vertices: usize) -> bool {
        match self {
            Self::Auto => vertices > COTANGENT_PRECONDITIONER_ABOVE,
            Self::Model => false,
            Self::Cotangent => true,
        }
    }
}

/// A candidate that passed the constraints, with what its evaluation found.
struct Evaluated {
    mesh: TriMesh,
    /// `E_h` of `mesh`.
    energy: f64,
    /// Its smallest face angle (degrees).
    min_angle: f64,
    /// Surface diffusion: its angle defects.
    defects: Option<Vec<f64>>,
}

/// What a line search found: the candidate and its step length, or the faces that blocked any
/// of its trials.
struct Search {
    outcome: Result<(Evaluated, f64), Vec<usize>>,
    evaluations: usize,
    redistributed: bool,
}

/// Rounds of the active set: vertices of blocking faces are held and the model re-solved.
const ACTIVE_SET_ROUNDS: usize = 8;
/// Halvings per line search before a round gives up (the last round uses `MAX_HALVINGS`).
const ROUND_HALVINGS: usize = 12;

/// What [`scan_faces`] finds on a candidate.
struct FaceScan {
    /// Faces inverted with respect to the reference or with an angle below the floor.
    violating: Vec<usize>,
    /// `Σ_f |f|`, bit for bit [`TriMesh::area`].
    area: f64,
    /// The smallest face angle (degrees), bit for bit [`min_angle_degrees`].
    min_angle: f64,
}

/// Faces per rayon task of [`scan_faces`].
const SCAN_CHUNK: usize = 8192;

/// One pass over the faces of a candidate `mesh`: the faces inverted with respect to
/// `reference` or with an angle below `floor` degrees (compared through cosines: an angle below
/// the floor has a cosine above the floor's), the area and the smallest angle. The faces are
/// evaluated in parallel chunks; the area is summed in face order afterwards, so the result does
/// not depend on the thread count.
fn scan_faces(mesh: &TriMesh, reference: &[Vec3], floor: f64) -> FaceScan {
    let floor_cosine = floor.to_radians().cos();
    let mut halves = vec![0.0; reference.len()];
    let chunks: Vec<(Vec<usize>, f64)> = halves
        .par_chunks_mut(SCAN_CHUNK)
        .enumerate()
        .map(|(c, out)| {
            let mut violating = Vec::new();
            let mut largest_cosine = -1.0f64;
            for (k, slot) in out.iter_mut().enumerate() {
                let f = c * SCAN_CHUNK + k;
                let corners = mesh.face_positions(f).map(Vec3::from);
                let (double, cosine) = area_vector_and_smallest_angle_cosine(corners);
                let half = double * 0.5;
                if half.dot(reference[f]) <= 0.0 || cosine > floor_cosine {
                    violating.push(f);
                }
                largest_cosine = largest_cosine.max(cosine);
                *slot = half.norm();
            }
            (violating, largest_cosine)
        })
        .collect();
    let mut area = 0.0;
    for h in &halves {
        area += h;
    }
    let largest_cosine = chunks.iter().map(|c| c.1).fold(-1.0, f64::max);
    FaceScan {
        violating: chunks.into_iter().flat_map(|c| c.0).collect(),
        area,
        min_angle: if reference.is_empty() {
            0.0
        } else {
            degrees_from_cosine(largest_cosine)
        },
    }
}

/// A failed line search whose predicted decrease `|gᵀs*|` is below this fraction of `E_h`
/// means a stationary state (the decrease is lost in the rounding of `E_h`).
const STATIONARY: f64 = 1e-10;
/// Armijo constant of the line search.
const ARMIJO: f64 = 1e-4;
/// A candidate whose smallest face angle is below `ANGLE_GUARD · min(θ₀, GUARDED_ANGLE)` (θ₀ the
/// input's smallest angle, degrees) and below the current one counts as an infinite energy, like
/// an inverted face: the guard keeps slivers from closing, not good angles from changing.
const ANGLE_GUARD: f64 = 0.9;
/// See [`ANGLE_GUARD`] (degrees).
const GUARDED_ANGLE: f64 = 20.0;
/// Step-length halvings before a step is declared stalled.
const MAX_HALVINGS: usize = 40;
/// What the last accepted step did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LineSearch {
    /// The accepted step length `α`.
    pub alpha: f64,
    /// Energy before the step.
    pub energy_before: f64,
    /// Energy after it.
    pub energy_after: f64,
    /// Whether the tangential redistribution was kept.
    pub redistributed: bool,
    /// Energy evaluations of the step.
    pub evaluations: usize,
    /// Whether the step reused an earlier step's Gauss–Newton matrix
    /// ([`EnergyFlow::with_model_refresh`]).
    pub model_reused: bool,
}

/// An energy-decreasing flow over a mesh with fixed connectivity (module docs).
#[derive(Debug)]
pub struct EnergyFlow {
    objective: Objective,
    state: FlowState,
    /// Operators refreshed on each candidate of a curvature energy: a copy of the state's made
    /// at a step's first candidate and dropped after the step, so that it is not held beside the
    /// model and its factorization (`None` between steps and for the area objectives).
    spare: Option<Operators>,
    gram: Option<GramPattern>,
    /// The cotangent `L` of the area objectives, refreshed each step on a fixed pattern.
    cotan: Option<CotanLaplacian>,
    square: Option<SquarePattern>,
    solver: ModelSolver,
    /// Values of the model matrix `G/τ + B` on the pattern of `B` (reused).
    system_values: Vec<f64>,
    /// Products with the model matrix in the accepted round's solve (1 for a direct solve).
    iterations: usize,
    /// The model solution of the last solve (before any volume projection): the next solve's
    /// PCG starts from it (docs/design.md 4.7).
    last_solution: Option<Vec<f64>>,
    redistribution: Option<Redistribution>,
    /// The component volumes surface diffusion keeps (`None` otherwise or where none is kept).
    volumes: Option<KeptVolumes>,
    energy: f64,
    last: LineSearch,
    /// The faces in the redistribution sweep's order (and the faces around every vertex).
    sweep_faces: SweepFaces,
    /// The redistribution sweep's face states, reused.
    sweep_scratch: SweepScratch,
    angle_floor: f64,
    min_angle: f64,
    /// Surface diffusion's caps on the angle defects; `None` for the other objectives.
    defects: Option<DefectCaps>,
    /// The curvature energies' roughness penalty ([`crate::roughness_penalty`]); `None` when
    /// off and for the area objectives.
    roughness: Option<RoughnessPenalty>,
    /// Whether a curvature energy's solves are preconditioned by the cotangent matrix
    /// ([`ModelPreconditioner`], [`cotangent_preconditioner`]).
    cotangent_preconditioner: bool,
    /// Steps one Gauss–Newton matrix serves (≥ 1; [`EnergyFlow::with_model_refresh`]).
    model_refresh: usize,
    /// Steps since the curvature energy's Gauss–Newton matrix in `gram` was assembled, while
    /// it may be reused (`None`: assemble at the next step).
    model_age: Option<usize>,
}

/// How a step ended when it did not stall.
enum StepOutcome {
    /// A candidate passed at step length `α`.
    Moved(Evaluated, f64),
    /// The state is stationary and stays.
    Stationary,
}

impl EnergyFlow {
    /// Prepares the flow; `boundary` says which vertices keep their positions. A curvature
    /// energy with fit options that have no curvature Jacobian (the cubic fits with
    /// `cubic_refit`; `quadfit_stencil::FitOptions::has_curvature_jacobian`) is
    /// [`FlowError::UnsupportedScheme`].
    pub fn new(
        mesh: TriMesh,
        objective: Objective,
        tau: f64,
        boundary: FixBoundary,
        fit: &FitOptions,
    ) -> Result<Self, FlowError> {
        let redistribution = match objective {
            Objective::Curvature(_) => Redistribution::for_curvature_energies(),
            _ => Redistribution::default(),
        };
        if let Objective::Curvature(f) = &objective {
            if !fit.has_curvature_jacobian() {
                return Err(FlowError::UnsupportedScheme {
                    flow: f.name(),
                    scheme: fit.scheme,
                });
            }
        }
        // The steps differentiate the fits and never apply Δ or □: no operator weights kept.
        let mut state = FlowState::records_only(mesh, tau, fit)?;
        state.fixed = fixed_vertices(&state.mesh, &state.conn, boundary);
        // The area does not depend on the fit, which only gives the observed H: planned afresh
        // on every state, as `quadfit curvature` would (docs/design.md 4.4).
        if !matches!(objective, Objective::Curvature(_)) {
            state.replan = Some(*fit);
        }
        let volumes = matches!(objective, Objective::AreaAtFixedVolume)
            .then(|| KeptVolumes::new(&state.mesh, &state.conn, &state.fixed))
            .flatten();
        let gram = matches!(objective, Objective::Curvature(_))
            .then(|| GramPattern::new(StencilPattern::of(state.ops().stencils())));
        let cotan = (!matches!(objective, Objective::Curvature(_)))
            .then(|| CotanLaplacian::new(&state.mesh));
        let square = matches!(objective, Objective::AreaAtFixedVolume)
            .then(|| SquarePattern::new(cotan.as_ref().expect("an area objective").view()));
        let energy = energy_of(&objective, &state.mesh, || state.ops(), None);
        // PCG's preconditioner is the kept factor rounded to f32 in place (docs/design.md 4.7).
        let solver = ModelSolver::with_single_precision_preconditioner();
        let sweep_faces = SweepFaces::new(state.mesh.vertex_count(), state.mesh.faces());
        let min_angle = min_angle_degrees(&state.mesh);
        let defects = matches!(objective, Objective::AreaAtFixedVolume).then(|| {
            let boundary = state.conn.boundary_vertex_mask();
            DefectCaps::new(&state.mesh, |i| boundary[i] || state.fixed[i])
        });
        Ok(Self {
            defects,
            angle_floor: ANGLE_GUARD * min_angle.min(GUARDED_ANGLE),
            min_angle,
            sweep_faces,
            sweep_scratch: Default::default(),
            spare: None,
            objective,
            state,
            gram,
            cotan,
            square,
            solver,
            system_values: Vec::new(),
            iterations: 0,
            last_solution: None,
            redistribution: Some(redistribution),
            volumes,
            energy,
            last: LineSearch::default(),
            model_refresh: DEFAULT_MODEL_REFRESH,
            model_age: None,
            roughness: None,
            cotangent_preconditioner: false,
        }
        .with_model_preconditioner(ModelPreconditioner::Auto))
    }

    /// Chooses the factor that preconditions a curvature energy's model solves (no effect on the
    /// area objectives).
    pub fn with_model_preconditioner(mut self, p: ModelPreconditioner) -> Self {
        let cotangent = p.is_cotangent_for(self.state.mesh.vertex_count());
        self.cotangent_preconditioner =
            cotangent && matches!(self.objective, Objective::Curvature(_));
        self
    }

    /// Adds the roughness penalty `β Σ_i A_i σ_i` with `β = weight` to a curvature energy
    /// ([`crate::roughness_penalty`]); `weight = 0` (or an area objective) leaves the flow
    /// without it.
    pub fn with_roughness_penalty(mut self, weight: f64) -> Self {
        self.roughness = (weight > 0.0 && matches!(self.objective, Objective::Curvature(_)))
            .then(|| RoughnessPenalty::new(self.state.ops().stencils(), &self.state.conn, weight));
        self.sync_energy();
        self
    }

    /// A curvature energy's Gauss–Newton matrix `B` is assembled at most every `refresh` steps
    /// (module docs; `1`: every step, `0` is read as `1`): a step reuses the last `B` when it
    /// is younger than `refresh` steps and the step before was accepted at `α = 1` in its first
    /// round. The area objectives assemble their cheap model every step whatever `refresh` is.
    pub fn with_model_refresh(mut self, refresh: usize) -> Self {
        self.model_refresh = refresh.max(1);
        self.model_age = None;
        self
    }

    /// Turns the tangential redistribution off (`None`) or sets its options.
    pub fn with_redistribution(mut self, r: Option<Redistribution>) -> Self {
        self.redistribution = r;
        self
    }
    /// The current mesh.
    pub fn mesh(&self) -> &TriMesh {
        &self.state.mesh
    }
    /// The energy `E_h` of the current state.
    pub fn energy(&self) -> f64 {
        self.energy
    }
    /// The last accepted step's line search.
    pub fn last_line_search(&self) -> LineSearch {
        self.last
    }
    pub(crate) fn state(&self) -> &FlowState {
        &self.state
    }
    pub(crate) fn state_mut(&mut self) -> &mut FlowState {
        &mut self.state
    }
    /// Recomputes the energy after the state was changed from outside (restore, rescaling).
    pub(crate) fn sync_energy(&mut self) {
        self.model_age = None;
        self.energy = energy_of(
            &self.objective,
            &self.state.mesh,
            || self.state.ops(),
            self.roughness.as_ref().map(|r| (r, None)),
        );
        self.min_angle = min_angle_degrees(&self.state.mesh);
        if let Some(d) = &mut self.defects {
            d.current = angle_defects(&self.state.mesh);
        }
    }

    /// The displacement directions, zero for fixed vertices: the fitted normals for the
    /// curvature energies, the area-weighted vertex normals `∇_j V/|∇_j V|` for the area
    /// objectives (module docs).
    fn directions(&self) -> Vec<[f64; 3]> {
        let normals: Vec<[f64; 3]> = match self.objective {
            Objective::Curvature(_) => self.state.ops().stencils().normals(),
            _ => area_weighted_normals(&self.state.mesh),
        };
        normals
            .into_iter()
            .zip(&self.state.fixed)
            .map(|(n, &f)| if f { [0.0; 3] } else { n })
            .collect()
    }

    /// One step (module docs); on error the state is unchanged.
    pub fn step(&mut self) -> Result<StepReport, FlowError> {
        let step = self.state.step + 1;
        let d = self.directions();
        let areas = barycentric_areas(&self.state.mesh);
        let model = self.model(&d, &areas);
        let before = self.energy;
        let reference = face_normals(&self.state.mesh);
        let mut evaluations = 0;
        let mut blocked = self.state.fixed.clone();
        let mut residual = 0.0;
        let mut accepted = None;
        let mut redistributed = false;
        let mut full_first_round = false;
        let model_reused = model.reused;
        for round in 0..ACTIVE_SET_ROUNDS {
            let (s, slope, r) = self.descent(&model, &areas, &blocked, step)?;
            residual = r;
            if slope.is_nan() || slope.abs() <= 1e-15 * before.abs().max(f64::MIN_POSITIVE) {
                // Stationary; after holding vertices that only means no admissible descent.
                if round == 0 {
                    accepted = Some(StepOutcome::Stationary);
                }
                break;
            }
            let last_round = round + 1 == ACTIVE_SET_ROUNDS;
            let halvings = if last_round {
                MAX_HALVINGS
            } else {
                ROUND_HALVINGS
            };
            let search = self.line_search(&d, &s, slope, &reference, halvings);
            evaluations += search.evaluations;
            redistributed = search.redistributed;
            match search.outcome {
                Ok((candidate, alpha)) => {
                    accepted = Some(StepOutcome::Moved(candidate, alpha));
                    full_first_round = round == 0 && alpha == 1.0;
                    break;
                }
                // A constraint (orientation, angle floor) blocks these vertices: hold them for
                // this step and minimise the model over the others.
                Err(violating) if !violating.is_empty() && !last_round => {
                    for f in violating {
                        for &v in &self.state.mesh.faces()[f] {
                            blocked[v as usize] = true;
                        }
                    }
                }
                // Armijo fails at every length although nothing blocks: if the predicted decrease
                // is at the rounding level of E_h the state is stationary.
                Err(violating) => {
                    if violating.is_empty() && slope.abs() <= STATIONARY * before.abs() {
                        accepted = Some(StepOutcome::Stationary);
                    }
                    break;
                }
            }
        }
        // The sweeps' face states serve this step's candidates only; not kept beside the next
        // step's model (73 MB at 655k vertices, `docs/design.md` 4.1).
        self.sweep_scratch = SweepScratch::default();
        // The next step may reuse this step's `B` only after a full step (module docs).
        if !full_first_round {
            self.model_age = None;
        }
        let accepted = accepted.ok_or_else(|| FlowError::Stalled {
            step,
            reason: format!(
                "no step length down to 2^-{MAX_HALVINGS} lowers the energy ({before:e}) without \
                 inverting a face{} or closing an angle below {:.3}°",
                if self.defects.is_some() {
                    ", raising a vertex's angle defect above its cap"
                } else {
                    ""
                },
                self.angle_floor.min(self.min_angle)
            ),
        })?;
        let (energy, alpha) = match accepted {
            StepOutcome::Moved(candidate, alpha) => {
                let energy = candidate.energy;
                self.accept(candidate);
                (energy, alpha)
            }
            StepOutcome::Stationary => (before, 0.0),
        };
        self.spare = None;
        self.advance_clock(step);
        self.last = LineSearch {
            alpha,
            energy_before: before,
            energy_after: energy,
            redistributed,
            evaluations,
            model_reused,
        };
        Ok(StepReport {
            step,
            time: self.state.time,
            residual,
        })
    }

    /// The model's minimiser `s*` with the vertices in `held` fixed, `gᵀs*`, and the solve's
    /// residual; steepest descent in `diag(A)` where `s*` is not a descent direction.
    fn descent(
        &mut self,
        model: &Model,
        areas: &[f64],
        held: &[bool],
        step: usize,
    ) -> Result<(Vec<f64>, f64, f64), FlowError> {
        let held_zero = |v: &[f64]| -> Vec<f64> {
            v.iter()
                .zip(held)
                .map(|(&x, &h)| if h { 0.0 } else { x })
                .collect()
        };
        let a = model.volume_gradient.as_deref().map(held_zero);
        // The gradient along the constraint aᵀs = 0 (all of g without one).
        let g = match (&a, &self.volumes) {
            (Some(a), Some(kept)) => {
                kept.project_out_gradient(&held_zero(&model.gradient), a, areas)
            }
            _ => held_zero(&model.gradient),
        };
        let rhs = match model.h_minus_one {
            false => g.iter().map(|x| -x).collect(),
            true => {
                let l = self.cotan.as_ref().expect("surface diffusion");
                let scaled: Vec<f64> = g
                    .iter()
                    .zip(areas)
                    .map(|(x, a)| 0.5 * x / a.max(f64::MIN_POSITIVE))
                    .collect();
                let mut rhs = l.view().mul_vec(&scaled);
                for (r, &h) in rhs.iter_mut().zip(held) {
                    if h {
                        *r = 0.0;
                    }
                }
                rhs
            }
        };
        // The previous solve's solution, held entries zeroed (held rows are identity rows with a
        // zero right-hand side).
        let guess = self.last_solution.take().map(|v| held_zero(&v));
        let tau = self.state.tau;
        let solved = match model.hessian {
            // The Gram matrix takes the metric in place (the curvature energies' largest
            // matrix: no copy of its values), restored after the solve for the next round.
            Hessian::Gram => {
                let gram = self.gram.as_mut().expect("curvature objective");
                let kept = add_metric_in_place(gram, areas, tau, held);
                let system = gram.view();
                let solved = if self.cotangent_preconditioner {
                    let mesh = &self.state.mesh;
                    self.solver
                        .solve_preconditioned_from(system, rhs, guess.as_deref(), || {
                            cotangent_preconditioner(mesh, areas, &model.weights, tau, held)
                        })
                } else {
                    self.solver.solve_from(system, rhs, guess.as_deref())
                };
                for (p, v) in kept {
                    gram.values[p] = v;
                }
                solved
            }
            Hessian::NegatedCotan | Hessian::Square => {
                let (hessian, sign) = match model.hessian {
                    Hessian::NegatedCotan => {
                        (self.cotan.as_ref().expect("area objective").view(), -1.0)
                    }
                    _ => (self.square.as_ref().expect("surface diffusion").view(), 1.0),
                };
                add_metric(hessian, sign, areas, tau, held, &mut self.system_values);
                let system = CsrView::try_new(
                    hessian.nrows(),
                    hessian.ncols(),
                    hessian.row_ptr(),
                    hessian.col_idx(),
                    &self.system_values,
                )
                .expect("the pattern of the Hessian model");
                self.solver.solve_from(system, rhs, guess.as_deref())
            }
        };
        let (mut s, solve) = solved.map_err(|source| FlowError::Solve { step, source })?;
        self.last_solution = Some(s.clone());
        let residual = solve.residual;
        self.iterations = solve.iterations.max(1);
        // Held rows are identity rows with a zero right-hand side: exactly zero in a direct
        // solve, only to the tolerance in PCG, and a held vertex must not move at all.
        for (sj, &h) in s.iter_mut().zip(held) {
            if h {
                *sj = 0.0;
            }
        }
        if let (Some(a), Some(kept)) = (&a, &self.volumes) {
            s = kept.project_out_step(&s, a, areas);
        }
        let mut slope: f64 = g.iter().zip(&s).map(|(a, b)| a * b).sum();
        if slope.is_nan() || slope >= 0.0 {
            // Not a descent direction (rounding, held rows of the H⁻¹ system, or the volume
            // projection): steepest descent along the constraint in the metric diag(A).
            s = g
                .iter()
                .zip(areas)
                .map(|(gj, a)| {
                    if *a > 0.0 {
                        -self.state.tau * gj / a
                    } else {
                        0.0
                    }
                })
                .collect();
            slope = g.iter().zip(&s).map(|(a, b)| a * b).sum();
        }
        Ok((s, slope, residual))
    }

    /// Backtracking from `α = 1` on the true energy (module docs, items 3–4): at each length the
    /// redistributed candidate first (when redistribution is on), then the plain normal step.
    fn line_search(
        &mut self,
        d: &[[f64; 3]],
        s: &[f64],
        slope: f64,
        reference: &[Vec3],
        halvings: usize,
    ) -> Search {
        let before = self.energy;
        let base = self.state.mesh.positions().to_vec();
        let mut alpha = 1.0;
        let mut violating = Vec::new();
        let mut evaluations = 0;
        for _ in 0..=halvings {
            let y = displaced(&base, s, d, alpha);
            let smoothed = self
                .redistribution
                .and_then(|r| self.redistributed(y.clone(), r, reference));
            for (candidate, redistributed) in
                smoothed.map(|z| (z, true)).into_iter().chain([(y, false)])
            {
                evaluations += 1;
                match self.evaluate(candidate, reference) {
                    Ok(c) if c.energy <= before + ARMIJO * alpha * slope => {
                        return Search {
                            outcome: Ok((c, alpha)),
                            evaluations,
                            redistributed,
                        }
                    }
                    Ok(_) => {}
                    // Surface diffusion: the redistribution keeps the defect caps move by move,
                    // but the normal step before it and the volume restoration after it can
                    // still break one; holding the vertices the normal step leaves alone would
                    // stall the step, so only the plain candidate's violations enter the active
                    // set.
                    Err(_) if redistributed && self.defects.is_some() => {}
                    Err(faces) => violating.extend(faces),
                }
            }
            alpha *= 0.5;
        }
        violating.sort_unstable();
        violating.dedup();
        Search {
            outcome: Err(violating),
            evaluations,
            redistributed: false,
        }
    }

    /// `y` after `r.sweeps` sweeps of tangential redistribution ([`crate::tangential`]) in the
    /// tangent planes of `y` itself (area-weighted vertex normals of the displaced mesh; those of
    /// `x^k` would move vertices off the surface where the normal step turned it), orientations
    /// kept w.r.t. `reference`; `None` when no vertex moves (the candidate is then the plain
    /// one, evaluated once).
    fn redistributed(
        &mut self,
        mut y: Vec<[f64; 3]>,
        r: Redistribution,
        reference: &[Vec3],
    ) -> Option<Vec<[f64; 3]>> {
        let moving: Vec<bool> = self.state.fixed.iter().map(|f| !f).collect();
        let mut scratch = std::mem::take(&mut self.sweep_scratch);
        let mut moved = 0;
        for _ in 0..r.sweeps {
            if y.iter().flatten().any(|c| !c.is_finite()) {
                break;
            }
            let normals = area_weighted_normals_at(&y, self.state.mesh.faces());
            let frame = SmoothingFrame {
                faces: &self.sweep_faces,
                conn: &self.state.conn,
                normals: &normals,
                moving: &moving,
                reference,
                defects: self.defects.as_ref(),
            };
            let now = smooth_tangentially(&mut y, &frame, &r, &mut scratch);
            moved += now;
            if now == 0 {
                break; // the next sweep would start from the same positions
            }
        }
        self.sweep_scratch = scratch;
        (moved > 0).then_some(y)
    }

    /// The step's quadratic model at `x^k` (module docs): exact gradient, Hessian model, and for
    /// surface diffusion the cotangent Laplacian of the H⁻¹ metric.
    fn model(&mut self, d: &[[f64; 3]], areas: &[f64]) -> Model {
        let mesh = &self.state.mesh;
        match &self.objective {
            Objective::Curvature(f) => {
                let st = self.state.ops().stencils();
                let conn = &self.state.conn;
                let gram = self.gram.as_mut().expect("curvature objective");
                let hk: Vec<(f64, f64)> = st
                    .vertices()
                    .iter()
                    .map(|v| (v.mean_curvature, v.gaussian_curvature))
                    .collect();
                let weights: Vec<[f64; 3]> = hk
                    .iter()
                    .zip(areas)
                    .map(|(&(h, k), &a)| psd_part(f.hessian(h, k)).map(|w| a * w))
                    .collect();
                // An earlier step's B while it is younger than `model_refresh` steps, or a new
                // one (module docs).
                let age = self.model_age.filter(|&a| a + 1 < self.model_refresh);
                let reused = age.is_some();
                self.model_age = Some(age.map_or(0, |a| a + 1));
                // With the penalty: one pass for both derivatives
                // (`quadfit_stencil::MeshStencils::curvature_jacobian_with_roughness`) writes the
                // penalty's blocks with `J_iᵀW_iJ_i` added where the fit is shared, then `JᵀWJ`
                // of the other vertices is added.
                let parts = match reused {
                    true => RoughnessParts::Gradient,
                    false => RoughnessParts::GradientAndGaussNewton,
                };
                let (jac, penalty, rest) = match &self.roughness {
                    Some(r) => {
                        let (model, jac, rest) =
                            r.model_with_jacobian(st, conn, mesh, d, areas, &weights, gram, parts);
                        (jac, Some(model), rest)
                    }
                    None => {
                        if !reused {
                            gram.values.fill(0.0);
                        }
                        (st.curvature_jacobian(mesh, conn, d), None, weights.clone())
                    }
                };
                let pattern = StencilPattern::of(st);
                if !reused {
                    gram.add_products(pattern, &jac.mean, &jac.gaussian, &rest);
                }
                let gradient = curvature_gradient(
                    f.as_ref(),
                    mesh,
                    &hk,
                    areas,
                    pattern,
                    &jac,
                    d,
                    penalty.as_ref(),
                );
                Model {
                    gradient,
                    hessian: Hessian::Gram,
                    h_minus_one: false,
                    volume_gradient: None,
                    weights,
                    reused,
                }
            }
            Objective::Area => {
                let cotan = self.cotan.as_mut().expect("area objective");
                cotan.update(mesh).expect("the faces of the flow");
                Model {
                    gradient: project(&area_gradient(mesh), d),
                    hessian: Hessian::NegatedCotan,
                    h_minus_one: false,
                    volume_gradient: None,
                    weights: Vec::new(),
                    reused: false,
                }
            }
            Objective::AreaAtFixedVolume => {
                let cotan = self.cotan.as_mut().expect("area objective");
                cotan.update(mesh).expect("the faces of the flow");
                let square = self.square.as_mut().expect("surface diffusion");
                square.multiply(cotan.view(), |_, k| 0.5 / areas[k].max(f64::MIN_POSITIVE));
                Model {
                    gradient: project(&area_gradient(mesh), d),
                    hessian: Hessian::Square,
                    h_minus_one: true,
                    volume_gradient: self
                        .volumes
                        .as_ref()
                        .map(|k| k.restrict(&project(&volume_gradient(mesh), d))),
                    weights: Vec::new(),
                    reused: false,
                }
            }
        }
    }

    /// The mesh at `positions` and its energy, or the faces that violate a constraint: inverted
    /// (or collapsed) with respect to `reference`, or with an angle below the floor (empty when
    /// the positions are not finite). For surface diffusion the volume is restored first. For
    /// curvature energies the spare operators are left refreshed on it.
    fn evaluate(
        &mut self,
        mut positions: Vec<[f64; 3]>,
        reference: &[Vec3],
    ) -> Result<Evaluated, Vec<usize>> {
        if let Some(kept) = &self.volumes {
            kept.restore(&mut positions, self.state.mesh.faces())
                .ok_or_else(Vec::new)?;
        }
        let mut mesh = self.state.mesh.clone();
        mesh.set_positions(positions).map_err(|_| Vec::new())?;
        let floor = self.angle_floor.min(self.min_angle);
        let FaceScan {
            mut violating,
            area,
            min_angle,
        } = scan_faces(&mesh, reference, floor);
        let mut defects = None;
        if let Some(caps) = &self.defects {
            let now = defects.insert(angle_defects(&mesh));
            for (i, &d) in now.iter().enumerate() {
                if caps.exceeds(i, d) {
                    violating.extend(self.sweep_faces.faces_around(i));
                }
            }
            violating.sort_unstable();
            violating.dedup();
        }
        if !violating.is_empty() {
            return Err(violating);
        }
        let energy = match &self.objective {
            Objective::Curvature(_) => {
                let spare = self.spare.get_or_insert_with(|| self.state.ops().clone());
                let conn = &self.state.conn;
                // The fits' own residuals give the penalty's σ wherever the fit is its fit.
                let fitted = match self.roughness {
                    Some(_) => spare.refresh_with_roughness(&mesh, conn).map(Some),
                    None => spare.refresh(&mesh, conn).map(|()| None),
                }
                .expect("same vertex count");
                let roughness = self.roughness.as_ref().map(|r| (r, fitted.as_deref()));
                energy_of(&self.objective, &mesh, || &*spare, roughness)
            }
            _ => area,
        };
        if energy.is_finite() {
            Ok(Evaluated {
                mesh,
                energy,
                min_angle,
                defects,
            })
        } else {
            Err(Vec::new())
        }
    }

    /// Makes `candidate`, the last one evaluated, the current state.
    fn accept(&mut self, candidate: Evaluated) {
        let Evaluated {
            mesh,
            energy,
            min_angle,
            defects,
        } = candidate;
        self.min_angle = min_angle;
        if let (Some(d), Some(now)) = (&mut self.defects, defects) {
            d.current = now;
        }
        self.state.mesh = mesh;
        if matches!(self.objective, Objective::Curvature(_)) {
            // The spare operators were refreshed on `mesh` by its evaluation.
            let spare = self.spare.as_mut().expect("curvature objective");
            std::mem::swap(self.state.ops_mut(), spare);
        } else {
            self.state.update_operators();
        }
        self.energy = energy;
    }

    /// Counts step `step` as taken (the state is the accepted candidate, or unchanged).
    fn advance_clock(&mut self, step: usize) {
        self.state.time += self.state.tau;
        self.state.step = step;
        self.state.last_residual = 0.0;
        self.state.last_iterations = self.iterations;
    }
}

/// `E_h` of `mesh` with curvatures from `ops` (module docs), plus the roughness penalty where
/// there is one, with the fits' roughness where known (`RoughnessPenalty::densities`); `ops` is
/// called only for the curvature energies (the area needs no fit).
pub(crate) fn energy_of<'a>(
    objective: &Objective,
    mesh: &TriMesh,
    ops: impl FnOnce() -> &'a Operators,
    roughness: Option<(&RoughnessPenalty, Option<&[f64]>)>,
) -> f64 {
    match (objective, roughness) {
        (Objective::Curvature(f), None) => barycentric_areas(mesh)
            .iter()
            .zip(ops().stencils().vertices())
            .map(|(a, v)| a * f.density(v.mean_curvature, v.gaussian_curvature))
            .sum(),
        (Objective::Curvature(f), Some((r, fitted))) => barycentric_areas(mesh)
            .iter()
            .zip(ops().stencils().vertices())
            .zip(r.densities(mesh, fitted))
            .map(|((a, v), p)| a * (f.density(v.mean_curvature, v.gaussian_curvature) + p))
            .sum(),
        _ => mesh.area(),
    }
}

/// `x_j + α s_j d_j`.
fn displaced(base: &[[f64; 3]], s: &[f64], d: &[[f64; 3]], alpha: f64) -> Vec<[f64; 3]> {
    base.iter()
        .zip(s.iter().zip(d))
        .map(|(p, (sj, dj))| std::array::from_fn(|k| p[k] + alpha * sj * dj[k]))
        .collect()
}

/// `g_j = d_j · ∂E/∂x_j` (zero where `d_j` is, e.g. for fixed vertices).
fn project(gradient: &[Vec3], d: &[[f64; 3]]) -> Vec<f64> {
    gradient
        .iter()
        .zip(d)
        .map(|(g, dj)| g.dot(Vec3::from(*dj)))
        .collect()
}

/// The exact `∂E/∂s_j` of `E = Σ_i A_i f(H_i, K_i)`, plus the roughness penalty's where there is
/// one: the fit part through the Jacobian, the area part through
/// `E = Σ_f |f| (f_a + f_b + f_c)/3` (zero where `d_j` is: the Jacobian was taken along `d`).
#[allow(clippy::too_many_arguments)]
fn curvature_gradient(
    f: &dyn Energy,
    mesh: &TriMesh,
    hk: &[(f64, f64)],
    areas: &[f64],
    pattern: StencilPattern,
    jac: &quadfit_stencil::CurvatureJacobian,
    d: &[[f64; 3]],
    penalty: Option<&PenaltyModel>,
) -> Vec<f64> {
    let n = mesh.vertex_count();
    let mut density: Vec<f64> = hk.iter().map(|&(h, k)| f.density(h, k)).collect();
    let mut g = match penalty {
        Some(p) => {
            for (x, q) in density.iter_mut().zip(&p.density) {
                *x += q;
            }
            p.fit_gradient.clone()
        }
        None => vec![0.0; n],
    };
    for i in 0..n {
        let [fh, fk] = f.gradient(hk[i].0, hk[i].1);
        let r = pattern.offsets[i];
        for (e, &j) in pattern.row(i).iter().enumerate() {
            g[j as usize] += areas[i] * (fh * jac.mean[r + e] + fk * jac.gaussian[r + e]);
        }
    }
    for (fi, face) in mesh.faces().iter().enumerate() {
        let mean = face.iter().map(|&v| density[v as usize]).sum::<f64>() / 3.0;
        let grad = crate::surface::face_area_gradient(mesh.face_positions(fi));
        for (k, &v) in face.iter().enumerate() {
            g[v as usize] += mean * grad[k].dot(Vec3::from(d[v as usize]));
        }
    }
    g
}

/// `out` ← the values of `sign·M + diag(A)/τ` on the pattern of `M`, with fixed vertices' rows and
/// columns replaced by the identity (`out` reused between calls: no allocation per round).
pub(crate) fn add_metric(
    m: CsrView,
    sign: f64,
    areas: &[f64],
    tau: f64,
    fixed: &[bool],
    out: &mut Vec<f64>,
) {
    out.clear();
    out.extend(m.values().iter().map(|&x| sign * x));
    add_metric_to_values(m.row_ptr(), m.col_idx(), out, areas, tau, fixed, |_, _| {});
}

/// [`add_metric`] of the Gram matrix (`sign = 1`) in place: `gram`'s values become those of
/// `B + diag(A)/τ` with fixed vertices' rows and columns replaced by the identity, bit for bit
/// as [`add_metric`] writes them; returns the positions it changed with their former values,
/// to restore `B`.
pub(crate) fn add_metric_in_place(
    gram: &mut GramPattern,
    areas: &[f64],
    tau: f64,
    fixed: &[bool],
) -> Vec<(usize, f64)> {
    let mut kept = Vec::new();
    let (row_ptr, col_idx) = (&gram.row_ptr, &gram.col_idx);
    let values = &mut gram.values;
    add_metric_to_values(row_ptr, col_idx, values, areas, tau, fixed, |p, v| {
        kept.push((p, v))
    });
    kept
}

/// The values `values` of the CSR matrix `M` (`row_ptr`, `col_idx`: sorted rows, the diagonal
/// in the pattern) become those of `M + diag(A)/τ` with fixed vertices' rows and columns
/// replaced by the identity, in place ([`add_metric`] applies it to a signed copy);
/// `changed(position, former value)` is called for every entry it changes, in CSR order.
pub(crate) fn add_metric_to_values(
    row_ptr: &[usize],
    col_idx: &[usize],
    values: &mut [f64],
    areas: &[f64],
    tau: f64,
    fixed: &[bool],
    changed: impl FnMut(usize, f64),
) {
    let n = row_ptr.len() - 1;
    let (pattern, metric) = ((row_ptr, col_idx), (areas, tau));
    if fixed[..n].contains(&true) {
        add_metric_with_fixed(pattern, values, metric, fixed, changed);
    } else {
        add_metric_to_diagonal(pattern, values, metric, changed);
    }
}

/// [`add_metric_to_values`] with nothing fixed: only the diagonal changes, found by a search in
/// each sorted row of `(row_ptr, col_idx)` instead of a scan of every entry (12M at 655k
/// vertices, serial); `(areas, tau)` the metric.
fn add_metric_to_diagonal(
    (row_ptr, col_idx): (&[usize], &[usize]),
    values: &mut [f64],
    (areas, tau): (&[f64], f64),
    mut changed: impl FnMut(usize, f64),
) {
    for i in 0..row_ptr.len() - 1 {
        let r = row_ptr[i]..row_ptr[i + 1];
        if let Ok(k) = col_idx[r.clone()].binary_search(&i) {
            let p = r.start + k;
            changed(p, values[p]);
            values[p] += areas[i].max(f64::MIN_POSITIVE) / tau;
        }
    }
}

/// [`add_metric_to_values`] by a scan of every entry of `(row_ptr, col_idx)`: the rows and
/// columns of fixed vertices become the identity's; `(areas, tau)` the metric.
fn add_metric_with_fixed(
    (row_ptr, col_idx): (&[usize], &[usize]),
    values: &mut [f64],
    (areas, tau): (&[f64], f64),
    fixed: &[bool],
    mut changed: impl FnMut(usize, f64),
) {
    for i in 0..row_ptr.len() - 1 {
        let r = row_ptr[i]..row_ptr[i + 1];
        for (p, &j) in r.clone().zip(&col_idx[r]) {
            if fixed[i] || fixed[j] || i == j {
                changed(p, values[p]);
            }
            if fixed[i] || fixed[j] {
                values[p] = 0.0;
            }
            if i == j {
                values[p] += if fixed[i] {
                    1.0
                } else {
                    areas[i].max(f64::MIN_POSITIVE) / tau
                };
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::defect_caps::DEFECT_TOLERANCE;
    use crate::energy::{Helfrich, TotalCurvature, Willmore};
    use quadfit_mesh::shapes::{icosphere, valence_irregular_sphere};

    /// A valence-irregular sphere with a bump, so H and K vary.
    fn bumpy() -> TriMesh {
        let m = valence_irregular_sphere(3, 3);
        let p = m
            .positions()
            .iter()
            .map(|p| p.map(|c| c * (1.0 + 0.1 * (3.0 * p[0]).sin() * p[1])))
            .collect();
        TriMesh::new(p, m.faces().to_vec()).unwrap()
    }

    /// `g · s` against the central difference of `E_h(x + ε s n)` (the same frozen plans).
    fn check_gradient(objective: Objective) {
        check_gradient_with(objective, &FitOptions::default(), 0.0);
    }

    /// [`check_gradient`] with the fit `fit` and the roughness penalty `β = penalty`.
    fn check_gradient_with(objective: Objective, fit: &FitOptions, penalty: f64) {
        let mesh = bumpy();
        let n = mesh.vertex_count();
        let mut flow = EnergyFlow::new(mesh, objective, 1e-3, FixBoundary::None, fit)
            .unwrap()
            .with_roughness_penalty(penalty);
        let d = flow.directions();
        let areas = barycentric_areas(&flow.state.mesh);
        let model = flow.model(&d, &areas);
        let s: Vec<f64> = (0..n)
            .map(|i| ((i * 7919) % 13) as f64 / 13.0 - 0.4)
            .collect();
        let slope: f64 = model.gradient.iter().zip(&s).map(|(a, b)| a * b).sum();
        let base = flow.state.mesh.positions().to_vec();
        let eps = 1e-6;
        let reference = face_normals(&flow.state.mesh);
        let mut at = |t: f64| {
            flow.volumes = None;
            flow.evaluate(displaced(&base, &s, &d, t), &reference)
                .map(|r| r.energy)
                .unwrap()
        };
        let fd = (at(eps) - at(-eps)) / (2.0 * eps);
        assert!(
            (fd - slope).abs() <= 1e-6 * slope.abs(),
            "directional derivative {fd} vs g·s {slope}"
        );
    }

    /// The exact discrete gradient against the first variation of `docs/design.md` §4.2
    /// `δE/δV = ½ Δf_H + □f_K + f_H (2H² − K) + 2HK f_K − 2H f` (fitted Δ and □) on a fine
    /// ellipsoid, in the weak form: `Σ_j φ_j g_j` against `Σ_i A_i φ_i δE/δV_i` for smooth `φ`;
    /// the largest difference relative to `Σ_i A_i |φ_i δE/δV_i|`. (Pointwise, `g_j / A_j` is
    /// not a consistent approximation: its leading part is `Δᵀ(A f_H)/2A`, and the fitted Δ is
    /// not symmetric; `docs/design.md`, "What the energy step's velocity converges to".)
    fn weak_gradient_vs_first_variation(f: Arc<dyn Energy>) -> f64 {
        let mesh = quadfit_mesh::shapes::ellipsoid_mesh(5, 1.0, 0.8, 0.6);
        let n = mesh.vertex_count();
        let mut flow = EnergyFlow::new(
            mesh,
            Objective::Curvature(f.clone()),
            1e-3,
            FixBoundary::None,
            &FitOptions::default(),
        )
        .unwrap();
        let d = flow.directions();
        let areas = barycentric_areas(&flow.state.mesh);
        let g = flow.model(&d, &areas).gradient;
        // The flow keeps no operator weights: Δ and □ of the same fit on the same mesh.
        let ops =
            &Operators::assemble_scalar(&flow.state.mesh, &flow.state.conn, &FitOptions::default());
        assert_eq!(
            ops.stencils().vertices(),
            flow.state.ops().stencils().vertices()
        );
        let v = ops.stencils().vertices();
        let fh: Vec<f64> = v
            .iter()
            .map(|v| f.gradient(v.mean_curvature, v.gaussian_curvature)[0])
            .collect();
        let fk: Vec<f64> = v
            .iter()
            .map(|v| f.gradient(v.mean_curvature, v.gaussian_curvature)[1])
            .collect();
        let (lap, gh) = (ops.laplace().mul_vec(&fh), ops.gh().mul_vec(&fk));
        let pde: Vec<f64> = (0..n)
            .map(|i| {
                let (h, k) = (v[i].mean_curvature, v[i].gaussian_curvature);
                0.5 * lap[i] + gh[i] + fh[i] * (2.0 * h * h - k) + 2.0 * h * k * fk[i]
                    - 2.0 * h * f.density(h, k)
            })
            .collect();
        let p = flow.state.mesh.positions();
        let tests: [&dyn Fn([f64; 3]) -> f64; 5] = [
            &|x| x[0] * x[0],
            &|x| x[2] * x[2],
            &|x| x[0] * x[1] + 0.3,
            &|x| (2.0 * x[0]).sin() * x[2],
            &|x| 1.0 + x[1] * x[1] * x[0],
        ];
        let mut worst = 0.0f64;
        for phi in tests {
            let discrete: f64 = (0..n).map(|j| phi(p[j]) * g[j]).sum();
            let smooth: f64 = (0..n).map(|i| phi(p[i]) * pde[i] * areas[i]).sum();
            let scale: f64 = (0..n).map(|i| (phi(p[i]) * pde[i]).abs() * areas[i]).sum();
            worst = worst.max((discrete - smooth).abs() / scale);
        }
        worst
    }

    #[test]
    fn discrete_gradients_match_the_first_variation_of_design_md_weakly() {
        for (f, tolerance) in [
            (Arc::new(Willmore) as Arc<dyn Energy>, 0.01),
            (
                Arc::new(Helfrich {
                    spontaneous_curvature: -0.5,
                }),
                0.01,
            ),
            (Arc::new(TotalCurvature), 0.01),
        ] {
            let rel = weak_gradient_vs_first_variation(f.clone());
            eprintln!("{}: weak-form relative difference {rel:.4}", f.name());
            assert!(rel < tolerance, "{}: {rel}", f.name());
        }
    }

    /// The area flows fit the curvature only when it is observed, and then as a fresh fit of
    /// the current positions would.
    #[test]
    fn area_flows_fit_the_curvature_only_when_observed() {
        for objective in [Objective::Area, Objective::AreaAtFixedVolume] {
            let fit = FitOptions::default();
            let mut flow =
                EnergyFlow::new(bumpy(), objective, 1e-3, FixBoundary::None, &fit).unwrap();
            flow.step().unwrap();
            assert!(!flow.state.operators_are_fitted());
            let observed = flow.state.observe();
            assert!(flow.state.operators_are_fitted());
            let fresh = Operators::assemble_scalar(&flow.state.mesh, &flow.state.conn, &fit);
            let h = fresh.stencils().mean_curvatures();
            let max_abs_h = h.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            assert_eq!(observed.max_abs_h.to_bits(), max_abs_h.to_bits());
        }
    }

    /// A step that no length can make admissible stops with `Stalled`, a message, and the state
    /// unchanged (an impossible angle floor blocks every candidate).
    #[test]
    fn a_step_that_cannot_make_progress_is_reported_and_changes_nothing() {
        let mesh = bumpy();
        let objective = Objective::Curvature(Arc::new(Willmore));
        let mut flow = EnergyFlow::new(
            mesh.clone(),
            objective,
            1e-3,
            FixBoundary::None,
            &FitOptions::default(),
        )
        .unwrap();
        flow.angle_floor = 179.0;
        flow.min_angle = 179.0;
        let before = flow.energy();
        let err = flow.step().unwrap_err();
        assert!(matches!(err, FlowError::Stalled { step: 1, .. }), "{err:?}");
        assert!(err.to_string().contains("cannot make progress"), "{err}");
        assert_eq!(flow.mesh(), &mesh);
        assert_eq!(flow.energy(), before);
        assert_eq!(flow.state.step, 0);
    }

    /// Held vertices get exactly zero displacement also when the model is solved by PCG with an
    /// earlier step's factor (which solves the identity rows only to its tolerance).
    #[test]
    fn held_vertices_do_not_move_when_the_model_is_solved_iteratively() {
        for objective in [
            Objective::Curvature(Arc::new(Willmore)),
            Objective::Area,
            Objective::AreaAtFixedVolume,
        ] {
            let mut flow = EnergyFlow::new(
                bumpy(),
                objective,
                1e-8,
                FixBoundary::None,
                &FitOptions::default(),
            )
            .unwrap();
            flow.step().unwrap();
            let d = flow.directions();
            let areas = barycentric_areas(&flow.state.mesh);
            let model = flow.model(&d, &areas);
            let held: Vec<bool> = (0..areas.len())
                .map(|i| [3, 40, 101].contains(&i))
                .collect();
            let before = flow.solver.factorizations();
            let (s, _, _) = flow.descent(&model, &areas, &held, 2).unwrap();
            assert_eq!(flow.solver.factorizations(), before, "solved by PCG");
            assert!(s.iter().zip(&held).all(|(x, &h)| !h || *x == 0.0));
            assert!(s.iter().any(|x| *x != 0.0));
        }
    }

    /// Surface diffusion (τ = 0.01) on the bumpy sphere with every vertex's defect cap set
    /// 0.01 rad above the input's `|δ|`.
    fn tightly_capped_surface_diffusion() -> EnergyFlow {
        let mut flow = EnergyFlow::new(
            bumpy(),
            Objective::AreaAtFixedVolume,
            1e-2,
            FixBoundary::None,
            &FitOptions::default(),
        )
        .unwrap();
        let caps = flow.defects.as_mut().expect("surface diffusion");
        caps.caps = caps.current.iter().map(|d| d.abs() + 0.01).collect();
        flow
    }

    /// `(max over vertices of |δ| − max(cap, |δ| before the step))` after `steps` surface
    /// diffusion steps on the bumpy sphere with every cap set 0.01 rad above the input's `|δ|`
    /// (`caps: false`: the same flow without caps).
    fn largest_defect_excess(caps: bool, steps: usize) -> f64 {
        let mut flow = tightly_capped_surface_diffusion();
        let cap = flow
            .defects
            .as_ref()
            .expect("surface diffusion")
            .caps
            .clone();
        if !caps {
            flow.defects = None;
        }
        let mut excess = f64::NEG_INFINITY;
        for _ in 0..steps {
            let before = angle_defects(flow.mesh());
            flow.step().unwrap();
            for (i, d) in angle_defects(flow.mesh()).iter().enumerate() {
                excess = excess.max(d.abs() - cap[i].max(before[i].abs() + DEFECT_TOLERANCE));
            }
        }
        excess
    }

    /// Where the caps bind, surface diffusion's steps are still redistributed: the sweep keeps
    /// the caps move by move (docs/design.md 4.4). With caps 0.01 rad above the bumpy sphere's
    /// input defects, every step used to take the plain candidate, the redistributed one
    /// breaking a cap.
    #[test]
    fn surface_diffusion_redistributes_where_the_defect_caps_bind() {
        let mut flow = tightly_capped_surface_diffusion();
        let mut redistributed = 0;
        for _ in 0..3 {
            flow.step().unwrap();
            redistributed += usize::from(flow.last_line_search().redistributed);
        }
        assert!(
            redistributed >= 2,
            "{redistributed} of 3 steps redistributed"
        );
    }

    /// Surface diffusion lets no vertex's angle defect grow above its cap (docs/design.md
    /// 4.4); without the caps the same steps do, so the check is not vacuous.
    #[test]
    fn surface_diffusion_keeps_angle_defects_below_their_caps() {
        let free = largest_defect_excess(false, 3);
        let capped = largest_defect_excess(true, 3);
        eprintln!("largest defect excess: without caps {free:e}, with {capped:e}");
        assert!(free > 0.0, "{free}");
        assert!(capped <= 0.0, "{capped}");
    }

    /// `steps` Willmore steps (cubic fit with the cull held, default penalty) on [`bumpy`] with
    /// the preconditioner `p`: the energies after each step and the flow.
    fn willmore_steps(p: ModelPreconditioner, steps: usize) -> (Vec<f64>, EnergyFlow) {
        willmore_steps_on(bumpy(), FixBoundary::None, 1e-4, p, steps)
    }

    #[test]
    fn the_candidates_operators_are_not_kept_between_steps() {
        // They are made at a step's first candidate and swapped in on acceptance; what is left
        // after the step would sit beside the next step's model and factorization.
        for p in [ModelPreconditioner::Model, ModelPreconditioner::Cotangent] {
            let (energies, flow) = willmore_steps(p, 2);
            assert!(energies[1] < energies[0], "{energies:?}");
            assert!(flow.last.evaluations > 0 && flow.spare.is_none());
        }
    }

    /// [`willmore_steps`] on `mesh` with `boundary` held and the step `tau`.
    fn willmore_steps_on(
        mesh: TriMesh,
        boundary: FixBoundary,
        tau: f64,
        p: ModelPreconditioner,
        steps: usize,
    ) -> (Vec<f64>, EnergyFlow) {
        let options = crate::FlowOptions::new(crate::FlowKind::Willmore, tau);
        let mut flow = EnergyFlow::new(
            mesh,
            Objective::Curvature(Arc::new(Willmore)),
            tau,
            boundary,
            &options.fit,
        )
        .unwrap()
        .with_roughness_penalty(options.roughness_penalty)
        .with_model_preconditioner(p);
        let energies = (0..steps)
            .map(|_| {
                flow.step().unwrap();
                flow.energy()
            })
            .collect();
        (energies, flow)
    }

    /// On a good mesh near its optimum a sweep with a well-shaped angle of 40° leaves every
    /// vertex where it is (the icosphere's angles are above 54°), so each step length is one
    /// candidate; with every vertex smoothed, the
    /// redistributed candidate fails where the plain one passes, and the steps evaluate both.
    #[test]
    fn well_shaped_meshes_evaluate_one_candidate_a_step_length() {
        let run = |well_shaped_angle: f64| {
            let redistribution = Redistribution {
                well_shaped_angle,
                ..Redistribution::default()
            };
            let (_, flow) = willmore_steps_on(
                icosphere(3, 1.0),
                FixBoundary::None,
                1e-3,
                ModelPreconditioner::Model,
                0,
            );
            let mut flow = flow.with_redistribution(Some(redistribution));
            (0..3)
                .map(|_| {
                    flow.step().unwrap();
                    let s = flow.last_line_search();
                    (s.alpha, s.evaluations, s.redistributed)
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(run(40.0), vec![(1.0, 1, false); 3]);
        // The first step's sweep is accepted; from then on the two candidates are evaluated.
        assert_eq!(run(60.0)[1..], [(1.0, 2, false); 2]);
    }

    /// A step that reuses `B` (docs/design.md 4.1, *Fourteenth session*) has the gradient of a
    /// fresh model bit for bit and leaves the earlier `B` in place, with the penalty and
    /// without it.
    #[test]
    fn a_reused_model_has_the_fresh_gradient_and_the_earlier_matrix() {
        for penalty in [crate::roughness_penalty::DEFAULT_ROUGHNESS_PENALTY, 0.0] {
            let (_, mut flow) = willmore_steps_on(
                bumpy(),
                FixBoundary::None,
                1e-4,
                ModelPreconditioner::Model,
                0,
            );
            flow = flow.with_roughness_penalty(penalty).with_model_refresh(2);
            let d = flow.directions();
            let areas = barycentric_areas(&flow.state.mesh);
            let fresh = flow.model(&d, &areas);
            assert!(!fresh.reused);
            let b = flow.gram.as_ref().unwrap().values.clone();
            assert!(b.iter().any(|&v| v != 0.0));
            // Spoil B where a reassembly would overwrite it: a reused model must not touch it.
            flow.gram.as_mut().unwrap().values[0] += 1.0;
            let reused = flow.model(&d, &areas);
            assert!(reused.reused, "penalty {penalty}");
            assert_eq!(reused.gradient, fresh.gradient, "penalty {penalty}");
            let kept = &flow.gram.as_ref().unwrap().values;
            assert_eq!(kept[0], b[0] + 1.0);
            assert_eq!(kept[1..], b[1..]);
            // The third model is fresh again (refresh 2) and reassembles B.
            let third = flow.model(&d, &areas);
            assert!(!third.reused);
            assert_eq!(flow.gram.as_ref().unwrap().values, b);
        }
    }

    /// With `refresh` 3 steps reuse `B` only after a full step (accepted at α = 1 in the first
    /// round), never raise the energy, and end close to the steps that assemble `B` every
    /// time; with `refresh` 1, no step reuses it, and after the state is changed from outside
    /// the next step assembles it.
    #[test]
    fn reused_models_lower_the_energy_like_fresh_ones() {
        let run = |refresh: usize| {
            let (_, flow) = willmore_steps_on(
                bumpy(),
                FixBoundary::None,
                1e-4,
                ModelPreconditioner::Model,
                0,
            );
            let mut flow = flow.with_model_refresh(refresh);
            let mut energies = vec![flow.energy()];
            let mut reused = Vec::new();
            let mut full = Vec::new();
            for _ in 0..6 {
                flow.step().unwrap();
                let l = flow.last_line_search();
                energies.push(flow.energy());
                reused.push(l.model_reused);
                full.push(l.alpha == 1.0);
            }
            (energies, reused, full, flow)
        };
        let (fresh, never, _, _) = run(1);
        assert!(never.iter().all(|r| !r), "{never:?}");
        let (lagged, reused, full, mut flow) = run(3);
        eprintln!("energies: fresh {fresh:?}, reused {lagged:?}; reused {reused:?}");
        assert!(lagged.windows(2).all(|e| e[1] <= e[0]), "{lagged:?}");
        assert!(!reused[0] && reused.iter().any(|&r| r), "{reused:?}");
        for k in 1..reused.len() {
            if reused[k] {
                assert!(full[k - 1], "step {k} reused after a step with α < 1");
            }
        }
        // No three reuses of one B in a row with refresh 3.
        assert!(
            !reused.windows(3).any(|w| w.iter().all(|&r| r)),
            "{reused:?}"
        );
        let (e0, e1, e2) = (fresh[0], fresh[6], lagged[6]);
        assert!(
            (e2 - e1).abs() <= 0.05 * (e0 - e1),
            "{e0} -> {e1} against {e2}"
        );
        flow.sync_energy();
        flow.step().unwrap();
        assert!(!flow.last_line_search().model_reused);
    }

    #[test]
    fn the_cotangent_preconditioner_never_factors_the_model_and_gives_its_steps() {
        let (own, own_flow) = willmore_steps(ModelPreconditioner::Model, 4);
        let (cotangent, flow) = willmore_steps(ModelPreconditioner::Cotangent, 4);
        assert!(own_flow.solver.factorizations() >= 1);
        assert_eq!(own_flow.solver.preconditioner_factorizations(), 0);
        // The 4-ring model matrix is never factored; PCG converges with the 2-ring factor.
        assert_eq!(flow.solver.factorizations(), 0);
        assert!(flow.solver.preconditioner_factorizations() >= 1);
        assert!(flow.iterations > 1, "PCG, not a direct solve");
        // Both solve the same model to PCG's tolerance: the same energies to ~1e-6.
        for (a, b) in own.iter().zip(&cotangent) {
            assert!((a - b).abs() <= 1e-6 * a.abs(), "{own:?} vs {cotangent:?}");
        }
        assert!(cotangent.windows(2).all(|w| w[1] <= w[0]), "{cotangent:?}");
    }

    /// An open, bumpy graph patch with its boundary and first ring fixed (C1): the cotangent
    /// preconditioner's held rows are identity rows like the model's, so both give the same
    /// steps, and the held vertices do not move.
    #[test]
    fn the_cotangent_preconditioner_holds_c1_boundaries_like_the_model() {
        use quadfit_mesh::shapes::{graph_grid, GraphSurface};
        let patch = graph_grid(16, &GraphSurface::default());
        let run = |p| willmore_steps_on(patch.clone(), FixBoundary::C1, 1e-5, p, 3);
        let (own, _) = run(ModelPreconditioner::Model);
        let (cotangent, flow) = run(ModelPreconditioner::Cotangent);
        assert_eq!(flow.solver.factorizations(), 0);
        for (a, b) in own.iter().zip(&cotangent) {
            assert!((a - b).abs() <= 1e-6 * a.abs(), "{own:?} vs {cotangent:?}");
        }
        assert!(cotangent[2] < cotangent[0], "{cotangent:?}");
        let fixed = &flow.state.fixed;
        assert!(fixed.iter().any(|&f| f) && fixed.iter().any(|&f| !f));
        for ((p, q), &f) in flow
            .mesh()
            .positions()
            .iter()
            .zip(patch.positions())
            .zip(fixed)
        {
            if f {
                assert_eq!(p, q);
            }
        }
    }

    /// The model's Gram matrix (penalty blocks with `J_iᵀW_iJ_i` fused where the fit is shared)
    /// against the penalty blocks alone plus `JᵀWJ` of every vertex, on a smooth mesh (every
    /// vertex fused) and on a fold (culled vertices go the separate path).
    #[test]
    fn the_fused_gram_matrix_is_the_penalty_plus_the_curvature_part() {
        let folded = quadfit_mesh::shapes::folded_grid(10, 0.65 * std::f64::consts::PI);
        for (mesh, boundary) in [(bumpy(), FixBoundary::None), (folded, FixBoundary::C1)] {
            let (_, mut flow) =
                willmore_steps_on(mesh, boundary, 1e-4, ModelPreconditioner::Model, 0);
            let d = flow.directions();
            let areas = barycentric_areas(&flow.state.mesh);
            let model = flow.model(&d, &areas);
            let fused = flow.gram.clone().unwrap();
            let (st, conn) = (flow.state.ops().stencils(), &flow.state.conn);
            let mut apart = fused.clone();
            let zero = vec![[0.0; 3]; model.weights.len()];
            let (_, jac, rest) = flow.roughness.as_ref().unwrap().model_with_jacobian(
                st,
                conn,
                &flow.state.mesh,
                &d,
                &areas,
                &zero,
                &mut apart,
                RoughnessParts::GradientAndGaussNewton,
            );
            assert_eq!(rest, zero);
            // Which vertices were fused: all of the smooth mesh's, not all of the fold's.
            let mut scratch = fused.clone();
            let (_, _, unfused) = flow.roughness.as_ref().unwrap().model_with_jacobian(
                st,
                conn,
                &flow.state.mesh,
                &d,
                &areas,
                &model.weights,
                &mut scratch,
                RoughnessParts::GradientAndGaussNewton,
            );
            let separate = unfused.iter().filter(|w| **w != [0.0; 3]).count();
            match boundary {
                FixBoundary::None => assert_eq!(separate, 0),
                _ => assert!(separate > 0 && separate < unfused.len() / 2, "{separate}"),
            }
            let pattern = StencilPattern::of(flow.state.ops().stencils());
            apart.add_products(pattern, &jac.mean, &jac.gaussian, &model.weights);
            let scale = fused.values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(scale > 0.0);
            for (a, b) in fused.values.iter().zip(&apart.values) {
                assert!((a - b).abs() <= 1e-12 * scale, "{a} vs {b}");
            }
        }
    }

    #[test]
    fn the_metric_in_place_equals_the_copy_and_is_undone() {
        let (_, mut flow) = willmore_steps_on(
            quadfit_mesh::shapes::folded_grid(8, 2.0),
            FixBoundary::C1,
            1e-4,
            ModelPreconditioner::Model,
            0,
        );
        let d = flow.directions();
        let areas = barycentric_areas(&flow.state.mesh);
        flow.model(&d, &areas);
        let gram = flow.gram.as_mut().unwrap();
        let before = gram.values.clone();
        let fixed = &flow.state.fixed;
        assert!(fixed.iter().any(|&f| f) && !fixed.iter().all(|&f| f));
        let mut copy = Vec::new();
        add_metric(gram.view(), 1.0, &areas, 1e-4, fixed, &mut copy);
        let kept = add_metric_in_place(gram, &areas, 1e-4, fixed);
        assert_eq!(gram.values, copy);
        assert_ne!(gram.values, before);
        for (p, v) in kept {
            gram.values[p] = v;
        }
        assert_eq!(gram.values, before);
    }

    /// Without fixed vertices the metric is added to the diagonal alone, which is what the
    /// scan of every entry does there: the same values, the same changed entries in order.
    #[test]
    fn the_metric_without_fixed_vertices_changes_the_diagonal_as_the_full_scan() {
        let (_, mut flow) = willmore_steps(ModelPreconditioner::Model, 0);
        let d = flow.directions();
        let areas = barycentric_areas(&flow.state.mesh);
        flow.model(&d, &areas);
        let gram = flow.gram.as_ref().unwrap();
        let (row_ptr, col_idx) = (&gram.row_ptr, &gram.col_idx);
        let nothing = vec![false; areas.len()];
        let mut by_search = (gram.values.clone(), Vec::new());
        let (pattern, metric) = ((&row_ptr[..], &col_idx[..]), (&areas[..], 1e-4));
        add_metric_to_diagonal(pattern, &mut by_search.0, metric, |p, v| {
            by_search.1.push((p, v))
        });
        let mut by_scan = (gram.values.clone(), Vec::new());
        add_metric_with_fixed(pattern, &mut by_scan.0, metric, &nothing, |p, v| {
            by_scan.1.push((p, v))
        });
        assert_eq!(by_search, by_scan);
        assert_eq!(by_search.1.len(), areas.len(), "one diagonal entry a row");
        assert_ne!(by_search.0, gram.values);
    }

    #[test]
    fn the_automatic_preconditioner_is_the_cotangent_one_above_the_size_limit() {
        let auto = ModelPreconditioner::Auto;
        assert!(!auto.is_cotangent_for(COTANGENT_PRECONDITIONER_ABOVE));
        assert!(auto.is_cotangent_for(COTANGENT_PRECONDITIONER_ABOVE + 1));
        assert!(ModelPreconditioner::Cotangent.is_cotangent_for(10));
        assert!(!ModelPreconditioner::Model.is_cotangent_for(usize::MAX));
        let (_, flow) = willmore_steps(ModelPreconditioner::Auto, 1);
        assert!(!flow.cotangent_preconditioner && flow.solver.factorizations() == 1);
        // The area objectives keep their own model's factor.
        let mcf = EnergyFlow::new(
            bumpy(),
            Objective::Area,
            1e-4,
            FixBoundary::None,
            &FitOptions::default(),
        )
        .unwrap()
        .with_model_preconditioner(ModelPreconditioner::Cotangent);
        assert!(!mcf.cotangent_preconditioner);
    }

    #[test]
    fn gradients_are_exact_derivatives_of_the_discrete_energies() {
        check_gradient(Objective::Curvature(Arc::new(Willmore)));
        check_gradient(Objective::Curvature(Arc::new(TotalCurvature)));
        check_gradient(Objective::Curvature(Arc::new(Helfrich {
            spontaneous_curvature: -0.8,
        })));
        check_gradient(Objective::Area);
    }

    /// The curvature energies' defaults (`FlowOptions::new`): the cubic fit with its cull held
    /// and the roughness penalty; the penalty's part of `g` alone too.
    #[test]
    fn gradients_with_the_roughness_penalty_are_exact_derivatives() {
        let held = FitOptions {
            hold_cull: true,
            ..FitOptions::cubic()
        };
        check_gradient_with(Objective::Curvature(Arc::new(Willmore)), &held, 10.0);
        check_gradient_with(Objective::Curvature(Arc::new(TotalCurvature)), &held, 10.0);
        check_gradient_with(
            Objective::Curvature(Arc::new(Willmore)),
            &FitOptions::paper(),
            1e3,
        );
    }
}
