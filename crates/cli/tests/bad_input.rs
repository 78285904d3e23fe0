//! The bad-input catalogue: every command that writes a file (`curvature`, `assemble`, `fair`)
//! on every kind of broken input exits with status 2, prints one line `error: PATH: …` naming
//! the problem and where it is, and leaves a previous output file untouched (no temporary file
//! left behind either). The inputs that are valid but odd (coincident or isolated vertices,
//! zero-area faces, a single triangle) work, with the documented fallback values, and a valid
//! file of one million faces works within a memory bound.

mod common;

use common::*;
use std::path::{Path, PathBuf};

const PREVIOUS: &str = "previous output\n";

/// Writes an OBJ file of `v` and `f` (0-based) into `dir`.
fn obj(dir: &Path, name: &str, v: &[[f64; 3]], f: &[[u32; 3]]) -> PathBuf {
    let mut text = String::new();
    for p in v {
        text += &format!("v {} {} {}\n", p[0], p[1], p[2]);
    }
    for t in f {
        text += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

const TET_V: [[f64; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
];
const TET_F: [[u32; 3]; 4] = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];

/// The failing cases: file and a fragment the error line must contain (what and where).
fn failing_cases(dir: &Path) -> Vec<(PathBuf, &'static str)> {
    let bad = |name: &str| {
        let to = dir.join(name);
        std::fs::copy(data(&format!("bad/{name}")), &to).unwrap();
        to
    };
    let garbage = std::fs::read(data("bad/garbage.bin")).unwrap();
    let mut two_tets_v = TET_V.to_vec();
    two_tets_v.extend([[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]]);
    let mut two_tets_f = TET_F.to_vec();
    two_tets_f.extend([[0, 5, 4], [0, 4, 6], [0, 6, 5], [4, 5, 6]]);
    let mut duplicated = TET_F.to_vec();
    duplicated.push(TET_F[3]);
    let mut mixed = TET_F.to_vec();
    mixed[1] = [0, 3, 1];
    let ply_2_32 = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n\
        property float y\nproperty float z\nelement face 1\n\
        property list uchar uint vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n\
        3 0 1 4294967296\n";
    vec![
        (bad("empty.obj"), "empty"),
        (bad("garbage.bin"), "unknown mesh format"),
        (write(dir, "garbage.ply", &garbage), "line 1"),
        (write(dir, "garbage.stl", &garbage), "byte offset"),
        (write(dir, "garbage.obj", &garbage), "line 1"),
        (write(dir, "garbage.off", &garbage), "line 1"),
        (bad("truncated_binary.ply"), "byte offset"),
        (bad("truncated_binary.stl"), "byte offset 184"),
        (bad("huge_count.ply"), "declares 4000000000"),
        (bad("huge_count.stl"), "declares 1000000000"),
        (bad("wrong_counts.off"), "line 10"),
        (bad("unterminated_header.ply"), "end_header"),
        (write(dir, "index_2_32.ply", ply_2_32), "vertex 4294967296"),
        (
            write(
                dir,
                "index_2_32.obj",
                b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4294967297\n",
            ),
            "line 4",
        ),
        (bad("negative_index.ply"), "vertex -2"),
        (bad("nan_coordinate.obj"), "line 2"),
        (
            write(dir, "inf.obj", b"v 0 0 0\nv 1 0 0\nv inf 1 0\nf 1 2 3\n"),
            "line 3",
        ),
        (
            write(
                dir,
                "nonmanifold_edge.obj",
                &std::fs::read(data("topology/nonmanifold_edge.obj")).unwrap(),
            ),
            "non-manifold edge (0, 1)",
        ),
        (
            obj(dir, "nonmanifold_vertex.obj", &two_tets_v, &two_tets_f),
            "non-manifold vertex 0",
        ),
        (
            write(
                dir,
                "mobius.obj",
                &std::fs::read(data("topology/mobius.obj")).unwrap(),
            ),
            "not orientable",
        ),
        (
            obj(dir, "mixed_orientation.obj", &TET_V, &mixed),
            "inconsistent orientation",
        ),
        (
            obj(dir, "duplicated_face.obj", &TET_V, &duplicated),
            "duplicated faces",
        ),
    ]
}

/// Runs `command` on `input` with a pre-existing output file; checks the failure contract.
fn check_failure(command: &str, input: &Path, fragment: &str, out_dir: &Path) {
    let ext = match command {
        "curvature" => "csv",
        "assemble" => "mtx",
        _ => "ply",
    };
    let output = out_dir.join(format!("out.{ext}"));
    std::fs::write(&output, PREVIOUS).unwrap();
    let mut args = vec![command, s(input), "-o", s(&output)];
    match command {
        "assemble" => args.extend(["--op", "laplace"]),
        "fair" => args.extend(["--flow", "willmore", "--dt", "1e-3", "--steps", "2"]),
        _ => {}
    }
    let out = quadfit(&args);
    let err = stderr(&out);
    let name = input.file_name().unwrap().to_string_lossy();
    assert_eq!(out.status.code(), Some(2), "{command} {name}: {err}");
    assert_eq!(err.lines().count(), 1, "{command} {name}: {err}");
    assert!(
        err.starts_with(&format!("error: {}: ", input.display())),
        "{command} {name}: {err}"
    );
    assert!(
        err.contains(fragment),
        "{command} {name}: `{fragment}` not in {err}"
    );
    assert_eq!(
        std::fs::read_to_string(&output).unwrap(),
        PREVIOUS,
        "{command} {name}: the previous output was touched"
    );
    let entries: Vec<_> = std::fs::read_dir(out_dir).unwrap().collect();
    assert_eq!(entries.len(), 1, "{command} {name}: files left behind");
}

#[test]
fn every_broken_input_fails_with_one_line_and_writes_nothing() {
    let inputs = tempfile::tempdir().unwrap();
    let cases = failing_cases(inputs.path());
    assert!(cases.len() >= 20);
    for command in ["curvature", "assemble", "fair"] {
        for (input, fragment) in &cases {
            let out_dir = tempfile::tempdir().unwrap();
            check_failure(command, input, fragment, out_dir.path());
        }
    }
}

/// `fair` refuses a mesh without faces (a point cloud, or one whose faces all collapse under
/// `--weld`) with the failure contract, where `curvature` writes zeros for it.
#[test]
fn fair_refuses_a_mesh_without_faces() {
    let inputs = tempfile::tempdir().unwrap();
    let points = obj(
        inputs.path(),
        "points.obj",
        &[[0.0; 3], [1.0, 0.0, 0.0]],
        &[],
    );
    let out_dir = tempfile::tempdir().unwrap();
    check_failure("fair", &points, "the mesh has no faces", out_dir.path());
    let collapsing = obj(
        inputs.path(),
        "collapsing.obj",
        &[[0.0; 3], [0.0; 3], [0.0; 3], [1.0, 0.0, 0.0]],
        &[[0, 1, 2], [0, 1, 3]],
    );
    let out = inputs.path().join("faired.ply");
    let o = quadfit(&[
        "fair",
        s(&collapsing),
        "-o",
        s(&out),
        "--weld",
        "--flow",
        "mcf",
        "--dt",
        "1e-3",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("the mesh has no faces"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists());
}

/// A manifold open patch with a zero-area (collinear) face: vertex 2 lies on edge 0–1.
fn zero_area_patch(dir: &Path) -> PathBuf {
    let v = [
        [0.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.1],
        [1.0, -1.0, 0.1],
    ];
    let f = [[0, 1, 3], [1, 0, 2], [2, 0, 4], [1, 2, 4]];
    obj(dir, "zero_area.obj", &v, &f)
}

/// Odd but valid inputs: `curvature` succeeds with finite values and documented zeros;
/// `fair` refuses zero-area faces (no step could pass its degeneracy check) and writes nothing.
#[test]
fn odd_valid_inputs_work_with_documented_fallbacks() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let coincident = obj(d, "coincident.obj", &[[1.0, 1.0, 1.0]; 4], &TET_F);
    let mut with_isolated = TET_V.to_vec();
    with_isolated.push([5.0, 5.0, 5.0]);
    let isolated = obj(d, "isolated.obj", &with_isolated, &TET_F);
    let one = obj(d, "one_triangle.obj", &TET_V[..3], &[[0, 1, 2]]);
    let zero_area = zero_area_patch(d);

    let csv = d.join("out.csv");
    let run = |input: &Path| {
        let out = quadfit(&["curvature", s(input), "-o", s(&csv)]);
        assert!(out.status.success(), "{}", stderr(&out));
        let (_, rows) = read_csv(&csv);
        assert!(rows.iter().flatten().all(|x| x.is_finite()));
        (stdout(&out), rows)
    };
    let (text, rows) = run(&coincident);
    assert_eq!(summary_number(&text, "unfittable"), 4, "{text}");
    assert!(rows.iter().all(|r| r.iter().all(|&x| x == 0.0)));
    let (text, rows) = run(&isolated);
    assert_eq!(summary_number(&text, "isolated"), 1, "{text}");
    assert_eq!(rows[4], [0.0; 7]);
    let (_, rows) = run(&one);
    for r in &rows {
        assert_eq!((r[0], r[1]), (0.0, 0.0));
        assert!((r[6].abs() - 1.0).abs() < 1e-15, "normal {r:?}");
    }
    let (_, rows) = run(&zero_area);
    assert_eq!(rows.len(), 5);

    for input in [&coincident, &zero_area] {
        let out_dir = tempfile::tempdir().unwrap();
        check_failure(
            "fair",
            input,
            "zero-area faces (first: face ",
            out_dir.path(),
        );
    }
    for input in [&isolated, &one] {
        let ply = d.join("faired.ply");
        let out = quadfit(&[
            "fair",
            s(input),
            "-o",
            s(&ply),
            "--flow",
            "mcf",
            "--dt",
            "1e-3",
            "--steps",
            "3",
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        let mesh = quadfit_mesh::io::read_path(&ply).unwrap().mesh;
        assert!(mesh.positions().iter().flatten().all(|x| x.is_finite()));
    }
}

/// A valid binary PLY of 1 000 000 faces (a 1000 × 500 torus grid): `info` and `curvature` work
/// and stay within 1.5 GB of resident memory.
#[test]
fn a_million_faces_work_within_memory_bounds() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = quadfit_mesh::shapes::torus_grid(1000, 500, 1.0, 0.4);
    assert_eq!(mesh.face_count(), 1_000_000);
    let input = dir.path().join("torus.ply");
    quadfit_mesh::io::write_path(&input, &mesh, &quadfit_mesh::io::VertexAttributes::new())
        .unwrap();
    let csv = dir.path().join("torus.csv");
    for args in [
        vec!["info", s(&input)],
        vec!["curvature", s(&input), "-o", s(&csv)],
    ] {
        let out = quadfit(&args);
        assert!(out.status.success(), "{args:?}: {}", stderr(&out));
    }
    let (_, rows) = read_csv(&csv);
    assert_eq!(rows.len(), 500_000);
    assert!(rows.iter().flatten().all(|x| x.is_finite()));
    if let Some(rss) = max_child_rss_bytes() {
        println!("peak RSS of the children: {rss} bytes");
        assert!(rss < 1_500_000_000, "peak RSS {rss} bytes");
    }
}

/// Peak resident set size of the largest child waited for so far (Linux: `ru_maxrss` in KiB).
#[cfg(target_os = "linux")]
fn max_child_rss_bytes() -> Option<u64> {
    let mut usage = std::mem::MaybeUninit::<libc::rusage>::zeroed();
    // SAFETY: getrusage writes a `rusage` into the pointer it is given.
    let rc = unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, usage.as_mut_ptr()) };
    if rc != 0 {
        return None;
    }
    // SAFETY: getrusage succeeded, so the struct is initialised.
    let usage = unsafe { usage.assume_init() };
    Some(usage.ru_maxrss as u64 * 1024)
}

#[cfg(not(target_os = "linux"))]
fn max_child_rss_bytes() -> Option<u64> {
    None
}
