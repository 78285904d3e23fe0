//! The curvature Jacobian and the roughness derivatives in one pass
//! ([`MeshStencils::curvature_jacobian_with_roughness`]), sharing the fit where both fit the same
//! points the same way (`docs/design.md` 4.1, *What the cubic fit costs in time*).
//!
//! The curvature energies' default fit is the plain cubic fit of the 2- or 3-ring with the
//! backfacing cull held ([`crate::cubic`]); the roughness `σ_i` ([`crate::roughness`]) fits the
//! same neighbourhood with the same basis, weights and frame but without the cull. So at every
//! vertex whose held cull keeps all points, the two are one fit: its adjoint sensitivities
//! ([`crate::cubic_sensitivity`]) give both `∂σ_i/∂s` with the Gauss–Newton block and
//! `∂H_i/∂s`, `∂K_i/∂s`. Elsewhere (a point culled, the corrected fit, a one-ring plan, a
//! rank-deficient fit) each is computed on its own, exactly as by
//! [`MeshStencils::curvature_jacobian`] and [`RoughnessStencils::for_each_derivative`].

use crate::jacobian::{CurvatureJacobian, JacobianError};
use crate::jacobian_cubic::cubic_curvature_derivatives;
use crate::mesh_pass::MeshStencils;
use crate::roughness::{in_chunks, RoughnessParts, RoughnessStencils, VertexRoughness};
use quadfit_mesh::{Connectivity, TriMesh};

impl MeshStencils {
    /// [`MeshStencils::try_curvature_jacobian`] and
    /// [`RoughnessStencils::for_each_derivative`] of `roughness` (built for these stencils,
    /// [`RoughnessStencils::of_stencils`]) in one pass (module docs): `visit(v, row, jacobian)`
    /// is called for every vertex in increasing order, `jacobian` being vertex `v`'s row of the
    /// Jacobian, `(∂H_v/∂s_j, ∂K_v/∂s_j)` in the stored order of its stencil (as
    /// [`MeshStencils::indices`]), and the Jacobian is returned. The values equal those
    /// of the two separate calls to rounding. `parts` says whether the roughness's Gauss–Newton
    /// blocks are computed; the Jacobian and the roughness gradient do not depend on it. Chunks
    /// of vertices in parallel, each vertex sequential: bit-identical whatever the thread count.
    ///
    /// # Panics
    /// If `directions`, `mesh` or `roughness` do not have this stencil set's vertex count.
    pub fn curvature_jacobian_with_roughness(
        &self,
        mesh: &TriMesh,
        conn: &Connectivity,
        directions: &[[f64; 3]],
        roughness: &RoughnessStencils,
        parts: RoughnessParts,
        mut visit: impl FnMut(usize, &VertexRoughness, &[(f64, f64)]) + Send,
    ) -> Result<CurvatureJacobian, JacobianError> {
        let cull = self.jacobian_cull(mesh, conn, directions)?;
        let n = self.vertex_count();
        assert_eq!(
            roughness.vertex_count(),
            n,
            "the roughness of these stencils"
        );
        let mut jacobian = CurvatureJacobian::with_capacity(self.indices().len());
        in_chunks(
            n,
            |v| {
                let mut shared = None;
                let row = self.vertex_jacobian(mesh, conn, v, directions, &cull, |s, kept| {
                    let same_fit =
                        kept[1..].iter().all(|&k| k) && roughness.neighbourhood(v) == s.ids;
                    if !same_fit {
                        return cubic_curvature_derivatives(s, directions, kept);
                    }
                    let (rough, curvature) =
                        roughness.vertex_derivatives(mesh, v, directions, true, parts);
                    shared = Some(rough);
                    curvature
                });
                let rough = shared.unwrap_or_else(|| {
                    roughness
                        .vertex_derivatives(mesh, v, directions, false, parts)
                        .0
                });
                (row, rough)
            },
            |v, ((row, fd), rough)| {
                jacobian.push_row(row, *fd);
                visit(v, rough, row);
            },
        );
        Ok(jacobian)
    }
}
