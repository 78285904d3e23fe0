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

/// `Σ_i A_i H_i²` of the mesh at `path` by a fresh fit with `quadfit curvature`'s default scheme
/// (corrected), `A_i` a third of the incident faces' areas: W measured independently of a flow.
fn fresh_willmore(path: &std::path::Path, dir: &std::path::Path) -> f64 {
    let csv = dir.join("fresh-willmore.csv");
    let out = quadfit(&["curvature", s(path), "-o", s(&csv)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let h = log_column(&csv, "H");
    let mesh = quadfit_mesh::io::read_path(path).unwrap().mesh;
    let area = quadfit_flows::observe::barycentric_areas(&mesh);
    area.iter().zip(&h).map(|(a, h)| a * h * h).sum()
}

/// Every model through 20 energy steps of `fair --repair --relative-dt` (no `--adaptive`; C0 on
/// the open ones): mean curvature flow at τ̂ = 1e-5, surface diffusion and Willmore flow at
/// τ̂ = 1e-6. Each run exits 0; its energy column never rises; no face inverts in any step
/// (consecutive frames keep every face's orientation); the smallest angle stays at or above
/// 0.8 of the input's; surface diffusion keeps the volume of the closed ones within 0.5%; the
/// area flows log the max |H| of a fresh fit of their output; Willmore flow lowers W as a fresh
/// corrected fit measures it, not only its own `E_h` (with the adaptive fit, the default until
/// 2026-12-17, rocker-arm's fresh W rose 420 → 1995 in these 20 steps while `E_h` fell: the
/// mesh crumpled, `docs/design.md` 4.1). The
/// 100-step runs at τ̂ ∈ {1e-7, 1e-6, 1e-4} are `bench/flows/shared_meshes.py`.
#[test]
fn shared_meshes_fair() {
    let Some(dir) = shared_meshes_dir() else {
        return;
    };
    let out_dir = tempfile::tempdir().unwrap();
    for name in SHARED_MESHES {
        let path = dir.join(name);
        let open = info_json(&path)["boundary_loops"].as_u64().unwrap() > 0;
        for (flow, dt) in [
            ("mcf", "1e-5"),
            ("surface-diffusion", "1e-6"),
            ("willmore", "1e-6"),
        ] {
            let out_path = out_dir.path().join(format!("{flow}-{name}.ply"));
            let log = out_dir.path().join(format!("{flow}-{name}.csv"));
            let frames = out_dir.path().join(format!("{flow}-{name}-frames"));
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
                dt,
                "--relative-dt",
                "--repair",
                "--log",
                s(&log),
            ];
            args.extend(["--every", "1", "--frames", s(&frames)]);
            if open {
                args.extend(["--fix-boundary", "c0"]);
            }
            let out = quadfit(&args);
            assert_eq!(
                out.status.code(),
                Some(0),
                "{name} {flow}: {}",
                stderr(&out)
            );
            let mesh = quadfit_mesh::io::read_path(&out_path).unwrap().mesh;
            assert!(
                mesh.positions().iter().flatten().all(|x| x.is_finite()),
                "{name} {flow}"
            );
            // No face inverts in any step: consecutive frames keep every face's orientation.
            let mut previous: Option<quadfit_mesh::TriMesh> = None;
            for k in 1..=20 {
                let frame = frames.join(format!("frame_{k:05}.ply"));
                let now = quadfit_mesh::io::read_path(&frame).unwrap().mesh;
                if let Some(before) = &previous {
                    for f in 0..now.face_count() {
                        let (a, b) = (now.face_area_vector(f), before.face_area_vector(f));
                        let dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
                        assert!(dot > 0.0, "{name} {flow}: face {f} inverted in step {k}");
                    }
                }
                previous = Some(now);
            }
            let energy = log_column(&log, "energy");
            assert_eq!(energy.len(), 21, "{name} {flow}");
            assert!(
                energy.windows(2).all(|w| w[1] <= w[0]),
                "{name} {flow}: energy rose: {energy:?}"
            );
            let angle = log_column(&log, "min_angle");
            assert!(
                angle.iter().all(|&a| a >= 0.8 * angle[0]),
                "{name} {flow}: min angle {angle:?}"
            );
            if flow == "surface-diffusion" && !open {
                let v = log_column(&log, "volume");
                assert!(
                    (v[20] - v[0]).abs() < 5e-3 * v[0].abs(),
                    "{name}: volume {v:?}"
                );
            }
            if flow == "willmore" && name != "woody.obj" {
                let start = out_dir.path().join(format!("{flow}-{name}-start.ply"));
                // The repaired input, as `fair` starts from it: the same command with 0 steps and
                // no log or frames.
                let mut first = args[..12].to_vec();
                first[3] = s(&start);
                first[7] = "0";
                let out = quadfit(&first);
                assert_eq!(out.status.code(), Some(0), "{name}: {}", stderr(&out));
                let (w0, w1) = (
                    fresh_willmore(&start, out_dir.path()),
                    fresh_willmore(&out_path, out_dir.path()),
                );
                assert!(w1 < w0, "{name} willmore: fresh W {w0} -> {w1}");
            }
            if flow != "willmore" {
                // The area flows observe H by a fresh fit of every state (docs/design.md 4.4):
                // the log's last max |H| is what `quadfit curvature` finds on the output with
                // `fair`'s scheme for the area flows (adaptive; `curvature`'s default is corrected).
                let csv = out_dir.path().join(format!("{flow}-{name}-curvature.csv"));
                let args = [
                    "curvature",
                    s(&out_path),
                    "-o",
                    s(&csv),
                    "--scheme",
                    "adaptive",
                ];
                let out = quadfit(&args);
                assert_eq!(out.status.code(), Some(0), "{name}: {}", stderr(&out));
                let max_h = log_column(&csv, "H")
                    .iter()
                    .fold(0.0f64, |m, h| m.max(h.abs()));
                assert_eq!(
                    log_column(&log, "max_abs_h")[20],
                    max_h,
                    "{name} {flow}: logged max |H| against a fresh fit"
                );
            }
            println!(
                "{name} {flow}: energy {:.6} -> {:.6}, min angle {:.2} -> {:.2}",
                energy[0], energy[20], angle[0], angle[20]
            );
        }
    }
}

/// Where surface diffusion comes to rest on teapot (docs/design.md 4.4): with its 19 patches
/// held at their seams, the flow at τ̂ = 1e-3 stops moving while `willmore_energy` is above
/// the input's, so no run length reaches issue 11's "W lowered by 30%" on this mesh.
/// - `--fix-boundary c1` (the protocol for fourth-order flows): a stationary state,
///   full steps accepted and the area still to 1e-7 relative over the last 10 of 150 steps;
/// - `--fix-boundary c0` (the bench's): at rest against the angle floor within 40 steps (the
///   area moves by under 1e-6 relative over the last 10, at step lengths down to 2⁻¹⁷).
///
/// The energy (area) never rises and the patches keep their volumes, as in every run.
#[test]
fn teapot_surface_diffusion_comes_to_rest_above_the_input_willmore_energy() {
    let Some(dir) = shared_meshes_dir() else {
        return;
    };
    let path = dir.join("teapot.obj");
    let out_dir = tempfile::tempdir().unwrap();
    for (fix, steps, still) in [("c1", 150usize, 1e-7), ("c0", 40, 1e-6)] {
        let out_path = out_dir.path().join(format!("teapot-{fix}.ply"));
        let log = out_dir.path().join(format!("teapot-{fix}.csv"));
        let steps_text = steps.to_string();
        let args = [
            "fair",
            s(&path),
            "-o",
            s(&out_path),
            "--flow",
            "surface-diffusion",
            "--steps",
            &steps_text,
            "--dt",
            "1e-3",
            "--relative-dt",
            "--repair",
            "--fix-boundary",
            fix,
            "--log",
            s(&log),
        ];
        let out = quadfit(&args);
        assert_eq!(out.status.code(), Some(0), "{fix}: {}", stderr(&out));
        let area = log_column(&log, "area");
        let w = log_column(&log, "willmore_energy");
        assert_eq!(area.len(), steps + 1, "{fix}");
        assert!(area.windows(2).all(|p| p[1] <= p[0]), "{fix}: area rose");
        let last = area[steps];
        let settled = (area[steps - 10] - last) / last;
        assert!(settled < still, "{fix}: area still moving, {settled:e}");
        assert!(last > 0.98 * area[0], "{fix}: area {} -> {last}", area[0]);
        assert!(
            w[steps] > w[0],
            "{fix}: W {} -> {} (the rest state was above the input's)",
            w[0],
            w[steps]
        );
        println!(
            "teapot {fix}: area {:.6} -> {last:.6}, W {:.2} -> {:.2}, last 10 steps {settled:.2e}",
            area[0], w[0], w[steps]
        );
    }
}
