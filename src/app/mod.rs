//! The desktop app: a few parts over the simulation worker, each owning its state and
//! drawing itself, composed here.
//!
//! - [`run::Run`]: the link to the worker (which owns the settings in force) and both
//!   runs as the views see them ([`run::RunView`]);
//! - [`views::Views`]: the scene, the plots, the section and the timeline;
//! - [`panels::Panels`]: the Parameters panel and the section and solver panel;
//! - [`tools::Tools`]: the inspector, the lessons, the Analysis tab, the prompts;
//! - [`host::Host`]: what differs between the desktop and the browser;
//! - [`shell::Shell`]: the message line, presentation mode, the frame statistics.
//!
//! Data flows one way: the worker's batches fill the runs' bounded histories, and the
//! parts only read them; what a part asks for comes back as a [`request::Request`],
//! carried out here after the frame is drawn. Every view is labelled from the machine's
//! description, so the app shows any machine of the catalogue.

pub mod analysis_tab;
pub mod compare;
#[cfg(not(target_arch = "wasm32"))]
pub mod desktop;
pub mod files;
pub mod frame_stats;
pub mod history;
pub mod host;
pub mod inspector;
pub mod keys;
pub mod layout;
pub mod lessons;
pub mod markdown;
pub mod page;
pub mod panels;
pub mod params;
pub mod persistence;
pub mod plots;
#[cfg(not(target_arch = "wasm32"))]
pub mod recording;
pub mod request;
pub mod run;
pub mod scene;
pub mod shell;
pub mod solver;
pub mod tools;
mod top_bar;
pub mod views;
#[cfg(target_arch = "wasm32")]
pub mod web;
pub mod worker;

pub use page::{default_preset, launch_from_link, Launch};
pub use views::{Drawn, Moment};
pub use worker::Speed;

use egui::RichText;
use files::FileAction;
use host::{Host, Offer};
use keys::Action;
use panels::Panels;
use params::ParamsPanel;
use pendulab_core::preset::{Preset, SHIPPED};
use pendulab_lab::link::Link;
use persistence::{restore, Persisted, STORAGE_KEY};
use plots::{PlotKind, TimeAxis};
use request::Request;
use run::{Run, Taken};
use shell::Shell;
use tools::Tools;
use views::Views;
use worker::{Command, SimLink};

/// This build's host.
#[cfg(not(target_arch = "wasm32"))]
pub type PlatformHost = desktop::DesktopHost;
/// This build's host.
#[cfg(target_arch = "wasm32")]
pub type PlatformHost = web::WebHost;

/// The app: its parts.
pub struct PendulabApp {
    /// The run part: the worker's link and both runs.
    pub run: Run,
    /// The views: the scene, the plots, the section, the timeline.
    pub views: Views,
    /// The side panels.
    pub panels: Panels,
    /// The tools: inspector, lessons, analysis, prompts.
    pub tools: Tools,
    /// What differs between the desktop and the browser.
    pub host: PlatformHost,
    /// The window around them: messages, presentation mode, frame statistics.
    pub shell: Shell,
}

impl PendulabApp {
    fn with_link(preset: Preset, label: String, link: SimLink, capacity: usize) -> Self {
        let kick = preset.machine.push_scale;
        Self {
            run: Run::new(link, preset, label, capacity),
            views: Views::default(),
            panels: Panels::new(kick),
            tools: Tools::default(),
            host: PlatformHost::new(),
            shell: Shell::default(),
        }
    }

    /// The app on a background simulation thread, on the launch preset or the last
    /// session's.
    pub fn new(cc: &eframe::CreationContext<'_>, launch: Launch) -> Self {
        let restored = cc
            .storage
            .and_then(|st| st.get_string(STORAGE_KEY))
            .and_then(|text| restore(&text));
        let (preset, label) = match (&launch.preset, &restored) {
            (Some((p, l)), _) => (p.clone(), l.clone()),
            (None, Some((p, stored))) => (p.clone(), stored.preset_label.clone()),
            (None, None) => (default_preset(), SHIPPED[0].name.to_string()),
        };
        let (link, governor) = Self::live_link(cc, preset.clone());
        let mut app = Self::with_link(preset, label, link, history::CAPACITY);
        #[cfg(not(target_arch = "wasm32"))]
        {
            app.shell.frame_stats = frame_stats::FrameStats::from_env();
        }
        app.shell.governor = governor;
        app.shell.native = true;
        app.shell.ctx = Some(cc.egui_ctx.clone());
        // A link's (or a named preset's) experiment takes nothing of the stored session
        // but the user's own things (recent files, lessons done, the speed they chose for
        // next time): it plays at its own speed, 1x when it names none.
        let from_link = launch.preset.is_some();
        if let Some((_, p)) = &restored {
            app.shell.chosen_speed = p.start_speed();
            app.host.set_recent(p.recent.clone());
            app.tools.lessons.done = p.lessons_done.clone();
            if !from_link {
                app.run.speed = p.start_speed();
                app.views.window = p.window;
                app.panels.params.kick = p.kick;
            }
        }
        let mut lesson_error = None;
        if let Some(l) = launch.lesson_file {
            app.tools.lessons.add(*l);
        }
        if let Some((name, step)) = &launch.lesson {
            match app.tools.lessons.open_at(name, *step) {
                Ok(Request::Load(p, label)) => app.load(*p, label),
                Ok(_) => {}
                Err(e) => lesson_error = Some(e),
            }
        }
        let speed = launch.speed.unwrap_or(if from_link {
            Speed::Times(1.0)
        } else {
            app.run.speed
        });
        app.run.set_speed(speed);
        if launch.play {
            app.run.play(None);
        }
        if launch.present {
            app.shell.set_presenting(&cc.egui_ctx, true);
        }
        if let Some(t) = launch.until {
            app.run.play(Some(t));
        }
        match (launch.message.or(lesson_error), &restored) {
            (Some(m), _) => app.shell.say(m, true),
            (None, Some((p, stored)))
                if !from_link
                    && (stored.preset_label != SHIPPED[0].name || *p != default_preset()) =>
            {
                app.shell.offer(
                    format!("restored your last session ({})", stored.preset_label),
                    "open the default",
                    Request::Load(Box::new(default_preset()), SHIPPED[0].name.to_string()),
                );
            }
            _ => {}
        }
        app
    }

    /// The simulation of a window: on its own thread, which asks for a frame at most
    /// every interval the governor keeps (25 frames a second where drawing is cheap;
    /// input still repaints at once), or in the browser on the page's thread in slices.
    #[cfg(not(target_arch = "wasm32"))]
    fn live_link(
        cc: &eframe::CreationContext<'_>,
        preset: Preset,
    ) -> (SimLink, Option<frame_stats::Governor>) {
        let ctx = cc.egui_ctx.clone();
        let governor = frame_stats::Governor::default();
        let interval = governor.shared();
        let link = SimLink::spawn(preset, move || {
            let us = interval.load(std::sync::atomic::Ordering::Relaxed);
            ctx.request_repaint_after(std::time::Duration::from_micros(us));
        });
        (link, Some(governor))
    }

    #[cfg(target_arch = "wasm32")]
    fn live_link(
        _: &eframe::CreationContext<'_>,
        preset: Preset,
    ) -> (SimLink, Option<frame_stats::Governor>) {
        (SimLink::sliced(preset), None)
    }

    /// The app on a background simulation thread without eframe's storage (tests).
    #[cfg(not(target_arch = "wasm32"))]
    pub fn threaded(preset: Preset, label: &str, ctx: egui::Context) -> Self {
        let link = SimLink::spawn(preset.clone(), move || ctx.request_repaint());
        Self::with_link(preset, label.to_string(), link, history::CAPACITY)
    }

    /// The app with an inline simulation and a deterministic clock (tests, screenshots).
    /// Its history holds fewer samples than a window's ([`history::HEADLESS_CAPACITY`]):
    /// a picture shows a window of the run, and a screenshot at any time stays within a
    /// few tens of megabytes.
    pub fn headless(preset: Preset, label: &str) -> Self {
        let link = SimLink::inline(preset.clone());
        let mut app = Self::with_link(preset, label.to_string(), link, history::HEADLESS_CAPACITY);
        app.shell.show_timing = false;
        app.absorb();
        app
    }

    /// Simulate `seconds` more at once (headless app only); memory stays bounded by the
    /// history whatever the time.
    pub fn advance(&mut self, seconds: f64) {
        let mut batches = Vec::new();
        // Absorb chunk by chunk: the link hands each one over as it is made.
        let stand_in = SimLink::inline(self.run.preset().clone());
        let mut link = std::mem::replace(self.run.link_mut(), stand_in);
        link.advance_inline(seconds, |b| {
            batches.push(b);
            if batches.len() >= 4 {
                for b in batches.drain(..) {
                    let taken = self.run.take(b);
                    self.route(taken);
                }
            }
        });
        *self.run.link_mut() = link;
        for b in batches {
            let taken = self.run.take(b);
            self.route(taken);
        }
    }

    /// The settings in force.
    pub fn preset(&self) -> &Preset {
        self.run.preset()
    }

    /// The main run's bounded history.
    pub fn history(&self) -> &history::History {
        &self.run.main.history
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.run.time
    }

    /// The state the main run's controller used last (with sensing set): what the
    /// scene's faint ghost shows.
    pub fn run_state_estimate(&self) -> Option<pendulab_core::State> {
        self.run.main.estimate
    }

    /// The inline worker (headless app only), to inspect the simulation in tests.
    pub fn inline_worker(&self) -> Option<&worker::Worker> {
        self.run.link().local_worker()
    }

    /// The time range the plots show when the user chose one (`None`: following the run).
    pub fn chosen_time_range(&self) -> Option<(f64, f64)> {
        self.views.axis.manual
    }

    /// Show the whole run in the plots.
    pub fn set_window_all(&mut self) {
        self.views.window = plots::Window::All;
    }

    /// The speed setting.
    pub fn speed(&self) -> Speed {
        self.run.speed
    }

    /// The status badge's text.
    pub fn status_text(&self) -> String {
        self.run.status_text()
    }

    /// The moment the views show: the scrubbed one, or the latest.
    pub fn moment(&self) -> Moment {
        self.views.moment(&self.run)
    }

    /// Where the last frame put the scene, the plots and the panels (tests measure it).
    pub fn drawn(&self) -> &Drawn {
        &self.views.drawn
    }

    /// Is presentation mode on?
    pub fn presenting(&self) -> bool {
        self.shell.present
    }

    /// Enter presentation mode at the next frame (for headless renders of it).
    pub fn present_at_next_frame(&mut self) {
        self.shell.present_next = true;
    }

    /// Is the Parameters panel open?
    pub fn params_open(&self, ctx: &egui::Context) -> bool {
        !self.shell.present && self.panels.params_open(ctx)
    }

    /// Is the section and solver panel open?
    pub fn section_open(&self, ctx: &egui::Context) -> bool {
        !self.shell.present && self.panels.section_open(ctx)
    }

    /// Send a command to the simulation as it is (tests).
    pub fn command(&mut self, cmd: Command) {
        if matches!(cmd, Command::Reset(_)) {
            self.views.restart();
        }
        self.run.send(cmd);
        self.absorb_now();
    }

    /// Take in what the simulation produced.
    fn absorb(&mut self) {
        if let Some(t) = self.run.poll() {
            self.route(t);
        }
    }

    /// Take in what an inline or sliced worker made at once.
    fn absorb_now(&mut self) {
        if let Some(t) = self.run.absorb_now() {
            self.route(t);
        }
    }

    /// What a batch brought for the parts besides the runs.
    fn route(&mut self, t: Taken) {
        if let Some(i) = t.inspection {
            self.tools.inspector.result = Some(i);
        }
        if t.member.is_some() {
            self.tools.inspector.member = t.member;
        }
        if let Some(why) = t.compare_ended {
            self.shell.say(why, true);
        }
    }

    /// A fresh run of `preset` (labelled `label`) as the settings in force.
    fn load(&mut self, preset: Preset, label: String) {
        if preset.machine.id != self.preset().machine.id {
            self.panels.params = ParamsPanel::new(preset.machine.push_scale);
            self.views.new_machine();
        } else {
            self.panels.params.forget();
        }
        self.views.restart();
        if let Some(t) = self.run.reset(Some((preset, label))) {
            self.route(t);
        }
    }

    /// Apply a preset's text (Open... or a shipped preset); on error show it and change nothing.
    pub fn load_preset_text(&mut self, text: &str, source: &str) -> Result<(), String> {
        match Preset::from_toml(text, source, &[]) {
            Ok(p) => {
                self.load(p, source.to_string());
                self.shell.say(format!("loaded {source}"), false);
                Ok(())
            }
            Err(e) => {
                let msg = e.to_string();
                self.shell.say(msg.clone(), true);
                Err(msg)
            }
        }
    }

    /// Run a second controller beside the first: the settings in force with `with`
    /// (overrides of `controller.*` or `model.*`). Both runs restart; a variant that
    /// cannot be is refused with the reason and nothing changes.
    pub fn compare_with(&mut self, with: &[String]) -> Result<(), String> {
        self.views.scrub = None;
        self.views.axis = TimeAxis::default();
        let label = self.run.compare_with(with)?;
        self.shell.say(
            format!("comparing with {label}: both runs restart together"),
            false,
        );
        self.absorb_now();
        Ok(())
    }

    /// Stop the comparison (the first run goes on).
    pub fn stop_comparing(&mut self) {
        self.run.stop_comparing();
    }

    /// Show the run at time `t` (within the history held), pausing it.
    pub fn scrub_to(&mut self, t: f64) {
        if let Some(t) = self.views.scrub_time(&self.run, t) {
            self.run.pause();
            self.views.scrub = Some(t);
        }
    }

    /// Step the scrubbed moment by `decisions` decision intervals (negative: back).
    fn scrub_by(&mut self, decisions: f64) {
        let from = self.views.scrub.unwrap_or(self.run.time);
        self.scrub_to(from + decisions * self.preset().controller.tau_c);
    }

    /// *Continue from here*: a fresh run from the scrubbed moment; the history after it
    /// is dropped.
    pub fn continue_here(&mut self) {
        if self.views.scrub.is_none() {
            return;
        }
        let p = self.views.moment_preset(&self.run);
        if let Err(e) = p.validate() {
            self.shell.say(
                format!("cannot continue from t = {:.3} s: {e}", p.start_time),
                true,
            );
            return;
        }
        let t = p.start_time;
        self.views.scrub = None;
        self.panels.params.forget();
        self.run.continue_from(p.initial, t);
        self.shell.say(
            format!("continuing from t = {t:.3} s: change any setting, then Play"),
            false,
        );
    }

    /// The moment as a TOML `[initial]` table, with the machine and the preset in a comment.
    pub fn moment_text(&self) -> String {
        self.views.moment_text(&self.run)
    }

    /// Paste a state (an `[initial]` table, or its bare keys) into the initial state,
    /// validated like a preset; a bad paste is refused with the reason.
    pub fn paste(&mut self, text: &str) -> Result<(), String> {
        let refuse = |why: String| format!("paste refused: {why}");
        let mut pasted: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| refuse(format!("not TOML: {}", e.message())))?;
        let initial = match pasted.remove("initial") {
            Some(toml::Value::Table(t)) => t,
            Some(_) => return Err(refuse("`initial` is not a table".into())),
            None => pasted,
        };
        if initial.is_empty() {
            return Err(refuse("no [initial] state in the clipboard".into()));
        }
        let mut root: toml::Table = self
            .preset()
            .to_toml()
            .parse()
            .map_err(|e: toml::de::Error| refuse(e.to_string()))?;
        root.insert("initial".into(), toml::Value::Table(initial));
        let text = toml::to_string(&root).map_err(|e| refuse(e.to_string()))?;
        let p =
            Preset::from_toml(&text, "the clipboard", &[]).map_err(|e| refuse(e.to_string()))?;
        self.run.send(Command::Initial {
            state: p.initial,
            t: p.start_time,
        });
        self.absorb_now();
        self.panels.params.forget();
        self.shell.say(
            format!(
                "pasted the state at t = {} s into the initial state: Reset starts from it",
                p.start_time
            ),
            false,
        );
        Ok(())
    }

    /// A name for files of the preset in force (the browser's downloads).
    fn stem(&self) -> String {
        let s: String = self
            .run
            .label
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '-' {
                    c
                } else {
                    '-'
                }
            })
            .collect();
        if s.trim_matches('-').is_empty() {
            "pendulab".into()
        } else {
            s
        }
    }

    /// Ask the host for a file action on what it concerns.
    fn file(&mut self, ctx: &egui::Context, action: FileAction) {
        let stem = self.stem();
        let said = match action {
            FileAction::Open | FileAction::OpenLesson => self.host.pick(action),
            FileAction::Save => self.host.offer(
                action,
                Offer::Preset {
                    name: format!("{stem}.toml"),
                    text: self.preset().to_toml(),
                    what: None,
                },
            ),
            FileAction::SaveState => {
                let p = self.views.moment_preset(&self.run);
                match p.validate() {
                    Err(e) => Some((format!("this moment cannot be a preset: {e}"), true)),
                    Ok(()) => self.host.offer(
                        action,
                        Offer::Preset {
                            name: format!("{stem}-t{:.3}.toml", p.start_time),
                            text: p.to_toml(),
                            what: Some(format!(
                                "the settings and the state at t = {} s",
                                p.start_time
                            )),
                        },
                    ),
                }
            }
            FileAction::ExportCsv => {
                let (trajectory, section) = self.run.csv_files();
                self.host.offer(
                    action,
                    Offer::Csv {
                        trajectory,
                        section,
                    },
                )
            }
            FileAction::ExportStudy => match &self.tools.analysis.result {
                None => Some(("no result to export".into(), true)),
                Some((r, base)) => self.host.offer(
                    action,
                    Offer::Study {
                        result: Box::new(r.clone()),
                        machine: base.machine,
                    },
                ),
            },
            FileAction::Screenshot => self.host.screenshot(ctx, &stem),
            FileAction::SaveRecording => {
                self.host
                    .toggle_recording(self.run.time, self.tools.record_scene_only, &stem)
            }
        };
        if let Some((m, e)) = said {
            self.shell.say(m, e);
        }
    }

    /// Carry out a key's action (the top bar's buttons ask for the same).
    pub fn act(&mut self, ctx: &egui::Context, action: Action) {
        use Action as A;
        match action {
            A::PlayPause => {
                // Playing goes on from the end of the run, not from a scrubbed moment.
                self.views.scrub = None;
                self.run.toggle_play();
            }
            A::Step => {
                self.run.send(Command::Step);
                self.absorb_now();
            }
            A::Reset => {
                self.views.restart();
                self.panels.params.forget();
                if let Some(t) = self.run.reset(None) {
                    self.route(t);
                }
            }
            A::Back => self.scrub_by(-1.0),
            A::Forward => self.scrub_by(1.0),
            A::BackToEnd => self.views.scrub = None,
            A::ContinueHere => self.continue_here(),
            A::Open => self.file(ctx, FileAction::Open),
            A::Save => self.file(ctx, FileAction::Save),
            A::SaveMoment => self.file(ctx, FileAction::SaveState),
            A::ExportCsv => self.file(ctx, FileAction::ExportCsv),
            A::Screenshot => self.file(ctx, FileAction::Screenshot),
            A::Record => self.file(ctx, FileAction::SaveRecording),
            A::Present => {
                let on = !self.shell.present;
                self.shell.set_presenting(ctx, on);
            }
            A::Keys => self.tools.keys_shown = !self.tools.keys_shown,
            A::ToggleParameters => {
                self.panels.show_params = Some(!self.params_open(ctx));
            }
            A::ToggleSection => {
                self.panels.show_section = Some(!self.section_open(ctx));
            }
            A::Analysis => self.tools.analysis_shown = !self.tools.analysis_shown,
            A::PreviousPreset | A::NextPreset => {
                let i = SHIPPED
                    .iter()
                    .position(|p| p.name == self.run.label)
                    .unwrap_or(0);
                let n = SHIPPED.len();
                let j = if action == A::NextPreset {
                    (i + 1) % n
                } else {
                    (i + n - 1) % n
                };
                let _ = self.load_preset_text(SHIPPED[j].text, SHIPPED[j].name);
            }
            A::Faster | A::Slower => {
                let choices = Speed::CHOICES;
                let i = choices
                    .iter()
                    .position(|s| *s == self.run.speed)
                    .unwrap_or(3);
                let j = if action == A::Faster {
                    (i + 1).min(choices.len() - 1)
                } else {
                    i.saturating_sub(1)
                };
                self.set_speed(choices[j]);
                self.shell
                    .say(format!("speed {}", self.run.speed.label()), false);
            }
            A::PlotWindow => {
                self.views.window = self.views.window.next();
                self.views.axis.manual = None;
            }
            A::Follow => {
                self.views.axis.manual = None;
                self.views.camera.fit();
            }
            A::KickLeft | A::KickRight => {
                let sign = if action == A::KickLeft { -1.0 } else { 1.0 };
                self.run.send(Command::Kick {
                    magnitude: sign * self.panels.params.kick,
                    length: 0.05,
                });
            }
            A::Compare => {
                let text = self
                    .run
                    .compare
                    .as_ref()
                    .map_or("controller.kind=lqr".to_string(), |c| c.with.join(", "));
                self.tools.compare_prompt = Some(compare::ComparePrompt::new(&text));
            }
            A::CopyLink => self.copy_link(ctx, false),
            A::CopyLinkHere => self.copy_link(ctx, true),
            A::Lessons => self.tools.lessons.open = !self.tools.lessons.open,
            A::Inspector => self.tools.inspector.open = !self.tools.inspector.open,
            A::Theme => {
                let dark = ctx.theme() == egui::Theme::Dark;
                ctx.set_theme(if dark {
                    egui::Theme::Light
                } else {
                    egui::Theme::Dark
                });
            }
        }
    }

    /// The speed the user chose (stored with the session).
    fn set_speed(&mut self, s: Speed) {
        self.shell.chosen_speed = s;
        self.run.set_speed(s);
    }

    /// Carry out what the parts asked for.
    fn handle(&mut self, ctx: &egui::Context, requests: Vec<Request>) {
        for r in requests {
            match r {
                Request::Act(a) => self.act(ctx, a),
                Request::Load(p, label) => self.load(*p, label),
                Request::LoadText { text, label } => {
                    let _ = self.load_preset_text(&text, &label);
                }
                Request::OpenRecent(path) => {
                    let more = self.host.open_recent(&path);
                    self.handle(ctx, more);
                }
                Request::Edit(changes) => self.run.apply(changes),
                Request::Run(cmd) => {
                    self.run.send(cmd);
                    self.absorb_now();
                }
                Request::Speed(s) => self.set_speed(s),
                Request::File(action) => self.file(ctx, action),
                Request::ScrubTo(t) => self.scrub_to(t),
                Request::ContinueHere => self.continue_here(),
                Request::CompareWith(with) => match self.compare_with(&with) {
                    Ok(()) => self.tools.compare_prompt = None,
                    Err(e) => {
                        if let Some(p) = self.tools.compare_prompt.as_mut() {
                            p.error = Some(e);
                        }
                    }
                },
                Request::StopComparing => self.stop_comparing(),
                Request::AddLesson(l) => self.tools.lessons.add(*l),
                Request::OpenLink(fragment) => {
                    let _ = self.open_link(&fragment);
                }
                Request::Message(m, e) => self.shell.say(m, e),
            }
        }
    }

    /// Copy and paste (the system's clipboard), and every key of [`keys::BINDINGS`].
    fn keyboard(&mut self, ctx: &egui::Context) -> Vec<Request> {
        let escape = ctx.input(|i| i.key_pressed(egui::Key::Escape));
        if self.tools.keys_shown && (escape || keys::pressed(ctx).contains(&Action::Keys)) {
            self.tools.keys_shown = false;
            return Vec::new();
        }
        // A window that asks for something takes the keys (Enter, Esc) itself.
        if self.host.asking() || self.tools.asking() {
            return Vec::new();
        }
        if escape && self.shell.present {
            self.shell.set_presenting(ctx, false);
            return Vec::new();
        }
        // Esc closes the inspector, then the Lessons window (unless a field has the keys).
        if escape && !ctx.egui_wants_keyboard_input() {
            if self.tools.inspector.open {
                self.tools.inspector.open = false;
                return Vec::new();
            }
            if self.tools.lessons.open {
                self.tools.lessons.open = false;
                return Vec::new();
            }
        }
        if ctx.egui_wants_keyboard_input() {
            return Vec::new();
        }
        let (copy, paste) = ctx.input(|i| {
            let copy = i.events.iter().any(|e| matches!(e, egui::Event::Copy));
            let paste = i.events.iter().find_map(|e| match e {
                egui::Event::Paste(t) => Some(t.clone()),
                _ => None,
            });
            (copy, paste)
        });
        if copy {
            let text = self.moment_text();
            match self.host.copy(ctx, text) {
                Ok(()) => self.shell.say(
                    format!(
                        "copied the state at t = {} s as an [initial] table",
                        self.moment().t
                    ),
                    false,
                ),
                Err(e) => self.shell.say(e, true),
            }
        }
        if let Some(text) = paste {
            if let Err(e) = self.paste(&text) {
                self.shell.say(e, true);
            }
        }
        keys::pressed(ctx).into_iter().map(Request::Act).collect()
    }

    /// Open a link's fragment in this window, as a fresh run; one that cannot be opened
    /// opens the default preset, and the reason goes to the message line.
    pub fn open_link(&mut self, fragment: &str) -> Result<(), String> {
        match page::opened(fragment) {
            Ok((launch, _)) => {
                let (preset, label) = launch.preset.expect("a link names a preset");
                self.load(preset, label);
                let mut problem = launch.message;
                if let Some((name, step)) = &launch.lesson {
                    match self.tools.lessons.open_at(name, *step) {
                        Ok(Request::Load(p, label)) => self.load(*p, label),
                        Ok(_) => {}
                        Err(e) => problem = problem.or(Some(e)),
                    }
                }
                // The link's experiment plays at its own speed: 1x when it names none.
                self.run
                    .set_speed(launch.speed.unwrap_or(Speed::Times(1.0)));
                if let Some(t) = launch.until {
                    self.run.play(Some(t));
                } else if launch.play {
                    self.run.play(None);
                } else {
                    self.run.pause();
                }
                match problem {
                    Some(m) => self.shell.say(m, true),
                    None => self
                        .shell
                        .say(format!("opened the link ({})", self.run.label), false),
                }
                Ok(())
            }
            Err(why) => {
                self.load(default_preset(), SHIPPED[0].name.to_string());
                let msg =
                    format!("the link could not be opened ({why}): showing the default preset");
                self.shell.say(msg.clone(), true);
                Err(msg)
            }
        }
    }

    /// The link of the settings in force (a branch's initial state and start time
    /// included), after `base` (the page's address): playing when the run plays, at its
    /// speed when that is not 1x; `at_moment`: one that plays to this moment and holds.
    pub fn link(&self, base: &str, at_moment: bool) -> String {
        format!("{base}{}", self.link_of(at_moment).fragment())
    }

    /// The [`Link`] of [`PendulabApp::link`].
    pub fn link_of(&self, at_moment: bool) -> Link {
        let mut l = Link::of(self.preset(), &self.run.label);
        if at_moment {
            l.until = Some(self.run.time);
        } else {
            l.play = self.run.playing;
        }
        if self.run.speed != Speed::Times(1.0) {
            l.speed = Some(match self.run.speed {
                Speed::Max => "max".to_string(),
                Speed::Times(v) => pendulab_core::fmt::number(v),
            });
        }
        l
    }

    /// Put the link of the settings in force on the clipboard (`at_moment`: playing to
    /// this moment), or say why there is none.
    fn copy_link(&mut self, ctx: &egui::Context, at_moment: bool) {
        let Some(base) = self.host.link_base() else {
            self.shell.say(
                "Copy link needs the web app's address: set PENDULAB_WEB_URL to it",
                true,
            );
            return;
        };
        let link = self.link(&base, at_moment);
        let n = link.len();
        let what = if at_moment {
            format!(
                "the link at t = {} s",
                pendulab_core::fmt::number(self.run.time)
            )
        } else {
            "the link".to_string()
        };
        match self.host.copy(ctx, link) {
            Ok(()) => self
                .shell
                .say(format!("copied {what} ({n} characters)"), false),
            Err(e) => self.shell.say(e, true),
        }
    }

    /// What `window.pendulab.state()` returns: the preset's label, the machine, the
    /// simulated time, the state in the CSV's column order (full precision), the status,
    /// whether it plays, the speed and the settings in force as preset TOML; with the
    /// message line's text and the frames drawn (for course pages and tests).
    pub fn page_state(&self) -> serde_json::Value {
        let p = self.preset();
        let n = 2 * p.machine.dof();
        serde_json::json!({
            "preset": self.run.label,
            "machine": p.machine.id,
            "t": self.run.time,
            "x": self.run.main.state.as_slice()[..n].to_vec(),
            "status": self.status_text(),
            "playing": self.run.playing,
            "speed": self.run.speed.label(),
            "settings": p.to_toml(),
            "modified": self.run.modified(),
            "lesson": self.tools.lessons.page_state(),
            "message": self.shell.message.as_ref().map(|m| m.0.clone()),
            "frames": self.shell.frames_drawn,
            "frame_cpu_ms": self.shell.frame_cpu.map(|c| f64::from(c) * 1e3),
        })
    }

    /// The session as eframe stores it (JSON of [`Persisted`]): the user's settings and
    /// preferences, never a mode.
    pub fn save_state(&self) -> String {
        serde_json::to_string(&Persisted {
            preset_toml: self.preset().to_toml(),
            preset_label: self.run.label.clone(),
            speed: self.shell.chosen_speed,
            window: self.views.window,
            recent: self.host.recent().to_vec(),
            kick: self.panels.params.kick,
            lessons_done: self.tools.lessons.done.clone(),
        })
        .unwrap_or_default()
    }

    /// Just the machine, filling `ui` (recordings of the scene for slides).
    pub fn scene_only(&mut self, ui: &mut egui::Ui) {
        self.views.scene_only(ui, &self.run);
    }

    /// The whole window (not presenting).
    fn window_ui(&mut self, ui: &mut egui::Ui, marks: &views::Marks) -> Vec<Request> {
        let ctx = ui.ctx().clone();
        let mut out = Vec::new();
        egui::Panel::top("top bar")
            .frame(self.shell.panel_frame(ui, false))
            .show(ui, |ui| {
                out.extend(top_bar::top_bar(
                    ui,
                    &self.run,
                    &mut self.views,
                    &self.host,
                    &mut self.tools.record_scene_only,
                ))
            });
        egui::Panel::top("message")
            .frame(self.shell.panel_frame(ui, false))
            .show(ui, |ui| {
                let error = self.run.sim_error.clone();
                out.extend(self.shell.message_line(ui, error.as_deref()));
            });
        let params_open = self.params_open(&ctx);
        let section_open = self.section_open(&ctx);
        let width = ctx.content_rect().width();
        if width < layout::NARROW {
            // A phone held upright: the panels are windows over the centre, which keeps
            // the whole width for the machine and the plots.
            let size = egui::vec2((width - 16.0).min(360.0), ctx.content_rect().height() * 0.6);
            if params_open {
                let mut open = true;
                egui::Window::new("Parameters")
                    .open(&mut open)
                    .anchor(egui::Align2::LEFT_TOP, [8.0, 90.0])
                    .fixed_size(size)
                    .collapsible(false)
                    .show(&ctx, |ui| {
                        egui::ScrollArea::vertical()
                            .id_salt("narrow parameters")
                            .show(ui, |ui| out.extend(self.panels.params_ui(ui, &self.run)));
                    });
                if !open {
                    self.panels.show_params = Some(false);
                }
            }
            if section_open {
                let timing = self.shell.show_timing;
                let mut open = true;
                egui::Window::new("Section")
                    .open(&mut open)
                    .anchor(egui::Align2::RIGHT_TOP, [-8.0, 90.0])
                    .fixed_size(size)
                    .collapsible(false)
                    .show(&ctx, |ui| {
                        self.panels
                            .section_ui(ui, &self.run, &mut self.views, marks, timing)
                    });
                if !open {
                    self.panels.show_section = Some(false);
                }
            }
        } else if params_open {
            let r = egui::Panel::left("parameters")
                .frame(self.shell.panel_frame(ui, false))
                .resizable(true)
                .default_size(300.0_f32.min(0.34 * width))
                .show(ui, |ui| out.extend(self.panels.params_ui(ui, &self.run)));
            self.views.drawn.params = Some(r.response.rect);
        }
        if section_open && width >= layout::NARROW {
            let timing = self.shell.show_timing;
            let r = egui::Panel::right("section")
                .frame(self.shell.panel_frame(ui, false))
                .resizable(true)
                .default_size(340.0_f32.min(0.36 * width))
                .show(ui, |ui| {
                    self.panels
                        .section_ui(ui, &self.run, &mut self.views, marks, timing)
                });
            self.views.drawn.section = Some(r.response.rect);
        }
        egui::CentralPanel::default()
            .frame(self.shell.panel_frame(ui, true))
            .show(ui, |ui| {
                self.views.drawn.centre = Some(ui.max_rect());
                out.extend(self.centre_ui(ui, params_open, section_open, marks));
            });
        out
    }

    /// The centre: tabs and actions, the comparison's line, the description, then the
    /// scene, scrubber and plots where [`layout::body`] puts them.
    fn centre_ui(
        &mut self,
        ui: &mut egui::Ui,
        params_open: bool,
        section_open: bool,
        marks: &views::Marks,
    ) -> Vec<Request> {
        use keys::tip;
        let mut out = Vec::new();
        ui.horizontal_wrapped(|ui| {
            let shown = &mut self.tools.analysis_shown;
            ui.selectable_value(shown, false, "Live")
                .on_hover_text(tip(Action::Analysis, "The live run"));
            ui.selectable_value(shown, true, "Analysis")
                .on_hover_text(tip(Action::Analysis, "Stability and robustness studies"));
            ui.separator();
            // The side panels' tab strip.
            if ui
                .selectable_label(params_open, "Parameters")
                .on_hover_text(tip(Action::ToggleParameters, "Show or hide the parameters"))
                .clicked()
            {
                self.panels.show_params = Some(!params_open);
            }
            if ui
                .selectable_label(self.tools.lessons.open, "Lessons")
                .on_hover_text(tip(Action::Lessons, "Guided steps through the method"))
                .clicked()
            {
                out.push(Request::Act(Action::Lessons));
            }
            if ui
                .selectable_label(self.tools.inspector.open, "Decision")
                .on_hover_text(tip(
                    Action::Inspector,
                    "Inside a decision: the cost over the box, the family, the prediction",
                ))
                .clicked()
            {
                out.push(Request::Act(Action::Inspector));
            }
            if ui
                .selectable_label(section_open, "Section")
                .on_hover_text(tip(
                    Action::ToggleSection,
                    "Show or hide the Poincare section and the solver",
                ))
                .clicked()
            {
                self.panels.show_section = Some(!section_open);
            }
            ui.separator();
            let preset = self.run.preset();
            let about = if preset.description.is_empty() {
                preset.machine.about.to_string()
            } else {
                preset.description.clone()
            };
            ui.add(egui::Label::new(RichText::new(&preset.name).strong()).truncate())
                .on_hover_text(about);
            ui.separator();
            let kick = self.panels.params.kick;
            let what = format!("{kick} N m on the first unactuated joint for 50 ms");
            if ui
                .button("kick <")
                .on_hover_text(tip(Action::KickLeft, &what))
                .clicked()
            {
                out.push(Request::Act(Action::KickLeft));
            }
            if ui
                .button("kick >")
                .on_hover_text(tip(Action::KickRight, &what))
                .clicked()
            {
                out.push(Request::Act(Action::KickRight));
            }
            if ui
                .button("Compare with...")
                .on_hover_text(tip(
                    Action::Compare,
                    "Run a second controller beside this one, from the same state",
                ))
                .clicked()
            {
                out.push(Request::Act(Action::Compare));
            }
        });
        if let Some(c) = &self.run.compare {
            let colour = crate::palette::RUN_COLOURS[1];
            ui.horizontal_wrapped(|ui| {
                ui.label(
                    RichText::new("this run")
                        .color(crate::palette::RUN_COLOURS[0])
                        .strong(),
                );
                ui.label(RichText::new(self.run.status_text()).small());
                ui.label("vs");
                ui.label(RichText::new(&c.label).color(colour).strong())
                    .on_hover_text(c.with.join(", "));
                ui.label(
                    RichText::new(c.view.status_text(self.run.playing))
                        .small()
                        .color(colour),
                );
                if ui.small_button("stop comparing").clicked() {
                    out.push(Request::StopComparing);
                }
            });
        }
        if self.tools.analysis_shown {
            let (case, export) = self.tools.analysis.ui(ui, self.run.preset());
            if export {
                out.push(Request::File(FileAction::ExportStudy));
            }
            if let Some(case) = case {
                // A clicked cell becomes the live run.
                out.push(Request::Load(Box::new(case), "analysis case".into()));
                self.tools.analysis_shown = false;
            }
            return out;
        }
        let window = ui.ctx().content_rect().size();
        // A short window keeps its height for the scene (the name's tooltip has it).
        if window.y >= 560.0 {
            views::description(ui, self.run.preset(), self.run.modified());
        }
        let area = ui.available_rect_before_wrap();
        let body = layout::body(area, window, 4);
        out.extend(self.views.body_ui(
            ui,
            &self.run,
            &body,
            PlotKind::fitting(body.n_plots),
            true,
            marks,
        ));
        out
    }

    /// Presentation mode: the preset's name and description as a caption, the scene
    /// beside its key plots, the time and status; Esc leaves.
    fn presentation_ui(&mut self, ui: &mut egui::Ui, marks: &views::Marks) -> Vec<Request> {
        let mut out = Vec::new();
        egui::CentralPanel::default()
            .frame(self.shell.panel_frame(ui, true))
            .show(ui, |ui| {
                self.views.drawn.centre = Some(ui.max_rect());
                let preset = self.run.preset();
                let text = if preset.description.is_empty() {
                    preset.machine.about.to_string()
                } else {
                    preset.description.clone()
                };
                // The machine takes the whole height on the left; the caption (name,
                // time and status, what is changed) heads the column on the right, the
                // plots under it, the description in what is left.
                let area = ui.available_rect_before_wrap();
                let mut body = layout::presentation(area, 3);
                let column = body.plots;
                let mut caption = ui.new_child(
                    egui::UiBuilder::new()
                        .max_rect(column)
                        .layout(egui::Layout::top_down(egui::Align::Min)),
                );
                caption
                    .add(egui::Label::new(RichText::new(&preset.name).heading().strong()).wrap());
                caption.label(
                    RichText::new(format!(
                        "t = {:.2} s   {}",
                        self.run.time,
                        self.run.status_text()
                    ))
                    .heading()
                    .monospace(),
                );
                if !self.run.modified().is_empty() {
                    caption.add(
                        egui::Label::new(
                            RichText::new(views::changed_line(self.run.modified()))
                                .size(13.0)
                                .color(crate::palette::WARNING),
                        )
                        .wrap(),
                    );
                }
                let used = caption.min_rect().bottom() + 6.0;
                // The keys' line at the column's foot, wrapped to its width.
                let keys = ui.painter().layout(
                    "Esc leaves   Space play/pause   R reset   ? keys".to_string(),
                    egui::FontId::proportional(11.0),
                    ui.visuals().weak_text_color(),
                    column.width(),
                );
                let foot = column.bottom() - keys.size().y;
                ui.painter().galley(
                    egui::pos2(column.left(), foot),
                    keys,
                    ui.visuals().weak_text_color(),
                );
                // Then the plots (the three of every preset where they fit at their
                // least height), then the description in what is left.
                let room = (foot - 4.0 - used).max(1.0);
                body.n_plots = layout::plots_fitting(room, 3);
                let plots_h = if body.n_plots == 3 {
                    (room - 120.0).clamp(3.0 * plots::MIN_PLOT_HEIGHT, room)
                } else {
                    room
                };
                body.plots = egui::Rect::from_min_max(
                    egui::pos2(column.left(), used),
                    egui::pos2(column.right(), used + plots_h),
                );
                let kinds = PlotKind::fitting(body.n_plots);
                out.extend(
                    self.views
                        .body_ui(ui, &self.run, &body, kinds, false, marks),
                );
                let rest = egui::Rect::from_min_max(
                    egui::pos2(column.left(), body.plots.bottom() + 6.0),
                    egui::pos2(column.right(), foot - 4.0),
                );
                if rest.height() > 30.0 {
                    let mut d = ui.new_child(egui::UiBuilder::new().max_rect(rest));
                    d.set_clip_rect(rest.intersect(ui.clip_rect()));
                    d.add(egui::Label::new(RichText::new(text).size(12.0)).wrap());
                }
            });
        out
    }
}

impl eframe::App for PendulabApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        self.shell.frame_cpu = frame.info().cpu_usage;
        #[cfg(target_arch = "wasm32")]
        web::PAGE_CTX.with(|c| {
            if c.borrow().is_none() {
                *c.borrow_mut() = Some(ctx.clone());
            }
        });
        if std::mem::take(&mut self.shell.present_next) {
            self.shell.set_presenting(&ctx, true);
        }
        self.absorb();
        let arrived = self.host.ui(&ctx);
        self.handle(&ctx, arrived);
        self.panels.follow_width(&ctx);
        let keyed = self.keyboard(&ctx);
        self.handle(&ctx, keyed);
        let prompted = self.tools.prompts(&ctx, &self.run);
        self.handle(&ctx, prompted);
        self.views.drawn = Drawn {
            window: ctx.content_rect(),
            ..Drawn::default()
        };
        let marks = self.tools.inspector.marks(self.moment().t);
        let asked = if self.shell.present {
            self.presentation_ui(ui, &marks)
        } else {
            let mut out = self.window_ui(ui, &marks);
            out.extend(self.tools.windows(
                &ctx,
                &self.run,
                self.views.scrub,
                self.shell.show_timing,
            ));
            out
        };
        if !asked.is_empty() {
            ctx.request_repaint();
        }
        self.handle(&ctx, asked);

        let ppp = ctx.pixels_per_point();
        // What a recording keeps: the scene alone, or the window below the app's own
        // chrome (the top bar with its REC badge, the message line).
        let d = &self.views.drawn;
        let kept = if self.tools.record_scene_only {
            d.scene
        } else {
            let top = [d.centre, d.params, d.section]
                .into_iter()
                .flatten()
                .map(|r| r.top())
                .fold(f32::INFINITY, f32::min);
            top.is_finite()
                .then(|| egui::Rect::from_min_max(egui::pos2(d.window.left(), top), d.window.max))
        };
        let crop = kept.map(|r| {
            egui::Rect::from_min_max(
                (r.min.to_vec2() * ppp).to_pos2(),
                (r.max.to_vec2() * ppp).to_pos2(),
            )
        });
        self.host.tick_recording(&ctx, self.run.time, crop);
        if self.run.playing
            && matches!(
                self.run.link(),
                SimLink::Inline { .. } | SimLink::Sliced { .. }
            )
        {
            ctx.request_repaint();
        }
        if let Some(s) = self.shell.frame_stats.as_mut() {
            s.frame(self.run.time, self.run.playing);
        }
        let governed = self.run.playing && self.run.speed != Speed::Max;
        if let Some(g) = self.shell.governor.as_mut() {
            g.frame(governed);
        }
        self.shell.frames_drawn += 1;
        let state = self.page_state();
        self.host.publish(&state);
        if self.host.follows_address() {
            // The address follows the experiment: a student who copies it shares what
            // they see. Worked out again only when what it is made of changes.
            let of = (
                self.run.main.preset_shared().clone(),
                self.run.label.clone(),
                self.run.playing,
                self.run.speed,
            );
            let same = self.shell.address.as_ref().is_some_and(|(o, _)| {
                std::sync::Arc::ptr_eq(&o.0, &of.0) && o.1 == of.1 && o.2 == of.2 && o.3 == of.3
            });
            if !same {
                let fragment = self.link_of(false).fragment();
                self.host.follow_address(&fragment);
                self.shell.address = Some((of, fragment));
            }
        }
    }

    fn clear_color(&self, visuals: &egui::Visuals) -> [f32; 4] {
        // The panels' own colour: the window's panels then draw no background, which on
        // a software rasteriser is most of a frame's cost (each full-window fill is one
        // more pass over every pixel).
        visuals.panel_fill.to_normalized_gamma_f32()
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        storage.set_string(STORAGE_KEY, self.save_state());
        #[cfg(not(target_arch = "wasm32"))]
        self.shell.unstore_presentation(storage);
    }

    fn persist_egui_memory(&self) -> bool {
        // Presentation's zoom is not the user's: `save` stores the zoom before it.
        !self.shell.present
    }

    fn auto_save_interval(&self) -> std::time::Duration {
        // eframe's web runner does not save when the tab closes (it listens for an
        // event named "onbeforeunload", which never fires): the page saves often.
        if cfg!(target_arch = "wasm32") {
            std::time::Duration::from_secs(5)
        } else {
            std::time::Duration::from_secs(30)
        }
    }
}

#[cfg(not(target_arch = "wasm32"))]
/// The window icon (`assets/icon.png`).
fn icon() -> Option<egui::IconData> {
    let img = image::load_from_memory(include_bytes!("../../assets/icon.png"))
        .ok()?
        .into_rgba8();
    let (width, height) = img.dimensions();
    Some(egui::IconData {
        rgba: img.into_raw(),
        width,
        height,
    })
}

#[cfg(not(target_arch = "wasm32"))]
/// The renderer of the window: wgpu (as the screenshots and UI tests), except where the
/// only graphics adapter is a software rasteriser, on which eframe's GL renderer was
/// measured to draw this app's frames at a third of wgpu's CPU cost (README, *Speed*).
/// `PENDULAB_RENDERER=wgpu` or `glow` chooses.
pub fn window_renderer() -> eframe::Renderer {
    match std::env::var("PENDULAB_RENDERER").ok().as_deref() {
        Some("wgpu") => return eframe::Renderer::Wgpu,
        Some("glow") => return eframe::Renderer::Glow,
        _ => {}
    }
    if crate::render::software_only() {
        eframe::Renderer::Glow
    } else {
        eframe::Renderer::Wgpu
    }
}

#[cfg(not(target_arch = "wasm32"))]
/// Open the desktop app.
pub fn run_native(launch: Launch) -> anyhow::Result<()> {
    let _ = env_logger::try_init();
    let mut viewport = egui::ViewportBuilder::default()
        .with_inner_size([1400.0, 900.0])
        .with_title("pendulab");
    if let Some(icon) = icon() {
        viewport = viewport.with_icon(icon);
    }
    let renderer = window_renderer();
    log::info!("drawing the window with {renderer:?}");
    let options = eframe::NativeOptions {
        viewport,
        renderer,
        // Dithering costs every pixel a noise function: measurable under a software
        // rasteriser, invisible at 8 bits per channel in this app's flat colours.
        dithering: false,
        ..Default::default()
    };
    eframe::run_native(
        "pendulab",
        options,
        Box::new(|cc| Ok(Box::new(PendulabApp::new(cc, launch)))),
    )
    .map_err(|e| anyhow::anyhow!("the app could not start: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_session_round_trips_garbage_is_ignored_and_max_speed_is_not_restored() {
        let mut app =
            PendulabApp::headless(Preset::load("ecp505-robust", &[]).unwrap(), "ecp505-robust");
        app.set_speed(Speed::Times(2.0));
        app.views.window = plots::Window::Last(30);
        let text = app.save_state();
        let (preset, stored) = restore(&text).expect("a saved session restores");
        assert_eq!(&preset, app.preset());
        assert_eq!(stored.start_speed(), Speed::Times(2.0));
        assert_eq!(stored.window, plots::Window::Last(30));
        assert!(restore("not json").is_none());
        let broken = text.replace("m1 = 0.18", "m1 = -1.0");
        assert_ne!(broken, text);
        assert!(
            restore(&broken).is_none(),
            "an invalid stored preset is refused"
        );
        app.set_speed(Speed::Max);
        let (_, stored) = restore(&app.save_state()).unwrap();
        assert_eq!(stored.speed, Speed::Max);
        assert_eq!(
            stored.start_speed(),
            Speed::Times(1.0),
            "a session never restarts at max speed"
        );
    }

    #[test]
    fn a_link_played_until_a_time_holds_the_state_run_gives_there() {
        let mut app = PendulabApp::headless(default_preset(), "x");
        app.open_link("#preset=ecp505-disturbance&until=2.5")
            .unwrap();
        for _ in 0..1000 {
            app.absorb_now();
            if !app.inline_worker().unwrap().running_until() {
                break;
            }
        }
        app.absorb_now();
        let p = pendulab_core::preset::Preset::load("ecp505-disturbance", &[]).unwrap();
        let mut sim = p.build();
        let mut rec = pendulab_core::Records::default();
        sim.run_until(2.5, &mut rec);
        assert_eq!(app.time(), sim.time());
        let s = app.page_state();
        let x: Vec<f64> = serde_json::from_value(s["x"].clone()).unwrap();
        assert_eq!(x, sim.state().as_slice()[..4].to_vec(), "bit for bit");
        assert_eq!(s["playing"], false);
        assert_eq!(s["preset"], "ecp505-disturbance");
    }
}
