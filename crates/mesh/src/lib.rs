//! # quadfit-mesh
//!
//! Triangle meshes for quadfit: the [`TriMesh`] type (geometry: `V`, an `N×3` array of `f64`
//! positions; connectivity: `F`, an `M×3` array of `u32` vertex indices, counter-clockwise seen
//! from outside), readers and writers for OBJ, PLY, OFF and STL ([`io`]), validation and repair
//! ([`validate()`], [`repair()`]), cyclically ordered one-rings and boundary loops ([`Connectivity`]),
//! and analytic surfaces with exact curvatures plus mesh families for convergence tests
//! ([`shapes`]).
//!
//! Conventions (fixed for the whole workspace, see `docs/design.md` §2):
//! faces are counter-clockwise seen from outside, so `(x_b − x_a) × (x_c − x_a)` points outward;
//! the one-ring `i_1 … i_n` of vertex `i` is ordered so that `[i, i_k, i_{k+1}]` is a face.
//!
//! ```
//! use quadfit_mesh::{TriMesh, Connectivity};
//! // A tetrahedron, faces counter-clockwise seen from outside.
//! let v = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
//! let f = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
//! let mesh = TriMesh::new(v, f).unwrap();
//! let conn = Connectivity::build(&mesh).unwrap();
//! assert_eq!(conn.euler_characteristic(), 2);
//! assert_eq!(conn.one_ring(0).neighbors().len(), 3);
//! ```
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod connectivity;
pub mod info;
pub mod io;
pub mod manifold;
pub mod mesh;
pub mod orientation;
pub mod repair;
pub mod shapes;
#[cfg(test)]
mod test_meshes;
mod union_find;
pub mod validate;
mod vec3;

pub use connectivity::{
    vertex_components, ComponentInfo, Connectivity, OneRing, TopologyError, VertexKind,
};
pub use mesh::{MeshError, TriMesh};
pub use orientation::{orientation_fix, NonOrientable, OrientationFix};
pub use repair::{
    repair, repair_for_connectivity, weld_coincident, RepairChanges, RepairError, RepairOptions,
    RepairReport, Repaired, Welded, WeldedCopies,
};
pub(crate) use union_find::UnionFind;
pub use validate::{coincident_pairs, validate, Problem, ValidationReport};
pub use vec3::Vec3;
