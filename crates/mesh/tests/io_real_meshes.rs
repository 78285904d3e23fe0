//! Real research meshes load: `suzanne.obj` from `tests/data/`, and the other models of
//! `../shared/data/meshes` when that directory is present.

use std::path::PathBuf;

use quadfit_mesh::io::{read_bytes, read_path, write_ply, Format, PlyEncoding, VertexAttributes};

fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn suzanne_mixed_quads_and_triangles() {
    let read = read_path(repo_root().join("tests/data/suzanne.obj")).unwrap();
    // 500 faces: 32 triangles and 468 quads, so 32 + 2 · 468 = 968 triangles.
    assert_eq!(read.mesh.vertex_count(), 507);
    assert_eq!(read.report.polygons_triangulated, 468);
    assert_eq!(read.report.triangles_from_polygons, 936);
    assert_eq!(read.report.dropped_faces, 0);
    assert_eq!(read.mesh.face_count(), 968);
    assert_eq!(read.report.ignored["vn"], 507);
    assert_eq!(read.report.format, Format::Obj);
    // And it survives a trip through binary PLY unchanged.
    let mut ply = Vec::new();
    write_ply(
        &mut ply,
        &read.mesh,
        &VertexAttributes::new(),
        PlyEncoding::BinaryLittleEndian,
    )
    .unwrap();
    assert_eq!(read_bytes(&ply, Format::Ply).unwrap().mesh, read.mesh);
}

#[test]
fn shared_test_meshes_load() {
    let dir = repo_root().join("../shared/data/meshes");
    if !dir.is_dir() {
        println!("skipping: {} not found", dir.display());
        return;
    }
    // (file, vertices, faces in the file) as listed in SOURCES.md; all but suzanne are
    // triangle meshes.
    let expected = [
        ("beetle.obj", 1148, 2053),
        ("cow.obj", 2903, 5804),
        ("fandisk.obj", 6475, 12946),
        ("rocker-arm.obj", 10044, 20088),
        ("spot.obj", 2930, 5856),
        ("suzanne.obj", 507, 500),
        ("teapot.obj", 3644, 6320),
        ("woody.obj", 694, 1267),
    ];
    for (name, vertices, faces) in expected {
        let read = read_path(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        let report = &read.report;
        assert_eq!(read.mesh.vertex_count(), vertices, "{name}");
        let file_faces = read.mesh.face_count() + report.dropped_faces
            - (report.triangles_from_polygons - report.polygons_triangulated);
        assert_eq!(file_faces, faces, "{name}");
        println!(
            "{name}: {} triangles, report {report:?}",
            read.mesh.face_count()
        );
    }
}
