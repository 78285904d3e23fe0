//! Time of one flow step (operator refresh + sparse solve) at τ = 1e-3 on unit icospheres
//! (`cargo bench --bench flow_step`).
//!
//! - mean curvature flow, 164k vertices (level 7): sparse LU and BiCGStab-ILU(1);
//! - mean curvature flow, 655k vertices (level 8): BiCGStab-ILU(1) (LU, 13 s and 4.2 GB a step,
//!   is measured once by `examples/flow_step_timing.rs` rather than sampled here);
//! - Willmore flow, 41k vertices (level 6): sparse LU (BiCGStab does not converge on the
//!   fourth-order system at this τ; the 164k LU step, 7 s and 2.4 GB, is in
//!   `examples/flow_step_timing.rs`).
//!
//! With `QUADFIT_BENCH_LARGE=1` it also samples the large direct solves: Willmore LU at 164k
//! and 655k vertices (≈ 74 s a step at 655k: about 15 minutes) and MCF LU at 655k.
//!
//! Each sample runs one step of a flow that keeps going, so later samples see a slightly
//! smaller sphere; the per-step work is the same.

use criterion::{criterion_group, criterion_main, Criterion, SamplingMode, Throughput};
use quadfit::flows::{Flow, FlowKind, FlowOptions, SolverKind};
use quadfit::mesh::shapes::icosphere;
use std::time::Duration;

fn flow(level: u32, kind: FlowKind, solver: SolverKind) -> Flow {
    let mut options = FlowOptions::new(kind, 1e-3);
    options.solver = Some(solver);
    Flow::new(icosphere(level, 1.0), options).expect("icospheres are valid flow inputs")
}

fn bench(c: &mut Criterion, name: &str, level: u32, kind: FlowKind, solvers: &[SolverKind]) {
    let mut group = c.benchmark_group(name);
    group
        .sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(20));
    for &solver in solvers {
        let mut f = flow(level, kind, solver);
        group.throughput(Throughput::Elements(f.mesh().vertex_count() as u64));
        group.bench_function(format!("{solver:?}"), |b| {
            b.iter(|| f.step().expect("the flow step succeeds"))
        });
    }
    group.finish();
}

fn flow_step(c: &mut Criterion) {
    bench(
        c,
        "mcf_164k",
        7,
        FlowKind::MeanCurvature,
        &[SolverKind::Lu, SolverKind::BiCgStab],
    );
    bench(
        c,
        "mcf_655k",
        8,
        FlowKind::MeanCurvature,
        &[SolverKind::BiCgStab],
    );
    bench(c, "willmore_41k", 6, FlowKind::Willmore, &[SolverKind::Lu]);
    if std::env::var_os("QUADFIT_BENCH_LARGE").is_some_and(|v| v == "1") {
        bench(c, "willmore_164k", 7, FlowKind::Willmore, &[SolverKind::Lu]);
        bench(
            c,
            "mcf_655k_lu",
            8,
            FlowKind::MeanCurvature,
            &[SolverKind::Lu],
        );
        bench(c, "willmore_655k", 8, FlowKind::Willmore, &[SolverKind::Lu]);
    }
}

criterion_group!(benches, flow_step);
criterion_main!(benches);
