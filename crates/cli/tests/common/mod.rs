//! Helpers shared by the CLI tests (included with `mod common;`).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository root.
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A file under `tests/data/`.
pub fn data(name: &str) -> PathBuf {
    repo_root().join("tests/data").join(name)
}

/// Runs the built `quadfit` binary.
pub fn quadfit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_quadfit"))
        .args(args)
        .output()
        .expect("the quadfit binary runs")
}

/// Runs the built `quadfit` binary with `RAYON_NUM_THREADS` set.
pub fn quadfit_with_threads(threads: usize, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_quadfit"))
        .env("RAYON_NUM_THREADS", threads.to_string())
        .args(args)
        .output()
        .expect("the quadfit binary runs")
}

/// `path` as `&str` (test paths are UTF-8).
pub fn s(path: &Path) -> &str {
    path.to_str().expect("UTF-8 path")
}

/// stdout as a string.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// stderr as a string.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `info --json` parsed.
pub fn info_json(path: &Path) -> serde_json::Value {
    let out = quadfit(&["info", "--json", s(path)]);
    assert!(out.status.success(), "{}", stderr(&out));
    serde_json::from_slice(&out.stdout).expect("info --json prints JSON")
}

/// The first number after `: ` on the line of a summary that starts with `label`.
pub fn summary_number(text: &str, label: &str) -> usize {
    let line = text
        .lines()
        .find(|l| l.starts_with(label))
        .unwrap_or_else(|| panic!("no `{label}` line in:\n{text}"));
    line.split_once(": ")
        .map_or("", |(_, rest)| rest)
        .split_whitespace()
        .next()
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no number in `{line}`"))
}

/// Parses a curvature CSV: the header and the rows.
pub fn read_csv(path: &Path) -> (String, Vec<[f64; 7]>) {
    let text = std::fs::read_to_string(path).expect("CSV written");
    let mut lines = text.lines();
    let header = lines.next().expect("header").to_string();
    let rows = lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().expect("number")).collect();
            v.try_into().expect("7 columns")
        })
        .collect();
    (header, rows)
}

/// One column of a CSV with a header row (a `fair --log`, a curvature CSV), by its name.
pub fn log_column(path: &Path, column: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header.iter().position(|h| *h == column).unwrap();
    lines
        .map(|l| l.split(',').nth(k).unwrap().parse().unwrap())
        .collect()
}

/// An icosphere of radius 2 and the same surface cut along a seam: the faces with a vertex
/// below `z = 0` use copies of their vertices above it (appended after the sphere's vertices,
/// at bit-identical positions), so the mesh is two patches whose borders coincide, as files
/// exported patch by patch are. Faces keep their order. Returns (sphere, seamed).
pub fn seamed_sphere() -> (quadfit_mesh::TriMesh, quadfit_mesh::TriMesh) {
    let sphere = quadfit_mesh::shapes::icosphere(3, 2.0);
    let mut positions = sphere.positions().to_vec();
    let mut copy = std::collections::HashMap::new();
    let faces: Vec<[u32; 3]> = sphere
        .faces()
        .iter()
        .map(|f| {
            let south = f.iter().any(|&v| sphere.position(v as usize)[2] < 0.0);
            f.map(|v| {
                let p = sphere.position(v as usize);
                match south && p[2] >= 0.0 {
                    true => *copy.entry(v).or_insert_with(|| {
                        positions.push(p);
                        positions.len() as u32 - 1
                    }),
                    false => v,
                }
            })
        })
        .collect();
    let seamed = quadfit_mesh::TriMesh::new(positions, faces).expect("a valid mesh");
    (sphere, seamed)
}
