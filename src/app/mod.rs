//! The desktop app: a thin egui front end over the simulation worker.
//!
//! Data flows one way: the [`Preset`] in force goes to the worker as commands, the
//! worker's [`worker::Batch`]es fill the [`history::History`], and the views (scene,
//! plots, section, solver panel) only read it.

pub mod analysis;
pub mod analysis_tab;
pub mod history;
pub mod params;
pub mod plots;
pub mod scene;
pub mod worker;

use history::{Channel, History};
use params::{Change, ParamsPanel};
use pendulab_core::preset::{ControllerKind, Preset, SHIPPED};
use pendulab_core::simulation::RunStatus;
use plots::Window;
use std::collections::VecDeque;
use std::path::PathBuf;
use worker::{Command, SimLink, Speed};

/// Key of the app's state in eframe's storage.
const STORAGE_KEY: &str = "pendulab";

/// What is restored on the next start.
#[derive(serde::Serialize, serde::Deserialize)]
struct Persisted {
    preset_toml: String,
    preset_label: String,
    speed: Speed,
    window: Window,
    recent: Vec<PathBuf>,
    kick: f64,
}

/// The app's state.
pub struct PendulabApp {
    /// The settings in force.
    pub preset: Preset,
    /// Where the settings came from (preset name or file).
    pub preset_label: String,
    link: SimLink,
    /// The run as recorded for the views.
    pub history: History,
    params: ParamsPanel,
    /// Simulated time (s).
    pub time: f64,
    /// Run status.
    pub status: RunStatus,
    /// Running or held.
    pub playing: bool,
    pending_controller: bool,
    state: [f64; 4],
    s_ref: Option<f64>,
    /// The simulation thread's error, if it panicked.
    pub sim_error: Option<String>,
    speed: Speed,
    window: Window,
    trail: VecDeque<[f64; 2]>,
    /// The last message to the user (text, is it an error).
    pub message: Option<(String, bool)>,
    recent: Vec<PathBuf>,
    /// Show wall-clock solve times (off in headless renders, which must be reproducible).
    show_timing: bool,
    /// The Analysis tab.
    pub analysis: analysis_tab::AnalysisTab,
    /// Is the Analysis tab shown (instead of the live scene and plots)?
    pub analysis_shown: bool,
}

impl PendulabApp {
    fn with_link(preset: Preset, label: String, link: SimLink) -> Self {
        let state = preset.initial.state();
        Self {
            preset,
            preset_label: label,
            link,
            history: History::default(),
            params: ParamsPanel::new(),
            time: 0.0,
            status: RunStatus::Running,
            playing: false,
            pending_controller: false,
            state: [state[0], state[1], state[2], state[3]],
            s_ref: None,
            sim_error: None,
            speed: Speed::Times(1.0),
            window: Window::Last(10),
            trail: VecDeque::new(),
            message: None,
            recent: Vec::new(),
            show_timing: true,
            analysis: Default::default(),
            analysis_shown: false,
        }
    }

    /// The app on a background simulation thread, restoring the last session.
    pub fn new(cc: &eframe::CreationContext<'_>) -> Self {
        let restored = cc
            .storage
            .and_then(|st| st.get_string(STORAGE_KEY))
            .and_then(|text| restore(&text));
        let (preset, label) = match &restored {
            Some((p, stored)) => (p.clone(), stored.preset_label.clone()),
            None => (default_preset(), SHIPPED[0].name.to_string()),
        };
        let link = SimLink::spawn(preset.clone(), cc.egui_ctx.clone());
        let mut app = Self::with_link(preset, label, link);
        if let Some((_, p)) = restored {
            app.speed = p.speed;
            app.window = p.window;
            app.recent = p.recent;
            app.params.kick = p.kick;
            app.link.send(Command::Speed(p.speed));
        }
        app
    }

    /// The app with an inline simulation and a deterministic clock (tests, screenshots).
    pub fn headless(preset: Preset, label: &str) -> Self {
        let link = SimLink::inline(preset.clone());
        let mut app = Self::with_link(preset, label.to_string(), link);
        app.show_timing = false;
        app.absorb();
        app
    }

    /// Simulate `seconds` more at once (headless app only).
    pub fn advance(&mut self, seconds: f64) {
        self.link.advance_inline(seconds);
        self.absorb();
    }

    /// The inline worker (headless app only), to inspect the simulation in tests.
    pub fn inline_worker(&self) -> Option<&worker::Worker> {
        match &self.link {
            SimLink::Inline { worker, .. } => Some(worker),
            SimLink::Thread { .. } => None,
        }
    }

    /// Show the whole run in the plots.
    pub fn set_window_all(&mut self) {
        self.window = Window::All;
    }

    /// Send a command to the simulation.
    pub fn command(&mut self, cmd: Command) {
        if let Command::Reset(p) = &cmd {
            self.preset = (**p).clone();
        }
        self.link.send(cmd);
    }

    /// Apply a preset's text (Open... or a shipped preset); on error show it and change nothing.
    pub fn load_preset_text(&mut self, text: &str, source: &str) -> Result<(), String> {
        match Preset::from_toml(text, source, &[]) {
            Ok(p) => {
                self.preset_label = source.to_string();
                self.reset_to(p);
                self.message = Some((format!("loaded {source}"), false));
                Ok(())
            }
            Err(e) => {
                let msg = e.to_string();
                self.message = Some((msg.clone(), true));
                Err(msg)
            }
        }
    }

    fn reset_to(&mut self, preset: Preset) {
        self.preset = preset.clone();
        self.history.clear();
        self.trail.clear();
        self.link.send(Command::Reset(Box::new(preset)));
        self.absorb_batches_now();
    }

    fn absorb_batches_now(&mut self) {
        if matches!(self.link, SimLink::Inline { .. }) {
            self.absorb();
        }
    }

    /// Take in what the simulation produced.
    fn absorb(&mut self) {
        for b in self.link.poll() {
            if b.reset {
                self.history.clear();
                self.trail.clear();
            }
            self.history.extend(&b.samples);
            self.history.section.extend(b.section.iter().copied());
            for s in b
                .samples
                .iter()
                .rev()
                .step_by(10)
                .take(400)
                .collect::<Vec<_>>()
                .into_iter()
                .rev()
            {
                if s.state.iter().all(|v| v.is_finite()) {
                    // The trail follows the top of the pendulum rod.
                    self.trail.push_back(scene::slide_centre(
                        self.preset.plant.l0,
                        0.0,
                        s.state[2],
                    ));
                }
            }
            while self.trail.len() > 200 {
                self.trail.pop_front();
            }
            self.time = b.time;
            if let Some(st) = b.status {
                self.status = st;
            }
            self.playing = b.playing;
            self.pending_controller = b.pending_controller;
            if b.state.iter().all(|v| v.is_finite()) {
                self.state = b.state;
            }
            self.s_ref = b.s_ref.filter(|v| v.is_finite());
            self.sim_error = b.error;
        }
    }

    fn converged(&self) -> bool {
        let m = self.preset.controller.targets.len().max(1);
        let sec = &self.history.section;
        // The section has settled and the pendulum is near the target now too.
        let Some(t) = self.preset.controller.targets.get((sec.len() + m - 1) % m) else {
            return false;
        };
        let q = self.preset.controller.q;
        let now = (q[0] * (self.state[2] - t.eta_f[0]).powi(2)
            + q[1] * (self.state[3] - t.eta_f[1]).powi(2))
        .sqrt();
        let near = m > 1 || now < 10.0 * self.preset.simulation.tolerance;
        self.preset.controller.kind == ControllerKind::Nmpc
            && near
            && sec.len() > m
            && sec[sec.len() - m..]
                .iter()
                .all(|p| p.eta_error_q < self.preset.simulation.tolerance)
    }

    /// The status badge's text.
    pub fn status_text(&self) -> String {
        if self.sim_error.is_some() {
            return "error".into();
        }
        match self.status {
            RunStatus::Fell { t } => format!("fell at t = {t:.3} s"),
            RunStatus::SlideLimit { t } => format!("slide limit at t = {t:.3} s"),
            RunStatus::Diverged { t } => format!("diverged at t = {t:.3} s"),
            _ if self.converged() => "converged".into(),
            _ if self.playing => "running".into(),
            _ => "paused".into(),
        }
    }

    fn toggle_play(&mut self) {
        self.command(if self.playing {
            Command::Pause
        } else {
            Command::Play
        });
        self.playing = !self.playing;
    }

    fn step(&mut self) {
        self.command(Command::Step);
        self.absorb_batches_now();
    }

    fn reset(&mut self) {
        let p = self.preset.clone();
        self.reset_to(p);
    }

    fn apply(&mut self, changes: Vec<Change>) {
        for c in changes {
            match c {
                Change::Plant(plant) => {
                    self.preset.plant = plant;
                    self.link.send(Command::Plant(plant));
                }
                Change::Controller(p) => {
                    self.preset.controller = p.controller.clone();
                    self.preset.model = p.model;
                    self.link.send(Command::Controller(p));
                }
                Change::Disturbances(list) => {
                    self.preset.disturbances = list.clone();
                    self.link.send(Command::Disturbances(list));
                }
                Change::Initial(p) => self.preset.initial = p.initial,
            }
        }
    }

    fn open_dialog(&mut self) {
        let Some(path) = rfd::FileDialog::new()
            .add_filter("pendulab preset", &["toml"])
            .pick_file()
        else {
            return;
        };
        self.open_path(path);
    }

    fn open_path(&mut self, path: PathBuf) {
        match std::fs::read_to_string(&path) {
            Ok(text) => {
                if self
                    .load_preset_text(&text, &path.display().to_string())
                    .is_ok()
                {
                    self.recent.retain(|p| p != &path);
                    self.recent.insert(0, path);
                    self.recent.truncate(8);
                }
            }
            Err(e) => self.message = Some((format!("cannot read {}: {e}", path.display()), true)),
        }
    }

    fn save_dialog(&mut self) {
        let Some(path) = rfd::FileDialog::new()
            .add_filter("pendulab preset", &["toml"])
            .set_file_name("preset.toml")
            .save_file()
        else {
            return;
        };
        self.message = Some(
            match crate::output::write_atomic(&path, self.preset.to_toml().as_bytes()) {
                Ok(()) => (format!("saved {}", path.display()), false),
                Err(e) => (format!("{e:#}"), true),
            },
        );
    }

    fn export_dialog(&mut self) {
        let Some(dir) = rfd::FileDialog::new().pick_folder() else {
            return;
        };
        self.message = Some(match self.export_csv(&dir) {
            Ok(()) => (
                format!("wrote trajectory.csv and section.csv in {}", dir.display()),
                false,
            ),
            Err(e) => (format!("{e:#}"), true),
        });
    }

    /// Write the history as `trajectory.csv` and `section.csv` into `dir`.
    pub fn export_csv(&self, dir: &std::path::Path) -> anyhow::Result<()> {
        use std::fmt::Write;
        let mut traj = String::from(crate::output::TRAJECTORY_HEADER);
        traj.push('\n');
        for s in self.history.samples() {
            let _ = writeln!(
                traj,
                "{},{},{},{},{},{},{},{}",
                s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7]
            );
        }
        let records = pendulab_core::simulation::Records {
            trajectory: Vec::new(),
            section: self.history.section.clone(),
            skip_trajectory: true,
        };
        let np = match self.preset.controller.kind {
            ControllerKind::Nmpc => self.preset.controller.n_params,
            ControllerKind::None => 0,
        };
        let section = crate::output::section_csv(&records, np, Default::default());
        crate::output::write_all_atomic(
            dir,
            &[
                ("trajectory.csv", traj.into_bytes()),
                ("section.csv", section),
            ],
        )
    }

    fn screenshot_dialog(&mut self, ctx: &egui::Context) {
        let Some(path) = rfd::FileDialog::new()
            .add_filter("PNG", &["png"])
            .set_file_name("pendulab.png")
            .save_file()
        else {
            return;
        };
        ctx.send_viewport_cmd(egui::ViewportCommand::Screenshot(
            egui::ScreenshotCallback::new(move |image| {
                if let Err(e) = save_color_image(&image, &path) {
                    log::error!("screenshot: {e:#}");
                }
            }),
        ));
    }

    fn keyboard(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let (space, s, r) = ctx.input(|i| {
            (
                i.key_pressed(egui::Key::Space),
                i.key_pressed(egui::Key::S),
                i.key_pressed(egui::Key::R),
            )
        });
        if space {
            self.toggle_play();
        }
        if s {
            self.step();
        }
        if r {
            self.reset();
        }
    }

    fn top_bar(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("Preset", |ui| {
                for p in SHIPPED {
                    if ui.button(p.name).clicked() {
                        let _ = self.load_preset_text(p.text, p.name);
                        ui.close();
                    }
                }
                if !self.recent.is_empty() {
                    ui.separator();
                    ui.label("Recent files");
                    for path in self.recent.clone() {
                        if ui.button(path.display().to_string()).clicked() {
                            self.open_path(path);
                            ui.close();
                        }
                    }
                }
            });
            if ui.button("Open...").clicked() {
                self.open_dialog();
            }
            if ui.button("Save...").clicked() {
                self.save_dialog();
            }
            if ui.button("Export CSV...").clicked() {
                self.export_dialog();
            }
            if ui.button("Screenshot...").clicked() {
                self.screenshot_dialog(ui.ctx());
            }
            ui.separator();
            if ui
                .button(if self.playing { "Pause" } else { "Play" })
                .on_hover_text("Space")
                .clicked()
            {
                self.toggle_play();
            }
            if ui
                .button("Step")
                .on_hover_text("Advance exactly one tau_c (S)")
                .clicked()
            {
                self.step();
            }
            if ui
                .button("Reset")
                .on_hover_text("Back to the initial state (R)")
                .clicked()
            {
                self.reset();
            }
            let speed_label = ui.label("speed");
            egui::ComboBox::from_id_salt("speed")
                .selected_text(self.speed.label())
                .show_ui(ui, |ui| {
                    for s in Speed::CHOICES {
                        if ui.selectable_label(self.speed == s, s.label()).clicked() {
                            self.speed = s;
                            self.link.send(Command::Speed(s));
                        }
                    }
                })
                .response
                .labelled_by(speed_label.id);
            let window_label = ui.label("plot window");
            egui::ComboBox::from_id_salt("window")
                .selected_text(self.window.label())
                .show_ui(ui, |ui| {
                    for w in Window::CHOICES {
                        if ui.selectable_label(self.window == w, w.label()).clicked() {
                            self.window = w;
                        }
                    }
                })
                .response
                .labelled_by(window_label.id);
            ui.separator();
            ui.monospace(format!("t = {:8.3} s", self.time));
            let text = self.status_text();
            let color = match text.as_str() {
                "running" => egui::Color32::from_rgb(70, 140, 230),
                "converged" => egui::Color32::from_rgb(60, 170, 90),
                "paused" => egui::Color32::from_gray(140),
                _ => egui::Color32::from_rgb(220, 70, 60),
            };
            ui.label(
                egui::RichText::new(format!(" {text} "))
                    .color(egui::Color32::WHITE)
                    .background_color(color)
                    .strong(),
            );
            ui.separator();
            let dark = ui.visuals().dark_mode;
            if ui
                .button(if dark { "Light theme" } else { "Dark theme" })
                .clicked()
            {
                ui.ctx().set_theme(if dark {
                    egui::Theme::Light
                } else {
                    egui::Theme::Dark
                });
            }
        });
    }

    fn solver_panel(&self, ui: &mut egui::Ui) {
        ui.heading("Solver");
        let decisions: Vec<_> = self
            .history
            .section
            .iter()
            .filter_map(|s| s.decision)
            .collect();
        let Some(last) = decisions.last() else {
            ui.label("no decision yet (open loop, or t = 0 not reached)");
            return;
        };
        let p: Vec<String> = (0..last.n_params)
            .map(|i| format!("{:+.5}", last.p[i]))
            .collect();
        let mut times: Vec<f64> = decisions.iter().map(|d| d.solve_us).collect();
        times.sort_by(f64::total_cmp);
        let median = times[times.len() / 2];
        egui::Grid::new("solver").num_columns(2).show(ui, |ui| {
            ui.label("p (m)");
            ui.monospace(p.join(" "));
            ui.end_row();
            ui.label("cost");
            ui.monospace(format!("{:.3e}", last.cost));
            ui.end_row();
            ui.label("iterations");
            ui.monospace(format!(
                "{} ({} predictions)",
                last.iterations, last.evaluations
            ));
            ui.end_row();
            ui.label("solve time");
            if self.show_timing {
                ui.monospace(format!(
                    "{:.1} us (median {:.1}, max {:.1})",
                    last.solve_us,
                    median,
                    times[times.len() - 1]
                ));
            } else {
                ui.monospace("not shown in headless renders");
            }
            ui.end_row();
            ui.label("decisions");
            ui.monospace(format!("{}", decisions.len()));
            ui.end_row();
        });
        if self.pending_controller {
            ui.label(egui::RichText::new("controller change waiting for the next t_k").italics());
        }
    }

    fn save_state(&self) -> String {
        serde_json::to_string(&Persisted {
            preset_toml: self.preset.to_toml(),
            preset_label: self.preset_label.clone(),
            speed: self.speed,
            window: self.window,
            recent: self.recent.clone(),
            kick: self.params.kick,
        })
        .unwrap_or_default()
    }
}

/// The stored session, if it still parses (otherwise a log line, and `None`).
fn restore(text: &str) -> Option<(Preset, Persisted)> {
    let stored = match serde_json::from_str::<Persisted>(text) {
        Ok(p) => p,
        Err(e) => {
            log::warn!("ignoring the stored session: {e}");
            return None;
        }
    };
    match Preset::from_toml(&stored.preset_toml, "stored session", &[]) {
        Ok(preset) => Some((preset, stored)),
        Err(e) => {
            log::warn!("ignoring the stored session's preset: {e}");
            None
        }
    }
}

/// The default preset (the first shipped one).
pub fn default_preset() -> Preset {
    Preset::from_toml(SHIPPED[0].text, SHIPPED[0].name, &[]).expect("shipped presets are valid")
}

/// Save an egui image as a PNG, atomically.
pub fn save_color_image(image: &egui::ColorImage, path: &std::path::Path) -> anyhow::Result<()> {
    let [w, h] = image.size;
    let rgba: Vec<u8> = image.pixels.iter().flat_map(|c| c.to_array()).collect();
    let img = image::RgbaImage::from_raw(w as u32, h as u32, rgba)
        .ok_or_else(|| anyhow::anyhow!("bad image size"))?;
    let mut png = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)?;
    crate::output::write_atomic(path, &png)
}

impl eframe::App for PendulabApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.absorb();
        let ctx = ui.ctx().clone();
        self.keyboard(&ctx);

        egui::Panel::top("top bar").show(ui, |ui| self.top_bar(ui));
        if let Some(err) = &self.sim_error {
            egui::Panel::top("error").show(ui, |ui| {
                ui.colored_label(egui::Color32::from_rgb(230, 70, 70), err);
            });
        } else if let Some((msg, is_err)) = self.message.clone() {
            egui::Panel::top("message").show(ui, |ui| {
                ui.horizontal(|ui| {
                    let color = if is_err {
                        egui::Color32::from_rgb(230, 70, 70)
                    } else {
                        ui.visuals().weak_text_color()
                    };
                    ui.colored_label(color, msg);
                    if ui.small_button("dismiss").clicked() {
                        self.message = None;
                    }
                });
            });
        }
        egui::Panel::left("parameters")
            .resizable(true)
            .default_size(300.0)
            .show(ui, |ui| {
                ui.heading("Parameters");
                egui::ScrollArea::vertical().show(ui, |ui| {
                    let preset = self.preset.clone();
                    let changes = self.params.ui(ui, &preset);
                    self.apply(changes);
                });
            });
        egui::Panel::right("section").resizable(true).default_size(340.0).show(ui, |ui| {
            ui.heading("Poincare section");
            ui.label(egui::RichText::new("eta(t_k) at each decision instant; contraction towards eta_f means stability").small().weak());
            let h = (ui.available_height() - 190.0).max(160.0);
            plots::section_plot(ui, &self.history, &self.preset, h);
            ui.separator();
            self.solver_panel(ui);
        });
        egui::CentralPanel::default().show(ui, |ui| {
            ui.horizontal(|ui| {
                ui.selectable_value(&mut self.analysis_shown, false, "Live");
                ui.selectable_value(&mut self.analysis_shown, true, "Analysis");
                ui.separator();
                ui.strong(&self.preset.name);
                ui.separator();
                let kick = self.params.kick;
                if ui
                    .button("kick <")
                    .on_hover_text(format!("{kick} N m for 50 ms"))
                    .clicked()
                {
                    self.link.send(Command::Kick {
                        magnitude: -kick,
                        length: 0.05,
                    });
                }
                if ui
                    .button("kick >")
                    .on_hover_text(format!("{kick} N m for 50 ms"))
                    .clicked()
                {
                    self.link.send(Command::Kick {
                        magnitude: kick,
                        length: 0.05,
                    });
                }
            });
            if self.analysis_shown {
                let preset = self.preset.clone();
                if let Some(case) = self.analysis.ui(ui, &preset) {
                    // A clicked cell becomes the live run.
                    self.preset_label = "analysis case".into();
                    self.reset_to(case);
                    self.analysis_shown = false;
                }
                return;
            }
            let scene_h = (ui.available_height() * 0.42).max(180.0);
            let (rect, _) = ui.allocate_exact_size(
                egui::vec2(ui.available_width(), scene_h),
                egui::Sense::hover(),
            );
            let mut scene_ui = ui.new_child(egui::UiBuilder::new().max_rect(rect));
            let trail: Vec<[f64; 2]> = self.trail.iter().copied().collect();
            let out = scene::show(
                &mut scene_ui,
                &scene::SceneInput {
                    preset: &self.preset,
                    state: self.state,
                    force: self.history.last(Channel::Force).unwrap_or(0.0),
                    s_ref: self.s_ref,
                    trail: &trail,
                    torque: self.history.last(Channel::Torque).unwrap_or(0.0),
                },
            );
            if let Some(t) = out.drag_torque {
                self.link.send(Command::UserTorque(t));
            }
            plots::time_plots(ui, &self.history, &self.preset, self.time, self.window);
        });

        if self.playing && matches!(self.link, SimLink::Inline { .. }) {
            ctx.request_repaint();
        }
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        storage.set_string(STORAGE_KEY, self.save_state());
    }
}

/// Open the desktop app on the default preset (or the last session's settings).
pub fn run_native() -> anyhow::Result<()> {
    let _ = env_logger::try_init();
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([1400.0, 900.0])
            .with_title("pendulab"),
        ..Default::default()
    };
    eframe::run_native(
        "pendulab",
        options,
        Box::new(|cc| Ok(Box::new(PendulabApp::new(cc)))),
    )
    .map_err(|e| anyhow::anyhow!("the app could not start: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_session_round_trips_and_garbage_is_ignored() {
        let mut app =
            PendulabApp::headless(Preset::load("ecp505-robust", &[]).unwrap(), "ecp505-robust");
        app.speed = Speed::Times(2.0);
        app.window = Window::Last(30);
        let text = app.save_state();
        let (preset, stored) = restore(&text).expect("a saved session restores");
        assert_eq!(preset, app.preset);
        assert_eq!(stored.speed, Speed::Times(2.0));
        assert_eq!(stored.window, Window::Last(30));
        assert!(restore("not json").is_none());
        let broken = text.replace("m1 = 0.18", "m1 = -1.0");
        assert_ne!(broken, text);
        assert!(
            restore(&broken).is_none(),
            "an invalid stored preset is refused"
        );
    }
}
