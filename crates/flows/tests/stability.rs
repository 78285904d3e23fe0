//! Damping per mode of mean curvature flow's step at `τ = 10 h²` on a valence-irregular sphere
//! (`docs/design.md`, "Stability").
//!
//! For a normal perturbation `δ` (one number per vertex, along the fitted normal) each scheme's
//! step is, to first order, a linear map `δ ↦ T δ`:
//!
//! * the energy step ([`quadfit_flows::minimizing`], `α = 1`): `T = I − (A/τ − L)⁻¹ ∇²E`, with
//!   `∇²E` the Hessian of the mesh area in normal coordinates (central differences of its exact
//!   gradient) and `L` the cotangent Laplacian;
//! * the semi-implicit fitted scheme (`(I − τΔ) x' = x`): `T = N (I − τΔ)⁻¹ Nᵀ` with the fitted Δ.
//!
//! Constant and linear perturbations (scaling and translation, which rescaling and recentring
//! remove) are projected out after every step. 1000 steps from a random perturbation must make
//! it decay for the energy step and make it grow for the semi-implicit scheme, whose Δ has
//! eigenvalues with positive real part on this mesh.

use nalgebra::{DMatrix, DVector};
use quadfit_assembly::cotan::cotangent_laplacian;
use quadfit_assembly::Operators;
use quadfit_flows::observe::barycentric_areas;
use quadfit_flows::surface::area_gradient;
use quadfit_mesh::shapes::{valence_irregular_sphere, SplitMix64};
use quadfit_mesh::{Connectivity, TriMesh, Vec3};
use quadfit_stencil::FitOptions;

/// `∂²Area/∂s_j∂s_l` for `x + s n`, by central differences of the exact gradient.
fn area_hessian(mesh: &TriMesh, normals: &[[f64; 3]]) -> DMatrix<f64> {
    let n = mesh.vertex_count();
    let gradient = |l: usize, e: f64| -> Vec<f64> {
        let mut p = mesh.positions().to_vec();
        for k in 0..3 {
            p[l][k] += e * normals[l][k];
        }
        let moved = TriMesh::new(p, mesh.faces().to_vec()).unwrap();
        area_gradient(&moved)
            .iter()
            .zip(normals)
            .map(|(g, d)| g.dot(Vec3::from(*d)))
            .collect()
    };
    let eps = 1e-6;
    let mut h = DMatrix::zeros(n, n);
    for l in 0..n {
        let (gp, gm) = (gradient(l, eps), gradient(l, -eps));
        for j in 0..n {
            h[(j, l)] = (gp[j] - gm[j]) / (2.0 * eps);
        }
    }
    (&h + h.transpose()) * 0.5
}

fn dense(m: quadfit_assembly::CsrView) -> DMatrix<f64> {
    let mut d = DMatrix::zeros(m.nrows(), m.ncols());
    for i in 0..m.nrows() {
        let (cols, vals) = m.row(i);
        for (&j, &v) in cols.iter().zip(vals) {
            d[(i, j)] = v;
        }
    }
    d
}

/// Removes the components along `1, x, y, z` (area-weighted least squares).
fn project(delta: &DVector<f64>, basis: &DMatrix<f64>, areas: &DVector<f64>) -> DVector<f64> {
    let w = DMatrix::from_diagonal(areas);
    let gram = basis.transpose() * &w * basis;
    let coef = gram.lu().solve(&(basis.transpose() * &w * delta)).unwrap();
    delta - basis * coef
}

/// `log10(‖δ_k‖/‖δ_0‖)` after `k = 1000` steps of `step`, with the projection (renormalised
/// every step, so neither overflow nor underflow hides the answer).
fn growth(
    step: impl Fn(&DVector<f64>) -> DVector<f64>,
    mesh: &TriMesh,
    areas: &DVector<f64>,
) -> f64 {
    let n = mesh.vertex_count();
    let basis = DMatrix::from_fn(
        n,
        4,
        |i, c| if c == 0 { 1.0 } else { mesh.position(i)[c - 1] },
    );
    let mut rng = SplitMix64::new(42);
    let start = project(
        &DVector::from_fn(n, |_, _| 2.0 * rng.next_f64() - 1.0),
        &basis,
        areas,
    );
    let mut delta = start.normalize();
    let mut log_growth = 0.0;
    for _ in 0..1000 {
        delta = project(&step(&delta), &basis, areas);
        let norm = delta.norm();
        log_growth += norm.log10();
        delta /= norm;
    }
    log_growth
}

#[test]
fn energy_step_damps_every_mode_and_the_semi_implicit_fitted_step_amplifies_some() {
    let mesh = valence_irregular_sphere(3, 7);
    let n = mesh.vertex_count();
    let conn = Connectivity::build(&mesh).unwrap();
    let ops = Operators::assemble_scalar(&mesh, &conn, &FitOptions::default());
    let normals = ops.stencils().normals();
    let e = mesh.edge_lengths();
    let h = e.iter().sum::<f64>() / e.len() as f64;
    let tau = 10.0 * h * h;
    let areas = DVector::from_vec(barycentric_areas(&mesh));

    let hessian = area_hessian(&mesh, &normals);
    let system =
        DMatrix::from_diagonal(&(areas.clone() / tau)) - dense(cotangent_laplacian(&mesh).view());
    let lu = system.lu();
    let energy = growth(|d| d - lu.solve(&(&hessian * d)).unwrap(), &mesh, &areas);

    let delta = dense(ops.laplace());
    let semi_lu = (DMatrix::identity(n, n) - delta * tau).lu();
    let nn = DMatrix::from_fn(n, 3, |i, c| normals[i][c]);
    let semi = growth(
        |d| {
            // δ n → (I − τΔ)⁻¹ per coordinate → normal part.
            let x = DMatrix::from_fn(n, 3, |i, c| d[i] * nn[(i, c)]);
            let y = semi_lu.solve(&x).unwrap();
            DVector::from_fn(n, |i, _| (0..3).map(|c| y[(i, c)] * nn[(i, c)]).sum())
        },
        &mesh,
        &areas,
    );
    eprintln!(
        "τ = 10 h² = {tau:.4}: after 1000 steps the perturbation is ×1e{energy:.1} (energy step, \
         ×{:.4} per step) and ×1e{semi:.1} (semi-implicit fitted, ×{:.4} per step)",
        10f64.powf(energy / 1000.0),
        10f64.powf(semi / 1000.0)
    );
    assert!(energy < -2.0, "energy step: ×1e{energy}");
    assert!(semi > 1.0, "semi-implicit: ×1e{semi}");
}
