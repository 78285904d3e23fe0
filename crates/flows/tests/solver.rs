//! The iterative solver against LU on flow matrices: agreement, warm start, failure, determinism.

use quadfit_assembly::{CsrMatrix, Operators};
use quadfit_flows::solver::{
    BiCgStabOptions, BiCgStabSolver, LuSolver, Preconditioner, SolveError, Solver, SolverKind,
    AUTO_BICGSTAB_THRESHOLD,
};
use quadfit_mesh::shapes::{edge_length_stats, icosphere, valence_irregular_sphere};
use quadfit_mesh::{Connectivity, TriMesh};
use quadfit_stencil::FitOptions;
use std::time::Instant;

/// `A = I − τΔ` on the pattern of the quadratic-fitting Laplacian of `mesh`.
fn mcf_matrix(mesh: &TriMesh, tau: f64) -> CsrMatrix {
    let conn = Connectivity::build(mesh).unwrap();
    let ops = Operators::assemble_scalar(mesh, &conn, &FitOptions::default());
    let l = ops.laplace();
    let n = l.nrows();
    let mut values = Vec::with_capacity(l.nnz());
    for i in 0..n {
        let (cols, vals) = l.row(i);
        for (&j, &w) in cols.iter().zip(vals) {
            values.push(if i == j { 1.0 } else { 0.0 } - tau * w);
        }
    }
    CsrMatrix::try_new(n, n, l.row_ptr().to_vec(), l.col_idx().to_vec(), values).unwrap()
}

/// The three coordinate columns.
fn coordinates(mesh: &TriMesh) -> Vec<Vec<f64>> {
    (0..3)
        .map(|c| mesh.positions().iter().map(|p| p[c]).collect())
        .collect()
}

/// τ = 10 h², h the longest edge.
fn ten_h_squared(mesh: &TriMesh) -> f64 {
    let h = edge_length_stats(mesh).2;
    10.0 * h * h
}

fn relative_difference(x: &[f64], y: &[f64]) -> f64 {
    let d: f64 = x.iter().zip(y).map(|(a, b)| (a - b) * (a - b)).sum();
    let n: f64 = y.iter().map(|b| b * b).sum();
    (d / n).sqrt()
}

const PRECONDITIONERS: [Preconditioner; 5] = [
    Preconditioner::None,
    Preconditioner::Jacobi,
    Preconditioner::Ilu(0),
    Preconditioner::Ilu(1),
    Preconditioner::Ilu(2),
];

/// LU and BiCGStab (each preconditioner) agree to 1e-8 relative, three right-hand sides.
fn assert_agrees_with_lu(mesh: &TriMesh, tau: f64) {
    let a = mcf_matrix(mesh, tau);
    let mut lu = coordinates(mesh);
    LuSolver::new().solve(a.view(), &mut lu).unwrap();
    for preconditioner in PRECONDITIONERS {
        let mut solver = BiCgStabSolver::with_options(BiCgStabOptions {
            preconditioner,
            ..Default::default()
        });
        let mut x = coordinates(mesh);
        let stats = solver.solve(a.view(), &mut x).unwrap();
        assert!(stats.residual <= 1e-10, "{preconditioner:?}: {stats:?}");
        assert!(stats.iterations > 0);
        for (c, (xi, li)) in x.iter().zip(&lu).enumerate() {
            let d = relative_difference(xi, li);
            assert!(d < 1e-8, "{preconditioner:?}, column {c}: {d:e}");
        }
    }
}

/// `I − τΔ`, τ = 10 h², on the level-4 icosphere.
#[test]
fn bicgstab_matches_lu_on_the_icosphere_at_ten_h_squared() {
    let mesh = icosphere(4, 1.0);
    assert_agrees_with_lu(&mesh, ten_h_squared(&mesh));
}

/// `I − τΔ` on the valence-irregular level-4 sphere with τ = 0.1 h², where `A` is still
/// positive real (see the next test for τ = 10 h²).
#[test]
fn bicgstab_matches_lu_on_the_irregular_sphere_at_small_tau() {
    let mesh = valence_irregular_sphere(4, 7);
    let h = edge_length_stats(&mesh).2;
    assert_agrees_with_lu(&mesh, 0.1 * h * h);
}

/// On valence-irregular meshes the fitting Laplacian has eigenvalues of positive real part
/// (about 3.5/h² at most on level 3: `I − τΔ` at τ = 10 h² has 78 of 642 eigenvalues with real
/// part below 1, down to −34), so from τ ≈ 0.3 h² on `A` is indefinite and BiCGStab with
/// these preconditioners does not converge in 1000 iterations. It must say so, not return.
#[test]
fn indefinite_irregular_matrix_is_reported_not_solved() {
    let mesh = valence_irregular_sphere(4, 7);
    let a = mcf_matrix(&mesh, ten_h_squared(&mesh));
    for preconditioner in [Preconditioner::Jacobi, Preconditioner::Ilu(1)] {
        let b = coordinates(&mesh);
        let mut x = b.clone();
        let result = BiCgStabSolver::with_options(BiCgStabOptions {
            preconditioner,
            ..Default::default()
        })
        .solve(a.view(), &mut x);
        match result {
            Err(SolveError::NotConverged { residual, .. }) => {
                assert!(residual.is_nan() || residual > 1e-10)
            }
            other => panic!("{preconditioner:?}: {other:?}"),
        }
        assert_eq!(x, b);
    }
}

/// The same through the front type, and `auto`'s choice.
#[test]
fn front_solver_dispatches() {
    let mesh = icosphere(3, 1.0);
    let a = mcf_matrix(&mesh, ten_h_squared(&mesh));
    let mut by_kind = Vec::new();
    for kind in [SolverKind::Lu, SolverKind::BiCgStab] {
        let mut solver = Solver::new(kind);
        assert_eq!(solver.kind(), kind);
        let mut x = coordinates(&mesh);
        let stats = solver.solve(a.view(), &mut x).unwrap();
        match kind {
            SolverKind::Lu => assert_eq!(stats.iterations, 1),
            SolverKind::BiCgStab => assert!(stats.iterations > 1),
        }
        assert!(stats.residual <= 1e-8);
        by_kind.push(x);
    }
    for (x, y) in by_kind[1].iter().zip(&by_kind[0]) {
        assert!(relative_difference(x, y) < 1e-8);
    }
    assert_eq!(Solver::auto(1000).kind(), SolverKind::Lu);
    assert_eq!(
        Solver::auto(AUTO_BICGSTAB_THRESHOLD).kind(),
        SolverKind::BiCgStab
    );
}

/// A second solve with a slightly changed matrix and right-hand side starts from the previous
/// solution and needs fewer iterations than the first, and than a cold start on it.
#[test]
fn warm_start_saves_iterations() {
    let mesh = icosphere(4, 1.0);
    let tau = ten_h_squared(&mesh);
    let a1 = mcf_matrix(&mesh, tau);
    let a2 = mcf_matrix(&mesh, 1.01 * tau);
    let b2: Vec<Vec<f64>> = coordinates(&mesh)
        .into_iter()
        .map(|col| col.iter().map(|v| v * 1.001).collect())
        .collect();
    for preconditioner in [Preconditioner::Ilu(1), Preconditioner::Jacobi] {
        let mut solver = BiCgStabSolver::with_options(BiCgStabOptions {
            preconditioner,
            ..Default::default()
        });
        let mut x = coordinates(&mesh);
        let first = solver.solve(a1.view(), &mut x).unwrap();
        let mut x = b2.clone();
        let warm = solver.solve(a2.view(), &mut x).unwrap();
        let mut y = b2.clone();
        let cold = BiCgStabSolver::with_options(BiCgStabOptions {
            preconditioner,
            ..Default::default()
        })
        .solve(a2.view(), &mut y)
        .unwrap();
        assert!(
            warm.iterations < first.iterations && warm.iterations < cold.iterations,
            "{preconditioner:?}: first {first:?}, warm {warm:?}, cold {cold:?}"
        );
        for (xi, yi) in x.iter().zip(&y) {
            assert!(relative_difference(xi, yi) < 1e-8);
        }
        // The solution itself is a fixed point: no iteration at all.
        let mut again = b2.clone();
        assert_eq!(solver.solve(a2.view(), &mut again).unwrap().iterations, 0);
        // After a reset the solver starts cold again.
        solver.reset();
        let mut z = b2.clone();
        assert_eq!(
            solver.solve(a2.view(), &mut z).unwrap().iterations,
            cold.iterations
        );
    }
}

/// Too few iterations, or a singular matrix, is an error, never a wrong `Ok`; `b` is kept.
#[test]
fn non_convergence_is_an_error() {
    let mesh = icosphere(4, 1.0);
    let a = mcf_matrix(&mesh, ten_h_squared(&mesh));
    let b = coordinates(&mesh);
    let mut x = b.clone();
    let err = BiCgStabSolver::with_options(BiCgStabOptions {
        max_iterations: 2,
        ..Default::default()
    })
    .solve(a.view(), &mut x)
    .unwrap_err();
    match err {
        SolveError::NotConverged {
            iterations,
            residual,
        } => {
            assert_eq!(iterations, 2);
            assert!(residual > 1e-10 && residual.is_finite(), "{residual}");
        }
        other => panic!("unexpected error {other:?}"),
    }
    assert_eq!(x, b, "the right-hand side is kept on error");

    // [[1, 1], [1, 1]] x = (1, 0) has no solution.
    let singular = CsrMatrix::try_new(2, 2, vec![0, 2, 4], vec![0, 1, 0, 1], vec![1.0; 4]).unwrap();
    for preconditioner in PRECONDITIONERS {
        let mut x = vec![vec![1.0, 0.0]];
        let result = BiCgStabSolver::with_options(BiCgStabOptions {
            preconditioner,
            ..Default::default()
        })
        .solve(singular.view(), &mut x);
        assert!(
            matches!(result, Err(SolveError::NotConverged { .. })),
            "{preconditioner:?}: {result:?}"
        );
        assert_eq!(x, vec![vec![1.0, 0.0]]);
    }
}

/// A zero right-hand side gives zero, a small nonsymmetric system its exact solution.
#[test]
fn trivial_and_small_systems() {
    // [[4, 1, 0], [2, 5, 1], [0, 3, 6]] x = (5, 8, 9) → x = (1, 1, 1).
    let a = CsrMatrix::try_new(
        3,
        3,
        vec![0, 2, 5, 7],
        vec![0, 1, 0, 1, 2, 1, 2],
        vec![4.0, 1.0, 2.0, 5.0, 1.0, 3.0, 6.0],
    )
    .unwrap();
    let mut solver = BiCgStabSolver::new();
    let mut x = vec![vec![5.0, 8.0, 9.0], vec![0.0; 3]];
    let stats = solver.solve(a.view(), &mut x).unwrap();
    assert!(stats.residual <= 1e-10);
    assert!(x[0].iter().all(|v| (v - 1.0).abs() < 1e-10), "{x:?}");
    assert_eq!(x[1], vec![0.0; 3]);
}

/// Bit-identical solutions with 1 and 4 rayon threads.
#[test]
fn deterministic_across_thread_counts() {
    let mesh = icosphere(5, 1.0);
    let a = mcf_matrix(&mesh, ten_h_squared(&mesh));
    for preconditioner in [Preconditioner::Ilu(1), Preconditioner::Jacobi] {
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| {
                    let mut solver = BiCgStabSolver::with_options(BiCgStabOptions {
                        preconditioner,
                        ..Default::default()
                    });
                    let mut x = coordinates(&mesh);
                    let first = solver.solve(a.view(), &mut x).unwrap();
                    // A warm-started second solve, as in a flow.
                    let second = solver.solve(a.view(), &mut x.clone()).unwrap();
                    let bits: Vec<Vec<u64>> = x
                        .iter()
                        .map(|col| col.iter().map(|v| v.to_bits()).collect())
                        .collect();
                    (bits, first.iterations, first.residual.to_bits(), second)
                })
        };
        let one = run(1);
        let four = run(4);
        assert!(one.1 > 0);
        assert_eq!(one.0, four.0, "{preconditioner:?}: solutions differ");
        assert_eq!((one.1, one.2), (four.1, four.2));
        assert_eq!(one.3, four.3);
    }
}

/// Timings on regular icospheres (run with `--ignored --nocapture`): LU (first solve with the
/// symbolic analysis, then a refactorization) against BiCGStab (cold, then warm-started on the
/// next step's right-hand side), three right-hand sides.
#[test]
#[ignore]
fn timings() {
    let levels: Vec<u32> = std::env::var("SOLVER_LEVELS")
        .map(|s| s.split(',').map(|l| l.parse().unwrap()).collect())
        .unwrap_or(vec![5, 6, 7]);
    for level in levels {
        let mesh = icosphere(level, 1.0);
        let n = mesh.vertex_count();
        for (name, tau) in [("1e-3", 1e-3), ("10h²", ten_h_squared(&mesh))] {
            let a = mcf_matrix(&mesh, tau);
            let b = coordinates(&mesh);
            let mut lu = LuSolver::new();
            let mut x = b.clone();
            let t = Instant::now();
            lu.solve(a.view(), &mut x).unwrap();
            let lu_first = t.elapsed().as_secs_f64() * 1e3;
            let mut x2 = x.clone();
            let t = Instant::now();
            lu.solve(a.view(), &mut x2).unwrap();
            let lu_again = t.elapsed().as_secs_f64() * 1e3;
            println!(
                "level {level} n {n} nnz/row {:.1} tau {name}: LU {lu_first:.0} ms first, {lu_again:.0} ms refactor+solve",
                a.view().nnz() as f64 / n as f64
            );
            for preconditioner in [
                Preconditioner::Jacobi,
                Preconditioner::Ilu(0),
                Preconditioner::Ilu(1),
                Preconditioner::Ilu(2),
            ] {
                let mut solver = BiCgStabSolver::with_options(BiCgStabOptions {
                    preconditioner,
                    ..Default::default()
                });
                let mut y = b.clone();
                let t = Instant::now();
                let cold = solver.solve(a.view(), &mut y).unwrap();
                let cold_ms = t.elapsed().as_secs_f64() * 1e3;
                let worst = y
                    .iter()
                    .zip(&x)
                    .map(|(p, q)| relative_difference(p, q))
                    .fold(0.0, f64::max);
                let mut y2 = y.clone();
                let t = Instant::now();
                let warm = solver.solve(a.view(), &mut y2).unwrap();
                let warm_ms = t.elapsed().as_secs_f64() * 1e3;
                println!(
                    "    {preconditioner:?}: cold {} it {cold_ms:.0} ms, warm (next step) {} it {warm_ms:.0} ms, vs LU {worst:.1e}",
                    cold.iterations, warm.iterations
                );
            }
        }
    }
}
