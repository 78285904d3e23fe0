//! Throughput of the operator assembly (`cargo bench --bench assembly`).
//!
//! Meshes: icospheres of levels 5, 7 and 8 (10 242 / 163 842 / 655 362 vertices) and a
//! valence-irregular sphere built from icosphere level 7 (`valence_irregular`, default options,
//! seed 1). For each mesh, one criterion group with these benchmarks:
//!
//! - `assemble`: `Operators::assemble` — the stencil pass (Δ, □, ∇, ◇ and curvatures of every
//!   vertex), written sorted so the stencil arrays are the CSR values;
//! - `assemble_scalar`: `Operators::assemble_scalar` — Δ and □ only (the target:
//!   Δ + □ at 655k in no more time than libigl's `cotmatrix`);
//! - `refresh`: `Operators::refresh` (scalar operators) for positions scaled by 1.001 — values
//!   only, the pattern and the neighbourhood plans are kept;
//! - `stencils`: the per-vertex curvature pass `compute_stencils` alone (all four operators).
//!
//! Throughput is in vertices, so criterion prints vertices/s. The output of `assemble` and
//! `stencils` is dropped outside the timed region. Sample size 10 with short warm-up and
//! measurement times and flat sampling for the large meshes keep the whole run to a few minutes
//! on a 2-core machine.

use criterion::measurement::WallTime;
use criterion::{
    criterion_group, criterion_main, BenchmarkGroup, Criterion, SamplingMode, Throughput,
};
use quadfit::mesh::shapes::{icosphere, valence_irregular, IrregularOptions, Sphere};
use quadfit::mesh::{Connectivity, TriMesh};
use quadfit::stencil::{compute_stencils, FitOptions};
use quadfit_assembly::Operators;
use std::hint::black_box;
use std::time::Duration;

/// One benchmark mesh and its timing budget.
struct Case {
    name: String,
    mesh: TriMesh,
    /// Criterion measurement time per benchmark.
    measurement: Duration,
    /// Whether to use flat sampling (every sample the same iteration count), for slow routines.
    flat: bool,
}

fn icosphere_case(level: u32, measurement: Duration, flat: bool) -> Case {
    let mesh = icosphere(level, 1.0);
    Case {
        name: format!("icosphere{level}_{}v", mesh.vertex_count()),
        mesh,
        measurement,
        flat,
    }
}

fn irregular_case(level: u32, measurement: Duration) -> Case {
    let sphere = Sphere {
        center: [0.0; 3],
        radius: 1.0,
    };
    let mesh = valence_irregular(
        &icosphere(level, 1.0),
        &sphere,
        1,
        &IrregularOptions::default(),
    );
    Case {
        name: format!("irregular{level}_{}v", mesh.vertex_count()),
        mesh,
        measurement,
        flat: true,
    }
}

/// The same mesh with every vertex scaled by `factor` (same connectivity).
fn scaled(mesh: &TriMesh, factor: f64) -> TriMesh {
    let mut moved = mesh.clone();
    let positions = mesh
        .positions()
        .iter()
        .map(|p| p.map(|x| x * factor))
        .collect();
    moved
        .set_positions(positions)
        .expect("scaling keeps the vertex count");
    moved
}

fn configure(group: &mut BenchmarkGroup<'_, WallTime>, case: &Case) {
    group
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(case.measurement)
        .throughput(Throughput::Elements(case.mesh.vertex_count() as u64));
    if case.flat {
        group.sampling_mode(SamplingMode::Flat);
    }
}

fn bench_case(c: &mut Criterion, case: &Case) {
    let mesh = &case.mesh;
    let conn = Connectivity::build(mesh).expect("benchmark meshes are manifold");
    let opts = FitOptions::default();
    let mut group = c.benchmark_group(&case.name);
    configure(&mut group, case);

    group.bench_function("assemble", |b| {
        b.iter_with_large_drop(|| Operators::assemble(black_box(mesh), &conn, &opts))
    });
    group.bench_function("assemble_scalar", |b| {
        b.iter_with_large_drop(|| Operators::assemble_scalar(black_box(mesh), &conn, &opts))
    });

    let moved = scaled(mesh, 1.001);
    let mut ops = Operators::assemble_scalar(mesh, &conn, &opts);
    let pattern = ops.laplace().col_idx().to_vec();
    group.bench_function("refresh", |b| {
        b.iter(|| {
            ops.refresh(black_box(&moved), &conn)
                .expect("same vertex count and connectivity")
        })
    });
    assert_eq!(
        ops.laplace().col_idx(),
        &pattern[..],
        "refresh kept the pattern"
    );
    assert_eq!(ops.gh().nnz(), pattern.len());
    drop(ops);

    group.bench_function("stencils", |b| {
        b.iter_with_large_drop(|| compute_stencils(black_box(mesh), &conn, &opts))
    });
    group.finish();
}

fn assembly(c: &mut Criterion) {
    let secs = Duration::from_secs;
    // Budgets from ~2.3 µs/vertex for a full assembly on 2 threads: level 7 ≈ 0.4 s and
    // level 8 ≈ 1.5 s per iteration, so 10 flat samples of one iteration fit.
    bench_case(c, &icosphere_case(5, secs(3), false));
    bench_case(c, &icosphere_case(7, secs(6), true));
    bench_case(c, &irregular_case(7, secs(6)));
    bench_case(c, &icosphere_case(8, secs(20), true));
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = assembly
}
criterion_main!(benches);
