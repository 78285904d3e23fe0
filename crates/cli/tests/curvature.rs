//! `quadfit curvature` end to end.

mod common;

use common::*;
use quadfit_mesh::io::{read_path, write_path, VertexAttributes};
use quadfit_mesh::shapes::icosphere;

/// An icosphere of radius 2 written to a temporary directory.
fn sphere_file(dir: &std::path::Path) -> (std::path::PathBuf, quadfit_mesh::TriMesh) {
    let mesh = icosphere(4, 2.0);
    let path = dir.join("sphere.obj");
    write_path(&path, &mesh, &VertexAttributes::new()).unwrap();
    (path, mesh)
}

fn check_sphere_csv(scheme: &str) {
    let dir = tempfile::tempdir().unwrap();
    let (input, mesh) = sphere_file(dir.path());
    let out_path = dir.path().join("k.csv");
    let out = quadfit(&[
        "curvature",
        s(&input),
        "-o",
        s(&out_path),
        "--scheme",
        scheme,
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    assert!(text.contains(&format!("scheme: {scheme}")), "{text}");
    assert_eq!(summary_number(&text, "vertices"), mesh.vertex_count());
    assert_eq!(summary_number(&text, "boundary vertices"), 0);
    assert_eq!(summary_number(&text, "unfittable"), 0);
    assert!(!text.contains("NaN"), "{text}");
    let (header, rows) = read_csv(&out_path);
    assert_eq!(header, "H,K,k1,k2,nx,ny,nz");
    assert_eq!(rows.len(), mesh.vertex_count());
    // The cubic 2-ring fit has a larger error constant than the one-ring quadratic on an
    // icosphere, where every quadratic fit is already second order (2.0e-3 measured here).
    let tol = if scheme == "cubic" { 5e-3 } else { 1e-3 };
    for (i, r) in rows.iter().enumerate() {
        assert!(r.iter().all(|x| x.is_finite()), "row {i}: {r:?}");
        assert!((r[0] + 0.5).abs() < tol, "H[{i}] = {}", r[0]);
        assert!((r[1] - 0.25).abs() < tol, "K[{i}] = {}", r[1]);
        assert!(r[2] >= r[3]);
        let p = mesh.position(i);
        let dot = p[0] * r[4] + p[1] * r[5] + p[2] * r[6];
        assert!(dot > 0.0, "normal {i} points inward");
        assert!(((r[4] * r[4] + r[5] * r[5] + r[6] * r[6]).sqrt() - 1.0).abs() < 1e-9);
    }
}

#[test]
fn icosphere_csv_adaptive() {
    check_sphere_csv("adaptive");
}

#[test]
fn icosphere_csv_paper() {
    check_sphere_csv("paper");
}

#[test]
fn icosphere_csv_cubic() {
    check_sphere_csv("cubic");
}

#[test]
fn icosphere_csv_corrected() {
    check_sphere_csv("corrected");
}

/// The summary of `quadfit curvature --scheme SCHEME` on the icosphere fixture, and its vertex
/// count.
fn sphere_summary(scheme: &str) -> (String, usize) {
    let dir = tempfile::tempdir().unwrap();
    let (input, mesh) = sphere_file(dir.path());
    let out_path = dir.path().join("k.csv");
    let args = [
        "curvature",
        s(&input),
        "-o",
        s(&out_path),
        "--scheme",
        scheme,
    ];
    let out = quadfit(&args);
    assert!(out.status.success(), "{}", stderr(&out));
    (stdout(&out), mesh.vertex_count())
}

/// The cubic scheme's summary counts cubic fits, 3-ring growth and quadratic fallbacks; on a
/// closed valence-6/5 icosphere every vertex gets the cubic 2-ring fit.
#[test]
fn cubic_summary_counts_the_fits() {
    let (text, n) = sphere_summary("cubic");
    assert_eq!(summary_number(&text, "cubic fits"), n);
    assert_eq!(summary_number(&text, "  grown to the 3-ring"), 0, "{text}");
    assert_eq!(summary_number(&text, "quadratic fallback"), 0, "{text}");
    assert!(!text.contains("one-ring fits"), "{text}");
    assert!(!text.contains("corrected"), "{text}");
}

/// The corrected scheme's summary also says how many vertices got the corrected one-ring
/// quadratic part: all of a closed icosphere's (valence 5 and 6, well-conditioned rings).
#[test]
fn corrected_summary_counts_the_corrected_fits() {
    let (text, n) = sphere_summary("corrected");
    assert_eq!(summary_number(&text, "cubic fits"), n);
    assert_eq!(
        summary_number(&text, "  one-ring quadratic part corrected"),
        n,
        "{text}"
    );
    assert!(text.contains("(plain cubic: 0)"), "{text}");
}

#[test]
fn icosphere_ply() {
    let dir = tempfile::tempdir().unwrap();
    let (input, mesh) = sphere_file(dir.path());
    let out_path = dir.path().join("k.ply");
    let out = quadfit(&["curvature", s(&input), "-o", s(&out_path)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let bytes = std::fs::read(&out_path).unwrap();
    let end = bytes
        .windows(10)
        .position(|w| w == b"end_header")
        .expect("PLY header");
    let header = String::from_utf8_lossy(&bytes[..end]);
    assert!(
        header.contains("format binary_little_endian 1.0"),
        "{header}"
    );
    for p in ["H", "K", "k1", "k2", "nx", "ny", "nz"] {
        assert!(
            header.contains(&format!("property double {p}\n")),
            "{header}"
        );
    }
    let read = read_path(&out_path).unwrap();
    assert_eq!(read.mesh.vertex_count(), mesh.vertex_count());
    assert_eq!(read.mesh.faces(), mesh.faces());
    // The same numbers as the CSV output, bit for bit.
    let csv = dir.path().join("k.csv");
    assert!(quadfit(&["curvature", s(&input), "-o", s(&csv)])
        .status
        .success());
    let (_, rows) = read_csv(&csv);
    let data_start = end + "end_header\n".len();
    let stride = 10 * 8; // x y z H K k1 k2 nx ny nz, doubles
    assert_eq!(rows.len(), mesh.vertex_count());
    for (i, row) in rows.iter().enumerate() {
        for (k, value) in row.iter().enumerate() {
            let at = data_start + i * stride + (3 + k) * 8;
            let ply = f64::from_le_bytes(bytes[at..at + 8].try_into().unwrap());
            assert_eq!(ply.to_bits(), value.to_bits(), "vertex {i}, column {k}");
        }
    }
}

#[test]
fn explicit_format_overrides_extension() {
    let dir = tempfile::tempdir().unwrap();
    let (input, mesh) = sphere_file(dir.path());
    let out_path = dir.path().join("values.txt");
    let out = quadfit(&[
        "curvature",
        s(&input),
        "-o",
        s(&out_path),
        "--format",
        "csv",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let (header, rows) = read_csv(&out_path);
    assert_eq!(header, "H,K,k1,k2,nx,ny,nz");
    assert_eq!(rows.len(), mesh.vertex_count());
}

#[test]
fn suzanne_needs_repair_then_works() {
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("suzanne.csv");
    let input = data("suzanne.obj");
    // The fixture has a non-manifold edge: refused without --repair, with a hint.
    let out = quadfit(&["curvature", s(&input), "-o", s(&out_path)]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("non-manifold edge") && err.contains("--repair"),
        "{err}"
    );
    assert!(!out_path.exists());
    for scheme in ["adaptive", "paper", "cubic", "corrected"] {
        let out = quadfit(&[
            "curvature",
            s(&input),
            "-o",
            s(&out_path),
            "--repair",
            "--scheme",
            scheme,
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        let text = stdout(&out);
        assert!(summary_number(&text, "boundary vertices") > 0, "{text}");
        assert!(
            text.contains("repair: 1 duplicated faces dropped"),
            "{text}"
        );
        assert!(!text.contains("NaN"), "{text}");
        let (_, rows) = read_csv(&out_path);
        assert_eq!(rows.len(), 507);
        assert!(rows.iter().flatten().all(|x| x.is_finite()));
    }
}

#[test]
fn open_mesh_reports_boundary() {
    // A manifold open mesh: a hemisphere-like cap cut from the icosphere.
    let sphere = icosphere(3, 1.0);
    let faces: Vec<[u32; 3]> = sphere
        .faces()
        .iter()
        .copied()
        .filter(|f| f.iter().all(|&v| sphere.position(v as usize)[2] > -0.2))
        .collect();
    let mesh = quadfit_mesh::TriMesh::new(sphere.positions().to_vec(), faces).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("cap.ply");
    write_path(&input, &mesh, &VertexAttributes::new()).unwrap();
    let out_path = dir.path().join("cap.csv");
    let out = quadfit(&["curvature", s(&input), "-o", s(&out_path)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    assert!(summary_number(&text, "boundary vertices") > 0, "{text}");
    // The vertices below the cut belong to no face: isolated, zeros, listed.
    assert!(summary_number(&text, "isolated") > 0, "{text}");
    let (_, rows) = read_csv(&out_path);
    assert_eq!(rows.len(), mesh.vertex_count());
    assert!(rows.iter().flatten().all(|x| x.is_finite()));
}

#[test]
fn refuses_to_overwrite_input() {
    let dir = tempfile::tempdir().unwrap();
    let (input, _) = sphere_file(dir.path());
    let before = std::fs::read(&input).unwrap();
    let same = dir.path().join(".").join("sphere.obj");
    for target in [input.clone(), same] {
        let out = quadfit(&["curvature", s(&input), "-o", s(&target), "--format", "csv"]);
        assert_eq!(out.status.code(), Some(2));
        let err = stderr(&out);
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains("refusing to overwrite the input"), "{err}");
    }
    assert_eq!(std::fs::read(&input).unwrap(), before);
}

#[test]
fn non_manifold_input_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("out.ply");
    let input = data("topology/nonmanifold_edge.obj");
    let out = quadfit(&["curvature", s(&input), "-o", s(&out_path)]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.starts_with("error: "), "{err}");
    assert!(err.contains("non-manifold edge"), "{err}");
    assert!(!out_path.exists());
    // No temporary file is left behind either.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    // With --repair it goes through, one row per input vertex.
    let csv = dir.path().join("out.csv");
    let out = quadfit(&["curvature", s(&input), "-o", s(&csv), "--repair"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(read_csv(&csv).1.len(), 6);
}

#[test]
fn mobius_strip_fails_even_with_repair() {
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("out.csv");
    let input = data("topology/mobius.obj");
    for repair in [false, true] {
        let mut args = vec!["curvature", s(&input), "-o", s(&out_path)];
        if repair {
            args.push("--repair");
        }
        let out = quadfit(&args);
        assert_eq!(out.status.code(), Some(2));
        let err = stderr(&out);
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains("not orientable"), "{err}");
        assert!(!out_path.exists());
    }
}

#[test]
fn flipped_face_is_repaired_keeping_vertex_order() {
    let dir = tempfile::tempdir().unwrap();
    let input = data("topology/flipped_face.obj");
    let out_path = dir.path().join("tet.ply");
    let out = quadfit(&["curvature", s(&input), "-o", s(&out_path)]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("rerun with --repair"));
    let out = quadfit(&["curvature", s(&input), "-o", s(&out_path), "--repair"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stdout(&out).contains("1 faces re-oriented"));
    let written = read_path(&out_path).unwrap().mesh;
    let original = read_path(&input).unwrap().mesh;
    assert_eq!(written.positions(), original.positions());
    assert_eq!(written.faces()[3], [1, 2, 3]);
    // Closed and outward now: positive volume.
    assert!(written.signed_volume() > 0.0);
}

#[test]
fn unreadable_input_is_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("out.csv");
    let out = quadfit(&[
        "curvature",
        s(&data("bad/nan_coordinate.obj")),
        "-o",
        s(&out_path),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(stderr(&out).lines().count(), 1);
    assert!(!out_path.exists());
}

/// `--weld` fits a seam of duplicated vertices as the interior it is: on a sphere cut into two
/// patches, the welded fit gives every row the uncut sphere's values bit for bit (the welded
/// mesh is the uncut one), a copy its original's row; without it both sides of the seam are
/// boundary vertices.
#[test]
fn welding_fits_a_seam_as_the_uncut_surface() {
    let dir = tempfile::tempdir().unwrap();
    let (sphere, seamed) = seamed_sphere();
    let (whole, cut) = (dir.path().join("whole.obj"), dir.path().join("cut.obj"));
    write_path(&whole, &sphere, &VertexAttributes::new()).unwrap();
    write_path(&cut, &seamed, &VertexAttributes::new()).unwrap();
    let run = |input: &std::path::Path, name: &str, weld: bool| {
        let csv = dir.path().join(name);
        let mut args = vec!["curvature", s(input), "-o", s(&csv)];
        if weld {
            args.push("--weld");
        }
        let out = quadfit(&args);
        assert!(out.status.success(), "{}", stderr(&out));
        (stdout(&out), read_csv(&csv).1)
    };
    let (_, expected) = run(&whole, "whole.csv", false);
    let (text, _) = run(&cut, "cut.csv", false);
    let copies = seamed.vertex_count() - sphere.vertex_count();
    assert!(copies > 0);
    assert_eq!(summary_number(&text, "boundary vertices"), 2 * copies);
    let (text, welded) = run(&cut, "welded.csv", true);
    assert!(
        text.contains(&format!("weld: {copies} vertices welded")),
        "{text}"
    );
    assert_eq!(summary_number(&text, "boundary vertices"), 0);
    assert_eq!(welded.len(), seamed.vertex_count());
    let bits = |r: &[f64; 7]| r.map(f64::to_bits);
    for (v, row) in welded.iter().enumerate() {
        // The copies follow the sphere's vertices; each reports the original at its position.
        let original = (0..sphere.vertex_count())
            .find(|&u| sphere.position(u) == seamed.position(v))
            .unwrap();
        assert_eq!(bits(row), bits(&expected[original]), "row {v}");
    }
}
