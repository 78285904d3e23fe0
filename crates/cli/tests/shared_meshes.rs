//! Every model of `<repo>/../shared/data/meshes` goes through `info` and `curvature`.

mod common;

use common::*;
use std::path::PathBuf;

/// The models of `../shared/data/meshes` (see its SOURCES.md).
const SHARED_MESHES: [&str; 8] = [
    "beetle.obj",
    "cow.obj",
    "fandisk.obj",
    "rocker-arm.obj",
    "spot.obj",
    "suzanne.obj",
    "teapot.obj",
    "woody.obj",
];

/// `<repo>/../shared/data/meshes`, or `None` (with a message) when it is absent.
fn shared_meshes_dir() -> Option<PathBuf> {
    let dir = repo_root().join("../shared/data/meshes");
    if dir.is_dir() {
        Some(dir)
    } else {
        println!("skipping: {} not found", dir.display());
        None
    }
}

#[test]
fn shared_meshes_info_and_curvature() {
    let Some(dir) = shared_meshes_dir() else {
        return;
    };
    let names = SHARED_MESHES;
    let out_dir = tempfile::tempdir().unwrap();
    for name in names {
        let path = dir.join(name);
        let text = quadfit(&["info", s(&path)]);
        assert!(text.status.success(), "{name}: {}", stderr(&text));
        assert!(!stdout(&text).contains("NaN"), "{name}");
        let j = info_json(&path);
        assert!(!j["genus"].is_null(), "{name}: no topology");
        match name {
            "rocker-arm.obj" => {
                assert_eq!(j["genus"], 1, "{name}");
                assert_eq!(j["boundary_loops"], 0, "{name}");
            }
            "teapot.obj" | "suzanne.obj" => {
                assert!(j["boundary_loops"].as_u64().unwrap() >= 1, "{name}");
                assert!(j["components"].as_u64().unwrap() > 1, "{name}");
            }
            "spot.obj" | "fandisk.obj" => {
                assert_eq!(j["genus"], 0, "{name}");
                assert_eq!(j["boundary_loops"], 0, "{name}");
                assert_eq!(j["problems"].as_array().unwrap().len(), 0, "{name}");
            }
            _ => {}
        }
        let csv = out_dir.path().join(name.replace(".obj", ".csv"));
        // --repair is needed by the non-manifold ones (beetle, cow, suzanne, teapot) and a
        // no-op on the others.
        let out = quadfit(&["curvature", s(&path), "-o", s(&csv), "--repair"]);
        assert!(out.status.success(), "{name}: {}", stderr(&out));
        assert!(!stdout(&out).contains("NaN"), "{name}");
        let (header, rows) = read_csv(&csv);
        assert_eq!(header, "H,K,k1,k2,nx,ny,nz");
        assert_eq!(
            rows.len(),
            j["vertices"].as_u64().unwrap() as usize,
            "{name}"
        );
        assert!(rows.iter().flatten().all(|x| x.is_finite()), "{name}");
        if j["connectivity"]["built"] == true {
            let ply = out_dir.path().join(name.replace(".obj", ".ply"));
            let out = quadfit(&["curvature", s(&path), "-o", s(&ply), "--scheme", "paper"]);
            assert!(out.status.success(), "{name}: {}", stderr(&out));
        }
    }
}

/// Every model through 20 steps of `fair --repair --adaptive` (C0 where it has boundary),
/// `dt = 1e-5`: mean curvature flow completes on all of them; Willmore flow either completes
/// or stops with a "step N rejected" error (inverted faces or an energy increase that halving τ
/// down to τ/1024 does not cure — on the models with creases, split non-manifold vertices and
/// tiny triangles), and in both cases the output holds a finite mesh (the last good state).
#[test]
fn shared_meshes_fair() {
    let Some(dir) = shared_meshes_dir() else {
        return;
    };
    let out_dir = tempfile::tempdir().unwrap();
    for name in SHARED_MESHES {
        let path = dir.join(name);
        let open = info_json(&path)["boundary_loops"].as_u64().unwrap() > 0;
        for flow in ["mcf", "willmore"] {
            let out_path = out_dir.path().join(format!("{flow}-{name}.ply"));
            let mut args = vec![
                "fair",
                s(&path),
                "-o",
                s(&out_path),
                "--flow",
                flow,
                "--steps",
                "20",
                "--dt",
                "1e-5",
                "--repair",
                "--adaptive",
            ];
            if open {
                args.extend(["--fix-boundary", "c0"]);
            }
            let out = quadfit(&args);
            let err = stderr(&out);
            match (flow, out.status.code()) {
                (_, Some(0)) => {}
                ("willmore", Some(2)) => assert!(err.contains("rejected"), "{name}: {err}"),
                _ => panic!("{name} {flow}: {err}"),
            }
            let mesh = quadfit_mesh::io::read_path(&out_path).unwrap().mesh;
            assert!(
                mesh.positions().iter().flatten().all(|x| x.is_finite()),
                "{name} {flow}"
            );
            println!("{name} {flow}: exit {:?} {}", out.status.code(), err.trim());
        }
    }
}
