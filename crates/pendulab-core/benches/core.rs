//! Speed of the core: one NMPC decision on every machine, one prediction, one plant
//! step, a whole run.
//!
//! `cargo bench -p pendulab-core --bench core`

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use pendulab_core::integrate::rk4_step;
use pendulab_core::machine::MACHINES;
use pendulab_core::model::{state, Ecp505, Model, Vec3};
use pendulab_core::preset::Preset;
use pendulab_core::simulation::Records;
use pendulab_core::{Controller, Target};
use std::hint::black_box;

fn decision(c: &mut Criterion) {
    for np in [1usize, 2] {
        let preset =
            Preset::load("ecp505-stabilize", &[format!("controller.n_params={np}")]).unwrap();
        let Controller::Nmpc(ctl) = preset.build_controller() else {
            unreachable!()
        };
        // A first decision (no earlier one to anchor on): the linear first iterate at
        // the target, then the optimiser, as `decide` does it.
        let x = state(&[0.0, 0.0, 0.1, 0.0]);
        c.bench_function(&format!("nmpc decision np={np} (theta = 0.1 rad)"), |b| {
            b.iter(|| ctl.decision(black_box(&x), 0))
        });
        // A decision once the section has settled: the state three intervals into the
        // run (the fourth decision's), from the target's linear first iterate.
        let mut sim = preset.build();
        let mut rec = Records::default();
        sim.run_until(3.0 * preset.controller.tau_c + 1e-9, &mut rec);
        let settled = rec
            .section
            .last()
            .expect("three decisions were taken")
            .state;
        c.bench_function(&format!("nmpc decision np={np} (settled, k = 3)"), |b| {
            b.iter(|| ctl.decision(black_box(&settled), 0))
        });
        c.bench_function(&format!("prediction with sensitivities np={np}"), |b| {
            b.iter(|| ctl.predict(black_box(&x), &Target::ORIGIN, &[0.01, 0.0][..np]))
        });
    }
}

/// The first decision of every machine's `-stabilize` preset, from its initial state.
fn machines(c: &mut Criterion) {
    for m in MACHINES {
        let preset = Preset::load(m.default_preset, &[]).unwrap();
        let Controller::Nmpc(ctl) = preset.build_controller() else {
            unreachable!()
        };
        let x = preset.initial;
        let target = preset.targets()[0];
        let np = preset.controller.n_params;
        c.bench_function(&format!("{}: decision np={np}", m.default_preset), |b| {
            b.iter(|| ctl.decision(black_box(&x), 0))
        });
        c.bench_function(&format!("{}: prediction np={np}", m.default_preset), |b| {
            b.iter(|| ctl.predict(black_box(&x), &target, &[0.0; 4][..np]))
        });
        // Every decision of the preset's run, in order, by a fresh controller (so each
        // starts from the iterate the run's own did): the figure divided by their count
        // is the mean decision along the run.
        let mut sim = preset.build();
        let mut rec = Records::default();
        sim.run_to_end(&mut rec, |_| true);
        let instants: Vec<_> = rec.section.iter().map(|s| (s.state, s.t)).collect();
        let name = format!(
            "{}: the run's {} decisions",
            m.default_preset,
            instants.len()
        );
        c.bench_function(&name, |b| {
            b.iter_batched(
                || preset.build_controller(),
                |controller| {
                    let Controller::Nmpc(mut ctl) = controller else {
                        unreachable!()
                    };
                    for (x, t) in &instants {
                        black_box(ctl.decide(x, *t));
                    }
                },
                BatchSize::SmallInput,
            )
        });
    }
}

fn plant_step(c: &mut Criterion) {
    let x = state(&[0.01, 0.02, 0.1, -0.2]);
    let ext = Vec3::zeros();
    // Through `dyn Model`, as the simulation holds its plant: the step is then the
    // library's own code (a generic instantiated here would be this crate's).
    let boxed: Box<dyn Model> = Box::new(Ecp505::nominal());
    c.bench_function("plant RK4 step", |b| {
        b.iter(|| boxed.step(black_box(&x), 0.3, &ext, 1e-3))
    });
    c.bench_function("plant RK4 step (stage by stage, dyn)", |b| {
        b.iter(|| rk4_step(black_box(&x), 1e-3, |y| boxed.derivative(y, 0.3, &ext)))
    });
}

fn closed_loop(c: &mut Criterion) {
    let preset = Preset::load("ecp505-stabilize", &["initial.theta=0.1".into()]).unwrap();
    let mut records = Records::with_capacity(10_001, 21);
    c.bench_function("10 s closed loop (10,000 steps, 20 decisions)", |b| {
        b.iter(|| {
            records.clear();
            let mut sim = preset.build();
            sim.run_to_end(&mut records, |_| true);
            black_box(sim.state())
        })
    });
}

/// A 100 s ECP 505 run with encoders, 2 ms delay and each estimator, beside the exact
/// run (the README's ratios to real time come from these).
fn sensing(c: &mut Criterion) {
    let mut g = c.benchmark_group("100 s ECP 505 run");
    g.sample_size(10);
    let runs = [
        (
            "exact state",
            "ecp505-stabilize",
            vec!["initial.theta=0.2".to_string()],
        ),
        (
            "encoders, difference",
            "ecp505-encoders",
            vec![
                "estimator.kind=\"difference\"".to_string(),
                "controller.kind=\"lqr\"".to_string(),
            ],
        ),
        (
            "encoders, kalman",
            "ecp505-encoders",
            vec!["estimator.kind=\"kalman\"".to_string()],
        ),
        ("encoders, ekf", "ecp505-encoders", vec![]),
    ];
    for (label, name, mut set) in runs {
        set.push("simulation.duration=100".into());
        let preset = Preset::load(name, &set).unwrap();
        g.bench_function(label, |b| {
            b.iter(|| {
                let mut sim = preset.build();
                sim.run_to_end(&mut pendulab_core::simulation::Discard, |_| true);
                black_box(sim.state())
            })
        });
    }
    g.finish();
}

criterion_group!(
    benches,
    decision,
    machines,
    plant_step,
    closed_loop,
    sensing
);
criterion_main!(benches);
