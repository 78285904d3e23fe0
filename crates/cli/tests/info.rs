//! `quadfit info` end to end.

mod common;

use common::*;
use quadfit_mesh::io::{write_path, VertexAttributes};
use quadfit_mesh::shapes::torus_grid;

#[test]
fn suzanne_text() {
    let out = quadfit(&["info", s(&data("suzanne.obj"))]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    assert!(text.contains("vertices: 507"), "{text}");
    assert!(text.contains("faces: 968"), "{text}");
    // Head and two separate eyes.
    assert!(text.contains("components: 3"), "{text}");
    assert!(text.contains("468 polygons triangulated"), "{text}");
    assert!(text.contains("vn 507"), "{text}");
    assert!(text.contains("non_manifold_edge: 1"), "{text}");
    assert!(text.contains("duplicate_face: 1"), "{text}");
    assert!(
        text.contains("connectivity: cannot be built as read"),
        "{text}"
    );
    assert!(text.contains("edge length: min"), "{text}");
    assert!(!text.contains("NaN"), "{text}");
}

#[test]
fn suzanne_json() {
    let j = info_json(&data("suzanne.obj"));
    for key in [
        "vertices",
        "faces",
        "components",
        "boundary_loops",
        "euler_characteristic",
        "genus",
        "isolated_vertices",
        "valence_histogram",
        "problems",
        "edge_length",
        "angle_degrees",
        "read_report",
        "connectivity",
    ] {
        assert!(j.get(key).is_some(), "missing key {key}");
    }
    assert_eq!(j["vertices"], 507);
    assert_eq!(j["faces"], 968);
    assert_eq!(j["components"], 3);
    assert_eq!(j["isolated_vertices"], 0);
    // Eyes: one loop each; head: eye sockets (+ the triangle cut off at the non-manifold edge).
    assert!(j["boundary_loops"].as_u64().unwrap() >= 3);
    assert_eq!(j["genus"], 0);
    assert_eq!(j["connectivity"]["built"], false);
    assert_eq!(j["connectivity"]["topology_from"], "repaired");
    assert_eq!(j["read_report"]["polygons_triangulated"], 468);
    let histogram = j["valence_histogram"].as_object().unwrap();
    let total: u64 = histogram.values().map(|v| v.as_u64().unwrap()).sum();
    assert_eq!(total, 507);
    let problems = j["problems"].as_array().unwrap();
    assert_eq!(problems.len(), 4);
    assert!(problems
        .iter()
        .all(|p| p["kind"].is_string() && p["message"].is_string()));
    assert!(problems.iter().any(|p| p["kind"] == "non_manifold_edge"));
    let e = &j["edge_length"];
    assert!(e["min"].as_f64().unwrap() > 0.0);
    assert!(e["min"].as_f64() <= e["mean"].as_f64() && e["mean"].as_f64() <= e["max"].as_f64());
    let a = &j["angle_degrees"];
    assert!((a["mean"].as_f64().unwrap() - 60.0).abs() < 1e-9);
    assert!(a["max"].as_f64().unwrap() < 180.0);
}

#[test]
fn torus_json() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("torus.obj");
    write_path(
        &path,
        &torus_grid(24, 12, 2.0, 0.5),
        &VertexAttributes::new(),
    )
    .unwrap();
    let j = info_json(&path);
    assert_eq!(j["vertices"], 24 * 12);
    assert_eq!(j["genus"], 1);
    assert_eq!(j["boundary_loops"], 0);
    assert_eq!(j["euler_characteristic"], 0);
    assert_eq!(j["components"], 1);
    assert_eq!(j["connectivity"]["built"], true);
    assert_eq!(j["connectivity"]["topology_from"], "mesh");
    let histogram = j["valence_histogram"].as_object().unwrap();
    assert_eq!(histogram.len(), 1);
    assert_eq!(histogram["6"], 24 * 12);
    assert_eq!(j["problems"].as_array().unwrap().len(), 0);
}

#[test]
fn unreadable_files_give_one_error_line() {
    let missing = repo_root().join("tests/data/does-not-exist.obj");
    for path in [
        data("bad/non_numeric.obj"),
        data("bad/truncated_binary.ply"),
        data("bad/empty.obj"),
        data("bad/garbage.bin"),
        data("bad/huge_count.stl"),
        missing,
    ] {
        for json in [false, true] {
            let mut args = vec!["info"];
            if json {
                args.push("--json");
            }
            args.push(s(&path));
            let out = quadfit(&args);
            assert!(!out.status.success(), "{}", path.display());
            assert_eq!(out.status.code(), Some(2));
            let err = stderr(&out);
            assert_eq!(err.lines().count(), 1, "{err}");
            assert!(
                err.starts_with(&format!("error: {}: ", path.display())),
                "{err}"
            );
            assert!(out.stdout.is_empty());
        }
    }
}

#[test]
fn non_manifold_edge_is_reported() {
    let path = data("topology/nonmanifold_edge.obj");
    let out = quadfit(&["info", s(&path)]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stdout(&out).contains("non_manifold_edge: 1"));
    let j = info_json(&path);
    let problems = j["problems"].as_array().unwrap();
    assert!(problems.iter().any(|p| p["kind"] == "non_manifold_edge"));
    assert_eq!(j["connectivity"]["built"], false);
    assert_eq!(j["vertices"], 6);
}

#[test]
fn mobius_strip_is_reported_without_topology() {
    let path = data("topology/mobius.obj");
    let out = quadfit(&["info", s(&path)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    assert!(text.contains("non_orientable: 1"), "{text}");
    assert!(text.contains("connectivity: could not be built"), "{text}");
    let j = info_json(&path);
    assert!(!j["problems"].as_array().unwrap().is_empty());
    assert_eq!(j["problems"][0]["kind"], "non_orientable");
    assert!(j["genus"].is_null());
    assert!(j["boundary_loops"].is_null());
    assert_eq!(j["connectivity"]["topology_from"], "none");
    // What the raw arrays give: V − E + F = 16 − 32 + 16 = 0, one component, one boundary.
    assert_eq!(j["euler_characteristic"], 0);
    assert_eq!(j["components"], 1);
    assert_eq!(j["boundary_edges"], 16);
}

#[test]
fn inconsistent_orientation_uses_reoriented_copy() {
    let j = info_json(&data("topology/flipped_face.obj"));
    assert_eq!(j["connectivity"]["built"], false);
    assert_eq!(j["connectivity"]["repairs"]["flipped_faces"], 1);
    assert_eq!(j["genus"], 0);
    assert_eq!(j["boundary_loops"], 0);
    assert_eq!(j["euler_characteristic"], 2);
}

/// A seam of duplicated vertices is listed with the option that welds it.
#[test]
fn a_seam_of_coincident_vertices_is_listed_with_weld() {
    let dir = tempfile::tempdir().unwrap();
    let (sphere, seamed) = seamed_sphere();
    let path = dir.path().join("cut.obj");
    write_path(&path, &seamed, &VertexAttributes::new()).unwrap();
    let out = quadfit(&["info", s(&path)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    let copies = seamed.vertex_count() - sphere.vertex_count();
    assert!(
        text.contains(&format!(
            "coincident_vertex: {copies} (`curvature --weld` and `fair --weld` weld them)"
        )),
        "{text}"
    );
}
