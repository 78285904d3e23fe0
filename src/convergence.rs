//! Convergence studies: errors of the fitted quantities against exact values on analytic
//! surfaces, over refinement levels, and the fitted order `p` of `error ≈ C h^p`.
//!
//! Errors are measured at the vertices (which lie exactly on the surface) against the exact
//! normal, `H`, `K`, and the exact surface gradient, Laplace–Beltrami and Giaquinta–Hildebrandt
//! operators applied to a smooth ambient test function `F` ([`TestFunction`]). Mesh size `h` is
//! the maximum edge length (the mean is reported too). The order is the least-squares slope of
//! `log(error)` against `log(h)`.

use quadfit_assembly::cotan::{angle_deficit_gaussian_curvature, cotan_mean_curvature};
use quadfit_mesh::shapes::{
    ellipsoid_mesh, icosphere, jitter, torus_grid, valence_irregular, Ellipsoid, IrregularOptions,
    Sphere, Surface, Torus,
};
use quadfit_mesh::{Connectivity, TriMesh};
use quadfit_stencil::{compute_stencils, FitOptions, MeshStencils, VertexStatus};

/// The analytic surfaces of the study.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// Unit sphere (every quadric fit is `O(h²)` on it, even on irregular meshes).
    Sphere,
    /// Ellipsoid with semi-axes 1, 0.8, 0.6.
    Ellipsoid,
    /// Torus with radii 1 and 0.4.
    Torus,
}

/// Mesh families.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Family {
    /// Valence-6 meshes (icosphere away from its 12 valence-5 vertices; torus grid).
    Regular,
    /// Tangentially jittered by 0.3 of the shortest incident edge, projected back.
    Jittered,
    /// Jittered plus random edge flips: valences 3 to 9 and more.
    Irregular,
}

impl Shape {
    /// All shapes.
    pub const ALL: [Shape; 3] = [Shape::Sphere, Shape::Ellipsoid, Shape::Torus];
    /// Lower-case name.
    pub fn name(&self) -> &'static str {
        match self {
            Shape::Sphere => "sphere",
            Shape::Ellipsoid => "ellipsoid",
            Shape::Torus => "torus",
        }
    }
    /// The exact surface.
    pub fn surface(&self) -> Box<dyn Surface> {
        match self {
            Shape::Sphere => Box::new(Sphere {
                center: [0.0; 3],
                radius: 1.0,
            }),
            Shape::Ellipsoid => Box::new(Ellipsoid {
                a: 1.0,
                b: 0.8,
                c: 0.6,
            }),
            Shape::Torus => Box::new(Torus {
                major: 1.0,
                minor: 0.4,
            }),
        }
    }
    /// The five refinement levels of the convergence tests and report: icosphere levels 3–7
    /// (642–163842 vertices), torus grids 32×16 to 512×256; one level finer with `finer`.
    pub fn study_levels(&self, finer: bool) -> Vec<u32> {
        let first = match self {
            Shape::Torus => 1,
            _ => 3,
        } + finer as u32;
        (first..first + 5).collect()
    }

    /// The regular mesh of refinement `level` (icosphere level, or a `16·2^l × 8·2^l` torus grid).
    pub fn regular_mesh(&self, level: u32) -> TriMesh {
        match self {
            Shape::Sphere => icosphere(level, 1.0),
            Shape::Ellipsoid => ellipsoid_mesh(level, 1.0, 0.8, 0.6),
            Shape::Torus => {
                let m = 8usize << level;
                torus_grid(2 * m, m, 1.0, 0.4)
            }
        }
    }
}

impl Family {
    /// All families.
    pub const ALL: [Family; 3] = [Family::Regular, Family::Jittered, Family::Irregular];
    /// Lower-case name.
    pub fn name(&self) -> &'static str {
        match self {
            Family::Regular => "regular",
            Family::Jittered => "jittered",
            Family::Irregular => "irregular",
        }
    }
}

/// The mesh of `shape`, `family` at refinement `level`, deterministic from `seed`.
pub fn study_mesh(shape: Shape, family: Family, level: u32, seed: u64) -> TriMesh {
    let base = shape.regular_mesh(level);
    let surface = shape.surface();
    match family {
        Family::Regular => base,
        Family::Jittered => jitter(&base, surface.as_ref(), 0.3, seed),
        Family::Irregular => {
            valence_irregular(&base, surface.as_ref(), seed, &IrregularOptions::default())
        }
    }
}

/// A smooth ambient test function with exact gradient and Hessian:
/// `F(x, y, z) = sin(x + ½) cos(0.7 y) + 0.3 z² + 0.2 x z`.
#[derive(Debug, Clone, Copy, Default)]
pub struct TestFunction;

impl TestFunction {
    /// `F(p)`.
    pub fn value(&self, p: [f64; 3]) -> f64 {
        let [x, y, z] = p;
        (x + 0.5).sin() * (0.7 * y).cos() + 0.3 * z * z + 0.2 * x * z
    }
    /// `∇F(p)` in R³.
    pub fn gradient(&self, p: [f64; 3]) -> [f64; 3] {
        let [x, y, z] = p;
        [
            (x + 0.5).cos() * (0.7 * y).cos() + 0.2 * z,
            -0.7 * (x + 0.5).sin() * (0.7 * y).sin(),
            0.6 * z + 0.2 * x,
        ]
    }
    /// `∇²F(p)`.
    pub fn hessian(&self, p: [f64; 3]) -> [[f64; 3]; 3] {
        let [x, y, _] = p;
        let (s, c) = ((x + 0.5).sin(), (x + 0.5).cos());
        let (sy, cy) = ((0.7 * y).sin(), (0.7 * y).cos());
        [
            [-s * cy, -0.7 * c * sy, 0.2],
            [-0.7 * c * sy, -0.49 * s * cy, 0.0],
            [0.2, 0.0, 0.6],
        ]
    }
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn quad(m: &[[f64; 3]; 3], a: [f64; 3]) -> f64 {
    (0..3)
        .map(|i| (0..3).map(|j| a[i] * m[i][j] * a[j]).sum::<f64>())
        .sum()
}

/// Exact surface operators of `F` at a surface point with principal frame `(e1, e2, n)` and
/// principal curvatures `k1, k2` (`H = (k1+k2)/2`, `K = k1 k2`):
/// `∇_S F = ∇F − (n·∇F) n`,
/// `Δ_S F = e1ᵀ∇²F e1 + e2ᵀ∇²F e2 + 2H n·∇F`,
/// `□_S F = k2 e1ᵀ∇²F e1 + k1 e2ᵀ∇²F e2 + 2K n·∇F` (from `□f = (adj b)^{ij}/g (f_ij − Γ^k_ij f_k)`).
pub fn exact_operators(
    f: &TestFunction,
    surface: &dyn Surface,
    p: [f64; 3],
) -> ([f64; 3], f64, f64) {
    let n = surface.normal(p);
    let (k1, k2) = surface.principal_curvatures(p);
    let (e1, e2) = surface.principal_directions(p);
    let g = f.gradient(p);
    let hs = f.hessian(p);
    let gn = dot(g, n);
    let grad = [0, 1, 2].map(|i| g[i] - gn * n[i]);
    let (a1, a2) = (quad(&hs, e1), quad(&hs, e2));
    let lap = a1 + a2 + (k1 + k2) * gn;
    let gh = k2 * a1 + k1 * a2 + 2.0 * k1 * k2 * gn;
    (grad, lap, gh)
}

/// Maximum and root-mean-square of a set of errors.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ErrorStats {
    /// Maximum error.
    pub max: f64,
    /// Root-mean-square error.
    pub rms: f64,
}

impl ErrorStats {
    fn of(errors: &[f64]) -> Self {
        let max = errors.iter().copied().fold(0.0, f64::max);
        let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len().max(1) as f64).sqrt();
        Self { max, rms }
    }
}

/// The measured quantities, in table order: quadfit's normal, ∇f, Δf, □f, H, K, then the
/// classical baselines for comparison, cotangent mean curvature and angle-deficit Gaussian
/// curvature (`quadfit_assembly::cotan`; independent of the fitting scheme).
pub const QUANTITIES: [&str; 8] = [
    "normal",
    "grad_f",
    "laplace_f",
    "gh_f",
    "H",
    "K",
    "cotan_H",
    "deficit_K",
];

/// Errors of one mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelErrors {
    /// Number of vertices.
    pub vertices: usize,
    /// Maximum edge length.
    pub h_max: f64,
    /// Mean edge length.
    pub h_mean: f64,
    /// Errors of each of [`QUANTITIES`], in that order.
    pub errors: [ErrorStats; 8],
    /// Vertices whose quadratic fit used the 2-ring (adaptive scheme; cubic scheme: quadratic
    /// fallbacks beyond the one-ring).
    pub extended: usize,
    /// Vertices whose cubic fit ([`quadfit_stencil::Scheme::Cubic`]) grew to the 3-ring.
    pub three_ring: usize,
}

/// Fits every vertex of `mesh` and measures the errors of [`QUANTITIES`] against `surface`.
///
/// The mesh must be closed and manifold (it comes from [`study_mesh`]).
pub fn measure(mesh: &TriMesh, surface: &dyn Surface, opts: &FitOptions) -> LevelErrors {
    let conn = Connectivity::build(mesh).expect("study meshes are closed manifolds");
    let st = compute_stencils(mesh, &conn, opts);
    measure_stencils(mesh, surface, &st)
}

/// Like [`measure`] with precomputed stencils.
pub fn measure_stencils(mesh: &TriMesh, surface: &dyn Surface, st: &MeshStencils) -> LevelErrors {
    let f = TestFunction;
    let values: Vec<f64> = mesh.positions().iter().map(|&p| f.value(p)).collect();
    let mut errs: [Vec<f64>; 8] = Default::default();
    let (mut extended, mut three_ring) = (0, 0);
    for (v, info) in st.vertices().iter().enumerate() {
        let p = mesh.position(v);
        match info.status {
            VertexStatus::Extended { .. } => extended += 1,
            VertexStatus::Cubic { rings: 3, .. } => three_ring += 1,
            _ => {}
        }
        let s = st.stencil(v);
        let (grad_exact, lap_exact, gh_exact) = exact_operators(&f, surface, p);
        let mut grad = [0.0; 3];
        let (mut lap, mut gh) = (0.0, 0.0);
        for (k, &j) in s.indices.iter().enumerate() {
            let fj = values[j as usize];
            lap += s.laplace[k] * fj;
            gh += s.gh[k] * fj;
            for (c, g) in grad.iter_mut().enumerate() {
                *g += s.grad[c][k] * fj;
            }
        }
        let n = surface.normal(p);
        let dn = [0, 1, 2].map(|c| info.normal[c] - n[c]);
        let dg = [0, 1, 2].map(|c| grad[c] - grad_exact[c]);
        errs[0].push(dot(dn, dn).sqrt());
        errs[1].push(dot(dg, dg).sqrt());
        errs[2].push((lap - lap_exact).abs());
        errs[3].push((gh - gh_exact).abs());
        errs[4].push((info.mean_curvature - surface.mean_curvature(p)).abs());
        errs[5].push((info.gaussian_curvature - surface.gaussian_curvature(p)).abs());
    }
    let cotan_h = cotan_mean_curvature(mesh);
    let deficit_k = angle_deficit_gaussian_curvature(mesh);
    for (v, p) in mesh.positions().iter().enumerate() {
        errs[6].push((cotan_h[v] - surface.mean_curvature(*p)).abs());
        errs[7].push((deficit_k[v] - surface.gaussian_curvature(*p)).abs());
    }
    let (_, h_mean, h_max) = quadfit_mesh::shapes::edge_length_stats(mesh);
    LevelErrors {
        vertices: mesh.vertex_count(),
        h_max,
        h_mean,
        errors: errs.map(|e| ErrorStats::of(&e)),
        extended,
        three_ring,
    }
}

/// Least-squares slope of `log(error)` against `log(h)` (the convergence order).
pub fn fitted_order(h: &[f64], error: &[f64]) -> f64 {
    let pts: Vec<(f64, f64)> = h
        .iter()
        .zip(error)
        .map(|(&h, &e)| (h.ln(), e.max(f64::MIN_POSITIVE).ln()))
        .collect();
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    sxy / sxx
}

/// A convergence series: one shape, family and scheme over several levels.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// The shape.
    pub shape: Shape,
    /// The mesh family.
    pub family: Family,
    /// Per-level errors.
    pub levels: Vec<LevelErrors>,
}

impl Series {
    /// Measures `shape`/`family` at each of `levels` with `opts` (seed fixed per level).
    pub fn run(shape: Shape, family: Family, levels: &[u32], opts: &FitOptions) -> Self {
        let surface = shape.surface();
        let levels = levels
            .iter()
            .map(|&l| {
                let mesh = study_mesh(shape, family, l, 1000 + l as u64);
                measure(&mesh, surface.as_ref(), opts)
            })
            .collect();
        Self {
            shape,
            family,
            levels,
        }
    }

    /// Fitted orders `(max, rms)` of quantity `q` (an index into [`QUANTITIES`]).
    pub fn order(&self, q: usize) -> (f64, f64) {
        let h: Vec<f64> = self.levels.iter().map(|l| l.h_max).collect();
        let max: Vec<f64> = self.levels.iter().map(|l| l.errors[q].max).collect();
        let rms: Vec<f64> = self.levels.iter().map(|l| l.errors[q].rms).collect();
        (fitted_order(&h, &max), fitted_order(&h, &rms))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fitted_order_recovers_a_power_law() {
        let h = [0.1, 0.05, 0.025, 0.0125];
        let e: Vec<f64> = h.iter().map(|h: &f64| 3.0 * h.powf(1.7)).collect();
        assert!((fitted_order(&h, &e) - 1.7).abs() < 1e-12);
    }

    /// On the unit sphere, `Δ_S F(p)` is the sum of `d²/dt² F(cos t p + sin t e_i)` along two
    /// orthogonal great circles (geodesics), and `□ = −Δ` (`adj b / g = −g⁻¹`).
    #[test]
    fn exact_operators_match_geodesic_differences_on_the_sphere() {
        let s = Sphere {
            center: [0.0; 3],
            radius: 1.0,
        };
        let f = TestFunction;
        for p in [[0.6, 0.0, 0.8], [0.0, -0.6, 0.8], [0.48, 0.6, 0.64]] {
            let (e1, e2) = s.principal_directions(p);
            let t = 1e-4;
            let second = |e: [f64; 3]| {
                let at = |t: f64| f.value([0, 1, 2].map(|i| t.cos() * p[i] + t.sin() * e[i]));
                (at(t) - 2.0 * at(0.0) + at(-t)) / (t * t)
            };
            let (grad, lap, gh) = exact_operators(&f, &s, p);
            let fd = second(e1) + second(e2);
            assert!((lap - fd).abs() < 1e-6, "{lap} vs {fd}");
            assert!((gh + lap).abs() < 1e-12);
            let first = |e: [f64; 3]| {
                let at = |t: f64| f.value([0, 1, 2].map(|i| t.cos() * p[i] + t.sin() * e[i]));
                (at(t) - at(-t)) / (2.0 * t)
            };
            assert!((dot(grad, e1) - first(e1)).abs() < 1e-7);
            assert!(dot(grad, s.normal(p)).abs() < 1e-14);
        }
    }
}
