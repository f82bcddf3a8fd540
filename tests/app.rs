//! The desktop app under egui_kittest: interactions, and snapshots rendered with wgpu
//! (Mesa's software rasteriser on a machine without a GPU).

use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use pendulab::app::worker::Command;
use pendulab::app::PendulabApp;
use pendulab_core::preset::Preset;
use pendulab_core::Controller;

const SIZE: egui::Vec2 = egui::vec2(1280.0, 800.0);

fn app(name: &str) -> PendulabApp {
    PendulabApp::headless(Preset::load(name, &[]).unwrap(), name)
}

fn harness(app: PendulabApp) -> Harness<'static, PendulabApp> {
    Harness::builder()
        .with_size(SIZE)
        .with_pixels_per_point(1.0)
        .build_eframe(|_| app)
}

fn wgpu_harness(app: PendulabApp) -> Harness<'static, PendulabApp> {
    pendulab::render::ensure_adapter().expect("snapshot tests need a wgpu adapter");
    Harness::builder()
        .with_size(SIZE)
        .with_pixels_per_point(1.0)
        .wgpu()
        .build_eframe(|_| app)
}

fn sim_time(h: &Harness<'_, PendulabApp>) -> f64 {
    h.state().inline_worker().unwrap().simulation().time()
}

#[test]
fn step_advances_exactly_one_tau_c_and_play_pause_reset_behave() {
    let mut h = harness(app("ecp505-stabilize"));
    assert_eq!(sim_time(&h), 0.0);
    h.get_by_label("Step").click();
    h.run();
    assert!((sim_time(&h) - 0.5).abs() < 1e-9, "t = {}", sim_time(&h));
    assert_eq!(h.state().history.section.len(), 1);
    h.get_by_label("Step").click();
    h.run();
    assert!((sim_time(&h) - 1.0).abs() < 1e-9);

    // Play runs on the deterministic clock: 1/60 s of simulated time per frame at 1x.
    h.get_by_label("Play").click();
    h.run_steps(30);
    let t = sim_time(&h);
    assert!(t > 1.3 && t < 1.6, "t = {t}");
    assert_eq!(h.state().status_text(), "running");
    h.get_by_label("Pause").click();
    h.run_steps(2);
    let held = sim_time(&h);
    h.run_steps(10);
    assert_eq!(sim_time(&h), held, "paused means paused");

    h.get_by_label("Reset").click();
    h.run();
    assert_eq!(sim_time(&h), 0.0);
    assert!(h.state().history.is_empty());
    assert_eq!(
        h.state().inline_worker().unwrap().simulation().state()[2],
        0.3
    );
}

#[test]
fn keyboard_shortcuts_step_play_and_reset() {
    let mut h = harness(app("ecp505-stabilize"));
    h.key_press(egui::Key::S);
    h.run();
    assert!((sim_time(&h) - 0.5).abs() < 1e-9);
    h.key_press(egui::Key::Space);
    h.run_steps(6);
    assert!(sim_time(&h) > 0.55);
    h.key_press(egui::Key::R);
    h.run();
    assert_eq!(sim_time(&h), 0.0);
}

fn set_field(h: &mut Harness<'_, PendulabApp>, label: &str, text: &str) {
    // Focus the field, select all of it, type over it, commit with Enter.
    h.get_by_label(label).focus();
    h.run();
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.run();
    h.get_by_label(label).type_text(text);
    h.run();
    h.key_press(egui::Key::Enter);
    h.run();
}

#[test]
fn tau_c_edits_reach_the_controller_at_the_next_decision() {
    let mut h = harness(app("ecp505-stabilize"));
    h.get_by_label("Step").click();
    h.run();
    set_field(&mut h, "tau_c", "0.3");
    assert_eq!(h.state().preset.controller.tau_c, 0.3);
    let sim = h.state().inline_worker().unwrap().simulation();
    assert!(sim.has_pending_controller());
    assert_eq!(sim.controller.tau_c(), 0.5, "not before the next t_k");
    // The next Step crosses t_k = 0.5, where the change lands: the following decision
    // comes 0.3 s later.
    h.get_by_label("Step").click();
    h.run();
    let times: Vec<f64> = h
        .state()
        .history
        .section
        .iter()
        .map(|p| (p.t * 1e6).round() / 1e6)
        .collect();
    assert_eq!(times, vec![0.0, 0.5, 0.8]);
    let Controller::Nmpc(n) = &h.state().inline_worker().unwrap().simulation().controller else {
        panic!("nmpc")
    };
    assert_eq!(n.config().tau_c, 0.3);
}

#[test]
fn invalid_values_are_refused_with_the_reason_and_never_reach_the_simulation() {
    let mut h = harness(app("ecp505-stabilize"));
    set_field(&mut h, "m1", "-1");
    assert_eq!(h.state().preset.plant_value("m1").unwrap(), 0.2);
    let worker = h.state().inline_worker().unwrap();
    assert_eq!(worker.preset().plant_value("m1"), Some(0.2));
    h.get_by_label_contains("plant.m1 = -1 refused: a mass must be in [0.000001, 10000] kg");

    set_field(&mut h, "tau_c", "0.001");
    assert_eq!(h.state().preset.controller.tau_c, 0.5);
    h.get_by_label_contains("tau_c must be more than two plant steps");
    assert!(!h
        .state()
        .inline_worker()
        .unwrap()
        .simulation()
        .has_pending_controller());

    set_field(&mut h, "m2", "heavy");
    assert_eq!(h.state().preset.plant_value("m2").unwrap(), 1.8);
    h.get_by_label_contains("is not a number");

    // A valid value is taken at once by the plant.
    set_field(&mut h, "m2", "1.7");
    let worker = h.state().inline_worker().unwrap();
    assert_eq!(worker.preset().plant_value("m2"), Some(1.7));
    let x = pendulab_core::State::zeros();
    let want = pendulab_core::Ecp505::new(pendulab_core::Ecp505Params {
        m2: 1.7,
        ..pendulab_core::Ecp505Params::NOMINAL
    });
    use pendulab_core::Model;
    assert_eq!(
        worker.simulation().plant.mass_matrix(&x),
        want.mass_matrix(&x)
    );
}

#[test]
fn a_bad_preset_shows_what_is_wrong_and_changes_nothing() {
    let mut h = harness(app("ecp505-stabilize"));
    h.get_by_label("Step").click();
    h.run();
    let before = h.state().preset.clone();
    let err = h
        .state_mut()
        .load_preset_text("name = \"x\"\n[plant]\nm1 = 0.2\nmass = 3\n", "bad.toml")
        .unwrap_err();
    assert!(
        err.contains("bad.toml:4") && err.contains("plant.mass"),
        "{err}"
    );
    h.run();
    h.get_by_label_contains("bad.toml:4: field `plant.mass`");
    assert_eq!(h.state().preset, before);
    assert!(
        (sim_time(&h) - 0.5).abs() < 1e-9,
        "the run goes on untouched"
    );
}

#[test]
fn a_panic_in_the_simulation_is_shown_and_reset_recovers() {
    let mut h = harness(app("ecp505-stabilize"));
    h.state_mut().command(Command::Crash);
    h.run();
    assert_eq!(h.state().status_text(), "error");
    h.get_by_label_contains("the simulation stopped");
    h.get_by_label("Reset").click();
    h.run();
    assert!(h.state().sim_error.is_none());
    h.get_by_label("Step").click();
    h.run();
    assert!((sim_time(&h) - 0.5).abs() < 1e-9);
}

#[test]
fn a_fall_stops_cleanly_with_its_status() {
    let mut a = app("ecp505-open-loop");
    a.advance(5.0);
    let mut h = harness(a);
    h.run();
    assert!(
        h.state().status_text().starts_with("slide limit at t = "),
        "{}",
        h.state().status_text()
    );
    assert!(h
        .state()
        .history
        .samples()
        .all(|s| s.1.iter().all(|v| v.is_finite())));
}

#[test]
fn snapshot_main_window_at_t0() {
    let mut h = wgpu_harness(app("ecp505-stabilize"));
    h.run();
    h.snapshot("main_window_t0");
}

#[test]
fn snapshot_main_window_after_3s_of_stabilise() {
    let mut a = app("ecp505-stabilize");
    a.advance(3.0);
    let mut h = wgpu_harness(a);
    h.run();
    h.snapshot("main_window_stabilise_3s");
}

#[test]
fn snapshot_poincare_section_of_the_limit_cycle() {
    let mut a = app("ecp505-limit-cycle");
    a.advance(10.0);
    let preset = a.preset.clone();
    let history = a.history.clone();
    pendulab::render::ensure_adapter().expect("snapshot tests need a wgpu adapter");
    let mut h = Harness::builder()
        .with_size(egui::vec2(480.0, 420.0))
        .with_pixels_per_point(1.0)
        .wgpu()
        .build_ui(move |ui| {
            pendulab::app::plots::section_plot(ui, &history, &preset, 400.0, 0, None)
        });
    h.run();
    h.snapshot("poincare_limit_cycle");
}

#[test]
fn analysis_tab_runs_a_study_in_the_background_and_loads_a_cell() {
    let mut h = harness(app("ecp505-stabilize"));
    h.get_by_label("Analysis").click();
    h.run();
    assert!(h.state().analysis_shown);
    {
        let tab = &mut h.state_mut().analysis;
        tab.kind = pendulab::app::analysis_tab::Kind::Basin;
        tab.basin.n_theta = 5;
        tab.basin.n_theta_dot = 5;
        tab.basin.decisions = 8;
    }
    h.run();
    h.get_by_label("Run").click();
    h.step();
    h.step();
    assert!(h.state().analysis.running() || h.state().analysis.result.is_some());
    h.state_mut().analysis.wait();
    h.run();
    let tab = &h.state().analysis;
    let Some((pendulab::study::AnalysisResult::Basin(g), _)) = &tab.result else {
        panic!("a basin result: {:?}", tab.message)
    };
    assert_eq!(g.cells.len(), 25);
    h.get_by_label_contains("click to load it into the live simulation");
    // A cell becomes a live run from that initial state.
    let case = h.state().analysis.case(4, 0).unwrap();
    assert_eq!((case.initial[2], case.initial[3]), (0.6, -2.0));
}

#[test]
fn analysis_cancel_keeps_the_previous_result() {
    let mut h = harness(app("ecp505-stabilize"));
    h.get_by_label("Analysis").click();
    h.run();
    h.state_mut().analysis.kind = pendulab::app::analysis_tab::Kind::Basin;
    h.state_mut().analysis.basin.n_theta = 200;
    h.state_mut().analysis.basin.n_theta_dot = 200;
    h.run();
    h.get_by_label("Run").click();
    h.step();
    h.step();
    h.get_by_label("Cancel").click();
    h.step();
    h.state_mut().analysis.wait();
    h.run();
    assert!(h.state().analysis.result.is_none());
    assert!(h
        .state()
        .analysis
        .message
        .as_deref()
        .unwrap_or("")
        .contains("cancelled"));
}

#[test]
fn snapshot_analysis_tab_with_a_basin() {
    let mut a = app("ecp505-stabilize");
    a.analysis_shown = true;
    a.analysis.kind = pendulab::app::analysis_tab::Kind::Basin;
    a.analysis.basin.n_theta = 15;
    a.analysis.basin.n_theta_dot = 15;
    a.analysis.basin.decisions = 10;
    let preset = a.preset.clone();
    a.analysis.start(&preset, &egui::Context::default());
    a.analysis.wait();
    let mut h = wgpu_harness(a);
    h.run();
    h.snapshot("analysis_basin");
}
