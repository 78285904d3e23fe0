//! `quadfit fair` end to end.

mod common;

use common::*;
use quadfit_mesh::io::{read_path, write_path, VertexAttributes};
use quadfit_mesh::shapes::{graph_grid, icosphere, valence_irregular_sphere, GraphSurface};
use std::process::Output;

fn write(dir: &std::path::Path, name: &str, mesh: &quadfit_mesh::TriMesh) -> std::path::PathBuf {
    let path = dir.join(name);
    write_path(&path, mesh, &VertexAttributes::new()).unwrap();
    path
}

#[test]
fn mcf_on_a_sphere_writes_mesh_log_and_frames() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "sphere.ply", &icosphere(3, 1.0));
    let out = dir.path().join("faired.obj");
    let log = dir.path().join("steps.csv");
    let frames = dir.path().join("frames");
    let o = quadfit(&[
        "fair",
        s(&input),
        "-o",
        s(&out),
        "--flow",
        "mcf",
        "--steps",
        "6",
        "--dt",
        "0.01",
        "--log",
        s(&log),
        "--every",
        "2",
        "--frames",
        s(&frames),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let faired = read_path(&out).unwrap().mesh;
    let r2: f64 = faired
        .positions()
        .iter()
        .map(|p| p[0] * p[0] + p[1] * p[1] + p[2] * p[2])
        .sum::<f64>()
        / faired.vertex_count() as f64;
    assert!((r2 - (1.0 - 4.0 * 0.06)).abs() < 0.03, "r² = {r2}");
    let text = std::fs::read_to_string(&log).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "step,time,area,volume,willmore_energy,max_abs_h,solver_iterations,residual,energy,min_angle,step_length,redistributed"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 7);
    let area: Vec<f64> = rows.iter().map(|r| r[2].parse().unwrap()).collect();
    assert!(
        area.windows(2).all(|w| w[1] < w[0]),
        "area decreases: {area:?}"
    );
    // mcf's energy is the area; the smallest angle is logged.
    let energy: Vec<f64> = rows.iter().map(|r| r[8].parse().unwrap()).collect();
    assert_eq!(energy, area);
    let min_angle: f64 = rows[6][9].parse().unwrap();
    assert!(min_angle > 30.0 && min_angle < 60.0, "{min_angle}");
    let mut names: Vec<String> = std::fs::read_dir(&frames)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(
        names,
        ["frame_00002.ply", "frame_00004.ply", "frame_00006.ply"]
    );
}

#[test]
fn willmore_c1_on_an_open_patch_keeps_the_boundary() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = graph_grid(12, &GraphSurface::default());
    let input = write(dir.path(), "patch.off", &mesh);
    let out = dir.path().join("faired.ply");
    let o = quadfit(&[
        "fair",
        s(&input),
        "-o",
        s(&out),
        "--flow",
        "willmore",
        "--steps",
        "3",
        "--dt",
        "1e-5",
        "--fix-boundary",
        "c1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let faired = read_path(&out).unwrap().mesh;
    for (v, &b) in mesh.boundary_vertex_mask().iter().enumerate() {
        if b {
            assert_eq!(faired.position(v), mesh.position(v));
        }
    }
}

#[test]
fn refuses_to_overwrite_the_input_unless_forced_and_checks_options() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "sphere.ply", &icosphere(2, 1.0));
    let before = std::fs::read(&input).unwrap();
    let o = quadfit(&[
        "fair",
        s(&input),
        "-o",
        s(&input),
        "--flow",
        "mcf",
        "--dt",
        "0.01",
    ]);
    assert!(!o.status.success());
    assert_eq!(std::fs::read(&input).unwrap(), before);
    let o = quadfit(&[
        "fair",
        s(&input),
        "-o",
        s(&input),
        "--flow",
        "mcf",
        "--dt",
        "0.01",
        "--steps",
        "1",
        "--force",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_ne!(std::fs::read(&input).unwrap(), before);
    // Preserving the volume of an open patch is refused with one line, no output written.
    let patch = write(
        dir.path(),
        "patch.obj",
        &graph_grid(6, &GraphSurface::default()),
    );
    let out = dir.path().join("x.ply");
    let o = quadfit(&[
        "fair",
        s(&patch),
        "-o",
        s(&out),
        "--flow",
        "mcf",
        "--dt",
        "0.01",
        "--preserve",
        "volume",
    ]);
    assert!(!o.status.success());
    assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
    assert!(!out.exists());
    let o = quadfit(&[
        "fair",
        s(&patch),
        "-o",
        s(&dir.path().join("x.stl")),
        "--flow",
        "mcf",
        "--dt",
        "0.01",
    ]);
    assert!(!o.status.success());
}

/// Non-manifold input (the bundled Suzanne: a duplicated face, a non-manifold edge) is refused
/// with the repair hint, and faired with `--repair`; a negative energy tolerance is a usage
/// error.
#[test]
fn repair_makes_non_manifold_input_fairable() {
    let dir = tempfile::tempdir().unwrap();
    let input = data("suzanne.obj");
    let out_path = dir.path().join("faired.ply");
    let base = [
        "fair",
        s(&input),
        "-o",
        s(&out_path),
        "--flow",
        "mcf",
        "--steps",
        "3",
        "--dt",
        "1e-5",
        "--fix-boundary",
        "c0",
    ];
    let out = quadfit(&base);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(err.contains("non-manifold edge"), "{err}");
    assert!(err.contains("rerun with --repair (it would: "), "{err}");
    assert!(!out_path.exists());

    let mut args = base.to_vec();
    args.push("--repair");
    let out = quadfit(&args);
    assert!(out.status.success(), "{}", stderr(&out));
    // After the note on suzanne's two coincident vertices (no --weld), the repair's line.
    assert!(
        stdout(&out)
            .lines()
            .any(|l| l.starts_with("repair: 1 duplicated faces dropped")),
        "{}",
        stdout(&out)
    );
    let faired = quadfit_mesh::io::read_path(&out_path).unwrap().mesh;
    let original = quadfit_mesh::io::read_path(&input).unwrap().mesh;
    assert_eq!(faired.face_count(), original.face_count() - 1);
    assert!(faired.positions().iter().flatten().all(|x| x.is_finite()));

    args.push("--energy-tolerance=-1");
    let out = quadfit(&args);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("--energy-tolerance"),
        "{}",
        stderr(&out)
    );
}

/// `--roughness-penalty` must be finite and non-negative; `0` turns the penalty off, so the
/// log's `energy` (the flow's own, `E_h + P`) is then the fitted W, and above it otherwise.
#[test]
fn roughness_penalty_is_checked_and_enters_the_flows_energy() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "sphere.ply", &icosphere(3, 1.0));
    let out = dir.path().join("out.ply");
    let log = dir.path().join("log.csv");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "fair",
            input.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--flow",
            "willmore",
            "--dt",
            "1e-4",
            "--steps",
            "1",
            "--log",
            log.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        quadfit(&args)
    };
    for bad in ["-1", "nan", "inf"] {
        let out = run(&["--roughness-penalty", bad]);
        assert_eq!(out.status.code(), Some(2), "{bad}");
        assert!(
            stderr(&out).contains("--roughness-penalty"),
            "{}",
            stderr(&out)
        );
    }
    let first_row = |extra: &[&str]| -> (f64, f64) {
        let out = run(extra);
        assert!(out.status.success(), "{}", stderr(&out));
        let text = std::fs::read_to_string(&log).unwrap();
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        let row: Vec<&str> = text.lines().nth(1).unwrap().split(',').collect();
        let col = |name: &str| -> f64 {
            row[header.iter().position(|h| *h == name).unwrap()]
                .parse()
                .unwrap()
        };
        (col("energy"), col("willmore_energy"))
    };
    let (off, w) = first_row(&["--roughness-penalty", "0"]);
    assert!((off - w).abs() <= 1e-12 * w, "{off} {w}");
    let (on, w) = first_row(&[]);
    assert!(on > w, "{on} {w}");
}

/// A Willmore run of `steps` steps at τ = 1e-4 on the valence-irregular sphere in `dir` with
/// the option `flag value`, logged to `dir/log.csv`.
fn willmore_with(dir: &std::path::Path, steps: &str, flag: &str, value: &str) -> Output {
    let input = write(dir, "sphere.ply", &valence_irregular_sphere(3, 3));
    let (out, log) = (dir.join("out.ply"), dir.join("log.csv"));
    quadfit(&[
        "fair",
        s(&input),
        "-o",
        s(&out),
        "--flow",
        "willmore",
        "--dt",
        "1e-4",
        "--steps",
        steps,
        flag,
        value,
        "--log",
        s(&log),
    ])
}

/// The `energy` column of [`willmore_with`]'s log, after asserting that the run succeeded.
fn willmore_energies(dir: &std::path::Path, steps: &str, flag: &str, value: &str) -> Vec<f64> {
    let o = willmore_with(dir, steps, flag, value);
    assert!(o.status.success(), "{flag} {value}: {}", stderr(&o));
    log_column(&dir.join("log.csv"), "energy")
}

/// `--preconditioner model` and `cotangent` solve the same model (to PCG's tolerance): the
/// same energies to 1e-6; an unknown value is a usage error.
#[test]
fn preconditioner_choices_give_the_same_willmore_steps() {
    let dir = tempfile::tempdir().unwrap();
    let model = willmore_energies(dir.path(), "3", "--preconditioner", "model");
    let cotangent = willmore_energies(dir.path(), "3", "--preconditioner", "cotangent");
    assert_eq!(model.len(), 4);
    for (a, b) in model.iter().zip(&cotangent) {
        assert!(
            (a - b).abs() <= 1e-6 * a.abs(),
            "{model:?} vs {cotangent:?}"
        );
    }
    assert!(cotangent[3] < cotangent[0], "{cotangent:?}");
    let bad = willmore_with(dir.path(), "3", "--preconditioner", "ilu");
    assert_eq!(bad.status.code(), Some(2));
    assert!(
        stderr(&bad).contains("--preconditioner"),
        "{}",
        stderr(&bad)
    );
}

/// `--model-refresh K` (the curvature energies' Gauss–Newton matrix reused between
/// assemblies): K = 3 gives a run whose energy never rises and which ends within 2 % of the
/// decrease of `--model-refresh 1`; the two are different runs; 0 is a usage error.
#[test]
fn model_refresh_keeps_the_energy_falling() {
    let dir = tempfile::tempdir().unwrap();
    let every = willmore_energies(dir.path(), "6", "--model-refresh", "1");
    let third = willmore_energies(dir.path(), "6", "--model-refresh", "3");
    assert_eq!(third.len(), 7);
    assert!(third.windows(2).all(|e| e[1] <= e[0]), "{third:?}");
    assert_ne!(every, third);
    let (e0, e1, e3) = (every[0], every[6], third[6]);
    assert!(
        e1 < e0 && (e3 - e1).abs() <= 0.02 * (e0 - e1),
        "{every:?} vs {third:?}"
    );
    let bad = willmore_with(dir.path(), "6", "--model-refresh", "0");
    assert_eq!(bad.status.code(), Some(2));
    assert!(stderr(&bad).contains("--model-refresh"), "{}", stderr(&bad));
}

/// `--relative-dt` reads `--dt` as τ̂: τ = τ̂ (A/4π)² for the fourth-order flows, so a sphere of
/// radius 2 (A/4π = 4) runs with τ = 16 τ̂; the log's time is absolute.
#[test]
fn relative_dt_scales_the_step_with_the_area() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "sphere.ply", &icosphere(3, 2.0));
    let out = dir.path().join("out.ply");
    let log = dir.path().join("log.csv");
    for (flow, factor) in [("willmore", 16.0), ("mcf", 4.0)] {
        let o = quadfit(&[
            "fair",
            s(&input),
            "-o",
            s(&out),
            "--flow",
            flow,
            "--steps",
            "2",
            "--dt",
            "1e-4",
            "--relative-dt",
            "--log",
            s(&log),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let text = std::fs::read_to_string(&log).unwrap();
        let last: Vec<&str> = text.lines().last().unwrap().split(',').collect();
        let time: f64 = last[1].parse().unwrap();
        // The icosphere's area is slightly below 16π, so the factor is slightly below.
        assert!(
            (time / (2.0 * 1e-4 * factor) - 1.0).abs() < 0.02,
            "{flow}: t = {time}"
        );
    }
}

/// Helfrich needs its spontaneous curvature, and only Helfrich takes one; the energy column
/// never rises for the curvature energies.
#[test]
fn helfrich_and_total_curvature_flows() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "sphere.ply", &icosphere(3, 1.0));
    let out = dir.path().join("out.ply");
    let log = dir.path().join("log.csv");
    let base = [
        "fair",
        s(&input),
        "-o",
        s(&out),
        "--steps",
        "3",
        "--dt",
        "1e-3",
    ];
    let o = quadfit(&[&base[..], &["--flow", "helfrich"]].concat());
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--spontaneous-curvature"),
        "{}",
        stderr(&o)
    );
    let o = quadfit(
        &[
            &base[..],
            &["--flow", "willmore", "--spontaneous-curvature", "-1"],
        ]
        .concat(),
    );
    assert_eq!(o.status.code(), Some(2));
    for extra in [
        &["--flow", "helfrich", "--spontaneous-curvature", "-0.5"][..],
        &["--flow", "total-curvature"][..],
    ] {
        let o = quadfit(&[&base[..], extra, &["--log", s(&log)]].concat());
        assert!(o.status.success(), "{extra:?}: {}", stderr(&o));
        let energy = log_column(&log, "energy");
        assert_eq!(energy.len(), 4);
        assert!(
            energy.windows(2).all(|w| w[1] <= w[0]),
            "{extra:?}: {energy:?}"
        );
    }
}

/// Without `--log` the per-step observers are skipped (no fit per step for mcf); the result and
/// the summary, whose end state is observed once, are those of a logged run.
#[test]
fn a_run_without_a_log_matches_a_logged_run() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "sphere.ply", &icosphere(3, 1.0));
    let run = |name: &str, log: bool| {
        let out = dir.path().join(name);
        let log_path = dir.path().join(format!("{name}.csv"));
        let mut args = vec![
            "fair",
            s(&input),
            "-o",
            s(&out),
            "--flow",
            "mcf",
            "--steps",
            "4",
            "--dt",
            "0.01",
        ];
        if log {
            args.extend(["--log", s(&log_path)]);
        }
        let o = quadfit(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let summary = String::from_utf8(o.stdout).unwrap();
        let summary = summary.split("; wrote").next().unwrap().to_string();
        (std::fs::read(&out).unwrap(), summary)
    };
    let (logged_mesh, logged_summary) = run("logged.ply", true);
    let (plain_mesh, plain_summary) = run("plain.ply", false);
    assert_eq!(logged_mesh, plain_mesh);
    assert_eq!(logged_summary, plain_summary);
    assert!(plain_summary.contains(" W "), "{plain_summary}");
}

/// `--weld` fairs a seam of duplicated vertices as the interior it is: a sphere cut into two
/// patches and welded is the uncut sphere, and fairs to it bit for bit (the copies removed,
/// the other vertices in input order); unwelded, the cut mesh keeps its copies.
#[test]
fn welding_fairs_a_seamed_sphere_as_the_uncut_one() {
    let dir = tempfile::tempdir().unwrap();
    let (sphere, seamed) = seamed_sphere();
    let whole = write(dir.path(), "whole.obj", &sphere);
    let cut = write(dir.path(), "cut.obj", &seamed);
    let run = |input: &std::path::Path, name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let mut args = vec![
            "fair",
            s(input),
            "-o",
            s(&out),
            "--flow",
            "willmore",
            "--steps",
            "2",
            "--dt",
            "1e-3",
        ];
        args.extend_from_slice(extra);
        let o = quadfit(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        (stdout(&o), read_path(&out).unwrap().mesh)
    };
    let (_, expected) = run(&whole, "whole.ply", &[]);
    let (text, welded) = run(&cut, "welded.ply", &["--weld"]);
    let copies = seamed.vertex_count() - sphere.vertex_count();
    assert!(
        text.contains(&format!("weld: {copies} vertices welded")),
        "{text}"
    );
    assert_eq!(welded.faces(), expected.faces());
    let bits = |m: &quadfit_mesh::TriMesh| {
        m.positions()
            .iter()
            .flatten()
            .map(|x| x.to_bits())
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&welded), bits(&expected));
    let (text, unwelded) = run(&cut, "cut.ply", &["--fix-boundary", "c1"]);
    assert_eq!(unwelded.vertex_count(), seamed.vertex_count());
    assert!(
        text.contains(&format!(
            "note: {copies} vertices share the position of an earlier vertex"
        )) && text.contains("--weld welds them"),
        "{text}"
    );
    let (text, _) = run(&whole, "whole-again.ply", &[]);
    assert!(!text.contains("note:"), "{text}");
}
