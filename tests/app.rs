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
            pendulab::app::plots::section_plot(ui, &history, &preset, 400.0, 0, None, None)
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
        h.state().time > 1.0,
        "max speed runs: t = {}",
        h.state().time
    );
    h.get_by_label("Pause").click();
    h.step();
    // The next frame already shows the click.
    assert!(!h.state().playing);
    assert_ne!(h.state().status_text(), "running");
    // The frame after shows Play, whatever batches made before the click bring.
    h.step();
    h.get_by_label("Play");
    // And the simulation does stop: what was in flight arrives, then nothing more.
    for _ in 0..20 {
        h.step();
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let held = h.state().time;
    for _ in 0..20 {
        h.step();
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    assert_eq!(h.state().time, held, "paused means paused");
    assert!(h.state().history.len() <= pendulab::app::history::CAPACITY);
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
    // The first time plot sits below the scene, in the centre column.
    let at = egui::pos2(640.0, 440.0);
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
    assert_eq!(saved, h.state().preset, "the preset round-trips");
    assert!(h.state().prompt.is_none(), "the window closed");
    h.get_by_label_contains("saved");
    // A path that cannot be written: the window stays with the reason.
    h.get_by_label("Export CSV...").click();
    h.run();
    let blocked = dir.path().join("saved.toml").join("sub");
    set_field(&mut h, "folder", blocked.to_str().unwrap());
    assert!(
        h.state().prompt.as_ref().is_some_and(|p| p.error.is_some()),
        "still open with the error"
    );
    assert!(!h
        .get_all_by_label_contains("saved.toml")
        .collect::<Vec<_>>()
        .is_empty());
    h.get_by_label("Cancel").click();
    h.run();
    assert!(h.state().prompt.is_none());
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
fn the_machine_menu_loads_a_machines_default_preset_and_presets_explain_themselves() {
    let mut h = harness(app("ecp505-stabilize"));
    h.get_by_label("Machine").click();
    h.run();
    h.get_by_label("double cart-pole").click();
    h.run();
    assert_eq!(h.state().preset.machine.id, "double-cart-pole");
    assert_eq!(h.state().preset_label, "double-cart-pole-stabilize");
    assert_eq!(h.state().history.n_state(), 6);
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
    let preset = a.preset.clone();
    let state = a.inline_worker().unwrap().simulation().state();
    let input = a
        .history
        .last(pendulab::app::history::Channel::Input)
        .unwrap_or(0.0);
    let reference = a
        .inline_worker()
        .unwrap()
        .simulation()
        .controller
        .reference(a.time)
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
                },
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
    assert!(h.state().playing);
    h.state_mut().scrub_to(1.25);
    h.run();
    assert!(!h.state().playing, "scrubbing pauses");
    let m = h.state().moment();
    assert!(m.scrubbed && (m.t - 1.25).abs() < 1e-9, "{m:?}");
    // The moment's state is the history's, exactly.
    let i = h.state().history.index_at(1.25).unwrap();
    assert_eq!(m.state, h.state().history.state_at(i));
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
    assert!(h.state().scrub.is_none() && h.state().playing);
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
    let t0 = h.state().preset.start_time;
    assert!((t0 - 2.3).abs() < 1e-9, "{t0}");
    assert!(
        h.state().history.time_span().unwrap().1 < t0,
        "the history after it is dropped"
    );
    // Another tau_c from the same moment.
    set_field(&mut h, "tau_c", "0.4");
    h.state_mut().advance(3.0);
    h.run();
    let app_dir = dir.path().join("app");
    h.state().export_csv(&app_dir).unwrap();
    // The preset of that moment, written by Save..., run from the command line.
    let preset = dir.path().join("moment.toml");
    std::fs::write(&preset, h.state().preset.to_toml()).unwrap();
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
    assert_eq!(h.state().preset.initial, moment.state, "exactly the state");
    assert_eq!(h.state().preset.start_time, moment.t);
    h.get_by_label_contains("pasted the state at t = 0.777 s");
    // A state of another machine, and text that is not a state, are refused.
    let before = h.state().preset.clone();
    for bad in [
        "[initial]\ns = 0.01\ntheta = 0.2\n",
        "not toml at all [",
        "[initial]\ntheta1 = 9.0\n",
    ] {
        h.event(egui::Event::Paste(bad.into()));
        h.run();
        assert_eq!(h.state().preset, before, "{bad}");
        let (msg, is_err) = h.state().message.clone().unwrap();
        assert!(is_err && msg.starts_with("paste refused"), "{msg}");
    }
}

#[test]
fn the_record_toggle_records_the_window_and_saves_a_gif() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = wgpu_harness(app("furuta-stabilize"));
    h.get_by_label("Record").click();
    // A recording repaints every frame: step the harness rather than run it to rest.
    h.run_steps(2);
    assert!(h.state().recording.as_ref().is_some_and(|r| r.is_running()));
    h.get_by_label("Play").click();
    // 30 frames of 1/60 s: 0.5 s of simulated time, about 12 frames at 25 per second.
    h.run_steps(30);
    assert!(
        !h.get_all_by_label_contains("REC")
            .collect::<Vec<_>>()
            .is_empty(),
        "the indicator shows"
    );
    h.get_by_label("Record").click();
    h.get_by_label("Pause").click();
    // A window shows its content from its second frame.
    h.run_steps(4);
    assert!(h
        .state()
        .prompt
        .as_ref()
        .is_some_and(|p| p.action == pendulab::app::files::FileAction::SaveRecording));
    let out = dir.path().join("live.gif");
    set_field(&mut h, "file", out.to_str().unwrap());
    assert!(h.state().recording.is_none(), "saved and cleared");
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut d = opts.read_info(std::fs::File::open(&out).unwrap()).unwrap();
    assert_eq!((d.width(), d.height()), (1280, 800));
    let mut n = 0;
    while d.read_next_frame().unwrap().is_some() {
        n += 1;
    }
    assert!((8..=16).contains(&n), "{n} frames");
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
    let c = h.state().compare.as_ref().expect("comparing");
    assert_eq!(c.label, "lqr");
    assert_eq!(
        c.preset.controller.kind,
        pendulab_core::preset::ControllerKind::Lqr
    );
    h.state_mut().advance(2.0);
    h.run();
    let base = Preset::load("cart-pole-stabilize", &[]).unwrap();
    let lqr = Preset::load("cart-pole-stabilize", &["controller.kind=lqr".into()]).unwrap();
    let app = h.state();
    let c = app.compare.as_ref().unwrap();
    // Each run is exactly what it is alone: the same plant, state and disturbances.
    assert_eq!(
        app.inline_worker().unwrap().simulation().state(),
        state_at(&base, 2.0)
    );
    assert_eq!(c.state, state_at(&lqr, 2.0));
    assert_ne!(c.state, app.inline_worker().unwrap().simulation().state());
    assert_eq!(c.history.len(), app.history.len());
    assert_eq!(c.history.time_span(), app.history.time_span());
    // Reset restarts both.
    h.get_by_label("Reset").click();
    h.run();
    let app = h.state();
    let c = app.compare.as_ref().unwrap();
    assert!(c.history.len() <= 1 && app.history.len() <= 1);
    assert_eq!(c.state, base.initial);
    // Stopping leaves the first run going alone.
    h.state_mut().stop_comparing();
    h.state_mut().advance(0.5);
    h.run();
    assert!(h.state().compare.is_none());
    assert!(h.state().inline_worker().unwrap().comparison().is_none());
}

#[test]
fn a_comparison_that_cannot_be_is_refused_with_the_reason() {
    let mut h = harness(app("cart-pole-stabilize"));
    h.state_mut().advance(1.0);
    h.run();
    let before = h.state().history.len();
    for (with, field) in [
        (vec!["plant.mc=2".to_string()], "plant.mc"),
        (vec!["controller.tau_c=-1".to_string()], "controller.tau_c"),
        (Vec::new(), "KEY=VALUE"),
    ] {
        let err = h.state_mut().compare_with(&with).unwrap_err();
        assert!(err.contains(field), "{with:?}: {err}");
        assert!(h.state().compare.is_none());
        assert_eq!(h.state().history.len(), before, "nothing restarted");
    }
    // In the window, the refusal shows there and the window stays open.
    h.get_by_label("Compare with...").click();
    h.run();
    h.state_mut().compare_prompt.as_mut().unwrap().text = "plant.mc=2".into();
    h.get_by_label("Compare").click();
    h.run();
    let prompt = h.state().compare_prompt.as_ref().expect("still open");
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
    let c = h.state().compare.as_ref().unwrap();
    assert!(
        c.history.time_span().unwrap().1 < 1.0,
        "its history after the moment is dropped"
    );
    assert_eq!(
        c.state, moment,
        "the comparison starts from the first run's moment"
    );
    h.state_mut().advance(0.5);
    h.run();
    let c = h.state().compare.as_ref().unwrap();
    let mut branch = Preset::load("cart-pole-stabilize", &["controller.kind=lqr".into()]).unwrap();
    branch.initial = moment;
    branch.start_time = 1.0;
    assert_eq!(c.state, state_at(&branch, 1.5));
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
    let switches = &h.state().history.switches;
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
    let Some((pendulab::study::AnalysisResult::Compared(c), _)) = &tab.result else {
        panic!("a comparison: {:?}", tab.message)
    };
    let progress = pendulab_core::analysis::Progress {
        cancel: &std::sync::atomic::AtomicBool::new(false),
        report: &|_, _| {},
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
