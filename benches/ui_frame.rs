//! Building one UI frame (layout and tessellation inputs, CPU only, no rendering) with
//! ten minutes of history recorded at 1 kHz.
//!
//! `cargo bench --bench ui_frame`

use criterion::{criterion_group, criterion_main, Criterion};
use pendulab::app::PendulabApp;
use pendulab_core::preset::Preset;

fn frame(c: &mut Criterion) {
    let preset = Preset::load("ecp505-disturbance", &[]).unwrap();
    let mut app = PendulabApp::headless(preset, "ecp505-disturbance");
    app.advance(600.0);
    assert!(app.history().len() >= 500_000, "{}", app.history().len());
    for window in ["10 s", "all"] {
        let mut harness = egui_kittest::Harness::builder()
            .with_size(egui::vec2(1400.0, 900.0))
            .build_eframe(|_| PendulabApp::headless(Preset::default(), "x"));
        *harness.state_mut() = clone_app(&app);
        if window == "all" {
            harness.state_mut().set_window_all();
        }
        harness.run_steps(2);
        c.bench_function(
            &format!("UI frame, 10 min of history, window {window}"),
            |b| b.iter(|| harness.step()),
        );
    }
}

fn clone_app(app: &PendulabApp) -> PendulabApp {
    let mut a = PendulabApp::headless(app.preset().clone(), "bench");
    a.run.main.history = app.history().clone();
    a.run.time = app.time();
    a
}

criterion_group!(benches, frame);
criterion_main!(benches);
