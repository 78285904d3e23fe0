//! The quadfit side of the side-by-side benchmark against libigl and CHOLMOD
//! (`bench/compare/run.sh`, issue 6).
//!
//! ```text
//! cargo run --release --example compare_quadfit -- generate DIR [--quick]
//! cargo run --release --example compare_quadfit -- measure DIR/NAME METHOD [--reps K] [--scheme S]
//! cargo run --release --example compare_quadfit -- check-exact DIR
//! ```
//!
//! `generate` builds the benchmark meshes with quadfit's own shape generators and writes, per
//! mesh `NAME`, `NAME.V.npy` (`N×3` float64 positions), `NAME.F.npy` (`M×3` int32 faces,
//! counter-clockwise seen from outside) and `NAME.exact.npy` (`N×4` float64: exact `H`, `K`,
//! `k1`, `k2` of the smooth surface at every vertex), plus `DIR/meshes.json` listing them.
//! Conventions are the project's (`docs/design.md` §2): outward normals, `H = (k1 + k2)/2`, so the unit
//! sphere has `H = −1`, `K = 1`. The meshes (all vertices on the exact surface):
//!
//! | name | mesh | vertices |
//! |---|---|---|
//! | `icosphere5`, `icosphere7`, `icosphere8` | `icosphere(level, 1.0)` | 10 242 / 163 842 / 655 362 |
//! | `torus_jitter` | `torus_grid(2m, m, 1.0, 0.4)`, `jitter(…, 0.3, seed 1)`, m = 284 | 161 312 |
//! | `irregular7` | `valence_irregular(icosphere(7, 1.0), sphere, seed 1, defaults)` | 163 842 |
//! | `ellipsoid_jitter7` | `jitter(ellipsoid_mesh(7, 1, 0.8, 0.6), ellipsoid, 0.3, seed 1)` | 163 842 |
//!
//! With `--quick`: `icosphere5`, `torus_jitter_small` (m = 72, 10 368 vertices),
//! `irregular5` (from icosphere level 5, 10 242 vertices) and `ellipsoid_jitter5` (level 5,
//! 10 242 vertices). The ellipsoid (semi-axes 1, 0.8, 0.6) and the torus (R = 1, r = 0.4) are
//! those of the convergence study (`src/convergence.rs`). Every entry of `meshes.json` also
//! names its `family` (the name without its size); the random-point meshes are written by
//! `bench/compare/meshes.py` (SciPy's convex hull) into the same directory.
//!
//! `check-exact DIR` re-evaluates, for every mesh of `DIR/meshes.json` whose surface is
//! `sphere` (unit), `ellipsoid` (1, 0.8, 0.6) or `torus` (1, 0.4), the exact `H`, `K`, `k1`, `k2`
//! with quadfit's [`Surface`] implementations at the stored vertices and compares them with
//! `NAME.exact.npy`; it also checks that the vertices lie on the surface and that the faces are
//! oriented outward (positive enclosed volume). It fails above `1e-9` (relative), so exact values
//! written by another program (the random-point meshes) are checked against the same formulas.
//!
//! `measure` loads one mesh, runs METHOD once as a warm-up and then `K` times (default 5), and
//! prints one JSON line with every timed run (seconds), the median, the peak resident memory of
//! this process (`VmHWM`, Linux) after loading the mesh and at the end, and for the curvature
//! pass the accuracy against the exact values (max and RMS error of `H`, `|H|`, `K`).
//! `--scheme paper|adaptive|cubic|corrected` (default `adaptive`, the library default) selects the
//! fitting scheme (`FitOptions::paper()`, `adaptive()`, `cubic()`, `corrected()`) of the assembly
//! and curvature methods and of the quadratic flow steps (without it the energy steps
//! `mcf_energy` and `willmore_energy` take their flow's default, `FlowKind::default_scheme`,
//! recorded as `default`: adaptive for mcf, paper for Willmore); for the `cli_*` methods it is passed as
//! `--scheme` when given (otherwise the command's own default runs, recorded as `default`); the
//! JSON line records it as `scheme`. Methods:
//!
//! - `assemble_scalar`: `Operators::assemble_scalar` — Δ and □ (the stencil pass, sorted CSR);
//! - `assemble`: `Operators::assemble` — Δ, □, ∇ and ◇;
//! - `curvature`: `compute_curvatures` — the per-vertex fits giving normals, `H`, `K`, `k1`,
//!   `k2`, weights not kept (what `quadfit curvature` runs; until 2026-12-17 this job timed
//!   `compute_stencils_with` without ∇ and ◇, which also stores the Δ and □ weights);
//! - `connectivity`: `Connectivity::build` — the ordered one-rings the passes above need, which
//!   libigl's functions build internally from `V, F`; the report adds it to them;
//! - `mcf_lu`, `mcf_bicgstab`: one step of mean curvature flow `(I − τΔ)x' = x` at τ = 1e-3 with
//!   sparse LU or BiCGStab-ILU(1) (tolerance 1e-10): `MeanCurvatureFlow::step`, the solve plus
//!   the operator refresh on the new positions. The flow is set up once (not timed); the warm-up
//!   step is step 1 and the timed runs are steps 2, 3, … (LU reuses its symbolic factorization,
//!   BiCGStab starts from the extrapolated positions, as in a real run);
//! - `willmore_lu`: one Willmore step (`FourthOrderFlow`, mixed form, LU), set up and sequenced
//!   like the MCF steps;
//! - `mcf_energy`, `willmore_energy`: one energy step (`quadfit_flows::minimizing`, the default of
//!   `quadfit fair`: exact gradient, SPD Cholesky solve, line search with redistribution) through
//!   `Flow`, sequenced likewise.
//!
//! The flow steps use the raw steppers, not `quadfit_flows::Flow`, whose per-step acceptance
//! checks (energy increase, inverted faces) reject τ = 1e-3 Willmore steps on the jittered and
//! irregular meshes; the work of a step is the same either way.
//!
//! Connectivity (`Connectivity::build`) is built once per process, outside the timed region,
//! for the assembly and curvature methods; it is timed on its own as `connectivity`.

use quadfit::flows::{
    FixBoundary, Flow, FlowError, FlowKind, FlowOptions, FourthOrderFlow, FourthOrderKind,
    MeanCurvatureFlow, Observation, SolverKind,
};
use quadfit::mesh::io::{write_path, VertexAttributes};
use quadfit::mesh::shapes::{
    ellipsoid_mesh, icosphere, jitter, torus_grid, valence_irregular, Ellipsoid, IrregularOptions,
    Sphere, Surface, Torus,
};
use quadfit::mesh::{Connectivity, TriMesh};
use quadfit::stencil::{compute_curvatures, FitOptions};
use quadfit_assembly::Operators;
use std::error::Error;
use std::fmt::Write as _;
use std::hint::black_box;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

type Result<T> = std::result::Result<T, Box<dyn Error>>;

/// Time step of the flow steps (the README's flow-step benchmarks use the same).
const TAU: f64 = 1e-3;

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("generate") => {
            let dir = args.get(1).ok_or("generate needs DIR")?;
            let quick = args.iter().any(|a| a == "--quick");
            generate(Path::new(dir), quick)
        }
        Some("measure") => {
            let stem = args.get(1).ok_or("measure needs DIR/NAME")?;
            let method = args.get(2).ok_or("measure needs METHOD")?;
            let reps = match args.iter().position(|a| a == "--reps") {
                Some(i) => args.get(i + 1).ok_or("--reps needs a value")?.parse()?,
                None => 5,
            };
            let given = match args.iter().position(|a| a == "--scheme") {
                Some(i) => Some(args.get(i + 1).ok_or("--scheme needs a value")?.as_str()),
                None => None,
            };
            if method.starts_with("cli_") {
                measure_cli(Path::new(stem), method, reps, given)
            } else {
                measure(Path::new(stem), method, reps, given)
            }
        }
        Some("check-exact") => {
            let dir = args.get(1).ok_or("check-exact needs DIR")?;
            check_exact(Path::new(dir))
        }
        _ => Err("usage: compare_quadfit generate DIR [--quick] | \
                  measure DIR/NAME METHOD [--reps K] [--scheme paper|adaptive|cubic|corrected] | \
                  check-exact DIR"
            .into()),
    }
}

// ---------------------------------------------------------------------------------------------
// Meshes

/// One benchmark mesh with the exact surface it samples.
struct BenchMesh {
    name: String,
    family: &'static str,
    /// `"all"`: every job of `driver.py`; `"accuracy"`: only the curvature and assembly passes
    /// and the peers' curvature methods (the families added for the accuracy table).
    jobs: &'static str,
    description: String,
    mesh: TriMesh,
    surface: Box<dyn Surface>,
}

fn unit_sphere() -> Sphere {
    Sphere {
        center: [0.0; 3],
        radius: 1.0,
    }
}

fn icosphere_mesh(level: u32) -> BenchMesh {
    BenchMesh {
        name: format!("icosphere{level}"),
        family: "icosphere",
        jobs: "all",
        description: format!("icosphere level {level}, radius 1"),
        mesh: icosphere(level, 1.0),
        surface: Box::new(unit_sphere()),
    }
}

fn torus_mesh(name: &str, m: usize) -> BenchMesh {
    let torus = study_torus();
    BenchMesh {
        name: name.into(),
        family: "torus_jitter",
        jobs: "all",
        description: format!(
            "torus grid {}x{m} (R = 1, r = 0.4), jittered 0.3 of the shortest edge, seed 1",
            2 * m
        ),
        mesh: jitter(&torus_grid(2 * m, m, 1.0, 0.4), &torus, 0.3, 1),
        surface: Box::new(torus),
    }
}

fn irregular_mesh(level: u32) -> BenchMesh {
    let sphere = unit_sphere();
    BenchMesh {
        name: format!("irregular{level}"),
        family: "irregular",
        jobs: "all",
        description: format!(
            "valence-irregular sphere from icosphere level {level} (default options, seed 1)"
        ),
        mesh: valence_irregular(
            &icosphere(level, 1.0),
            &sphere,
            1,
            &IrregularOptions::default(),
        ),
        surface: Box::new(sphere),
    }
}

/// The ellipsoid of the convergence study (`src/convergence.rs`).
fn study_ellipsoid() -> Ellipsoid {
    Ellipsoid {
        a: 1.0,
        b: 0.8,
        c: 0.6,
    }
}

/// The torus of the benchmark and of the convergence study.
fn study_torus() -> Torus {
    Torus {
        major: 1.0,
        minor: 0.4,
    }
}

fn ellipsoid_jitter_mesh(level: u32) -> BenchMesh {
    let e = study_ellipsoid();
    BenchMesh {
        name: format!("ellipsoid_jitter{level}"),
        family: "ellipsoid_jitter",
        jobs: "accuracy",
        description: format!(
            "icosphere level {level} mapped onto the ellipsoid (1, 0.8, 0.6), jittered 0.3 of the \
             shortest edge, seed 1"
        ),
        mesh: jitter(&ellipsoid_mesh(level, e.a, e.b, e.c), &e, 0.3, 1),
        surface: Box::new(e),
    }
}

fn generate(dir: &Path, quick: bool) -> Result<()> {
    std::fs::create_dir_all(dir)?;
    let meshes: Vec<fn() -> BenchMesh> = if quick {
        vec![
            || icosphere_mesh(5),
            || torus_mesh("torus_jitter_small", 72),
            || irregular_mesh(5),
            || ellipsoid_jitter_mesh(5),
        ]
    } else {
        vec![
            || icosphere_mesh(5),
            || icosphere_mesh(7),
            || icosphere_mesh(8),
            || torus_mesh("torus_jitter", 284),
            || irregular_mesh(7),
            || ellipsoid_jitter_mesh(7),
        ]
    };
    let mut index = String::from("[\n");
    for (k, make) in meshes.iter().enumerate() {
        let start = Instant::now();
        let b = make();
        let n = b.mesh.vertex_count();
        let positions: Vec<f64> = b.mesh.positions().iter().flatten().copied().collect();
        let faces: Vec<i32> = b
            .mesh
            .faces()
            .iter()
            .flatten()
            .map(|&v| i32::try_from(v))
            .collect::<std::result::Result<_, _>>()?;
        let exact: Vec<f64> = b
            .mesh
            .positions()
            .iter()
            .flat_map(|&p| {
                let (k1, k2) = b.surface.principal_curvatures(p);
                [
                    b.surface.mean_curvature(p),
                    b.surface.gaussian_curvature(p),
                    k1,
                    k2,
                ]
            })
            .collect();
        let stem = dir.join(&b.name);
        write_npy_f64(&with_suffix(&stem, "V.npy"), &positions, [n, 3])?;
        write_npy_i32(
            &with_suffix(&stem, "F.npy"),
            &faces,
            [b.mesh.face_count(), 3],
        )?;
        write_npy_f64(&with_suffix(&stem, "exact.npy"), &exact, [n, 4])?;
        // The input of the whole-process CLI jobs (binary PLY, as a user would have it).
        write_path(with_suffix(&stem, "ply"), &b.mesh, &VertexAttributes::new())?;
        let sep = if k + 1 < meshes.len() { "," } else { "" };
        writeln!(
            index,
            "  {{\"name\": \"{}\", \"family\": \"{}\", \"jobs\": \"{}\", \"surface\": \"{}\", \
             \"vertices\": {n}, \"faces\": {}, \"description\": \"{}\"}}{sep}",
            b.name,
            b.family,
            b.jobs,
            b.surface.name(),
            b.mesh.face_count(),
            b.description
        )?;
        eprintln!(
            "{}: {n} vertices, {} faces ({:.1} s)",
            b.name,
            b.mesh.face_count(),
            start.elapsed().as_secs_f64()
        );
    }
    index.push_str("]\n");
    std::fs::write(dir.join("meshes.json"), index)?;
    Ok(())
}

/// The exact surface of a `meshes.json` entry by its `surface` name (the benchmark's fixed
/// parameters: unit sphere, ellipsoid 1, 0.8, 0.6, torus 1, 0.4).
fn surface_by_name(name: &str) -> Option<Box<dyn Surface>> {
    match name {
        "sphere" => Some(Box::new(unit_sphere())),
        "ellipsoid" => Some(Box::new(study_ellipsoid())),
        "torus" => Some(Box::new(study_torus())),
        _ => None,
    }
}

/// The string value of `"key": "value"` in `text` (the flat objects of `meshes.json`).
fn json_str_field<'a>(text: &'a str, key: &str) -> Option<&'a str> {
    let pat = format!("\"{key}\"");
    let rest = &text[text.find(&pat)? + pat.len()..];
    let rest = rest
        .trim_start()
        .strip_prefix(':')?
        .trim_start()
        .strip_prefix('"')?;
    Some(&rest[..rest.find('"')?])
}

fn check_exact(dir: &Path) -> Result<()> {
    let index = std::fs::read_to_string(dir.join("meshes.json"))?;
    let mut failures = Vec::new();
    // The entries are flat objects: one `{ ... }` each.
    for entry in index.split('{').skip(1) {
        let entry = entry.split('}').next().unwrap_or_default();
        let (Some(name), Some(surface_name)) = (
            json_str_field(entry, "name"),
            json_str_field(entry, "surface"),
        ) else {
            continue;
        };
        let Some(surface) = surface_by_name(surface_name) else {
            eprintln!("{name}: surface {surface_name:?} not known here, not checked");
            continue;
        };
        let (mesh, exact) = load(&dir.join(name))?;
        let (mut off_surface, mut worst) = (0.0f64, [0.0f64; 4]);
        for (&p, e) in mesh.positions().iter().zip(&exact) {
            let q = surface.project(p);
            off_surface = off_surface.max((0..3).map(|i| (p[i] - q[i]).abs()).fold(0.0, f64::max));
            let (k1, k2) = surface.principal_curvatures(p);
            let want = [
                surface.mean_curvature(p),
                surface.gaussian_curvature(p),
                k1,
                k2,
            ];
            for c in 0..4 {
                worst[c] = worst[c].max((e[c] - want[c]).abs() / want[c].abs().max(1.0));
            }
        }
        let volume: f64 = mesh
            .faces()
            .iter()
            .map(|f| {
                let [a, b, c] = f.map(|v| mesh.position(v as usize));
                (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                    + a[2] * (b[0] * c[1] - b[1] * c[0]))
                    / 6.0
            })
            .sum();
        let ok = off_surface <= 1e-9 && worst.iter().all(|&w| w <= 1e-9) && volume > 0.0;
        eprintln!(
            "{name} ({surface_name}): max distance to the surface {off_surface:.1e}, \
             max relative difference H {:.1e}, K {:.1e}, k1 {:.1e}, k2 {:.1e}, \
             enclosed volume {volume:.4}: {}",
            worst[0],
            worst[1],
            worst[2],
            worst[3],
            if ok { "ok" } else { "FAILED" }
        );
        if !ok {
            failures.push(name.to_string());
        }
    }
    if failures.is_empty() {
        Ok(())
    } else {
        Err(format!("check-exact failed for {}", failures.join(", ")).into())
    }
}

/// `stem` + `.` + `suffix` (`dir/name` → `dir/name.V.npy`).
fn with_suffix(stem: &Path, suffix: &str) -> PathBuf {
    let mut s = stem.as_os_str().to_owned();
    s.push(".");
    s.push(suffix);
    PathBuf::from(s)
}

// ---------------------------------------------------------------------------------------------
// .npy (format version 1.0, little endian, C order, 2-D)

fn npy_header(descr: &str, shape: [usize; 2]) -> Vec<u8> {
    let dict = format!(
        "{{'descr': '{descr}', 'fortran_order': False, 'shape': ({}, {}), }}",
        shape[0], shape[1]
    );
    // magic (6) + version (2) + header length (2) + dict + padding + '\n' ≡ 0 (mod 64).
    let unpadded = 10 + dict.len() + 1;
    let total = unpadded.div_ceil(64) * 64;
    let mut header = dict.into_bytes();
    header.resize(total - 10 - 1, b' ');
    header.push(b'\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    let len = u16::try_from(header.len()).expect("the header is short");
    out.extend_from_slice(&len.to_le_bytes());
    out.extend_from_slice(&header);
    out
}

fn write_npy_f64(path: &Path, data: &[f64], shape: [usize; 2]) -> Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    f.write_all(&npy_header("<f8", shape))?;
    for x in data {
        f.write_all(&x.to_le_bytes())?;
    }
    f.flush()?;
    Ok(())
}

fn write_npy_i32(path: &Path, data: &[i32], shape: [usize; 2]) -> Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    f.write_all(&npy_header("<i4", shape))?;
    for x in data {
        f.write_all(&x.to_le_bytes())?;
    }
    f.flush()?;
    Ok(())
}

/// Reads a 2-D `.npy` written by [`write_npy_f64`] or [`write_npy_i32`] (or numpy with the same
/// dtype and C order): its `descr`, shape and raw data.
fn read_npy(path: &Path) -> Result<(String, [usize; 2], Vec<u8>)> {
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .map_err(|e| format!("{}: {e}", path.display()))?
        .read_to_end(&mut bytes)?;
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(format!("{}: not a .npy file", path.display()).into());
    }
    let (len, start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        _ => (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
    };
    let header = std::str::from_utf8(&bytes[start..start + len])?;
    let field = |key: &str| -> Result<&str> {
        let i = header
            .find(key)
            .ok_or_else(|| format!("{}: no {key} in header", path.display()))?;
        Ok(header[i + key.len()..].trim_start_matches([':', ' ']))
    };
    let descr = field("'descr'")?
        .trim_start_matches('\'')
        .split('\'')
        .next()
        .unwrap_or_default()
        .to_string();
    if field("'fortran_order'")?.starts_with("True") {
        return Err(format!("{}: Fortran order is not supported", path.display()).into());
    }
    let shape_text = field("'shape'")?.trim_start_matches('(');
    let dims: Vec<usize> = shape_text
        .split(')')
        .next()
        .unwrap_or_default()
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(str::parse)
        .collect::<std::result::Result<_, _>>()?;
    let [rows, cols] = dims[..] else {
        return Err(format!("{}: expected a 2-D array, shape {dims:?}", path.display()).into());
    };
    let data = bytes.split_off(start + len);
    Ok((descr, [rows, cols], data))
}

fn read_f64(path: &Path, cols: usize) -> Result<Vec<f64>> {
    let (descr, shape, data) = read_npy(path)?;
    if descr != "<f8" || shape[1] != cols || data.len() != shape[0] * cols * 8 {
        return Err(format!("{}: expected <f8 N×{cols}", path.display()).into());
    }
    Ok(data
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
        .collect())
}

fn read_faces(path: &Path) -> Result<Vec<[u32; 3]>> {
    let (descr, shape, data) = read_npy(path)?;
    let width = match descr.as_str() {
        "<i4" => 4,
        "<i8" => 8,
        _ => return Err(format!("{}: faces must be <i4 or <i8", path.display()).into()),
    };
    if shape[1] != 3 || data.len() != shape[0] * 3 * width {
        return Err(format!("{}: expected M×3 faces", path.display()).into());
    }
    let index = |c: &[u8]| -> Result<u32> {
        let v = if width == 4 {
            i64::from(i32::from_le_bytes(c.try_into().expect("4 bytes")))
        } else {
            i64::from_le_bytes(c.try_into().expect("8 bytes"))
        };
        Ok(u32::try_from(v)?)
    };
    data.chunks_exact(3 * width)
        .map(|f| {
            Ok([
                index(&f[..width])?,
                index(&f[width..2 * width])?,
                index(&f[2 * width..])?,
            ])
        })
        .collect()
}

fn load(stem: &Path) -> Result<(TriMesh, Vec<[f64; 4]>)> {
    let v = read_f64(&with_suffix(stem, "V.npy"), 3)?;
    let faces = read_faces(&with_suffix(stem, "F.npy"))?;
    let positions = v.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect();
    let exact = read_f64(&with_suffix(stem, "exact.npy"), 4)?
        .chunks_exact(4)
        .map(|e| [e[0], e[1], e[2], e[3]])
        .collect();
    Ok((TriMesh::new(positions, faces)?, exact))
}

// ---------------------------------------------------------------------------------------------
// Measurements

/// Peak resident memory of this process (`VmHWM` of `/proc/self/status`) in bytes.
fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line["VmHWM:".len()..]
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some(kb * 1024)
}

/// Maximum and RMS of `|a − b|`.
fn errors(a: impl Iterator<Item = f64>, b: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut max, mut sum, mut n) = (0.0f64, 0.0, 0usize);
    for (x, y) in a.zip(b) {
        let e = (x - y).abs();
        max = max.max(e);
        sum += e * e;
        n += 1;
    }
    (max, (sum / n.max(1) as f64).sqrt())
}

fn json_num(x: f64) -> String {
    if x.is_finite() {
        format!("{x:e}")
    } else {
        "null".into()
    }
}

fn json_opt(x: Option<u64>) -> String {
    x.map_or("null".into(), |b| b.to_string())
}

fn median(xs: &[f64]) -> f64 {
    let mut s = xs.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

/// Runs `f` once as a warm-up and then `reps` times, returning the warm-up and timed seconds;
/// `f` returns the seconds of its own timed region (so bookkeeping can stay outside it).
fn time_runs(reps: usize, mut f: impl FnMut() -> Result<f64>) -> Result<(f64, Vec<f64>)> {
    let warmup = f()?;
    let times = (0..reps).map(|_| f()).collect::<Result<_>>()?;
    Ok((warmup, times))
}

/// Seconds taken by `f`, its result dropped outside the timed region.
fn timed<T>(f: impl FnOnce() -> T) -> Result<f64> {
    let t = Instant::now();
    let out = black_box(f());
    let seconds = t.elapsed().as_secs_f64();
    drop(out);
    Ok(seconds)
}

/// The raw time steppers (no acceptance checks; see the module docs).
enum Stepper {
    Mcf(MeanCurvatureFlow),
    Willmore(FourthOrderFlow),
    Energy(Box<Flow>),
}

impl Stepper {
    fn step(&mut self) -> std::result::Result<(), FlowError> {
        match self {
            Stepper::Mcf(f) => f.step().map(drop),
            Stepper::Willmore(f) => f.step().map(drop),
            Stepper::Energy(f) => f.step().map(drop),
        }
    }

    fn observe(&self) -> Observation {
        match self {
            Stepper::Mcf(f) => f.observe(),
            Stepper::Willmore(f) => f.observe(),
            Stepper::Energy(f) => f.observe(),
        }
    }
}

/// The whole `quadfit` command as a user runs it, on `DIR/NAME.ply` (written by `generate`),
/// timed from spawn to exit (read, connectivity, fit, write), output into `DIR`:
/// `cli_curvature` is `quadfit curvature NAME.ply -o OUT.ply`, `cli_curvature_csv` the same with
/// `-o OUT.csv --format csv`, `cli_info` is `quadfit info NAME.ply` (stdout discarded). The
/// binary is `$QUADFIT_CLI`, else `quadfit` beside this example's directory
/// (`target/release/quadfit`). `scheme`, when given, is passed as `--scheme` (the curvature
/// commands only). The driver's peak RSS of this job includes the child's.
fn measure_cli(stem: &Path, method: &str, reps: usize, scheme: Option<&str>) -> Result<()> {
    let cli = match std::env::var_os("QUADFIT_CLI") {
        Some(p) => PathBuf::from(p),
        None => std::env::current_exe()?
            .parent()
            .and_then(Path::parent)
            .ok_or("no directory above the example")?
            .join("quadfit"),
    };
    let input = with_suffix(stem, "ply");
    let output = match method {
        "cli_curvature" => Some(with_suffix(stem, "cli-out.ply")),
        "cli_curvature_csv" => Some(with_suffix(stem, "cli-out.csv")),
        "cli_info" => None,
        other => return Err(format!("unknown method {other:?}").into()),
    };
    let mut args: Vec<std::ffi::OsString> = Vec::new();
    match &output {
        Some(out) => {
            args.extend(["curvature".into(), input.clone().into(), "-o".into()]);
            args.push(out.clone().into());
            if method == "cli_curvature_csv" {
                args.extend(["--format".into(), "csv".into()]);
            }
            if let Some(scheme) = scheme {
                args.extend(["--scheme".into(), scheme.into()]);
            }
        }
        None => args.extend(["info".into(), input.clone().into()]),
    }
    let (warmup, times) = time_runs(reps, || {
        let t = Instant::now();
        let status = Command::new(&cli)
            .args(&args)
            .stdout(Stdio::null())
            .status()?;
        let seconds = t.elapsed().as_secs_f64();
        if !status.success() {
            return Err(format!("{} {args:?}: {status}", cli.display()).into());
        }
        Ok(seconds)
    })?;
    if let Some(out) = &output {
        std::fs::remove_file(out)?;
    }
    let n = ply_vertex_count(&input)?;
    let scheme = scheme.unwrap_or("default");
    print_record(stem, n, method, scheme, warmup, &times, None, "")
}

/// The vertex count in a PLY header.
fn ply_vertex_count(path: &Path) -> Result<usize> {
    let mut head = vec![0u8; 4096];
    let len = std::fs::File::open(path)?.read(&mut head)?;
    let text = String::from_utf8_lossy(&head[..len]);
    let count = text
        .lines()
        .find_map(|l| l.strip_prefix("element vertex "))
        .ok_or_else(|| format!("{}: no vertex element", path.display()))?;
    Ok(count.trim().parse()?)
}

fn measure(stem: &Path, method: &str, reps: usize, given: Option<&str>) -> Result<()> {
    // The energy flow steps take their flow's default fit (`FlowKind::default_scheme`) unless a
    // scheme is given; everything else the library default, adaptive.
    let flow_default = given.is_none() && method.ends_with("_energy");
    let scheme = if flow_default {
        "default"
    } else {
        given.unwrap_or("adaptive")
    };
    let opts = match given.unwrap_or("adaptive") {
        "paper" => FitOptions::paper(),
        "adaptive" => FitOptions::adaptive(),
        "cubic" => FitOptions::cubic(),
        "corrected" => FitOptions::corrected(),
        other => {
            return Err(
                format!("unknown scheme {other:?} (paper, adaptive, cubic, corrected)").into(),
            )
        }
    };
    let (mesh, exact) = load(stem)?;
    let rss_loaded = peak_rss_bytes();
    let n = mesh.vertex_count();
    let mut extra = String::new();
    let (warmup, times) = match method {
        "assemble_scalar" | "assemble" | "curvature" | "connectivity" => {
            let conn = Connectivity::build(&mesh)?;
            let r = match method {
                "assemble_scalar" => time_runs(reps, || {
                    timed(|| Operators::assemble_scalar(&mesh, &conn, &opts))
                })?,
                "assemble" => {
                    time_runs(reps, || timed(|| Operators::assemble(&mesh, &conn, &opts)))?
                }
                "connectivity" => time_runs(reps, || timed(|| Connectivity::build(&mesh)))?,
                _ => time_runs(reps, || timed(|| compute_curvatures(&mesh, &conn, &opts)))?,
            };
            if method == "curvature" {
                let v = compute_curvatures(&mesh, &conn, &opts);
                let (h_max, h_rms) = errors(
                    v.iter().map(|c| c.mean_curvature),
                    exact.iter().map(|e| e[0]),
                );
                let (ha_max, ha_rms) = errors(
                    v.iter().map(|c| c.mean_curvature.abs()),
                    exact.iter().map(|e| e[0].abs()),
                );
                let (k_max, k_rms) = errors(
                    v.iter().map(|c| c.gaussian_curvature),
                    exact.iter().map(|e| e[1]),
                );
                write!(
                    extra,
                    ", \"accuracy\": {{\"H\": {{\"max\": {}, \"rms\": {}}}, \
                     \"absH\": {{\"max\": {}, \"rms\": {}}}, \"K\": {{\"max\": {}, \"rms\": {}}}}}",
                    json_num(h_max),
                    json_num(h_rms),
                    json_num(ha_max),
                    json_num(ha_rms),
                    json_num(k_max),
                    json_num(k_rms)
                )?;
            }
            r
        }
        "mcf_lu" | "mcf_bicgstab" | "willmore_lu" | "mcf_energy" | "willmore_energy" => {
            let setup = Instant::now();
            let mut stepper = match method {
                "mcf_energy" | "willmore_energy" => {
                    let kind = if method == "mcf_energy" {
                        FlowKind::MeanCurvature
                    } else {
                        FlowKind::Willmore
                    };
                    let mut options = FlowOptions::new(kind, TAU);
                    if !flow_default {
                        options.fit = FitOptions {
                            hold_cull: options.fit.hold_cull,
                            ..opts
                        };
                    }
                    options.energy_tolerance = f64::INFINITY;
                    Stepper::Energy(Box::new(Flow::new(mesh, options)?))
                }
                "mcf_lu" | "mcf_bicgstab" => {
                    let solver = if method == "mcf_lu" {
                        SolverKind::Lu
                    } else {
                        SolverKind::BiCgStab
                    };
                    Stepper::Mcf(
                        MeanCurvatureFlow::new(mesh, TAU, FixBoundary::None, &opts)?
                            .with_solver(solver),
                    )
                }
                _ => Stepper::Willmore(
                    FourthOrderFlow::new(
                        mesh,
                        FourthOrderKind::Willmore,
                        TAU,
                        FixBoundary::None,
                        &opts,
                    )?
                    .with_solver(SolverKind::Lu),
                ),
            };
            let setup = setup.elapsed().as_secs_f64();
            let mut iterations = Vec::new();
            let mut residuals = Vec::new();
            let r = time_runs(reps, || {
                let t = Instant::now();
                stepper.step()?;
                let seconds = t.elapsed().as_secs_f64();
                let o = stepper.observe();
                iterations.push(o.solver_iterations);
                residuals.push(o.residual);
                Ok(seconds)
            })?;
            write!(
                extra,
                ", \"tau\": {}, \"setup_s\": {}, \"iterations_warmup_first\": {:?}, \
                 \"residuals_warmup_first\": [{}]",
                json_num(TAU),
                json_num(setup),
                iterations,
                residuals
                    .iter()
                    .map(|&r| json_num(r))
                    .collect::<Vec<_>>()
                    .join(", ")
            )?;
            r
        }
        other => return Err(format!("unknown method {other:?}").into()),
    };
    print_record(stem, n, method, scheme, warmup, &times, rss_loaded, &extra)
}

/// Prints one measurement as the JSON line the driver reads.
#[allow(clippy::too_many_arguments)]
fn print_record(
    stem: &Path,
    n: usize,
    method: &str,
    scheme: &str,
    warmup: f64,
    times: &[f64],
    rss_loaded: Option<u64>,
    extra: &str,
) -> Result<()> {
    let name = stem
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let threads = rayon_threads();
    println!(
        "{{\"tool\": \"quadfit\", \"mesh\": \"{name}\", \"vertices\": {n}, \"method\": \"{method}\", \
         \"scheme\": \"{scheme}\", \"threads\": {threads}, \"warmup_s\": {}, \"times_s\": [{}], \"median_s\": {}, \
         \"rss_after_load_bytes\": {}, \"peak_rss_bytes\": {}{extra}}}",
        json_num(warmup),
        times
            .iter()
            .map(|&t| json_num(t))
            .collect::<Vec<_>>()
            .join(", "),
        json_num(median(times)),
        json_opt(rss_loaded),
        json_opt(peak_rss_bytes()),
    );
    Ok(())
}

/// Threads rayon uses (`RAYON_NUM_THREADS`, else the hardware threads).
fn rayon_threads() -> usize {
    std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|s| s.parse().ok())
        .filter(|&t: &usize| t > 0)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}
