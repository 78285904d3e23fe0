//! The roughness penalty `β Σ_i A_i σ_i` of the curvature energies (`docs/design.md` 4.1,
//! *The roughness penalty*).
//!
//! The curvature energies step `E_h + P` with
//!
//! ```text
//! P = β Σ_i A_i σ_i,
//! ```
//!
//! `A_i` the barycentric vertex areas and `σ_i` the fit roughness of
//! [`quadfit_stencil::RoughnessStencils`]: the mean squared residual of the weighted cubic fit
//! of vertex `i`'s 2-ring over `ρ_i⁴`. On a smooth surface `σ_i = O(h⁴)`, so `P` vanishes under
//! refinement and the flow stays consistent with `∫ f(H, K) dA`; a normal oscillation that the
//! curvature fits do not see (or misread) costs `≈ β A (ε/ρ²)²`, the size of the curvature it
//! hides. The penalty enters the step like the energy (module [`crate::minimizing`]): its exact
//! gradient joins `g`, its Gauss–Newton matrix `2β Σ_i A_i/(m_i ρ_i⁴) Σ_k (∂R_k/∂s)ᵀ(∂R_k/∂s)`
//! (positive semi-definite) joins the model `B` — each vertex's block scattered once, with the
//! curvature part `J_iᵀ W_i J_i` of the same vertex added first wherever the two share their
//! points (the shared fits of [`MeshStencils::curvature_jacobian_with_roughness`]), so that `B`
//! needs no second pass there — and every candidate's `E_h + P` is what the line search
//! compares, its `σ_i` taken from the candidate's refreshed fit wherever that fit is `σ_i`'s
//! ([`quadfit_stencil::MeshStencils::refresh_with_roughness`]). The neighbourhoods are those of the fit's 2- and 3-ring plans
//! ([`quadfit_stencil::RoughnessStencils::of_stencils`]), so the blocks lie in `B`'s pattern;
//! one-ring plans (the paper scheme, the adaptive scheme's well-posed one-rings) and open fans
//! carry no penalty.

use crate::gram::{position_from, GramPattern};
use quadfit_mesh::{Connectivity, TriMesh};
use quadfit_stencil::{
    CurvatureJacobian, MeshStencils, RoughnessParts, RoughnessStencils, VertexRoughness,
};

/// The default weight `β` of the curvature energies' penalty (`docs/design.md` 4.1, *The
/// roughness penalty*, for how it was chosen).
pub const DEFAULT_ROUGHNESS_PENALTY: f64 = 30.0;

/// `β` and the neighbourhoods of `σ` (module docs).
#[derive(Debug, Clone)]
pub(crate) struct RoughnessPenalty {
    weight: f64,
    stencils: RoughnessStencils,
}

/// What a step's model takes from the penalty at `x^k`.
pub(crate) struct PenaltyModel {
    /// `β σ_i` (`N`): added to the energy density in the area part of the gradient.
    pub density: Vec<f64>,
    /// `β Σ_i A_i ∂σ_i/∂s_j` (`N`): the fit part of the gradient.
    pub fit_gradient: Vec<f64>,
}

impl RoughnessPenalty {
    /// The penalty with weight `weight > 0` on the neighbourhoods of the fit `stencils` of the
    /// mesh with connectivity `conn`.
    pub(crate) fn new(stencils: &MeshStencils, conn: &Connectivity, weight: f64) -> Self {
        Self {
            weight,
            stencils: RoughnessStencils::of_stencils(stencils, conn),
        }
    }

    /// `β σ_i` of every vertex of `mesh`, `σ_i` taken from `fitted` where it is finite (the fit
    /// roughness of a refresh on `mesh`: [`RoughnessStencils::roughness_reusing`]).
    pub(crate) fn densities(&self, mesh: &TriMesh, fitted: Option<&[f64]>) -> Vec<f64> {
        let mut sigma = self.stencils.roughness_reusing(mesh, fitted);
        for s in &mut sigma {
            *s *= self.weight;
        }
        sigma
    }

    /// The penalty's part of the model at `mesh` for the displacements along `d`, with vertex
    /// areas `areas`, and the curvature Jacobian of `stencils` (the fit the penalty was built
    /// for), in one pass ([`MeshStencils::curvature_jacobian_with_roughness`]). `gram`'s values
    /// are set to the penalty's Gauss–Newton matrix (its pattern holds every neighbourhood's
    /// block: [`RoughnessPenalty::new`]) plus, at every vertex whose Jacobian row has the
    /// block's points (the shared fits), the curvature part `J_iᵀ W_i J_i` with `W_i =
    /// weights[i]` (`[w_HH, w_HK, w_KK]`, PSD), added to the block before it is scattered; the
    /// returned weights are `weights` with those vertices' zeroed, for the curvature part of the
    /// others to be added ([`GramPattern::add_products`]). Vertices are summed in increasing
    /// order (thread-count independent). With [`RoughnessParts::Gradient`] (a step that reuses
    /// the Gauss–Newton matrix already in `gram`) `gram` is left as it is, and the density and
    /// gradient are bit for bit those of a full pass.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn model_with_jacobian(
        &self,
        stencils: &MeshStencils,
        conn: &Connectivity,
        mesh: &TriMesh,
        d: &[[f64; 3]],
        areas: &[f64],
        weights: &[[f64; 3]],
        gram: &mut GramPattern,
        parts: RoughnessParts,
    ) -> (PenaltyModel, CurvatureJacobian, Vec<[f64; 3]>) {
        let n = mesh.vertex_count();
        let mut fit_gradient = vec![0.0; n];
        let mut density = vec![0.0; n];
        let mut remaining = weights.to_vec();
        let assemble = parts == RoughnessParts::GradientAndGaussNewton;
        if assemble {
            gram.values.fill(0.0);
        }
        let mut block = BlockScratch::default();
        let visit = |i: usize, r: &VertexRoughness, jacobian: &[(f64, f64)]| {
            let c = self.weight * areas[i];
            density[i] = self.weight * r.roughness;
            let ids = self.stencils.neighbourhood(i);
            let stencil = &stencils.indices()[stencils.offsets()[i]..stencils.offsets()[i + 1]];
            if assemble && block.load(ids, stencil, jacobian, weights[i]) {
                remaining[i] = [0.0; 3];
            }
            let p = ids.len();
            for (a, &j) in ids.iter().enumerate() {
                let j = j as usize;
                fit_gradient[j] += c * r.gradient[a];
                if !assemble {
                    continue;
                }
                let row = gram.row_ptr[j]..gram.row_ptr[j + 1];
                let cols = &gram.col_idx[row.clone()];
                let mut pos = 0;
                for (k, &b) in block.order.iter().enumerate() {
                    pos = position_from(cols, pos, ids[b] as usize);
                    gram.values[row.start + pos] +=
                        c * r.gauss_newton[a * p + b] + block.curvature_entry(a, k);
                }
            }
        };
        let jacobian = stencils
            .curvature_jacobian_with_roughness(mesh, conn, d, &self.stencils, parts, visit)
            .expect("the curvature energies' fit has a Jacobian (checked by EnergyFlow::new)");
        let model = PenaltyModel {
            density,
            fit_gradient,
        };
        (model, jacobian, remaining)
    }
}

/// One penalty block's column order and, where the vertex's Jacobian row has the block's points,
/// the curvature part `[J_H, J_K]_a W [J_H, J_K]_bᵀ` of its entries.
#[derive(Default)]
struct BlockScratch {
    /// The block's columns in increasing vertex order (`order[k]`: the neighbourhood position of
    /// the `k`-th smallest vertex), so that one merge finds them in each sorted Gram row.
    order: Vec<usize>,
    /// `(vertex << 32) | position` of each neighbourhood point, sorted to give `order` (one
    /// integer sort instead of a sort by an indirect key).
    keys: Vec<u64>,
    /// `W [J_H, J_K]ᵀ` of each neighbourhood position (empty when not fused).
    left: Vec<[f64; 2]>,
    /// `[J_H, J_K]` in increasing vertex order (the Jacobian row's stored order).
    sorted: Vec<(f64, f64)>,
}

impl BlockScratch {
    /// Prepares the block of the neighbourhood `ids`; with the vertex's `stencil` (sorted) and
    /// `jacobian` row on it, fuses the curvature part when both hold the same points and returns
    /// whether it did.
    fn load(
        &mut self,
        ids: &[u32],
        stencil: &[u32],
        jacobian: &[(f64, f64)],
        [whh, whk, wkk]: [f64; 3],
    ) -> bool {
        // The vertices of a neighbourhood are distinct: the order is that of the keys.
        self.keys.clear();
        self.keys.extend(
            ids.iter()
                .enumerate()
                .map(|(b, &j)| (u64::from(j) << 32) | b as u64),
        );
        self.keys.sort_unstable();
        self.order.clear();
        self.order.extend(
            self.keys
                .iter()
                .map(|&k| (k & u64::from(u32::MAX)) as usize),
        );
        self.left.clear();
        self.sorted.clear();
        let same_points = ids.len() == stencil.len()
            && stencil.len() == jacobian.len()
            && self.order.iter().zip(stencil).all(|(&b, &j)| ids[b] == j);
        if !same_points {
            return false;
        }
        self.sorted.extend_from_slice(jacobian);
        self.left.resize(ids.len(), [0.0; 2]);
        for (&b, &(h, k)) in self.order.iter().zip(jacobian) {
            self.left[b] = [h * whh + k * whk, h * whk + k * wkk];
        }
        true
    }

    /// The curvature part of entry (`a`, the `k`-th smallest column) of the block; zero when not
    /// fused.
    fn curvature_entry(&self, a: usize, k: usize) -> f64 {
        match self.left.get(a) {
            Some(l) => {
                let (h, kk) = self.sorted[k];
                l[0] * h + l[1] * kk
            }
            None => 0.0,
        }
    }
}
