//! The desktop app under egui_kittest: interactions, and snapshots rendered with wgpu
//! (Mesa's software rasteriser on a machine without a GPU).

use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use pendulab::app::worker::Command;
use pendulab::app::PendulabApp;
use pendulab_core::preset::Preset;
use pendulab_core::Controller;

/// The app's default window size: wide enough for both side panels.
const SIZE: egui::Vec2 = egui::vec2(1400.0, 900.0);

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
    assert_eq!(h.state().history().section.len(), 1);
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
    assert!(h.state().history().is_empty());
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
    assert_eq!(h.state().preset().controller.tau_c, 0.3);
    let sim = h.state().inline_worker().unwrap().simulation();
    assert!(sim.has_pending_controller());
    assert_eq!(sim.controller.tau_c(), 0.5, "not before the next t_k");
    // The next Step crosses t_k = 0.5, where the change lands: the following decision
    // comes 0.3 s later.
    h.get_by_label("Step").click();
    h.run();
    let times: Vec<f64> = h
        .state()
        .history()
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
    assert_eq!(h.state().preset().plant_value("m1").unwrap(), 0.2);
    let worker = h.state().inline_worker().unwrap();
    assert_eq!(worker.preset().plant_value("m1"), Some(0.2));
    h.get_by_label_contains("plant.m1 = -1 refused: a mass must be in [0.000001, 10000] kg");

    set_field(&mut h, "tau_c", "0.001");
    assert_eq!(h.state().preset().controller.tau_c, 0.5);
    h.get_by_label_contains("tau_c must be more than two plant steps");
    assert!(!h
        .state()
        .inline_worker()
        .unwrap()
        .simulation()
        .has_pending_controller());

    set_field(&mut h, "m2", "heavy");
    assert_eq!(h.state().preset().plant_value("m2").unwrap(), 1.8);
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
    let before = h.state().preset().clone();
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
    assert_eq!(h.state().preset(), &before);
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
    assert!(h.state().run.sim_error.is_none());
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
        .history()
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
    let preset = a.preset().clone();
    let history = a.history().clone();
    pendulab::render::ensure_adapter().expect("snapshot tests need a wgpu adapter");
    let mut h = Harness::builder()
        .with_size(egui::vec2(480.0, 420.0))
        .with_pixels_per_point(1.0)
        .wgpu()
        .build_ui(move |ui| {
            pendulab::app::plots::section_plot(
                ui,
                &pendulab::app::plots::SectionPlot {
                    history: &history,
                    preset: &preset,
                    height: 400.0,
                    pair: 0,
                    cursor: None,
                    other: None,
                    overlay: None,
                },
            );
        });
    h.run();
    h.snapshot("poincare_limit_cycle");
}

#[test]
fn analysis_tab_runs_a_study_in_the_background_and_loads_a_cell() {
    let mut h = harness(app("ecp505-stabilize"));
    h.get_by_label("Analysis").click();
    h.run();
    assert!(h.state().tools.analysis_shown);
    {
        let tab = &mut h.state_mut().tools.analysis;
        tab.kind = pendulab::app::analysis_tab::Kind::Basin;
        tab.basin.n_theta = 5;
        tab.basin.n_theta_dot = 5;
        tab.basin.decisions = 8;
    }
    h.run();
    h.get_by_label("Run").click();
    h.step();
    h.step();
    assert!(h.state().tools.analysis.running() || h.state().tools.analysis.result.is_some());
    h.state_mut().tools.analysis.wait();
    h.run();
    let tab = &h.state().tools.analysis;
    let Some((pendulab_lab::study::AnalysisResult::Basin(g), _)) = &tab.result else {
        panic!("a basin result: {:?}", tab.message)
    };
    assert_eq!(g.cells.len(), 25);
    h.get_by_label_contains("click to load it into the live simulation");
    // A cell becomes a live run from that initial state.
    let case = h.state().tools.analysis.case(4, 0).unwrap();
    assert_eq!((case.initial[2], case.initial[3]), (0.6, -2.0));
}

#[test]
fn analysis_cancel_keeps_the_previous_result() {
    let mut h = harness(app("ecp505-stabilize"));
    h.get_by_label("Analysis").click();
    h.run();
    h.state_mut().tools.analysis.kind = pendulab::app::analysis_tab::Kind::Basin;
    h.state_mut().tools.analysis.basin.n_theta = 200;
    h.state_mut().tools.analysis.basin.n_theta_dot = 200;
    h.run();
    h.get_by_label("Run").click();
    h.step();
    h.step();
    h.get_by_label("Cancel").click();
    h.step();
    h.state_mut().tools.analysis.wait();
    h.run();
    assert!(h.state().tools.analysis.result.is_none());
    assert!(h
        .state()
        .tools
        .analysis
        .message
        .as_deref()
        .unwrap_or("")
        .contains("cancelled"));
}

#[test]
fn snapshot_analysis_tab_with_a_basin() {
    let mut a = app("ecp505-stabilize");
    a.tools.analysis_shown = true;
    a.tools.analysis.kind = pendulab::app::analysis_tab::Kind::Basin;
    a.tools.analysis.basin.n_theta = 15;
    a.tools.analysis.basin.n_theta_dot = 15;
    a.tools.analysis.basin.decisions = 10;
    let preset = a.preset().clone();
    a.tools.analysis.start(&preset, &egui::Context::default());
    a.tools.analysis.wait();
    let mut h = wgpu_harness(a);
    h.run();
    h.snapshot("analysis_basin");
}

#[test]
fn pause_acts_at_once_at_max_speed() {
    let preset = Preset::load("ecp505-disturbance", &["simulation.duration=1e5".into()]).unwrap();
    let mut h = Harness::builder()
        .with_size(SIZE)
        .with_pixels_per_point(1.0)
        .build_eframe(move |cc| PendulabApp::threaded(preset, "max", cc.egui_ctx.clone()));
    h.state_mut()
        .command(Command::Speed(pendulab::app::Speed::Max));
    h.get_by_label("Play").click();
    for _ in 0..30 {
        h.step();
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    assert!(
        h.state().time() > 1.0,
        "max speed runs: t = {}",
        h.state().time()
    );
    h.get_by_label("Pause").click();
    h.step();
    // The next frame already shows the click.
    assert!(!h.state().run.playing);
    assert_ne!(h.state().status_text(), "running");
    // The frame after shows Play, whatever batches made before the click bring.
    h.step();
    h.get_by_label("Play");
    // And the simulation does stop: what was in flight arrives, then nothing more.
    for _ in 0..20 {
        h.step();
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let held = h.state().time();
    for _ in 0..20 {
        h.step();
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    assert_eq!(h.state().time(), held, "paused means paused");
    assert!(h.state().history().len() <= pendulab::app::history::CAPACITY);
}

#[test]
fn dragging_a_time_plot_pans_it_and_a_double_click_follows_the_run_again() {
    let mut a = app("ecp505-stabilize");
    a.advance(12.0);
    // Frames 1/60 s apart, so two clicks make a double click.
    let mut h = Harness::builder()
        .with_size(SIZE)
        .with_pixels_per_point(1.0)
        .with_step_dt(1.0 / 60.0)
        .build_eframe(|_| a);
    h.run();
    assert_eq!(h.state().chosen_time_range(), None, "following the run");
    // The middle of the first time plot.
    let plots = h.state().drawn().plots.expect("plots drawn");
    let at = egui::pos2(plots.center().x, plots.top() + 0.12 * plots.height());
    h.drag_at(at);
    h.step();
    h.hover_at(at + egui::vec2(-120.0, 0.0));
    h.step();
    h.drop_at(at + egui::vec2(-120.0, 0.0));
    h.run();
    let (t0, t1) = h.state().chosen_time_range().expect("a chosen range");
    // Dragging left shows later times: the range moved right of the followed window.
    assert!(t1 > 12.2 && t0 > 2.0, "({t0}, {t1})");
    // It stays where the user put it while the run goes on.
    h.get_by_label("Step").click();
    h.run();
    assert_eq!(h.state().chosen_time_range(), Some((t0, t1)));
    h.hover_at(at);
    h.step();
    for pressed in [true, false, true, false] {
        h.event(egui::Event::PointerButton {
            pos: at,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: egui::Modifiers::NONE,
        });
        h.step();
    }
    h.run();
    assert_eq!(
        h.state().chosen_time_range(),
        None,
        "a double click follows again"
    );
}

#[test]
fn file_actions_have_a_path_field_and_show_failures_in_the_window() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(app("cart-pole-stabilize"));
    h.get_by_label("Save...").click();
    h.run();
    h.get_by_label_contains("Save the settings as a preset");
    let field = h.get_by_label("file");
    assert!(
        field.value().unwrap().ends_with("preset.toml"),
        "a default path"
    );
    let target = dir.path().join("saved.toml");
    // Enter in the field (or the Save button) saves.
    set_field(&mut h, "file", target.to_str().unwrap());
    let saved = Preset::load(target.to_str().unwrap(), &[]).unwrap();
    assert_eq!(&saved, h.state().preset(), "the preset round-trips");
    assert!(h.state().host.prompt.is_none(), "the window closed");
    h.get_by_label_contains("saved");
    // A path that cannot be written: the window stays with the reason.
    h.get_by_label("Export CSV...").click();
    h.run();
    let blocked = dir.path().join("saved.toml").join("sub");
    set_field(&mut h, "folder", blocked.to_str().unwrap());
    assert!(
        h.state()
            .host
            .prompt
            .as_ref()
            .is_some_and(|p| p.error.is_some()),
        "still open with the error"
    );
    assert!(!h
        .get_all_by_label_contains("saved.toml")
        .collect::<Vec<_>>()
        .is_empty());
    h.get_by_label("Cancel").click();
    h.run();
    assert!(h.state().host.prompt.is_none());
    // Export into a new folder writes both files with the machine's columns.
    h.get_by_label("Export CSV...").click();
    h.run();
    let out = dir.path().join("export");
    h.get_by_label("folder").focus();
    h.run();
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.run();
    h.get_by_label("folder").type_text(out.to_str().unwrap());
    h.run();
    h.get_by_label("Export").click();
    h.run();
    let traj = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    assert!(
        traj.starts_with("t,x,x_dot,theta,theta_dot,force,x_ref,torque"),
        "{traj}"
    );
}

#[test]
fn path_windows_take_their_prefilled_path_with_enter_close_with_esc_and_ask_before_making_folders()
{
    let dir = tempfile::tempdir().unwrap();
    let here = std::env::current_dir().unwrap();
    let mut h = harness(app("ecp505-stabilize"));
    // Esc closes a window and does nothing.
    h.key_press(egui::Key::W);
    h.run();
    assert!(h.state().host.prompt.is_some(), "W opens Save");
    h.key_press(egui::Key::Escape);
    h.run();
    assert!(h.state().host.prompt.is_none(), "Esc closes it");
    // Enter takes the prefilled path as it stands (the field has focus from the start).
    h.key_press(egui::Key::W);
    h.run();
    let prefilled = h.state().host.prompt.as_ref().unwrap().path.clone();
    assert_eq!(
        std::path::PathBuf::from(&prefilled),
        here.join("preset.toml")
    );
    let target = dir.path().join("prefilled.toml");
    h.state_mut().host.prompt.as_mut().unwrap().path = target.display().to_string();
    h.run();
    h.key_press(egui::Key::Enter);
    h.run();
    assert!(target.is_file(), "Enter saved to the path in the field");
    assert!(h.state().host.prompt.is_none());
    // A path in a folder that does not exist: asked first, nothing made until then.
    let deep = dir.path().join("new").join("deeper").join("p.toml");
    h.key_press(egui::Key::W);
    h.run();
    h.state_mut().host.prompt.as_mut().unwrap().path = deep.display().to_string();
    h.run();
    h.key_press(egui::Key::Enter);
    h.run();
    assert!(
        !dir.path().join("new").exists(),
        "no folder made without asking"
    );
    h.get_by_label_contains("does not exist");
    h.get_by_label("Create the folder and save").click();
    h.run();
    assert!(deep.is_file(), "made and saved once asked");
    assert!(h.state().host.prompt.is_none());
}

#[test]
fn the_machine_menu_loads_a_machines_default_preset_and_presets_explain_themselves() {
    let mut h = harness(app("ecp505-stabilize"));
    h.get_by_label("Machine").click();
    h.run();
    h.get_by_label("double cart-pole").click();
    h.run();
    assert_eq!(h.state().preset().machine.id, "double-cart-pole");
    assert_eq!(h.state().run.label, "double-cart-pole-stabilize");
    assert_eq!(h.state().history().n_state(), 6);
    // The panels follow the machine: its parameters and its state.
    h.get_by_label("m0");
    h.get_by_label("theta2_dot_f");
    // The description is shown above the scene.
    assert!(h
        .get_all_by_label_contains("Two degrees of under-actuation")
        .next()
        .is_some());
    // And on hover in the preset menu.
    h.get_by_label("Preset").click();
    h.run();
    h.get_by_label("furuta-no-zoh").hover();
    h.run();
    h.get_by_label_contains("without zero-order-hold compensation");
}

#[test]
fn at_start_the_app_says_how_to_play() {
    let mut h = harness(app("pendubot-stabilize"));
    h.run();
    h.get_by_label_contains("Space: play/pause");
}

/// A machine's scene alone, after `t` seconds of its default preset.
fn scene_harness(name: &str, t: f64) -> Harness<'static> {
    let mut a = app(name);
    a.advance(t);
    let preset = a.preset().clone();
    let state = a.inline_worker().unwrap().simulation().state();
    let input = a
        .history()
        .last(pendulab::app::history::Channel::Input)
        .unwrap_or(0.0);
    let reference = a
        .inline_worker()
        .unwrap()
        .simulation()
        .controller
        .reference(a.time())
        .map(|r| r.pos);
    pendulab::render::ensure_adapter().expect("snapshot tests need a wgpu adapter");
    Harness::builder()
        .with_size(egui::vec2(720.0, 420.0))
        .with_pixels_per_point(1.0)
        .wgpu()
        .build_ui(move |ui| {
            pendulab::app::scene::show(
                ui,
                &pendulab::app::scene::SceneInput {
                    preset: &preset,
                    state,
                    input,
                    reference,
                    trail: &[],
                    push: 0.0,
                    hint: None,
                    ghost: None,
                    estimate: None,
                    family: &[],
                    large: false,
                },
                &mut pendulab::app::scene::Camera::default(),
            );
        })
}

#[test]
fn snapshot_every_machines_scene() {
    let mut results = egui_kittest::SnapshotResults::new();
    for m in pendulab_core::machine::MACHINES {
        let mut h = scene_harness(m.default_preset, 0.25);
        h.run();
        h.snapshot(format!("scene_{}", m.id));
        results.extend_harness(&mut h);
    }
}

#[test]
fn dragging_the_scrubber_pauses_and_shows_that_moment_and_arrows_step_one_interval() {
    let mut a = app("ecp505-stabilize");
    a.advance(4.0);
    let mut h = harness(a);
    h.get_by_label("Play").click();
    h.run_steps(3);
    assert!(h.state().run.playing);
    h.state_mut().scrub_to(1.25);
    h.run();
    assert!(!h.state().run.playing, "scrubbing pauses");
    let m = h.state().moment();
    assert!(m.scrubbed && (m.t - 1.25).abs() < 1e-9, "{m:?}");
    // The moment's state is the history's, exactly.
    let i = h.state().history().index_at(1.25).unwrap();
    assert_eq!(m.state, h.state().history().state_at(i));
    h.get_by_label("Continue from here");
    h.key_press(egui::Key::ArrowLeft);
    h.run();
    assert!(
        (h.state().moment().t - 0.75).abs() < 1e-9,
        "{}",
        h.state().moment().t
    );
    h.key_press(egui::Key::ArrowRight);
    h.key_press(egui::Key::ArrowRight);
    h.run();
    assert!((h.state().moment().t - 1.75).abs() < 1e-9);
    // Play goes on from the end of the run.
    h.get_by_label("Play").click();
    h.run_steps(2);
    assert!(h.state().views.scrub.is_none() && h.state().run.playing);
}

#[test]
fn continuing_from_a_moment_is_exactly_a_fresh_run_from_that_state_and_time() {
    let dir = tempfile::tempdir().unwrap();
    let mut a = app("ecp505-disturbance");
    a.advance(3.0);
    let mut h = harness(a);
    h.state_mut().scrub_to(2.3);
    h.run();
    h.get_by_label("Continue from here").click();
    h.run();
    let t0 = h.state().preset().start_time;
    assert!((t0 - 2.3).abs() < 1e-9, "{t0}");
    assert!(
        h.state().history().time_span().unwrap().1 < t0,
        "the history after it is dropped"
    );
    // Another tau_c from the same moment.
    set_field(&mut h, "tau_c", "0.4");
    h.state_mut().advance(3.0);
    h.run();
    let app_dir = dir.path().join("app");
    let (trajectory, section) = h.state().run.csv_files();
    std::fs::create_dir_all(&app_dir).unwrap();
    std::fs::write(app_dir.join("trajectory.csv"), trajectory).unwrap();
    std::fs::write(app_dir.join("section.csv"), section).unwrap();
    // The preset of that moment, written by Save..., run from the command line.
    let preset = dir.path().join("moment.toml");
    std::fs::write(&preset, h.state().preset().to_toml()).unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_pendulab"))
        .args([
            "run",
            preset.to_str().unwrap(),
            "--duration",
            "2.9",
            "--no-timing",
            "--out",
        ])
        .arg(dir.path().join("cli"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let cli = std::fs::read_to_string(dir.path().join("cli/trajectory.csv")).unwrap();
    let app_rows: Vec<String> = std::fs::read_to_string(app_dir.join("trajectory.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .filter(|l| l.split(',').next().unwrap().parse::<f64>().unwrap() >= t0 - 1e-9)
        .map(String::from)
        .collect();
    let cli_rows: Vec<&str> = cli.lines().skip(1).collect();
    assert_eq!(cli_rows.len(), 2900);
    for (k, row) in cli_rows.iter().enumerate() {
        assert_eq!(*row, app_rows[k], "row {k} after the branch");
    }
}

#[test]
fn copy_then_paste_round_trips_the_state_and_a_bad_paste_is_refused() {
    let mut a = app("double-cart-pole-stabilize");
    a.advance(1.3);
    let mut h = harness(a);
    h.state_mut().scrub_to(0.777);
    h.run();
    h.event(egui::Event::Copy);
    h.step();
    let copied = h
        .output()
        .platform_output
        .commands
        .iter()
        .find_map(|c| match c {
            egui::OutputCommand::CopyText(t) => Some(t.clone()),
            _ => None,
        })
        .expect("the state was copied");
    assert!(copied.starts_with("# pendulab: the double cart-pole (plant.machine = \"double-cart-pole\") at t = 0.777 s"), "{copied}");
    assert!(
        copied.contains("[initial]") && copied.contains("theta2_dot = "),
        "{copied}"
    );
    let moment = h.state().moment();
    h.event(egui::Event::Paste(copied.clone()));
    h.run();
    assert_eq!(
        h.state().preset().initial,
        moment.state,
        "exactly the state"
    );
    assert_eq!(h.state().preset().start_time, moment.t);
    h.get_by_label_contains("pasted the state at t = 0.777 s");
    // Tiny and long numbers in their shortest exact form, and the same bits when pasted.
    let p = Preset::load("ecp505-stabilize", &["initial.s=4.0787e-33".into()]).unwrap();
    let text = PendulabApp::headless(p, "x").moment_text();
    assert!(text.contains("\ns = 4.0787e-33\n"), "{text}");
    assert!(text.lines().all(|l| l.len() < 120), "{text}");
    // A state of another machine, and text that is not a state, are refused.
    let before = h.state().preset().clone();
    for bad in [
        "[initial]\ns = 0.01\ntheta = 0.2\n",
        "not toml at all [",
        "[initial]\ntheta1 = 9.0\n",
    ] {
        h.event(egui::Event::Paste(bad.into()));
        h.run();
        assert_eq!(h.state().preset(), &before, "{bad}");
        let (msg, is_err) = h.state().shell.message.clone().unwrap();
        assert!(is_err && msg.starts_with("paste refused"), "{msg}");
    }
}

/// Fail the test (instead of hanging CI) if it has not finished in `seconds`.
fn watchdog(seconds: u64) -> std::sync::Arc<std::sync::atomic::AtomicBool> {
    let done = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let d = done.clone();
    std::thread::spawn(move || {
        std::thread::sleep(std::time::Duration::from_secs(seconds));
        if !d.load(std::sync::atomic::Ordering::SeqCst) {
            eprintln!("watchdog: the test hung for {seconds} s (the UI thread is stuck)");
            std::process::exit(101);
        }
    });
    done
}

/// The delays of a GIF's frames (hundredths of a second) and its size.
fn gif_delays(path: &std::path::Path) -> (Vec<u16>, (u16, u16)) {
    let mut d = gif::DecodeOptions::new()
        .read_info(std::fs::File::open(path).unwrap())
        .unwrap();
    let size = (d.width(), d.height());
    let mut out = Vec::new();
    while let Some(f) = d.read_next_frame().unwrap() {
        out.push(f.delay);
    }
    (out, size)
}

/// Record with F9 while playing at `speed` for `frames` frames, stop with F9 while it
/// still plays, save to `file`; the simulated time the recording covered.
fn record_while_playing(
    h: &mut Harness<'_, PendulabApp>,
    speed: pendulab::app::Speed,
    frames: usize,
    file: &std::path::Path,
) -> f64 {
    h.state_mut().command(Command::Speed(speed));
    h.get_by_label("Play").click();
    h.run_steps(2);
    h.key_press(egui::Key::F9);
    h.step();
    assert!(h
        .state()
        .host
        .recording
        .as_ref()
        .is_some_and(|r| r.is_running()));
    let t_start = h.state().time();
    h.run_steps(frames);
    h.get_by_label_contains("REC");
    let stop = std::time::Instant::now();
    h.key_press(egui::Key::F9);
    h.step();
    let t_stop = h.state().time();
    assert!(
        stop.elapsed() < std::time::Duration::from_secs(1),
        "stopping took {:?}",
        stop.elapsed()
    );
    assert!(h.state().run.playing, "stopped while the run still plays");
    // The run goes on while the last screenshots arrive and the path window opens.
    h.run_steps(4);
    assert!(h
        .state()
        .host
        .prompt
        .as_ref()
        .is_some_and(|p| p.action == pendulab::app::files::FileAction::SaveRecording));
    // The run still plays: step the harness, it never settles.
    h.get_by_label("file").focus();
    h.step();
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.step();
    h.get_by_label("file").type_text(file.to_str().unwrap());
    h.step();
    h.key_press(egui::Key::Enter);
    h.run_steps(2);
    for (m, e) in h.state_mut().host.wait_for_saves() {
        h.state_mut().shell.say(m, e);
    }
    assert!(h.state().host.recording.is_none(), "saved and cleared");
    let (msg, is_err) = h.state().shell.message.clone().unwrap();
    assert!(!is_err && msg.starts_with("saved"), "{msg}");
    t_stop - t_start
}

#[test]
fn stopping_a_recording_while_playing_returns_at_once_and_the_gif_lasts_what_it_shows() {
    let done = watchdog(120);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("live.gif");
    let mut h = wgpu_harness(app("furuta-stabilize"));
    let simulated = record_while_playing(&mut h, pendulab::app::Speed::Times(1.0), 30, &out);
    let (delays, size) = gif_delays(&out);
    // The window below the app's own chrome: no top bar, no REC badge in any frame.
    let d = h.state().drawn().clone();
    let top = d
        .centre
        .unwrap()
        .top()
        .min(d.params.map_or(f32::INFINITY, |r| r.top()));
    assert_eq!(
        size,
        (1400, (900.0 - top).round() as u16),
        "top bar at {top}"
    );
    assert!(top > 20.0);
    // The message counts the file's frames.
    let (msg, _) = h.state().shell.message.clone().unwrap();
    assert!(
        msg.starts_with(&format!("saved {} frames", delays.len())),
        "{msg}"
    );
    let seconds = delays.iter().map(|d| *d as f64).sum::<f64>() / 100.0;
    // Within one frame (1/25 s) of the simulated time it covered.
    assert!(
        (seconds - simulated).abs() <= 0.04 + 1e-9,
        "{seconds} s of GIF for {simulated} s simulated ({} frames)",
        delays.len()
    );
    assert!((10..=15).contains(&delays.len()), "{} frames", delays.len());
    done.store(true, std::sync::atomic::Ordering::SeqCst);
}

#[test]
fn a_window_that_draws_fewer_frames_than_the_recording_wants_still_records_real_time() {
    let done = watchdog(120);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fast.gif");
    let mut h = wgpu_harness(app("ecp505-stabilize"));
    // At 10x the deterministic clock moves 1/6 s per frame: the window draws 6 frames
    // per simulated second, fewer than the 25 a recording takes.
    let simulated = record_while_playing(&mut h, pendulab::app::Speed::Times(10.0), 24, &out);
    assert!(simulated > 3.5, "{simulated}");
    let (delays, _) = gif_delays(&out);
    let seconds = delays.iter().map(|d| *d as f64).sum::<f64>() / 100.0;
    assert!(
        (seconds - simulated).abs() <= 0.04 + 1e-9,
        "{seconds} s of GIF for {simulated} s simulated"
    );
    done.store(true, std::sync::atomic::Ordering::SeqCst);
}

/// The state a run of `preset` reaches at `t` (a plain core simulation).
fn state_at(preset: &Preset, t: f64) -> pendulab_core::State {
    let mut sim = preset.build();
    let mut rec = pendulab_core::Records::default();
    sim.run_until(t, &mut rec);
    sim.state()
}

#[test]
fn a_comparison_runs_the_variant_beside_from_the_same_state_and_both_restart_together() {
    let mut h = harness(app("cart-pole-stabilize"));
    h.get_by_label("Compare with...").click();
    h.run();
    // The window offers quick choices and takes overrides as text.
    h.get_by_label("LQR").click();
    h.run();
    h.get_by_label("Compare").click();
    h.run();
    let c = h.state().run.compare.as_ref().expect("comparing");
    assert_eq!(c.label, "lqr");
    assert_eq!(
        c.view.preset().controller.kind,
        pendulab_core::preset::ControllerKind::Lqr
    );
    h.state_mut().advance(2.0);
    h.run();
    let base = Preset::load("cart-pole-stabilize", &[]).unwrap();
    let lqr = Preset::load("cart-pole-stabilize", &["controller.kind=lqr".into()]).unwrap();
    let app = h.state();
    let c = app.run.compare.as_ref().unwrap();
    // Each run is exactly what it is alone: the same plant, state and disturbances.
    assert_eq!(
        app.inline_worker().unwrap().simulation().state(),
        state_at(&base, 2.0)
    );
    assert_eq!(c.view.state, state_at(&lqr, 2.0));
    assert_ne!(
        c.view.state,
        app.inline_worker().unwrap().simulation().state()
    );
    assert_eq!(c.view.history.len(), app.history().len());
    assert_eq!(c.view.history.time_span(), app.history().time_span());
    // Reset restarts both.
    h.get_by_label("Reset").click();
    h.run();
    let app = h.state();
    let c = app.run.compare.as_ref().unwrap();
    assert!(c.view.history.len() <= 1 && app.history().len() <= 1);
    assert_eq!(c.view.state, base.initial);
    // Stopping leaves the first run going alone.
    h.state_mut().stop_comparing();
    h.state_mut().advance(0.5);
    h.run();
    assert!(h.state().run.compare.is_none());
    assert!(h.state().inline_worker().unwrap().comparison().is_none());
}

#[test]
fn a_comparison_that_cannot_be_is_refused_with_the_reason() {
    let mut h = harness(app("cart-pole-stabilize"));
    h.state_mut().advance(1.0);
    h.run();
    let before = h.state().history().len();
    for (with, field) in [
        (vec!["plant.mc=2".to_string()], "plant.mc"),
        (vec!["controller.tau_c=-1".to_string()], "controller.tau_c"),
        (Vec::new(), "KEY=VALUE"),
    ] {
        let err = h.state_mut().compare_with(&with).unwrap_err();
        assert!(err.contains(field), "{with:?}: {err}");
        assert!(h.state().run.compare.is_none());
        assert_eq!(h.state().history().len(), before, "nothing restarted");
    }
    // In the window, the refusal shows there and the window stays open.
    h.get_by_label("Compare with...").click();
    h.run();
    h.state_mut().tools.compare_prompt.as_mut().unwrap().text = "plant.mc=2".into();
    h.get_by_label("Compare").click();
    h.run();
    let prompt = h.state().tools.compare_prompt.as_ref().expect("still open");
    assert!(prompt.error.as_deref().unwrap().contains("plant.mc"));
}

#[test]
fn a_branch_restarts_the_comparison_from_the_first_runs_moment() {
    let mut a = app("cart-pole-stabilize");
    a.compare_with(&["controller.kind=lqr".into()]).unwrap();
    a.advance(2.0);
    let mut h = harness(a);
    h.state_mut().scrub_to(1.0);
    h.run();
    let moment = h.state().moment().state;
    h.get_by_label("Continue from here").click();
    h.run();
    let c = h.state().run.compare.as_ref().unwrap();
    assert!(
        c.view.history.time_span().unwrap().1 < 1.0,
        "its history after the moment is dropped"
    );
    assert_eq!(
        c.view.state, moment,
        "the comparison starts from the first run's moment"
    );
    h.state_mut().advance(0.5);
    h.run();
    let c = h.state().run.compare.as_ref().unwrap();
    let mut branch = Preset::load("cart-pole-stabilize", &["controller.kind=lqr".into()]).unwrap();
    branch.initial = moment;
    branch.start_time = 1.0;
    assert_eq!(c.view.state, state_at(&branch, 1.5));
}

#[test]
fn a_swing_up_switch_reaches_the_plots_at_the_time_the_summary_gives() {
    let preset = Preset::load("cart-pole-swing-up", &[]).unwrap();
    let mut sim = preset.build();
    sim.run_to_end(&mut pendulab_core::simulation::Discard, |_| true);
    let summary = pendulab_core::simulation::Summary::new(&sim, preset.simulation.tolerance);
    let catch = summary.catch_at.unwrap();
    let mut a = app("cart-pole-swing-up");
    a.advance(catch + 1.0);
    let h = harness(a);
    let switches = &h.state().history().switches;
    assert_eq!(switches.len(), 1);
    assert_eq!(switches[0].t, catch);
    assert_eq!(switches[0].to, pendulab_core::control::Mode::Catch);
    // The panel reports the catch.
    h.get_by_label_contains("caught at t = ");
}

#[test]
fn snapshot_main_window_comparing_the_nmpc_with_the_lqr() {
    let mut a = app("cart-pole-stabilize");
    a.compare_with(&["controller.kind=lqr".into()]).unwrap();
    a.advance(0.8);
    let mut h = wgpu_harness(a);
    h.run_steps(4);
    h.snapshot("main_window_compare_lqr");
}

#[test]
fn the_analysis_tab_compares_two_controllers_on_a_basin() {
    let mut tab = pendulab::app::analysis_tab::AnalysisTab::default();
    tab.kind = pendulab::app::analysis_tab::Kind::Basin;
    tab.with = "controller.kind=lqr".into();
    tab.basin.n_theta = 5;
    tab.basin.n_theta_dot = 5;
    tab.basin.decisions = 6;
    let preset = Preset::load("cart-pole-stabilize", &[]).unwrap();
    let ctx = egui::Context::default();
    tab.start(&preset, &ctx);
    tab.wait();
    let Some((pendulab_lab::study::AnalysisResult::Compared(c), _)) = &tab.result else {
        panic!("a comparison: {:?}", tab.message)
    };
    let progress = pendulab_core::analysis::Progress {
        cancel: &std::sync::atomic::AtomicBool::new(false),
        report: &|_, _| {},
        slices: None,
        shard: None,
    };
    let lqr = Preset::load("cart-pole-stabilize", &["controller.kind=lqr".into()]).unwrap();
    let a = pendulab_core::analysis::basin(&preset, tab.basin, &progress).unwrap();
    let b = pendulab_core::analysis::basin(&lqr, tab.basin, &progress).unwrap();
    assert_eq!(c.grids[0], a);
    assert_eq!(c.grids[1], b);
    assert_eq!(
        c.difference,
        pendulab_core::analysis::difference(&a, &b).unwrap()
    );
    assert_eq!(c.labels, ["nmpc".to_string(), "lqr".to_string()]);
    // A cell loads the first controller's case.
    let case = tab.case(0, 0).unwrap();
    assert_eq!(
        case.controller.kind,
        pendulab_core::preset::ControllerKind::Nmpc
    );
}

/// A wgpu harness of `a` at `w` x `h` points.
fn sized(a: PendulabApp, w: f32, h: f32) -> Harness<'static, PendulabApp> {
    pendulab::render::ensure_adapter().expect("snapshot tests need a wgpu adapter");
    Harness::builder()
        .with_size(egui::vec2(w, h))
        .with_pixels_per_point(1.0)
        .wgpu()
        .build_eframe(|_| a)
}

#[test]
fn the_layout_fits_a_projector_at_every_size_and_nothing_is_cut_off() {
    let mut results = egui_kittest::SnapshotResults::new();
    for (w, hgt) in [
        (640.0, 400.0),
        (800.0, 600.0),
        (1024.0, 768.0),
        (1280.0, 720.0),
    ] {
        for scrubbed in [false, true] {
            let mut a = app("cart-pole-stabilize");
            a.advance(3.0);
            let mut h = sized(a, w, hgt);
            if scrubbed {
                h.state_mut().scrub_to(1.5);
            }
            h.run();
            let d = h.state().drawn().clone();
            let window = egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(w, hgt));
            let case = format!("{w}x{hgt}{}", if scrubbed { " scrubbing" } else { "" });
            let scene = d.scene.expect("the scene is drawn");
            let plots = d.plots.expect("plots are drawn");
            let centre = d.centre.expect("a centre");
            let share = scene.area() / window.area();
            let least = match (w as u32, hgt as u32) {
                (1024, 768) | (1280, 720) => 0.40,
                (800, 600) => 0.30,
                _ => 0.20,
            };
            assert!(
                share >= least,
                "{case}: the scene has {share:.2} of the window"
            );
            assert!(!d.plot_kinds.is_empty(), "{case}: no plot");
            assert!(plots.height() >= 60.0, "{case}: plots {plots:?}");
            for r in [scene, plots, d.scrubber.unwrap()] {
                assert!(
                    centre.expand(1.0).contains_rect(r),
                    "{case}: {r:?} outside the centre {centre:?}"
                );
            }
            // Narrow windows fold the side panels away; nothing runs under them.
            assert!(d.params.is_none() && d.section.is_none(), "{case}");
            // Every control is whole and inside the window; the scrubber's inside the centre.
            let mut names = vec![
                "Play",
                "Step",
                "Reset",
                "Record",
                "Save as preset...",
                "Compare with...",
                "kick >",
                "Parameters",
                "Section",
            ];
            if scrubbed {
                names.extend(["Continue from here", "Back to the end"]);
            }
            for name in names {
                let r = h.get_by_label(name).rect();
                assert!(window.contains_rect(r), "{case}: {name} at {r:?}");
            }
            for name in ["Save as preset..."].iter().chain(if scrubbed {
                &["Continue from here", "Back to the end"][..]
            } else {
                &[][..]
            }) {
                let r = h.get_by_label(name).rect();
                assert!(
                    centre.contains_rect(r),
                    "{case}: {name} at {r:?} leaves the centre"
                );
                assert!(
                    d.scrubber.unwrap().expand(1.0).contains_rect(r),
                    "{case}: {name} outside the scrubber"
                );
            }
            h.snapshot(format!(
                "layout_{}x{}{}",
                w as u32,
                hgt as u32,
                if scrubbed { "_scrubbing" } else { "" }
            ));
            results.extend_harness(&mut h);
        }
    }
}

#[test]
fn narrow_windows_open_the_side_panels_on_demand_and_wide_ones_show_them() {
    let mut h = sized(app("ecp505-stabilize"), 1024.0, 768.0);
    h.run();
    assert!(h.state().drawn().params.is_none());
    h.key_press(egui::Key::OpenBracket);
    h.run();
    assert!(h.state().drawn().params.is_some(), "[ opens the parameters");
    h.get_by_label("tau_c");
    h.get_by_label("Section").click();
    h.run();
    assert!(
        h.state().drawn().section.is_some(),
        "the tab opens the section"
    );
    h.key_press(egui::Key::CloseBracket);
    h.key_press(egui::Key::OpenBracket);
    h.run();
    assert!(h.state().drawn().params.is_none() && h.state().drawn().section.is_none());
    let mut wide = harness(app("ecp505-stabilize"));
    wide.run();
    let d = wide.state().drawn().clone();
    assert!(
        d.params.is_some() && d.section.is_some(),
        "1400 wide shows both"
    );
    assert!(
        !d.plots.unwrap().intersects(d.section.unwrap()),
        "plots stop at the right panel"
    );
}

#[test]
fn the_scene_zooms_about_the_pointer_pans_with_shift_drag_and_a_double_click_fits() {
    let mut a = app("cart-pole-stabilize");
    a.advance(1.0);
    let mut h = harness(a);
    h.run();
    let scene = h.state().drawn().scene.unwrap();
    let at = scene.center();
    h.hover_at(at);
    h.step();
    h.event(egui::Event::MouseWheel {
        unit: egui::MouseWheelUnit::Point,
        delta: egui::vec2(0.0, 200.0),
        phase: egui::TouchPhase::Move,
        modifiers: egui::Modifiers::NONE,
        source: egui::MouseWheelSource::Wheel,
    });
    h.run();
    let z = h.state().views.camera.zoom;
    assert!(z > 1.2, "scrolling up zooms in: {z}");
    // A drag with the right button pans (as Shift+drag does), and pushes nothing.
    let right = egui::PointerButton::Secondary;
    h.event(egui::Event::PointerButton {
        pos: at,
        button: right,
        pressed: true,
        modifiers: egui::Modifiers::NONE,
    });
    h.step();
    for k in 1..=6 {
        h.event(egui::Event::PointerMoved(
            at + egui::vec2(20.0 * k as f32, 0.0),
        ));
        h.step();
    }
    h.event(egui::Event::PointerButton {
        pos: at + egui::vec2(120.0, 0.0),
        button: right,
        pressed: false,
        modifiers: egui::Modifiers::NONE,
    });
    h.run();
    assert!(
        h.state().views.camera.pan[0] < 0.0,
        "dragging right moves the view left: {:?}",
        h.state().views.camera.pan
    );
    assert_eq!(
        h.state().inline_worker().unwrap().simulation().user_torque,
        0.0,
        "panning pushes nothing"
    );
    // F fits again (as does a double click).
    h.key_press(egui::Key::F);
    h.run();
    assert!(h.state().views.camera.is_fitted());
}

#[test]
fn presentation_mode_shows_the_scene_its_key_plots_and_the_description_large_and_esc_leaves() {
    let mut a = app("ecp505-disturbance");
    a.advance(3.0);
    let mut h = sized(a, 1280.0, 720.0);
    h.run();
    let zoom = h.ctx.zoom_factor();
    h.key_press(egui::Key::F5);
    h.run();
    assert!(h.state().presenting());
    assert_eq!(
        h.ctx.zoom_factor(),
        zoom * pendulab::app::shell::PRESENT_ZOOM,
        "large type"
    );
    let d = h.state().drawn().clone();
    // The unactuated, the actuated (the wheel speed of `reaction-wheel-speed`) and the
    // input: every preset's key plot is among them.
    assert_eq!(
        d.plot_kinds,
        vec![
            pendulab::app::plots::PlotKind::Unactuated,
            pendulab::app::plots::PlotKind::Actuated,
            pendulab::app::plots::PlotKind::Input
        ]
    );
    // The machine takes the whole height, the caption and plots the column beside it.
    let (scene, plots) = (d.scene.unwrap(), d.plots.unwrap());
    assert!(plots.left() > scene.right() && scene.height() > 0.95 * d.centre.unwrap().height());
    assert!(d.params.is_none() && d.section.is_none() && d.scrubber.is_none());
    // The caption wraps: its node holds the text as its value.
    assert!(
        h.query_all_by(|n| n
            .value()
            .is_some_and(|v| v.contains("struck by torque impulses")))
            .next()
            .is_some(),
        "the description is the caption"
    );
    assert!(h.query_all_by_label("Step").next().is_none(), "no top bar");
    h.snapshot("presentation_1280x720");
    h.key_press(egui::Key::Escape);
    h.run();
    assert!(!h.state().presenting());
    assert_eq!(h.ctx.zoom_factor(), zoom);
    h.get_by_label("Step");
}

#[test]
fn every_key_is_in_the_overlay_and_the_tooltips_name_them() {
    let mut h = harness(app("ecp505-stabilize"));
    h.run();
    h.key_press(egui::Key::Questionmark);
    h.run();
    assert!(h.state().tools.keys_shown);
    for b in pendulab::app::keys::BINDINGS {
        h.get_by_label(b.what);
    }
    h.get_by_label_contains("zoom the whole window");
    h.key_press(egui::Key::Escape);
    h.run();
    assert!(!h.state().tools.keys_shown, "Esc closes the overlay");
    for (button, key) in [
        ("Step", "(S)"),
        ("Reset", "(R)"),
        ("Record", "(F9)"),
        ("Present", "(F5)"),
        ("Save...", "(W)"),
    ] {
        h.get_by_label(button).hover();
        h.run();
        assert!(
            h.query_all_by_label_contains(key).next().is_some(),
            "{button}'s tooltip names {key}"
        );
        h.hover_at(egui::pos2(700.0, 890.0));
        h.run();
    }
    // A key does what its button does.
    h.key_press(egui::Key::S);
    h.run();
    assert!((sim_time(&h) - 0.5).abs() < 1e-9);
    h.key_press(egui::Key::PageDown);
    h.run();
    assert_eq!(
        h.state().run.label,
        "ecp505-deadbeat",
        "PageDown loads the next preset"
    );
}

#[test]
fn a_target_that_is_no_equilibrium_is_said_in_the_field() {
    let preset = Preset::load(
        "ecp505-stabilize",
        &["controller.targets.0.xi_f=[0.08,0.0]".into()],
    )
    .unwrap();
    let w = preset.target_warnings();
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].contains("theta accelerates") && w[0].contains("s = 0.08"),
        "{w:?}"
    );
    let mut h = harness(PendulabApp::headless(preset, "off-centre"));
    h.run();
    h.get_by_label_contains("warning: controller.targets.0: no equilibrium of the model");
    // The shipped presets hold their targets (the limit cycle's sequence is not checked).
    for p in pendulab_core::preset::SHIPPED {
        let preset = Preset::load(p.name, &[]).unwrap();
        assert!(
            preset.target_warnings().is_empty(),
            "{}: {:?}",
            p.name,
            preset.target_warnings()
        );
    }
}

#[test]
fn hovering_a_time_plot_reads_out_every_trace_at_that_time_and_a_section_point_its_k_t_and_eta() {
    let mut a = app("ecp505-stabilize");
    a.advance(4.0);
    let mut h = harness(a);
    h.run();
    let plots = h.state().drawn().plots.unwrap();
    // Over the first plot: the read-out time is the pointer's.
    let at = egui::pos2(
        plots.left() + 0.3 * plots.width(),
        plots.top() + 0.15 * plots.height(),
    );
    h.hover_at(at);
    h.run();
    h.hover_at(at + egui::vec2(1.0, 0.0));
    h.run();
    let legend = h
        .get_by_label_contains("theta' ")
        .value()
        .unwrap_or_default();
    let t: f64 = legend
        .split("t = ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no time in {legend:?}"));
    // The values are the history's at that time (as the read-out rounds them).
    let hist = &h.state().history();
    let i = hist.index_at(t).unwrap();
    let theta = hist.value(pendulab::app::history::Channel::State(2), i);
    let want = format!("theta {} rad", pendulab::app::plots::readout(theta));
    assert!(legend.contains(&want), "{legend:?} lacks {want:?}");
    // Every plot's row reads out at the same time (the input's here).
    let f = hist.value(pendulab::app::history::Channel::Input, i);
    h.get_by_label_contains(&format!("F {} N", pendulab::app::plots::readout(f)));
    // A section point under the pointer: its k, t and eta.
    let p = h.state().history().section[2];
    let transform = h
        .state()
        .drawn()
        .section_transform
        .expect("the section was drawn");
    let pos = transform.position_from_point(&egui_plot::PlotPoint::new(p.state[2], p.state[3]));
    h.hover_at(pos);
    h.run();
    h.hover_at(pos + egui::vec2(0.5, 0.0));
    h.run();
    let tip: String = h
        .get_all_by_label_contains("k = 2")
        .filter_map(|n| n.value())
        .max_by_key(|v| v.len())
        .unwrap_or_default();
    assert!(tip.contains(&format!("t = {:.3} s", p.t)), "{tip}");
    assert!(
        tip.contains(&format!(
            "theta = {} rad",
            pendulab::app::plots::readout(p.state[2])
        )),
        "{tip}"
    );
}

#[test]
fn a_cost_of_zero_or_rounding_noise_sits_on_the_floor_and_every_axis_has_labels() {
    // From the upright at rest the NMPC's cost is exactly 0: the plot's floor takes it.
    let mut a = PendulabApp::headless(
        Preset::load("ecp505-stabilize", &["initial.theta=0.0".into()]).unwrap(),
        "still",
    );
    a.advance(2.0);
    assert!(a
        .history()
        .section
        .iter()
        .any(|s| s.decision.is_some_and(|d| d.cost == 0.0)));
    let mut h = harness(a);
    h.run();
    h.get_by_label_contains("below 1e-20");
    h.get_by_label_contains("floor 1e-20");
}

#[test]
fn copy_link_of_a_branch_opens_the_same_run_bit_for_bit() {
    let mut a = app("ecp505-disturbance");
    a.advance(3.0);
    let mut h = harness(a);
    h.state_mut().scrub_to(2.3);
    h.run();
    h.get_by_label("Continue from here").click();
    h.run();
    set_field(&mut h, "tau_c", "0.4");
    let base = "https://example.org/course/pendulab/";
    let link = h.state().link(base, false);
    let fragment = link
        .strip_prefix(base)
        .expect("the link starts with the base");
    // The preset it came from and what the branch changes, as overrides.
    assert!(
        fragment.starts_with("#preset=ecp505-disturbance&set=")
            && fragment.contains("initial.t%3D2.3"),
        "{fragment}"
    );
    // Opened in another window: the branch's settings, initial state and start time.
    let mut b = app("cart-pole-stabilize");
    b.open_link(fragment).unwrap();
    assert_eq!(b.preset(), h.state().preset());
    assert!((b.preset().start_time - 2.3).abs() < 1e-9);
    assert_eq!(b.time(), h.state().time());
    // And played on, the same bits as the branch itself.
    h.state_mut().advance(1.5);
    b.advance(1.5);
    assert!(b.time() > 3.7, "played on: {}", b.time());
    assert_eq!(b.time(), h.state().time());
    assert_eq!(
        b.page_state()["x"],
        h.state().page_state()["x"],
        "bit for bit"
    );
}

/// Frames until `done` holds (the lesson check runs on its own thread).
fn run_until(h: &mut Harness<'_, PendulabApp>, done: impl Fn(&PendulabApp) -> bool) {
    for _ in 0..500 {
        h.run();
        if done(h.state()) {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    panic!("timed out");
}

#[test]
fn a_lesson_step_starts_checks_the_live_settings_and_its_solution_completes_it() {
    use pendulab::app::lessons::Check;
    let checked = |a: &PendulabApp| matches!(a.tools.lessons.check, Check::Done { .. });
    let mut h = wgpu_harness(app("ecp505-stabilize"));
    h.key_press(egui::Key::G);
    h.run();
    assert!(h.state().tools.lessons.open);
    let i = h
        .state()
        .tools
        .lessons
        .lessons
        .iter()
        .position(|l| l.source == "lessons/03-tau-c-and-the-input.md")
        .unwrap();
    h.state_mut().tools.lessons.current = i;
    h.run();
    h.get_by_label("Start this step").click();
    run_until(&mut h, checked);
    assert_eq!(
        h.state().preset().controller.tau_c,
        0.5,
        "the step's settings"
    );
    assert_eq!(h.state().preset().simulation.duration, 6.0);
    assert!(!h.state().tools.lessons.is_done(i, 0));
    h.get_by_label_contains("not yet: status = \"fell\"");
    // A change the student makes is checked again: still too short.
    let changed = Preset::load(
        "cart-pole-short-tau-c",
        &[
            "simulation.duration=6.0".into(),
            "controller.tau_c=0.6".into(),
        ],
    )
    .unwrap();
    h.state_mut()
        .load_preset_text(&changed.to_toml(), "student")
        .unwrap();
    run_until(&mut h, |a| {
        checked(a) && a.preset().controller.tau_c == 0.6 && {
            let Check::Done { preset, .. } = &a.tools.lessons.check else {
                return false;
            };
            preset.controller.tau_c == 0.6
        }
    });
    assert!(!h.state().tools.lessons.is_done(i, 0));
    h.get_by_label("Show solution").click();
    run_until(&mut h, |a| {
        checked(a) && a.preset().controller.tau_c == 1.3 && {
            let Check::Done { preset, .. } = &a.tools.lessons.check else {
                return false;
            };
            preset.controller.tau_c == 1.3
        }
    });
    // Settings that pass are not the step done: the student plays the run to its end.
    h.run();
    assert!(!h.state().tools.lessons.is_done(i, 0), "done before Play");
    h.get_by_label_contains("play the run to t = 6 s to see it");
    // A change while it runs: the run shown is not a run of these settings.
    h.state_mut().advance(0.5);
    set_field(&mut h, "tau_c", "1.25");
    run_until(
        &mut h,
        |a| matches!(&a.tools.lessons.check, Check::Done { preset, .. } if preset.controller.tau_c == 1.25),
    );
    h.run();
    h.get_by_label_contains("press R (Reset) to see it");
    assert!(!h.state().tools.lessons.is_done(i, 0));
    h.key_press(egui::Key::R);
    h.run();
    h.get_by_label_contains("play the run to t = 6 s");
    h.state_mut().advance(6.0);
    run_until(&mut h, |a| a.tools.lessons.is_done(i, 0));
    assert_eq!(h.state().preset().controller.tau_c, 1.25);
    h.get_by_label_contains("done: status = \"completed\"");
    h.run();
    h.snapshot("lesson_step_done");
    // Progress is remembered with the session.
    let stored = h.state().save_state();
    let (_, p) = pendulab::app::persistence::restore(&stored).unwrap();
    assert_eq!(p.lessons_done["lessons/03-tau-c-and-the-input.md"], [0]);
}

#[test]
fn the_inspector_shows_the_latest_decision_as_taken_and_a_click_shows_a_members_prediction() {
    let mut h = wgpu_harness(app("ecp505-stabilize"));
    h.key_press(egui::Key::D);
    h.run();
    assert!(h.state().tools.inspector.open);
    h.state_mut().advance(1.2);
    h.run();
    let result = h
        .state()
        .tools
        .inspector
        .result
        .as_ref()
        .expect("an inspection");
    let ins = result.inspection.as_ref().unwrap();
    assert!(result.exact, "captured as the run took it");
    // The latest decision (t_k = 1.0 s), the run's own.
    let last = *h.state().history().section.last().unwrap();
    assert_eq!(ins.decision.k, last.k);
    assert_eq!(ins.decision.report.p, last.decision.unwrap().p);
    assert_eq!(
        ins.decision.iterates.len(),
        last.decision.unwrap().evaluations
    );
    h.get_by_label_contains("decision k = 2 at t_k = 1.000 s");
    h.get_by_label_contains("prediction error at t_k+1: the run has not got there yet");
    h.state_mut().advance(0.6);
    h.run();
    // The latest (decision 3) has no end yet; decision 2's error is known.
    h.get_by_label_contains("decision k = 3 at t_k = 1.500 s");
    h.get_by_label_contains("(decision 2's was");
    // Scrubbed back into decision 2's interval: its own error, solved again.
    h.state_mut().scrub_to(1.2);
    h.run();
    h.run();
    h.get_by_label_contains("decision k = 2 at t_k = 1.000 s");
    h.get_by_label_contains("prediction error at t_k+1: ||F(eta_k, p_k) - eta(t_k+1)||_Q =");
    assert!(!h.state().tools.inspector.result.as_ref().unwrap().exact);
    h.snapshot("inspector_np1");
    // A member asked for: its prediction comes back from the worker.
    let p = [0.1, 0.0, 0.0, 0.0];
    h.state_mut().command(Command::InspectMember(p));
    h.run();
    let m = h
        .state()
        .tools
        .inspector
        .member
        .as_ref()
        .expect("the member's prediction");
    assert_eq!(m.p, p);
    assert_eq!(m.path.len(), 41);
    // Closing it stops the capture.
    h.key_press(egui::Key::D);
    h.run();
    assert!(!h.state().tools.inspector.open);
    assert!(h.state().tools.inspector.result.is_none());
}

#[test]
fn the_inspector_maps_two_parameters_and_a_scrubbed_decision_is_solved_again() {
    let mut h = wgpu_harness(app("cart-pole-stabilize"));
    h.state_mut().advance(1.05);
    h.key_press(egui::Key::D);
    h.run();
    h.run();
    let result = h
        .state()
        .tools
        .inspector
        .result
        .as_ref()
        .expect("an inspection");
    assert!(
        !result.exact,
        "decided before the inspector opened: solved again"
    );
    let ins = result.inspection.as_ref().unwrap();
    assert_eq!(ins.landscape.axes, vec![0, 1]);
    assert_eq!(ins.landscape.cost.len(), 41 * 41);
    let last = *h.state().history().section.last().unwrap();
    let taken = last.decision.unwrap();
    for i in 0..2 {
        assert!(
            (ins.decision.report.p[i] - taken.p[i]).abs() < 1e-6,
            "the same answer from a cold start: {:?} vs {:?}",
            ins.decision.report.p,
            taken.p
        );
    }
    h.snapshot("inspector_np2");
    // Scrubbing back to the first interval shows decision 0.
    h.state_mut().scrub_to(0.2);
    h.run();
    h.run();
    let ins = h
        .state()
        .tools
        .inspector
        .result
        .as_ref()
        .unwrap()
        .inspection
        .as_ref()
        .unwrap();
    assert_eq!(ins.decision.k, 0);
    assert_eq!(ins.decision.t, 0.0);
}

#[test]
fn the_panel_keeps_values_no_widget_spans_until_they_are_edited() {
    let sets: Vec<String> = [
        "controller.prediction_steps=2000",
        "controller.q=[2e6, 3e-6]",
        "controller.kp=2500",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let p = Preset::load("ecp505-stabilize", &sets).unwrap();
    let mut h = harness(PendulabApp::headless(p.clone(), "wide values"));
    h.run_steps(4);
    assert_eq!(h.state().preset(), &p, "drawing the panel changes nothing");
    let sim = h.state().inline_worker().unwrap().simulation();
    assert!(!sim.has_pending_controller(), "nothing was pushed");
    // An edit of another field changes that field alone.
    set_field(&mut h, "tau_c", "0.6");
    let c = &h.state().preset().controller;
    assert_eq!(c.tau_c, 0.6);
    assert_eq!(c.prediction_steps, 2000);
    assert_eq!(c.q, vec![2e6, 3e-6]);
    assert_eq!(c.kp, 2500.0);
    let worker = h
        .state()
        .inline_worker()
        .unwrap()
        .preset()
        .controller
        .clone();
    assert_eq!(&worker, c, "the worker runs what the panel shows");
}

#[test]
fn what_differs_from_the_named_preset_is_said_under_its_title_and_esc_closes_the_windows() {
    let p = Preset::load(
        "cart-pole-stabilize",
        &["controller.tau_c=0.9".into(), "plant.mp=0.15".into()],
    )
    .unwrap();
    let mut h = harness(PendulabApp::headless(p, "cart-pole-stabilize"));
    h.run();
    h.get_by_label_contains("changed: ");
    let modified = h.state().page_state()["modified"].clone();
    let mut m: Vec<String> = serde_json::from_value(modified).unwrap();
    m.sort();
    assert_eq!(m, ["controller.tau_c = 0.9", "plant.mp = 0.15"]);
    // A link of it names the preset and the two overrides, and opens the same settings.
    let f = h.state().link_of(false).fragment();
    assert!(f.starts_with("#preset=cart-pole-stabilize&set="), "{f}");
    let mut b = app("ecp505-stabilize");
    b.open_link(&f).unwrap();
    assert_eq!(b.preset(), h.state().preset());
    // The bare preset: nothing said.
    let mut h = harness(app("cart-pole-stabilize"));
    h.run();
    assert!(h.query_by_label_contains("changed: ").is_none());
    assert!(h.state().run.modified().is_empty());
    // Esc closes the inspector, then the Lessons window.
    h.key_press(egui::Key::G);
    h.key_press(egui::Key::D);
    h.run();
    assert!(h.state().tools.lessons.open && h.state().tools.inspector.open);
    h.key_press(egui::Key::Escape);
    h.run();
    assert!(!h.state().tools.inspector.open && h.state().tools.lessons.open);
    h.key_press(egui::Key::Escape);
    h.run();
    assert!(!h.state().tools.lessons.open);
}

#[test]
fn a_lesson_opened_by_name_and_step_loads_that_step_and_bad_ones_are_refused() {
    let mut a = app("ecp505-stabilize");
    a.open_link("#lesson=02-one-decision&step=2").unwrap();
    assert!(a.tools.lessons.open);
    assert_eq!(a.preset().controller.p_bound, 0.02, "the step's settings");
    assert_eq!(
        a.page_state()["lesson"],
        serde_json::json!({"name": "02-one-decision", "step": 2, "done": false})
    );
    for (f, says) in [
        ("#lesson=nope", "lesson=nope: no such lesson"),
        (
            "#lesson=02-one-decision&step=9",
            "step=9: the lesson 02-one-decision has steps 1 to 2",
        ),
    ] {
        let mut a = app("ecp505-stabilize");
        a.open_link(f).unwrap();
        let m = a.page_state()["message"]
            .as_str()
            .unwrap_or_default()
            .to_string();
        assert!(m.contains(says), "{f}: {m}");
    }
}

/// Pixels per metre the scene draws the machine at, in the normal window and in
/// presentation mode, for `preset` in a window of `w` x `h` pixels.
fn machine_scales(preset: &str, w: f32, h: f32) -> (f32, f32) {
    let mut h_ = harness_sized(app(preset), w, h);
    h_.run();
    let normal = h_.state().drawn().scene_scale.unwrap() * h_.ctx.zoom_factor();
    h_.key_press(egui::Key::F5);
    h_.run();
    h_.run();
    assert!(h_.state().presenting());
    let present = h_.state().drawn().scene_scale.unwrap() * h_.ctx.zoom_factor();
    (normal, present)
}

fn harness_sized(a: PendulabApp, w: f32, h: f32) -> Harness<'static, PendulabApp> {
    Harness::builder()
        .with_size(egui::vec2(w, h))
        .with_pixels_per_point(1.0)
        .build_eframe(|_| a)
}

#[test]
fn presentation_at_1024x768_and_800x600_keeps_the_key_plots_and_the_whole_machine() {
    let mut results = egui_kittest::SnapshotResults::new();
    for (w, hh) in [(1024.0, 768.0), (800.0, 600.0)] {
        let mut a = app("reaction-wheel-speed");
        a.advance(4.0);
        let mut small = sized(a, w, hh);
        small.run();
        small.key_press(egui::Key::F5);
        small.run();
        small.run();
        let d = small.state().drawn().clone();
        assert_eq!(d.plot_kinds.len(), 3, "{w}x{hh}: {:?}", d.plot_kinds);
        small.snapshot(format!("presentation_{w}x{hh}"));
        results.extend_harness(&mut small);
    }
}

#[test]
fn presentation_draws_every_machine_at_least_1_3_times_as_large_as_the_window_does() {
    let mut worst = f32::INFINITY;
    let mut seen = Vec::new();
    for preset in pendulab_core::machine::MACHINES
        .iter()
        .map(|m| m.default_preset)
        .chain(["reaction-wheel-speed", "cart-pole-swing-up"])
    {
        for (w, h) in [(1024.0, 768.0), (1280.0, 720.0)] {
            let (n, p) = machine_scales(preset, w, h);
            let ratio = p / n;
            seen.push(format!("{preset} {w}x{h}: {ratio:.2}"));
            worst = worst.min(ratio);
        }
    }
    eprintln!("{}", seen.join("\n"));
    assert!(worst >= 1.3, "presentation / normal:\n{}", seen.join("\n"));
}

#[test]
fn a_phone_held_upright_keeps_the_machine_whole_with_the_parameters_over_it() {
    let mut a = app("cart-pole-stabilize");
    a.advance(2.0);
    let mut h = sized(a, 412.0, 915.0);
    h.run();
    let d = h.state().drawn().clone();
    let centre = d.centre.unwrap();
    // The top bar folds into one menu: two lines, not four.
    assert!(
        centre.top() <= 110.0,
        "the bars take {} points",
        centre.top()
    );
    h.get_by_label("Menu");
    let scene = d.scene.unwrap();
    assert!(
        scene.width() >= 380.0 && scene.height() >= 200.0,
        "{scene:?}"
    );
    // The Parameters panel opens over the centre: the scene keeps its size.
    h.key_press(egui::Key::OpenBracket);
    h.run();
    h.run();
    let after = h.state().drawn().clone();
    assert!(after.params.is_none(), "no side panel at this width");
    assert_eq!(after.scene.unwrap(), scene, "the scene is not squeezed");
    h.get_by_label("tau_c");
    h.snapshot("layout_412x915");
}

#[test]
fn snapshot_plots_with_steep_traces() {
    // The swing-up's rates and input rise and fall steeply: each slope drawn solid.
    let mut a = app("cart-pole-swing-up");
    a.advance(6.0);
    let mut h = sized(a, 1024.0, 768.0);
    h.run();
    h.snapshot("plot_steep_traces");
}

#[test]
fn the_sensors_section_edits_the_sensing_in_force_at_once() {
    let mut h = harness(app("ecp505-encoders"));
    h.get_by_label("Step").click();
    h.run();
    let at = h.state().inline_worker().unwrap().simulation().steps();
    set_field(&mut h, "sensor delay", "0.005");
    let sensors = h.state().preset().sensing.sensors.unwrap();
    assert_eq!(sensors.delay, 0.005);
    let sim = h.state().inline_worker().unwrap().simulation();
    let fitted = sim.sensing().and_then(|s| s.sensors.as_ref()).unwrap();
    assert_eq!(fitted.delay(), 5, "fitted now, not on Reset");
    assert_eq!(sim.steps(), at, "the run goes on from where it was");
    // A value outside the rule is refused with the reason, and nothing changes.
    set_field(&mut h, "sensor delay", "0.0015");
    assert_eq!(h.state().preset().sensing.sensors.unwrap().delay, 0.005);
    h.get_by_label("difference").click();
    h.run();
    h.run();
    assert_eq!(
        h.state().preset().sensing.estimator_kind(),
        pendulab_core::sensing::EstimatorKind::Difference
    );
    let sim = h.state().inline_worker().unwrap().simulation();
    assert_eq!(
        sim.sensing().unwrap().estimator.kind(),
        pendulab_core::sensing::EstimatorKind::Difference
    );
    // The estimate is drawn: the run part holds it.
    assert!(h.state().run_state_estimate().is_some());
}

#[test]
fn snapshot_the_sensors_section_and_the_estimate() {
    let mut a = app("ecp505-encoders");
    a.advance(1.0);
    let mut h = wgpu_harness(a);
    h.run();
    h.snapshot("sensors_section");
}

#[test]
fn the_exported_trajectory_has_the_measured_and_estimated_columns_of_the_run_file() {
    let mut a = app("ecp505-encoders");
    a.advance(0.5);
    let (trajectory, _) = a.run.csv_files();
    let text = String::from_utf8(trajectory).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        header,
        [
            "t",
            "s",
            "s_dot",
            "theta",
            "theta_dot",
            "force",
            "s_ref",
            "torque",
            "s_meas",
            "theta_meas",
            "s_est",
            "s_dot_est",
            "theta_est",
            "theta_dot_est"
        ]
    );
    // The rows are the run's: a measurement is a whole number of encoder counts.
    let count = std::f64::consts::TAU / 4096.0;
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() > 400);
    for r in &rows {
        let c = r[9] / count;
        assert!((c - c.round()).abs() < 1e-6, "{}", r[9]);
    }
    // With an actuator, the command too: the input lags behind it.
    let lagging = Preset::load("ecp505-encoders", &["actuator.lag=0.02".to_string()]).unwrap();
    let mut a = PendulabApp::headless(lagging, "lagging");
    a.advance(0.3);
    let (t, _) = a.run.csv_files();
    let t = String::from_utf8(t).unwrap();
    assert!(t
        .lines()
        .next()
        .unwrap()
        .ends_with(",theta_dot_est,force_cmd"));
    let row: Vec<f64> = t
        .lines()
        .nth(100)
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert_ne!(row[5], row[14], "the input lags its command");
    // Without sensing the file is the machine's columns only (as before).
    let mut plain = app("ecp505-stabilize");
    plain.advance(0.2);
    let (t, _) = plain.run.csv_files();
    assert!(String::from_utf8(t)
        .unwrap()
        .starts_with("t,s,s_dot,theta,theta_dot,force,s_ref,torque\n"));
}
