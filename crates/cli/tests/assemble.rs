//! `quadfit assemble` end to end, and byte-identical outputs for 1 and 2 threads.

mod common;

use common::*;
use quadfit_assembly::CsrMatrix;
use quadfit_mesh::io::{write_path, VertexAttributes};
use quadfit_mesh::shapes::{torus_grid, valence_irregular, IrregularOptions, Torus};

/// A valence-irregular torus written to `dir`.
fn torus_file(dir: &std::path::Path) -> (std::path::PathBuf, quadfit_mesh::TriMesh) {
    irregular_torus_file(dir, 32, 2)
}

/// A valence-irregular torus from a `2m × m` grid (seed `seed`) written to `dir`.
fn irregular_torus_file(
    dir: &std::path::Path,
    m: usize,
    seed: u64,
) -> (std::path::PathBuf, quadfit_mesh::TriMesh) {
    let t = Torus {
        major: 1.0,
        minor: 0.4,
    };
    let mesh = valence_irregular(
        &torus_grid(m, m / 2, 1.0, 0.4),
        &t,
        seed,
        &IrregularOptions::default(),
    );
    let path = dir.join("torus.ply");
    write_path(&path, &mesh, &VertexAttributes::new()).unwrap();
    (path, mesh)
}

#[test]
fn every_operator_is_written_with_its_shape() {
    let dir = tempfile::tempdir().unwrap();
    let (input, mesh) = torus_file(dir.path());
    let n = mesh.vertex_count();
    for (op, rows) in [
        ("laplace", n),
        ("gh", n),
        ("grad", 3 * n),
        ("diamond", 3 * n),
    ] {
        let out_path = dir.path().join(format!("{op}.mtx"));
        let out = quadfit(&["assemble", s(&input), "--op", op, "-o", s(&out_path)]);
        assert!(out.status.success(), "{op}: {}", stderr(&out));
        let m = CsrMatrix::read_matrix_market(&out_path).unwrap();
        assert_eq!((m.view().nrows(), m.view().ncols()), (rows, n), "{op}");
        if op == "laplace" || op == "cotan" {
            // Δ 1 = 0 and Δ z ≈ 2 H n_z: on a torus the z-coordinate's Laplacian is bounded.
            let y = m.view().mul_vec(&vec![1.0; n]);
            assert!(y.iter().all(|v| v.abs() < 1e-9));
        }
    }
}

#[test]
fn refuses_bad_input_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let (input, _) = torus_file(dir.path());
    let out = quadfit(&["assemble", s(&input), "--op", "laplace", "-o", s(&input)]);
    assert!(!out.status.success());
    let bad = data("topology/nonmanifold_edge.obj");
    let out_path = dir.path().join("x.mtx");
    let out = quadfit(&["assemble", s(&bad), "--op", "laplace", "-o", s(&out_path)]);
    assert!(!out.status.success());
    assert_eq!(stderr(&out).lines().count(), 1, "{}", stderr(&out));
    assert!(stderr(&out).starts_with("error:"));
    assert!(!out_path.exists());
}

/// `quadfit curvature` and `quadfit assemble` give byte-identical files for 1 and 2 threads.
#[test]
fn outputs_do_not_depend_on_the_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    // 8192 vertices: 16 work blocks of the mesh pass, so two threads really split the work.
    let (input, _) = irregular_torus_file(dir.path(), 128, 3);
    let mut files = Vec::new();
    for threads in [1, 2] {
        let mut outputs = Vec::new();
        for op in ["laplace", "gh", "grad", "diamond"] {
            let mtx = dir.path().join(format!("{op}{threads}.mtx"));
            let out =
                quadfit_with_threads(threads, &["assemble", s(&input), "--op", op, "-o", s(&mtx)]);
            assert!(out.status.success(), "{}", stderr(&out));
            outputs.push(mtx);
        }
        let cubic_mtx = dir.path().join(format!("laplace-cubic{threads}.mtx"));
        let out = quadfit_with_threads(
            threads,
            &[
                "assemble",
                s(&input),
                "--op",
                "laplace",
                "--scheme",
                "cubic",
                "-o",
                s(&cubic_mtx),
            ],
        );
        assert!(out.status.success(), "{}", stderr(&out));
        assert!(stdout(&out).contains("scheme cubic"), "{}", stdout(&out));
        outputs.push(cubic_mtx);
        for (scheme, ext) in [
            ("adaptive", "csv"),
            ("paper", "csv"),
            ("adaptive", "ply"),
            ("cubic", "csv"),
        ] {
            let path = dir.path().join(format!("k-{scheme}{threads}.{ext}"));
            let out = quadfit_with_threads(
                threads,
                &["curvature", s(&input), "-o", s(&path), "--scheme", scheme],
            );
            assert!(out.status.success(), "{}", stderr(&out));
            outputs.push(path);
        }
        files.push(
            outputs
                .into_iter()
                .map(|p| std::fs::read(p).unwrap())
                .collect::<Vec<_>>(),
        );
    }
    for (k, (one, two)) in files[0].iter().zip(&files[1]).enumerate() {
        assert_eq!(one, two, "output {k} differs between 1 and 2 threads");
    }
}
