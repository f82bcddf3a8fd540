//! Speed of the studies on all cores: a 100 x 100 basin of 10-s closed loops, and the
//! contraction test for one k0 on 64 radii x 256 angles.
//!
//! `cargo bench -p pendulab-core --bench analysis` (the inspector's landscapes alone:
//! `cargo bench -p pendulab-core --bench analysis -- inspect`)

use criterion::{criterion_group, criterion_main, Criterion};
use pendulab_core::analysis::{
    basin, contraction, inspect, inspect_run, BasinOptions, ContractionOptions, InspectOptions,
    Progress,
};
use pendulab_core::preset::Preset;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

fn studies(c: &mut Criterion) {
    let preset = Preset::load("ecp505-stabilize", &[]).unwrap();
    let cancel = AtomicBool::new(false);
    let report = |_: usize, _: usize| {};
    let progress = Progress {
        cancel: &cancel,
        report: &report,
        slices: None,
        shard: None,
    };
    let mut g = c.benchmark_group("analysis");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(60))
        .warm_up_time(Duration::from_secs(1));
    g.bench_function("basin 100 x 100, 10 s runs (20 decisions)", |b| {
        let opts = BasinOptions {
            n_theta: 100,
            n_theta_dot: 100,
            decisions: 20,
            ..BasinOptions::default()
        };
        b.iter(|| basin(&preset, opts, &progress).unwrap())
    });
    g.bench_function("contraction k0 = 1, 64 radii x 256 angles", |b| {
        let opts = ContractionOptions {
            k0: 1,
            radii: 64,
            angles: 256,
            r_max: Some(0.05),
        };
        b.iter(|| contraction(&preset, opts, &progress).unwrap())
    });
    g.finish();
}

/// The inspector's landscape of one decision (one prediction per grid point, on one
/// core): the ECP 505's np = 1 curve of 101 points and np = 2 map of 41 x 41.
fn inspector(c: &mut Criterion) {
    let mut g = c.benchmark_group("inspect");
    g.sample_size(20).measurement_time(Duration::from_secs(5));
    for (np, label) in [(1, "np = 1, 101 points"), (2, "np = 2, 41 x 41 points")] {
        let preset =
            Preset::load("ecp505-stabilize", &[format!("controller.n_params={np}")]).unwrap();
        let options = InspectOptions::default();
        let (ins, _) = inspect_run(&preset, 1, &options).unwrap();
        let controller = preset.build_controller();
        let nmpc = controller.nmpc().unwrap();
        g.bench_function(label, |b| {
            b.iter(|| inspect(nmpc, ins.decision.clone(), &options).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, studies, inspector);
criterion_main!(benches);
