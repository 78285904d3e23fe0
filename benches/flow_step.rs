//! Time of one flow step at τ = 1e-3 on unit icospheres (`cargo bench --bench flow_step`).
//!
//! `Energy` is the default energy step (`docs/design.md` 4.1: exact gradient, SPD Cholesky
//! solve, line search with redistribution); `Lu` and `BiCgStab` are the semi-implicit schemes with
//! that solver.
//!
//! - mean curvature flow, 164k vertices (level 7): energy step, semi-implicit LU and BiCGStab;
//! - mean curvature flow, 655k vertices (level 8): energy step, semi-implicit BiCGStab;
//! - Willmore flow, 41k vertices (level 6): energy step, semi-implicit LU.
//!
//! With `QUADFIT_BENCH_LARGE=1` it also samples Willmore at 164k (energy, LU) and 655k (energy)
//! and semi-implicit MCF LU at 655k. One-off timings with peak memory:
//! `bench/timing/flow_step_timing.rs`.
//!
//! Each sample runs one step of a flow that keeps going, so later samples see a slightly
//! smaller sphere; the per-step work is the same.

use criterion::{criterion_group, criterion_main, Criterion, SamplingMode, Throughput};
use quadfit::flows::{Flow, FlowKind, FlowOptions, SolverKind, Stepping};
use quadfit::mesh::shapes::icosphere;
use std::time::Duration;

/// How a step is computed: the energy step, or a semi-implicit scheme with a solver.
#[derive(Debug, Clone, Copy)]
enum Method {
    Energy,
    Lu,
    BiCgStab,
}

fn flow(level: u32, kind: FlowKind, method: Method) -> Flow {
    let mut options = FlowOptions::new(kind, 1e-3);
    match method {
        Method::Energy => {}
        Method::Lu | Method::BiCgStab => {
            options.stepping = Stepping::SemiImplicit;
            options.solver = Some(match method {
                Method::Lu => SolverKind::Lu,
                _ => SolverKind::BiCgStab,
            });
        }
    }
    Flow::new(icosphere(level, 1.0), options).expect("icospheres are valid flow inputs")
}

fn bench(c: &mut Criterion, name: &str, level: u32, kind: FlowKind, methods: &[Method]) {
    let mut group = c.benchmark_group(name);
    group
        .sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(20));
    for &method in methods {
        let mut f = flow(level, kind, method);
        group.throughput(Throughput::Elements(f.mesh().vertex_count() as u64));
        group.bench_function(format!("{method:?}"), |b| {
            b.iter(|| f.step().expect("the flow step succeeds"))
        });
    }
    group.finish();
}

fn flow_step(c: &mut Criterion) {
    use Method::*;
    bench(
        c,
        "mcf_164k",
        7,
        FlowKind::MeanCurvature,
        &[Energy, Lu, BiCgStab],
    );
    bench(
        c,
        "mcf_655k",
        8,
        FlowKind::MeanCurvature,
        &[Energy, BiCgStab],
    );
    bench(c, "willmore_41k", 6, FlowKind::Willmore, &[Energy, Lu]);
    if std::env::var_os("QUADFIT_BENCH_LARGE").is_some_and(|v| v == "1") {
        bench(c, "willmore_164k", 7, FlowKind::Willmore, &[Energy, Lu]);
        bench(c, "mcf_655k_lu", 8, FlowKind::MeanCurvature, &[Lu]);
        bench(c, "willmore_655k", 8, FlowKind::Willmore, &[Energy]);
    }
}

criterion_group!(benches, flow_step);
criterion_main!(benches);
