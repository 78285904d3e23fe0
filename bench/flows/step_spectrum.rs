//! Largest amplification per step of a normal perturbation, for mean curvature flow's energy step
//! and its semi-implicit fitted scheme, on any mesh (`docs/design.md` 4.6).
//!
//! ```text
//! cargo run --release --example step_spectrum -- MESH [TAU_OVER_H2] [ITERATIONS]
//! ```
//!
//! `τ = TAU_OVER_H2 · h²` (default 10, `h` the mean edge length). For a normal perturbation `δ`
//! (one number per vertex) the linearised steps are `T_E δ = δ − (A/τ − L)⁻¹ ∇²Area δ` (energy
//! step at `α = 1`; the Hessian–vector product by central differences of the exact area
//! gradient) and `T_S δ = N(I − τΔ)⁻¹Nᵀδ` (semi-implicit, fitted Δ). Power iteration gives the
//! modulus of the dominant eigenvalue of each: above 1, that mode grows. Boundary vertices are held
//! (C0). The energy step's map also has the physical growth of mean curvature flow,
//! `1 + O(τ|II|²)`, where the surface is curved on the scale of `h`; the semi-implicit scheme's
//! extra growth comes from the non-dissipative fitted Δ. Meshes must be manifold (repair first:
//! `quadfit fair MESH -o REPAIRED.ply --flow mcf --steps 0 --dt 1 --repair`).

use quadfit::assembly::cotan::cotangent_laplacian;
use quadfit::assembly::{CsrMatrix, Operators};
use quadfit::flows::cholesky::CholeskySolver;
use quadfit::flows::observe::barycentric_areas;
use quadfit::flows::solver::LuSolver;
use quadfit::flows::surface::area_gradient;
use quadfit::mesh::io::read_path;
use quadfit::mesh::{Connectivity, TriMesh, Vec3};
use quadfit::stencil::FitOptions;

fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// `n_j · ∂Area/∂x_j` of `x + s n`.
fn gradient(mesh: &TriMesh, normals: &[[f64; 3]], s: &[f64]) -> Vec<f64> {
    let p: Vec<[f64; 3]> = mesh
        .positions()
        .iter()
        .zip(normals.iter().zip(s))
        .map(|(p, (n, t))| std::array::from_fn(|k| p[k] + t * n[k]))
        .collect();
    let moved = TriMesh::new(p, mesh.faces().to_vec()).expect("same faces");
    area_gradient(&moved)
        .iter()
        .zip(normals)
        .map(|(g, n)| g.dot(Vec3::from(*n)))
        .collect()
}

/// Modulus of the dominant eigenvalue of `step` by power iteration from a fixed start.
fn dominant(n: usize, iterations: usize, mut step: impl FnMut(&[f64]) -> Vec<f64>) -> f64 {
    let mut x: Vec<f64> = (0..n)
        .map(|i| ((i * 2654435761) % 1000) as f64 / 500.0 - 1.0)
        .collect();
    let mut rate = 0.0;
    for _ in 0..iterations {
        let l = norm(&x);
        x.iter_mut().for_each(|v| *v /= l);
        x = step(&x);
        rate = norm(&x);
    }
    rate
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args
        .first()
        .ok_or("usage: step_spectrum MESH [TAU_OVER_H2] [ITERATIONS]")?;
    let ratio: f64 = args.get(1).map_or(Ok(10.0), |a| a.parse())?;
    let iterations: usize = args.get(2).map_or(Ok(200), |a| a.parse())?;
    let mesh = read_path(path)?.mesh;
    let conn = Connectivity::build(&mesh)?;
    let n = mesh.vertex_count();
    let fixed = mesh.boundary_vertex_mask();
    let ops = Operators::assemble_scalar(&mesh, &conn, &FitOptions::default());
    let normals: Vec<[f64; 3]> = ops
        .stencils()
        .normals()
        .into_iter()
        .zip(&fixed)
        .map(|(v, &f)| if f { [0.0; 3] } else { v })
        .collect();
    let e = mesh.edge_lengths();
    let h = e.iter().sum::<f64>() / e.len() as f64;
    let tau = ratio * h * h;
    let areas = barycentric_areas(&mesh);

    // Energy step: P = A/τ − L (fixed rows identity), H δ by central differences.
    let l = cotangent_laplacian(&mesh);
    let lv = l.view();
    let mut values = Vec::with_capacity(lv.nnz());
    for i in 0..n {
        let (cols, vals) = lv.row(i);
        for (&j, &v) in cols.iter().zip(vals) {
            let off = if fixed[i] || fixed[j] { 0.0 } else { -v };
            let diag = if i == j {
                if fixed[i] {
                    1.0
                } else {
                    areas[i] / tau
                }
            } else {
                0.0
            };
            values.push(off + diag);
        }
    }
    let p = CsrMatrix::try_new(n, n, lv.row_ptr().to_vec(), lv.col_idx().to_vec(), values)?;
    let mut chol = CholeskySolver::new();
    let eps = 1e-6 * h;
    let energy = dominant(n, iterations, |d| {
        let s: Vec<f64> = d.iter().map(|x| eps * x).collect();
        let ms: Vec<f64> = s.iter().map(|x| -x).collect();
        let (gp, gm) = (
            gradient(&mesh, &normals, &s),
            gradient(&mesh, &normals, &ms),
        );
        let hd: Vec<f64> = (0..n)
            .map(|j| {
                if fixed[j] {
                    0.0
                } else {
                    (gp[j] - gm[j]) / (2.0 * eps)
                }
            })
            .collect();
        let mut rhs = vec![hd];
        chol.solve(p.view(), &mut rhs).expect("A/τ − L is SPD");
        d.iter().zip(&rhs[0]).map(|(a, b)| a - b).collect()
    });

    // Semi-implicit: (I − τΔ), fixed rows identity.
    let dv = ops.laplace();
    let mut values = Vec::with_capacity(dv.nnz());
    for (i, &held) in fixed.iter().enumerate() {
        let (cols, vals) = dv.row(i);
        for (&j, &v) in cols.iter().zip(vals) {
            let a = if held { 0.0 } else { -tau * v };
            values.push(a + if i == j { 1.0 } else { 0.0 });
        }
    }
    let m = CsrMatrix::try_new(n, n, dv.row_ptr().to_vec(), dv.col_idx().to_vec(), values)?;
    let mut lu = LuSolver::new();
    let semi = dominant(n, iterations, |d| {
        let mut rhs: Vec<Vec<f64>> = (0..3)
            .map(|c| (0..n).map(|i| d[i] * normals[i][c]).collect())
            .collect();
        lu.solve(m.view(), &mut rhs).expect("I − τΔ is regular");
        (0..n)
            .map(|i| (0..3).map(|c| rhs[c][i] * normals[i][c]).sum())
            .collect()
    });
    println!(
        "{path}: {n} vertices, τ = {ratio} h² = {tau:.3e}: dominant amplification per step {energy:.4} (energy step), {semi:.4} (semi-implicit fitted)"
    );
    Ok(())
}
