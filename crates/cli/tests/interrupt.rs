//! SIGINT: `fair` stops after the current step and writes the last good state (exit 130);
//! `curvature` interrupted at any moment leaves the previous output or the complete new one,
//! never a partial or temporary file.
#![cfg(target_os = "linux")]

mod common;

use common::*;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_quadfit"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the quadfit binary runs")
}

fn sigint(child: &Child) {
    let pid = libc::pid_t::try_from(child.id()).unwrap();
    // SAFETY: kill(2) with a pid we own and a valid signal number.
    assert_eq!(unsafe { libc::kill(pid, libc::SIGINT) }, 0);
}

/// Files in `dir` whose name marks a temporary output.
fn temporaries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect()
}

#[test]
fn sigint_stops_fair_after_a_step_and_keeps_a_complete_output() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mesh = quadfit_mesh::shapes::torus_grid(60, 30, 2.0, 1.0);
    let input = d.join("torus.obj");
    quadfit_mesh::io::write_path(&input, &mesh, &Default::default()).unwrap();
    let (output, log, frames) = (d.join("out.ply"), d.join("log.csv"), d.join("frames"));
    let mut child = spawn(&[
        "fair",
        s(&input),
        "-o",
        s(&output),
        "--flow",
        "willmore",
        "--dt",
        "1e-4",
        "--steps",
        "1000000",
        "--log",
        s(&log),
        "--every",
        "1",
        "--frames",
        s(&frames),
    ]);
    let start = Instant::now();
    while !frames.join("frame_00002.ply").exists() {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no frames written"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    sigint(&child);
    let status = child.wait().unwrap();
    let mut err = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut err).unwrap();
    assert_eq!(status.code(), Some(130), "{err}");
    let last = err.lines().last().unwrap();
    assert!(last.starts_with("error: "), "{err}");
    assert!(last.contains("interrupted: stopped after step"), "{err}");

    let step: usize = last
        .split("after step ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .expect("the step is named");
    assert!((2..1_000_000).contains(&step), "{last}");
    let out = quadfit_mesh::io::read_path(&output).unwrap().mesh;
    assert_eq!(out.faces(), mesh.faces());
    assert!(out.positions().iter().flatten().all(|x| x.is_finite()));
    let log = std::fs::read_to_string(&log).unwrap();
    assert_eq!(
        log.lines().count(),
        step + 2,
        "header, step 0, steps 1..={step}"
    );
    assert!(log.lines().last().unwrap().starts_with(&format!("{step},")));
    assert!(temporaries(d).is_empty() && temporaries(&frames).is_empty());
}

#[test]
fn sigint_during_curvature_never_leaves_a_partial_output() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mesh = quadfit_mesh::shapes::icosphere(6, 1.0);
    let input = d.join("sphere.ply");
    quadfit_mesh::io::write_path(&input, &mesh, &Default::default()).unwrap();
    let output = d.join("out.csv");
    let previous = "previous\n";
    let reference = d.join("reference.csv");
    let out = quadfit(&["curvature", s(&input), "-o", s(&reference)]);
    assert!(out.status.success());
    let complete = std::fs::read(&reference).unwrap();
    let mut outcomes = [0usize; 2];
    for delay_ms in [0, 5, 20, 50, 100, 150, 200, 300, 400, 600] {
        std::fs::write(&output, previous).unwrap();
        let child = spawn(&["curvature", s(&input), "-o", s(&output)]);
        std::thread::sleep(Duration::from_millis(delay_ms));
        sigint(&child);
        let result = child.wait_with_output().unwrap();
        let written = std::fs::read(&output).unwrap();
        let is_previous = written == previous.as_bytes();
        let is_complete = written == complete;
        assert!(
            is_previous || is_complete,
            "after {delay_ms} ms: a partial output of {} bytes",
            written.len()
        );
        match result.status.code() {
            // 130: the handler ran (possibly just after the output was renamed into place);
            // None: killed before the handler was installed.
            Some(130) | None => {
                outcomes[usize::from(is_complete)] += 1;
            }
            Some(0) => {
                assert!(
                    is_complete,
                    "after {delay_ms} ms: exit 0 without the new output"
                );
                outcomes[1] += 1;
            }
            other => panic!("exit {other:?} after {delay_ms} ms: {}", stderr(&result)),
        }
        assert!(temporaries(d).is_empty(), "after {delay_ms} ms");
    }
    println!(
        "previous output kept {} times, complete new output {} times",
        outcomes[0], outcomes[1]
    );
}
