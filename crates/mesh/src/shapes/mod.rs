//! Analytic surfaces with exact curvatures and mesh families for convergence tests.
//!
//! Surfaces ([`Surface`]: projection, outward normal, `H`, `K`, `k1 ≥ k2` and directions, all
//! closed form, conventions of `docs/design.md` §2 — a sphere of radius `r` has `H = −1/r`):
//!
//! | surface          | projection           | curvature signs            |
//! |------------------|----------------------|----------------------------|
//! | [`Sphere`]       | closest point        | `K > 0`, umbilic           |
//! | [`Ellipsoid`]    | radial from centre   | `K > 0`                    |
//! | [`Torus`]        | closest point        | `K > 0` outside, `< 0` inside |
//! | [`GraphSurface`] | vertical             | both, open with boundary   |
//!
//! Mesh families (deterministic, every vertex on the surface, faces counter-clockwise seen from
//! outside): [`icosphere`], [`ellipsoid_mesh`], [`torus_grid`] (all valence 6),
//! [`graph_grid`] (open), and the perturbations [`jitter`] (tangential noise) and
//! [`valence_irregular`] (jitter plus random quality-constrained edge flips).
//! [`vertex_valences`] and [`edge_length_stats`] describe a mesh; [`SplitMix64`] is the
//! seeded generator behind the random families.
//!
//! ```
//! use quadfit_mesh::shapes::{icosphere, Sphere, Surface};
//! let sphere = Sphere { center: [0.0; 3], radius: 2.0 };
//! let mesh = icosphere(3, 2.0);
//! let p = mesh.position(100);
//! assert!((sphere.mean_curvature(p) + 0.5).abs() < 1e-15);
//! ```

mod edge_flip;
mod ellipsoid;
mod ellipsoid_mesh;
mod folded_grid;
mod graph;
mod graph_grid;
mod icosphere;
mod jitter;
mod quad_grid;
mod rng;
mod shape_operator;
mod sphere;
mod stats;
mod surface;
mod torus;
mod torus_grid;
mod valence_irregular;

pub use ellipsoid::Ellipsoid;
pub use ellipsoid_mesh::ellipsoid_mesh;
pub use folded_grid::folded_grid;
pub use graph::GraphSurface;
pub use graph_grid::graph_grid;
pub use icosphere::icosphere;
pub use jitter::jitter;
pub use rng::SplitMix64;
pub use sphere::Sphere;
pub use stats::{edge_length_stats, valences_from_edges, vertex_valences};
pub use surface::Surface;
pub use torus::Torus;
pub use torus_grid::torus_grid;
pub use valence_irregular::{valence_irregular, valence_irregular_sphere, IrregularOptions};
