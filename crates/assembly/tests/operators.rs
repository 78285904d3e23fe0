//! Global operators: consistency with the stencils, determinism, refresh, interop, Matrix Market.

use quadfit_assembly::{CsrMatrix, CsrView, Operators};
use quadfit_mesh::shapes::{
    icosphere, jitter, torus_grid, valence_irregular, IrregularOptions, Torus,
};
use quadfit_mesh::{Connectivity, TriMesh};
use quadfit_stencil::FitOptions;

fn irregular_torus() -> TriMesh {
    let t = Torus {
        major: 1.0,
        minor: 0.4,
    };
    valence_irregular(
        &torus_grid(48, 24, 1.0, 0.4),
        &t,
        11,
        &IrregularOptions::default(),
    )
}

fn coordinates(mesh: &TriMesh, c: usize) -> Vec<f64> {
    mesh.positions().iter().map(|p| p[c]).collect()
}

fn assemble(mesh: &TriMesh, opts: &FitOptions) -> Operators {
    Operators::assemble(mesh, &Connectivity::build(mesh).unwrap(), opts)
}

/// `Δ X = 2 H n` and `□ X = 2 K n` with H, K, n of the stencil crate; Δ 1 = □ 1 = 0.
#[test]
fn laplace_and_gh_of_positions_are_curvature_normals() {
    let mesh = irregular_torus();
    let ops = assemble(&mesh, &FitOptions::default());
    let lx: Vec<Vec<f64>> = (0..3)
        .map(|c| ops.laplace().mul_vec(&coordinates(&mesh, c)))
        .collect();
    let gx: Vec<Vec<f64>> = (0..3)
        .map(|c| ops.gh().mul_vec(&coordinates(&mesh, c)))
        .collect();
    for (i, v) in ops.stencils().vertices().iter().enumerate() {
        for c in 0..3 {
            let expected_l = 2.0 * v.mean_curvature * v.normal[c];
            let expected_g = 2.0 * v.gaussian_curvature * v.normal[c];
            assert!(
                (lx[c][i] - expected_l).abs() <= 1e-9 * (1.0 + expected_l.abs()),
                "Δx at {i}"
            );
            assert!(
                (gx[c][i] - expected_g).abs() <= 1e-8 * (1.0 + expected_g.abs()),
                "□x at {i}"
            );
        }
    }
    let ones = vec![1.0; mesh.vertex_count()];
    for m in [ops.laplace(), ops.gh()] {
        let y = m.mul_vec(&ones);
        for (i, yi) in y.iter().enumerate() {
            let scale: f64 = m.row(i).1.iter().map(|w| w.abs()).sum();
            assert!(yi.abs() <= 1e-12 * scale, "row {i} of {:?}", yi);
        }
    }
}

/// ∇ of the coordinate functions is the tangent projector `I − n nᵀ`, row by row of the
/// stacked `3N×N` matrix.
#[test]
fn stacked_gradient_of_coordinates_is_the_tangent_projector() {
    let mesh = jitter(
        &icosphere(3, 1.0),
        &quadfit_mesh::shapes::Sphere {
            center: [0.0; 3],
            radius: 1.0,
        },
        0.3,
        5,
    );
    let ops = assemble(&mesh, &FitOptions::default());
    let g = ops.grad_stacked().unwrap();
    let n = mesh.vertex_count();
    assert_eq!((g.view().nrows(), g.view().ncols()), (3 * n, n));
    for col in 0..3 {
        let y = g.view().mul_vec(&coordinates(&mesh, col));
        for (i, v) in ops.stencils().vertices().iter().enumerate() {
            for row in 0..3 {
                let expected = if row == col { 1.0 } else { 0.0 } - v.normal[row] * v.normal[col];
                assert!((y[row * n + i] - expected).abs() < 1e-9);
            }
        }
    }
    assert_eq!(
        ops.grad(1).unwrap().values(),
        &g.view().values()[g.view().nnz() / 3..2 * g.view().nnz() / 3]
    );
}

fn bits(m: CsrView) -> (Vec<usize>, Vec<usize>, Vec<u64>) {
    (
        m.row_ptr().to_vec(),
        m.col_idx().to_vec(),
        m.values().iter().map(|v| v.to_bits()).collect(),
    )
}

fn with_threads<T: Send>(n: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn matrices_are_bit_identical_for_one_and_four_threads() {
    let mesh = irregular_torus();
    let a = with_threads(1, || assemble(&mesh, &FitOptions::default()));
    let b = with_threads(4, || assemble(&mesh, &FitOptions::default()));
    assert_eq!(bits(a.laplace()), bits(b.laplace()));
    assert_eq!(bits(a.gh()), bits(b.gh()));
    for c in 0..3 {
        assert_eq!(bits(a.grad(c).unwrap()), bits(b.grad(c).unwrap()));
        assert_eq!(bits(a.diamond(c).unwrap()), bits(b.diamond(c).unwrap()));
    }
    let x = coordinates(&mesh, 0);
    let ya = with_threads(1, || a.laplace().mul_vec(&x));
    let yb = with_threads(4, || a.laplace().mul_vec(&x));
    assert_eq!(
        ya.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        yb.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
}

#[test]
fn refresh_equals_fresh_assembly() {
    let mesh = irregular_torus();
    let conn = Connectivity::build(&mesh).unwrap();
    let mut moved = mesh.clone();
    moved
        .set_positions(
            mesh.positions()
                .iter()
                .map(|p| [p[0] * 1.2, p[1], p[2] * 0.8 + 0.1 * p[0]])
                .collect(),
        )
        .unwrap();
    let mut ops = Operators::assemble(&mesh, &conn, &FitOptions::paper());
    let pattern = (
        ops.laplace().row_ptr().to_vec(),
        ops.laplace().col_idx().to_vec(),
    );
    let values_ptr = ops.laplace().values().as_ptr();
    ops.refresh(&moved, &conn).unwrap();
    let fresh = Operators::assemble(&moved, &conn, &FitOptions::paper());
    assert_eq!(bits(ops.laplace()), bits(fresh.laplace()));
    assert_eq!(bits(ops.gh()), bits(fresh.gh()));
    assert_eq!(bits(ops.grad(2).unwrap()), bits(fresh.grad(2).unwrap()));
    assert_eq!(
        bits(ops.diamond(0).unwrap()),
        bits(fresh.diamond(0).unwrap())
    );
    assert_eq!(
        (
            ops.laplace().row_ptr().to_vec(),
            ops.laplace().col_idx().to_vec()
        ),
        pattern
    );
    assert_eq!(
        ops.laplace().values().as_ptr(),
        values_ptr,
        "refresh reuses the value storage"
    );
}

#[test]
fn matrix_market_round_trip_is_exact() {
    let mesh = irregular_torus();
    let ops = assemble(&mesh, &FitOptions::default());
    let dir = std::env::temp_dir().join(format!("quadfit-mm-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (name, m) in [
        ("laplace", ops.laplace().to_owned()),
        ("grad", ops.grad_stacked().unwrap()),
    ] {
        let path = dir.join(format!("{name}.mtx"));
        m.view().write_matrix_market(&path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.starts_with("%%MatrixMarket matrix coordinate real general"));
        let back = CsrMatrix::read_matrix_market(&path).unwrap();
        assert_eq!(bits(back.view()), bits(m.view()), "{name}");
    }
    std::fs::write(
        dir.join("bad.mtx"),
        "%%MatrixMarket matrix coordinate real general\n2 2 1\n3 1 1.0\n",
    )
    .unwrap();
    assert!(CsrMatrix::read_matrix_market(dir.join("bad.mtx")).is_err());
    assert!(CsrMatrix::read_matrix_market(dir.join("missing.mtx")).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn conversions_agree_entry_for_entry() {
    let mesh = icosphere(2, 1.0);
    let ops = assemble(&mesh, &FitOptions::default());
    let l = ops.laplace();
    // faer: a view of the same memory.
    let f = l.as_faer();
    assert_eq!(f.symbolic().row_ptr(), l.row_ptr());
    assert_eq!(f.symbolic().col_idx(), l.col_idx());
    assert_eq!(f.val().as_ptr(), l.values().as_ptr());
    #[cfg(feature = "sprs")]
    {
        // sprs: a view of the same memory, and back.
        let s = l.as_sprs();
        for i in 0..l.nrows() {
            let (cols, vals) = l.row(i);
            for (&j, &v) in cols.iter().zip(vals) {
                assert_eq!(s.get(i, j).copied(), Some(v));
            }
        }
        assert_eq!(CsrMatrix::from_sprs(&s.to_owned()).unwrap(), l.to_owned());
        let csc = s.to_owned().to_csc();
        assert_eq!(CsrMatrix::from_sprs(&csc).unwrap(), l.to_owned());
    }
    #[cfg(feature = "nalgebra-sparse")]
    {
        // nalgebra-sparse: a copy with the same triplets.
        let nl = l.to_nalgebra();
        assert_eq!(nl.nnz(), l.nnz());
        for (i, j, &v) in nl.triplet_iter() {
            assert_eq!(l.get(i, j), v);
        }
    }
}

/// `assemble_scalar` gives the same Δ and □ as `assemble`, and no vector operators.
#[test]
fn scalar_assembly_matches_full_assembly() {
    let mesh = irregular_torus();
    let full = assemble(&mesh, &FitOptions::default());
    let scalar = Operators::assemble_scalar(
        &mesh,
        &Connectivity::build(&mesh).unwrap(),
        &FitOptions::default(),
    );
    assert_eq!(bits(full.laplace()), bits(scalar.laplace()));
    assert_eq!(bits(full.gh()), bits(scalar.gh()));
    assert!(scalar.grad(0).is_none() && scalar.diamond_stacked().is_none());
    assert!(full.has_vector_operators() && !scalar.has_vector_operators());
}
