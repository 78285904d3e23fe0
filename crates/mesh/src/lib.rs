//! # quadfit-mesh
//!
//! Triangle meshes for quadfit: the [`TriMesh`] type (geometry: `V`, an `N×3` array of `f64`
//! positions; connectivity: `F`, an `M×3` array of `u32` vertex indices, counter-clockwise seen
//! from outside), readers and writers for OBJ, PLY, OFF and STL ([`io`]), validation and repair
//! ([`validate`], [`repair`]), cyclically ordered one-rings and boundary loops ([`Connectivity`]),
//! and analytic surfaces with exact curvatures plus mesh families for convergence tests
//! ([`shapes`]).
//!
//! Conventions (fixed for the whole workspace, see `DESIGN.md`):
//! faces are counter-clockwise seen from outside, so `(x_b − x_a) × (x_c − x_a)` points outward;
//! the one-ring `i_1 … i_n` of vertex `i` is ordered so that `[i, i_k, i_{k+1}]` is a face.
//!
//! ```
//! use quadfit_mesh::TriMesh;
//! // A tetrahedron, faces counter-clockwise seen from outside.
//! let v = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
//! let f = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
//! let mesh = TriMesh::new(v, f).unwrap();
//! assert_eq!(mesh.face_count(), 4);
//! ```
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod io;
pub mod mesh;
pub mod shapes;
mod vec3;

pub use mesh::{MeshError, TriMesh};
pub use vec3::Vec3;
