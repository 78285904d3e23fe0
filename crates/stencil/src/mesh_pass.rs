//! The per-mesh pass: Algorithm 3.1 at every vertex, in parallel, into flat arrays.
//!
//! Layout (CSR-like): vertex `i`'s stencil is `indices[offsets[i]..offsets[i+1]]`; in the
//! default [`StencilLayout::CenterFirst`] it starts with `i` itself, then its one-ring in ring
//! order, then (adaptive scheme, where used) its 2-ring in traversal order ([`Scheme::Cubic`]:
//! its 2-ring and, where grown, its 3-ring, each in breadth-first traversal order), and in
//! [`StencilLayout::SortedColumns`] it is sorted by vertex index (a CSR row). The weight arrays
//! share those offsets; ∇ and ◇ are stored as one array per component. The pass runs in two
//! parallel sweeps — plan the stencil sizes, then fill pre-sized blocks of vertices — so no
//! per-vertex heap allocation happens and every vertex is computed by the same sequential code:
//! the result is bit-identical whatever the number of threads.

use crate::vertex::{
    cubic_plan_ok, fan_normal, fit_planned, needs_extension, plan_rings, plan_with, FitPlan,
    FitScratch, Neighborhood, WeightSlices,
};
use crate::vertex_curvature::{VertexCurvature, VertexStatus};
use crate::FitOptions;
use quadfit_mesh::{Connectivity, TriMesh, Vec3, VertexKind};
use rayon::prelude::*;

/// Vertices per parallel work item of the fill sweep.
const BLOCK: usize = 512;

/// The stencils and curvatures of every vertex of a mesh (see the module docs for the layout).
#[derive(Debug, Clone, PartialEq)]
pub struct MeshStencils {
    offsets: Vec<usize>,
    indices: Vec<u32>,
    laplace: Vec<f64>,
    gh: Vec<f64>,
    grad: [Vec<f64>; 3],
    diamond: [Vec<f64>; 3],
    vertices: Vec<VertexCurvature>,
    boundary: Vec<bool>,
    plans: Vec<Option<FitPlan>>,
    options: FitOptions,
    storage: StencilStorage,
    /// [`Connectivity::fingerprint`] of the connectivity the plans were made on.
    connectivity: u64,
    /// With [`FitOptions::hold_cull`]: whether the planning pass's cull kept each stencil
    /// point, aligned with `offsets` in fill order (centre, one-ring, extra rings; the centre's
    /// entry unused); empty otherwise.
    held_cull: Vec<bool>,
}

/// What the mesh pass stores and in which order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StencilStorage {
    /// Order of the points within each stencil.
    pub layout: StencilLayout,
    /// Whether the vector operators ∇ and ◇ are computed and stored (six of the eight weight
    /// arrays); only with [`StencilStorage::scalar_operators`].
    pub vector_operators: bool,
    /// Whether the weights of Δ and □ are stored (two arrays). Without them the pass keeps each
    /// vertex's stencil indices, plan and result ([`MeshStencils::vertices`]) only, its fit
    /// writing the weights into scratch: what a caller that needs the curvatures and the
    /// stencils' pattern but no operator (the curvature energies' steps) stores.
    pub scalar_operators: bool,
}

impl Default for StencilStorage {
    /// Center-first stencils with all four operators.
    fn default() -> Self {
        Self {
            layout: StencilLayout::CenterFirst,
            vector_operators: true,
            scalar_operators: true,
        }
    }
}

/// Order of the points within each vertex's stencil.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StencilLayout {
    /// The vertex itself, its one-ring in ring order, then the 2-ring points used (the order of
    /// Algorithm 3.1).
    #[default]
    CenterFirst,
    /// Increasing vertex index: each stencil is directly a row of a CSR matrix with sorted
    /// columns (what `quadfit-assembly` stores, without a second copy of the weights).
    SortedColumns,
}

/// [`MeshStencils::refresh`] was given a mesh or connectivity that does not match the stencils.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum RefreshError {
    /// The mesh has another number of vertices.
    #[error("the stencils were computed for {expected} vertices, the mesh has {found}")]
    VertexCount {
        /// Vertex count of the stencils.
        expected: usize,
        /// Vertex count of the mesh given.
        found: usize,
    },
    /// The connectivity is not the one the stencils were computed with
    /// ([`Connectivity::fingerprint`] differs): its rings would not match the planned stencils.
    #[error("the connectivity is not the one the stencils were computed with")]
    Connectivity,
}

/// One vertex's stencil, borrowed from [`MeshStencils`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VertexStencil<'a> {
    /// Stencil vertices ([`StencilLayout::CenterFirst`]: `indices[0]` is the vertex itself).
    pub indices: &'a [u32],
    /// Δ weights.
    pub laplace: &'a [f64],
    /// □ weights.
    pub gh: &'a [f64],
    /// ∇ weights, one slice per component `x, y, z`.
    pub grad: [&'a [f64]; 3],
    /// ◇ weights, one slice per component.
    pub diamond: [&'a [f64]; 3],
}

impl MeshStencils {
    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.vertices.len()
    }
    /// CSR offsets (`vertex_count() + 1` entries).
    pub fn offsets(&self) -> &[usize] {
        &self.offsets
    }
    /// Stencil vertex indices of all vertices, concatenated.
    pub fn indices(&self) -> &[u32] {
        &self.indices
    }
    /// Δ weights of all vertices, concatenated like [`MeshStencils::indices`].
    pub fn laplace_weights(&self) -> &[f64] {
        &self.laplace
    }
    /// □ weights, concatenated.
    pub fn gh_weights(&self) -> &[f64] {
        &self.gh
    }
    /// Component `c` (0 = x, 1 = y, 2 = z) of the ∇ weights, concatenated; empty when the
    /// vector operators were not stored ([`StencilStorage::vector_operators`]).
    pub fn grad_weights(&self, c: usize) -> &[f64] {
        &self.grad[c]
    }
    /// Component `c` of the ◇ weights, concatenated; empty when not stored.
    pub fn diamond_weights(&self, c: usize) -> &[f64] {
        &self.diamond[c]
    }
    /// The order of the points within each stencil.
    pub fn layout(&self) -> StencilLayout {
        self.storage.layout
    }
    /// Whether ∇ and ◇ weights are stored.
    pub fn has_vector_operators(&self) -> bool {
        self.storage.vector_operators && self.storage.scalar_operators
    }
    /// Whether Δ and □ weights are stored ([`StencilStorage::scalar_operators`]); without them
    /// [`MeshStencils::laplace_weights`] and [`MeshStencils::gh_weights`] are empty.
    pub fn has_scalar_operators(&self) -> bool {
        self.storage.scalar_operators
    }
    /// The stencil of vertex `v`.
    pub fn stencil(&self, v: usize) -> VertexStencil<'_> {
        let r = self.offsets[v]..self.offsets[v + 1];
        VertexStencil {
            indices: &self.indices[r.clone()],
            laplace: self.laplace.get(r.clone()).unwrap_or(&[]),
            gh: self.gh.get(r.clone()).unwrap_or(&[]),
            grad: self
                .grad
                .each_ref()
                .map(|g| g.get(r.clone()).unwrap_or(&[])),
            diamond: self
                .diamond
                .each_ref()
                .map(|d| d.get(r.clone()).unwrap_or(&[])),
        }
    }
    /// Per-vertex curvature results.
    pub fn vertices(&self) -> &[VertexCurvature] {
        &self.vertices
    }
    /// The per-vertex results, the weights dropped (for a caller that needs only the
    /// curvatures: no copy of them beside the weights).
    pub fn into_vertices(self) -> Vec<VertexCurvature> {
        self.vertices
    }
    /// Whether each vertex lies on the boundary (open fan).
    pub fn is_boundary(&self) -> &[bool] {
        &self.boundary
    }
    /// Mean curvatures of all vertices.
    pub fn mean_curvatures(&self) -> Vec<f64> {
        self.vertices.iter().map(|v| v.mean_curvature).collect()
    }
    /// Gaussian curvatures of all vertices.
    pub fn gaussian_curvatures(&self) -> Vec<f64> {
        self.vertices.iter().map(|v| v.gaussian_curvature).collect()
    }
    /// Normals of all vertices.
    pub fn normals(&self) -> Vec<[f64; 3]> {
        self.vertices.iter().map(|v| v.normal).collect()
    }
}

/// Per-thread buffers of the mesh pass.
#[derive(Default)]
pub(crate) struct PassScratch {
    fit: FitScratch,
    points: PointScratch,
    sort: SortScratch,
}

/// Positions (and, for the cubic scheme, vertex normals) and extra-ring indices of the vertex
/// being fitted.
#[derive(Default)]
struct PointScratch {
    ring: Vec<[f64; 3]>,
    extra_ids: Vec<u32>,
    extra: Vec<[f64; 3]>,
    normals: Vec<[f64; 3]>,
    seen: Vec<u32>,
}

impl PointScratch {
    /// Gathers vertex `v`'s ring positions and, when `normals` is not empty, their normals (and
    /// clears the extra points).
    fn gather_ring(&mut self, mesh: &TriMesh, conn: &Connectivity, v: usize, normals: &[[f64; 3]]) {
        let p = mesh.positions();
        let ring = conn.one_ring(v).neighbors();
        self.ring.clear();
        self.ring.extend(ring.iter().map(|&j| p[j as usize]));
        self.normals.clear();
        if !normals.is_empty() {
            self.normals
                .extend(ring.iter().map(|&j| normals[j as usize]));
        }
        self.extra_ids.clear();
        self.extra.clear();
    }

    /// Sets the extra points to vertex `v`'s rings 2 to `rings` ([`k_ring`]), with their
    /// normals when `normals` is not empty.
    fn gather_extra(
        &mut self,
        mesh: &TriMesh,
        conn: &Connectivity,
        v: usize,
        rings: u8,
        normals: &[[f64; 3]],
    ) {
        let p = mesh.positions();
        let ring_len = self.ring.len();
        self.extra_ids.clear();
        self.extra.clear();
        self.normals
            .truncate(if normals.is_empty() { 0 } else { ring_len });
        k_ring(conn, v, rings, &mut self.seen, &mut self.extra_ids);
        self.extra
            .extend(self.extra_ids.iter().map(|&j| p[j as usize]));
        if !normals.is_empty() {
            self.normals
                .extend(self.extra_ids.iter().map(|&j| normals[j as usize]));
        }
    }

    fn neighborhood<'s>(
        &'s self,
        mesh: &TriMesh,
        conn: &Connectivity,
        v: usize,
    ) -> Neighborhood<'s> {
        Neighborhood::one_ring(mesh.position(v), &self.ring, conn.one_ring(v).is_closed())
            .with_extra(&self.extra)
            .with_normals(&self.normals)
    }
}

/// Rings 2 to `depth` of `v` (the vertices at graph distance 2, …, `depth`), appended to `out`
/// layer by layer in breadth-first traversal order: layer `l` visits the one-rings of layer
/// `l − 1` in order (layer 1 = the one-ring in ring order). Deterministic; `seen` is scratch.
pub(crate) fn k_ring(
    conn: &Connectivity,
    v: usize,
    depth: u8,
    seen: &mut Vec<u32>,
    out: &mut Vec<u32>,
) {
    let ring = conn.one_ring(v).neighbors();
    seen.clear();
    seen.push(v as u32);
    seen.extend_from_slice(ring);
    let start = out.len();
    let mut layer = start..start;
    for l in 2..=depth {
        let next_start = out.len();
        if l == 2 {
            for &r in ring {
                visit(conn, r, seen, out);
            }
        } else {
            for k in layer.clone() {
                let r = out[k];
                visit(conn, r, seen, out);
            }
        }
        layer = next_start..out.len();
    }
}

/// Appends the unseen one-ring neighbours of `r` to `out` (and marks them seen). `seen` is a
/// plain list: a k-ring has a few dozen vertices, for which a linear scan is cheaper than
/// keeping it sorted (`k_ring` went from 9% to 7% of the cubic pass in `perf`).
fn visit(conn: &Connectivity, r: u32, seen: &mut Vec<u32>, out: &mut Vec<u32>) {
    for &s in conn.one_ring(r as usize).neighbors() {
        if !seen.contains(&s) {
            seen.push(s);
            out.push(s);
        }
    }
}

/// Area-weighted fan normals ([`fan_normal`]) of every vertex, the vertex normals of the cubic
/// scheme's backfacing cull (zero where a vertex has no fan normal); empty for the quadratic
/// schemes. Each vertex is computed independently: deterministic for any thread count.
pub(crate) fn cull_normals(
    mesh: &TriMesh,
    conn: &Connectivity,
    opts: &FitOptions,
) -> Vec<[f64; 3]> {
    if !opts.scheme.fits_cubics() {
        return Vec::new();
    }
    let p = mesh.positions();
    (0..mesh.vertex_count())
        .into_par_iter()
        .map_init(Vec::new, |ring: &mut Vec<[f64; 3]>, v| {
            let one = conn.one_ring(v);
            ring.clear();
            ring.extend(one.neighbors().iter().map(|&j| p[j as usize]));
            fan_normal(&Neighborhood::one_ring(p[v], ring, one.is_closed()))
                .map_or([0.0; 3], Into::into)
        })
        .collect()
}

/// The neighbourhood plan of vertex `v` (`None` for an isolated vertex). [`Scheme::Cubic`] on a
/// closed fan: the cubic 2-ring fit if well posed, else the cubic 3-ring fit if well posed,
/// else the quadratic fit of the 3-ring; every other case as [`Scheme::Adaptive`] /
/// [`Scheme::Paper`].
pub(crate) fn plan_vertex(
    mesh: &TriMesh,
    conn: &Connectivity,
    v: usize,
    opts: &FitOptions,
    normals: &[[f64; 3]],
    s: &mut PassScratch,
) -> Option<FitPlan> {
    s.points.gather_ring(mesh, conn, v, normals);
    let ring_len = s.points.ring.len();
    if ring_len == 0 {
        return None;
    }
    if opts.scheme.fits_cubics() && conn.one_ring(v).is_closed() {
        for rings in [2, 3] {
            s.points.gather_extra(mesh, conn, v, rings, normals);
            let nb = s.points.neighborhood(mesh, conn, v);
            if cubic_plan_ok(&nb, opts, &mut s.fit) {
                return Some(plan_rings(ring_len, rings, s.points.extra.len(), true));
            }
        }
        return Some(plan_rings(ring_len, 3, s.points.extra.len(), false));
    }
    let nb = s.points.neighborhood(mesh, conn, v);
    let extend = needs_extension(&nb, opts, &mut s.fit).ok()?;
    if extend {
        s.points.gather_extra(mesh, conn, v, 2, normals);
    }
    Some(plan_with(ring_len, extend, s.points.extra.len()))
}

/// Algorithm 3.1 at every vertex of `mesh` (see the module docs), stencils in
/// [`StencilLayout::CenterFirst`] order, all four operators.
///
/// Never fails and never produces NaN: isolated and unfittable vertices are marked in
/// [`VertexCurvature::status`] and get zero weights and zero curvature.
pub fn compute_stencils(mesh: &TriMesh, conn: &Connectivity, opts: &FitOptions) -> MeshStencils {
    compute_stencils_with(mesh, conn, opts, StencilStorage::default())
}

/// [`compute_stencils`] with a choice of point order and of stored operators.
pub fn compute_stencils_with(
    mesh: &TriMesh,
    conn: &Connectivity,
    opts: &FitOptions,
    storage: StencilStorage,
) -> MeshStencils {
    let n = mesh.vertex_count();
    let normals = cull_normals(mesh, conn, opts);
    let plans: Vec<Option<FitPlan>> = (0..n)
        .into_par_iter()
        .map_init(PassScratch::default, |s, v| {
            plan_vertex(mesh, conn, v, opts, &normals, s)
        })
        .collect();
    let mut offsets = Vec::with_capacity(n + 1);
    offsets.push(0usize);
    for p in &plans {
        offsets.push(offsets.last().copied().unwrap_or(0) + p.map_or(1, |p| p.len));
    }
    let total = offsets[n];
    let scalar_len = if storage.scalar_operators { total } else { 0 };
    let vector_len = if storage.vector_operators {
        scalar_len
    } else {
        0
    };
    let mut out = MeshStencils {
        indices: vec![0; total],
        laplace: vec![0.0; scalar_len],
        gh: vec![0.0; scalar_len],
        grad: std::array::from_fn(|_| vec![0.0; vector_len]),
        diamond: std::array::from_fn(|_| vec![0.0; vector_len]),
        vertices: vec![VertexCurvature::unfitted([0.0; 3], VertexStatus::Isolated); n],
        boundary: conn
            .vertex_kinds()
            .iter()
            .map(|k| *k == VertexKind::Boundary)
            .collect(),
        offsets,
        plans,
        options: *opts,
        storage,
        connectivity: conn.fingerprint(),
        held_cull: Vec::new(),
    };
    if opts.hold_cull && !normals.is_empty() {
        out.held_cull = held_cull(conn, &out.plans, &normals);
    }
    fill_blocks(mesh, conn, &normals, &mut out, None);
    out
}

/// The cull of every cubic plan on `normals` ([`FitOptions::hold_cull`]): `n_k · n_v > 0` for the
/// points of `v`'s stencil in fill order, `false` for the centre and quadratic plans.
fn held_cull(conn: &Connectivity, plans: &[Option<FitPlan>], normals: &[[f64; 3]]) -> Vec<bool> {
    let rows: Vec<Vec<bool>> = (0..plans.len())
        .into_par_iter()
        .map(|v| {
            let Some(plan) = plans[v] else {
                return vec![false];
            };
            let ids = planned_ids(conn, v, plan);
            let nv = Vec3::from(normals[v]);
            let mut row = vec![false];
            row.extend(
                ids[1..]
                    .iter()
                    .map(|&j| plan.cubic && Vec3::from(normals[j as usize]).dot(nv) > 0.0),
            );
            row
        })
        .collect();
    rows.concat()
}

/// Vertex `v`'s stencil as `plan` fills it: the centre, its one-ring in fan order, then rings
/// 2 to `plan.rings` ([`k_ring`]) when the plan is extended.
pub(crate) fn planned_ids(conn: &Connectivity, v: usize, plan: FitPlan) -> Vec<u32> {
    let ring = conn.one_ring(v).neighbors();
    let mut ids = Vec::with_capacity(plan.len);
    ids.push(v as u32);
    ids.extend_from_slice(ring);
    if plan.extended() {
        k_ring(conn, v, plan.rings, &mut Vec::new(), &mut ids);
    }
    ids
}

/// The held cull of vertex `v` (centre's entry first) out of `held`, the flat array aligned
/// with `offsets`; empty when nothing is held.
fn held_cull_row<'a>(held: &'a [bool], offsets: &[usize], v: usize) -> &'a [bool] {
    if held.is_empty() {
        &[]
    } else {
        &held[offsets[v]..offsets[v + 1]]
    }
}

/// Replaces the cull normals of a stencil's points (fill order, centre excluded) by `±n_v`, `+`
/// where `kept` (the held cull, centre's entry first): the cull test `n_k · n_0 > 0` then
/// repeats the held decision.
pub(crate) fn apply_held_cull(normals: &mut [[f64; 3]], kept: &[bool], centre: [f64; 3]) {
    let away = centre.map(|c| -c);
    for (n, &k) in normals.iter_mut().zip(&kept[1..]) {
        *n = if k { centre } else { away };
    }
}

impl MeshStencils {
    /// Re-fits every vertex for new positions of the same mesh (same faces, same
    /// `Connectivity`), keeping each vertex's neighbourhood as planned when the stencils were
    /// computed, so the stencil indices — the sparsity pattern — do not change. Writes into the
    /// existing arrays: no per-vertex allocation, only a few per call (one work list and one
    /// scratch buffer per rayon task).
    ///
    /// The result equals [`compute_stencils`] on the moved mesh bit for bit whenever the adaptive
    /// scheme would plan the same neighbourhoods there (always for [`Scheme::Paper`](crate::Scheme::Paper)).
    pub fn refresh(&mut self, mesh: &TriMesh, conn: &Connectivity) -> Result<(), RefreshError> {
        self.refit(mesh, conn, None)
    }

    /// [`MeshStencils::refresh`], which also returns each vertex's fit roughness `σ_i`
    /// ([`crate::RoughnessStencils`], module docs of `roughness`) where its fit is the
    /// roughness fit: a closed fan fitted by the cubic solve on its 2- or 3-ring with every
    /// point kept, by Cholesky, without [`FitOptions::cubic_refit`] (`σ_i` up to rounding, from
    /// the fit's own residuals); NaN at every other vertex (`N`).
    pub fn refresh_with_roughness(
        &mut self,
        mesh: &TriMesh,
        conn: &Connectivity,
    ) -> Result<Vec<f64>, RefreshError> {
        let mut roughness = vec![f64::NAN; self.vertex_count()];
        self.refit(mesh, conn, Some(&mut roughness))?;
        Ok(roughness)
    }

    /// The fits of [`MeshStencils::refresh`], with the fit roughness into `roughness` (`N`,
    /// filled with NaN by the caller: only the fits that are σ's write).
    fn refit(
        &mut self,
        mesh: &TriMesh,
        conn: &Connectivity,
        roughness: Option<&mut [f64]>,
    ) -> Result<(), RefreshError> {
        if mesh.vertex_count() != self.vertex_count() {
            return Err(RefreshError::VertexCount {
                expected: self.vertex_count(),
                found: mesh.vertex_count(),
            });
        }
        if conn.fingerprint() != self.connectivity {
            return Err(RefreshError::Connectivity);
        }
        let normals = cull_normals(mesh, conn, &self.options);
        fill_blocks(mesh, conn, &normals, self, roughness);
        Ok(())
    }

    /// The held cull of vertex `v`'s stencil points in fill order, centre's entry first (empty
    /// without [`FitOptions::hold_cull`]).
    pub(crate) fn held_cull_of(&self, v: usize) -> &[bool] {
        held_cull_row(&self.held_cull, &self.offsets, v)
    }

    /// The options the stencils were computed with.
    pub fn options(&self) -> &FitOptions {
        &self.options
    }

    /// Vertex `v`'s neighbourhood plan (`None` for an isolated vertex).
    pub(crate) fn plan(&self, v: usize) -> Option<FitPlan> {
        self.plans[v]
    }
}

/// A block of consecutive vertices with its slices of the output arrays.
struct Block<'a> {
    first: usize,
    vertices: &'a mut [VertexCurvature],
    indices: &'a mut [u32],
    weights: WeightSlices<'a>,
    /// The block's fit roughness (NaN on entry, `σ` written where a fit is σ's:
    /// [`MeshStencils::refresh_with_roughness`]); empty when not asked for.
    roughness: &'a mut [f64],
}

/// [`take`], or nothing from an empty slice (an operator that is not stored).
fn take_or_empty<'a>(rest: &mut &'a mut [f64], len: usize) -> &'a mut [f64] {
    if rest.is_empty() {
        std::mem::take(rest)
    } else {
        take(rest, len)
    }
}

/// Splits `len` entries off the front of a mutable slice held in `rest`.
fn take<'a, T>(rest: &mut &'a mut [T], len: usize) -> &'a mut [T] {
    let (head, tail) = std::mem::take(rest).split_at_mut(len);
    *rest = tail;
    head
}

/// The fits of every vertex into `out`; with `roughness` (`N`) also each vertex's fit roughness
/// ([`MeshStencils::refresh_with_roughness`]).
fn fill_blocks(
    mesh: &TriMesh,
    conn: &Connectivity,
    normals: &[[f64; 3]],
    out: &mut MeshStencils,
    roughness: Option<&mut [f64]>,
) {
    let (offsets, plans, opts, layout) =
        (&out.offsets, &out.plans, &out.options, out.storage.layout);
    let held = &out.held_cull[..];
    let mut ind = &mut out.indices[..];
    let mut lap = &mut out.laplace[..];
    let mut gh = &mut out.gh[..];
    let mut grad = out.grad.each_mut().map(|g| &mut g[..]);
    let mut dia = out.diamond.each_mut().map(|d| &mut d[..]);
    let mut blocks = Vec::with_capacity(out.vertices.len() / BLOCK + 1);
    let mut sigma = roughness.unwrap_or_default();
    for (b, vertices) in out.vertices.chunks_mut(BLOCK).enumerate() {
        let first = b * BLOCK;
        let len = offsets[first + vertices.len()] - offsets[first];
        let sigma_len = if sigma.is_empty() { 0 } else { vertices.len() };
        blocks.push(Block {
            roughness: take(&mut sigma, sigma_len),
            first,
            vertices,
            indices: take(&mut ind, len),
            weights: WeightSlices {
                laplace: take_or_empty(&mut lap, len),
                gh: take_or_empty(&mut gh, len),
                grad: grad.each_mut().map(|g| take_or_empty(g, len)),
                diamond: dia.each_mut().map(|d| take_or_empty(d, len)),
            },
        });
    }
    let frame = PassFrame {
        normals,
        opts,
        plans,
        offsets,
        layout,
        held,
    };
    blocks
        .into_par_iter()
        .for_each_init(PassScratch::default, |s, block| {
            fill_block(mesh, conn, &frame, s, block)
        });
}

/// What every block of a mesh pass shares.
struct PassFrame<'a> {
    normals: &'a [[f64; 3]],
    opts: &'a FitOptions,
    plans: &'a [Option<FitPlan>],
    offsets: &'a [usize],
    layout: StencilLayout,
    /// [`MeshStencils::held_cull`].
    held: &'a [bool],
}

fn fill_block(
    mesh: &TriMesh,
    conn: &Connectivity,
    frame: &PassFrame,
    s: &mut PassScratch,
    block: Block,
) {
    let (normals, plans, offsets, held) = (frame.normals, frame.plans, frame.offsets, frame.held);
    let Block {
        first,
        vertices,
        indices,
        mut weights,
        roughness,
    } = block;
    // `roughness` comes filled with NaN ([`MeshStencils::refresh_with_roughness`]); the fits
    // that are σ's write theirs.
    s.fit.wants_roughness = !roughness.is_empty();
    let base = offsets[first];
    // Without stored weights the fits write theirs here (one pair per block).
    let stored = !weights.laplace.is_empty() || vertices.is_empty();
    let (mut laplace, mut gh) = (Vec::new(), Vec::new());
    for (k, result) in vertices.iter_mut().enumerate() {
        let v = first + k;
        let r = offsets[v] - base..offsets[v + 1] - base;
        let ids = &mut indices[r.clone()];
        ids[0] = v as u32;
        let Some(plan) = plans[v] else {
            continue; // isolated: stencil [v], zero weight, already initialised
        };
        s.points.gather_ring(mesh, conn, v, normals);
        if plan.extended() {
            s.points.gather_extra(mesh, conn, v, plan.rings, normals);
        }
        let held_row = held_cull_row(held, offsets, v);
        if plan.cubic && !held_row.is_empty() {
            apply_held_cull(&mut s.points.normals, held_row, normals[v]);
        }
        let ring = conn.one_ring(v).neighbors();
        ids[1..=ring.len()].copy_from_slice(ring);
        if plan.extended() {
            ids[1 + ring.len()..].copy_from_slice(&s.points.extra_ids);
        }
        let len = r.len();
        let mut slices = if stored {
            weights.range(r)
        } else {
            laplace.clear();
            laplace.resize(len, 0.0);
            gh.clear();
            gh.resize(len, 0.0);
            WeightSlices {
                laplace: &mut laplace,
                gh: &mut gh,
                grad: [&mut [], &mut [], &mut []],
                diamond: [&mut [], &mut [], &mut []],
            }
        };
        *result = fit_gathered(mesh, conn, v, frame.opts, &plan, s, &mut slices);
        if let (Some(sigma), Some(out)) = (s.fit.roughness, roughness.get_mut(k)) {
            *out = sigma;
        }
        if frame.layout == StencilLayout::SortedColumns {
            sort_row(ids, &mut slices, &mut s.sort);
        }
    }
}

/// The fit of vertex `v` as planned, on the points gathered in `s.points`, its weights into
/// `slices`; an unfittable vertex gets zero weights, zero curvature and its fan normal.
pub(crate) fn fit_gathered(
    mesh: &TriMesh,
    conn: &Connectivity,
    v: usize,
    opts: &FitOptions,
    plan: &FitPlan,
    s: &mut PassScratch,
    slices: &mut WeightSlices,
) -> VertexCurvature {
    let nb = s.points.neighborhood(mesh, conn, v);
    match fit_planned(&nb, opts, plan, &mut s.fit, slices) {
        Ok(g) => g.curvature,
        Err(reason) => {
            slices.clear();
            let normal = fan_normal(&nb).map_or([0.0; 3], Into::into);
            VertexCurvature::unfitted(normal, VertexStatus::Unfittable { reason })
        }
    }
}

/// Buffers for [`sort_row`].
#[derive(Default)]
struct SortScratch {
    /// `(vertex << 32) | position` of each stencil entry (one integer sort).
    order: Vec<u64>,
    values: Vec<f64>,
}

/// Reorders one stencil (indices and all eight weight arrays) by increasing vertex index.
fn sort_row(ids: &mut [u32], w: &mut WeightSlices, scratch: &mut SortScratch) {
    if ids.windows(2).all(|p| p[0] < p[1]) {
        return;
    }
    let SortScratch { order, values } = scratch;
    order.clear();
    order.extend(
        ids.iter()
            .enumerate()
            .map(|(k, &j)| (u64::from(j) << 32) | k as u64),
    );
    order.sort_unstable();
    let position = |key: u64| (key & u64::from(u32::MAX)) as usize;
    for (slot, &key) in ids.iter_mut().zip(order.iter()) {
        *slot = (key >> 32) as u32;
    }
    for a in w.arrays().into_iter().filter(|a| !a.is_empty()) {
        values.clear();
        values.extend(order.iter().map(|&key| a[position(key)]));
        a.copy_from_slice(values);
    }
}
