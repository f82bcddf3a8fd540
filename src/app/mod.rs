//! The desktop app: a thin egui front end over the simulation worker.
//!
//! Data flows one way: the [`Preset`] in force goes to the worker as commands, the
//! worker's [`worker::Batch`]es fill the bounded [`history::History`], and the views
//! (scene, plots, section, solver panel) only read it. Every view is labelled from the
//! machine's description, so the app shows any machine of the catalogue.

#[cfg(not(target_arch = "wasm32"))]
mod actions;
pub mod analysis_tab;
pub mod compare;
pub mod files;
pub mod frame_stats;
pub mod history;
pub mod inspector;
pub mod keys;
pub mod layout;
pub mod lessons;
pub mod markdown;
pub mod page;
pub mod params;
pub mod persistence;
pub mod plots;
#[cfg(not(target_arch = "wasm32"))]
pub mod recording;
pub mod scene;
pub mod timeline;
mod top_bar;
#[cfg(target_arch = "wasm32")]
pub mod web;
mod window;
pub mod worker;

pub use window::Drawn;

pub use page::launch_from_link;
pub use worker::Speed;

use files::{FileAction, PathPrompt};
use history::History;
use params::{Change, ParamsPanel};
use pendulab_core::machine::MachineSpec;
use pendulab_core::model::State;
use pendulab_core::preset::{ControllerKind, Preset, SHIPPED};
use pendulab_core::simulation::RunStatus;
use pendulab_core::stats;
use persistence::{restore, Persisted, STORAGE_KEY};
use plots::{TimeAxis, Window};
use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use worker::{Command, SimLink};

/// How the window opens (`pendulab app`): a preset, playing or not, at a speed.
#[derive(Default)]
pub struct Launch {
    /// The preset and its label (none: the last session, or the default).
    pub preset: Option<(Preset, String)>,
    /// Start playing at once.
    pub play: bool,
    /// Speed to start at.
    pub speed: Option<Speed>,
    /// Start in presentation mode.
    pub present: bool,
    /// Play to this simulated time at once and pause there (a link's `until`).
    pub until: Option<f64>,
    /// A message for the message line (why a link could not be opened).
    pub message: Option<String>,
}

/// How much larger type is in presentation mode.
pub const PRESENT_ZOOM: f32 = 1.5;

/// Messages that arrive from callbacks (screenshots) for the message bar.
type Inbox = Arc<Mutex<Vec<(String, bool)>>>;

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
    state: State,
    reference: Option<f64>,
    /// The simulation thread's error, if it panicked.
    pub sim_error: Option<String>,
    speed: Speed,
    window: Window,
    axis: TimeAxis,
    trail: VecDeque<[f64; 2]>,
    /// The last message to the user (text, is it an error).
    pub message: Option<(String, bool)>,
    /// Frames drawn since the window opened (the page API reports it: frame rate).
    pub frames_drawn: u64,
    /// The lessons, the step shown and the steps done.
    pub lessons: lessons::Lessons,
    /// Inside a decision.
    pub inspector: inspector::Inspector,
    /// Seconds the last frame took on this thread before painting (eframe's measure).
    pub frame_cpu: Option<f32>,
    inbox: Inbox,
    recent: Vec<PathBuf>,
    /// Show wall-clock solve times (off in headless renders, which must be reproducible).
    show_timing: bool,
    /// The Analysis tab.
    pub analysis: analysis_tab::AnalysisTab,
    /// Is the Analysis tab shown (instead of the live scene and plots)?
    pub analysis_shown: bool,
    /// The open path window, if any.
    pub prompt: Option<PathPrompt>,
    /// Which unactuated coordinate the section shows.
    section_pair: usize,
    /// Commands sent to the simulation.
    sent: u64,
    /// `sent` at the last Play or Pause: until the worker has handled that many, the
    /// UI's own play state stands (a batch made before the click must not undo it).
    toggled_at: u64,
    /// Batches the worker made before this many commands belong to a run the user has
    /// branched away from: they are dropped.
    discard_before: u64,
    /// The scrubbed time, when the views show a moment of the history.
    pub scrub: Option<f64>,
    /// The live recording, if one is running or waits to be saved.
    #[cfg(not(target_arch = "wasm32"))]
    pub recording: Option<recording::Recording>,
    /// The live recording (in memory, downloaded as a GIF when it stops).
    #[cfg(target_arch = "wasm32")]
    pub recording: Option<web::WebRecording>,
    /// What the page sends in (a picked preset file).
    #[cfg(target_arch = "wasm32")]
    web_inbox: web::WebInbox,
    /// Record the scene only (not the whole window).
    pub record_scene_only: bool,
    /// Recordings being encoded on their own threads.
    #[cfg(not(target_arch = "wasm32"))]
    saving: Vec<recording::SaveJob>,
    /// Where the scene was drawn last (pixels), to crop scene-only recordings.
    scene_rect: Option<egui::Rect>,
    /// The second controller beside the first, while one runs.
    pub compare: Option<compare::Comparison>,
    /// The open *Compare with...* window, if any.
    pub compare_prompt: Option<compare::ComparePrompt>,
    lqr_cache: LqrCache,
    lqr_cache_compare: LqrCache,
    /// The user's zoom and pan of the scene.
    pub camera: scene::Camera,
    /// Presentation mode.
    present: bool,
    zoom_before_present: Option<f32>,
    /// The keys overlay is open.
    pub keys_shown: bool,
    /// The user's choice of showing the side panels (`None`: by the window's width).
    show_params: Option<bool>,
    show_section: Option<bool>,
    last_wide: Option<bool>,
    drawn: Drawn,
    frame_stats: Option<frame_stats::FrameStats>,
    governor: Option<frame_stats::Governor>,
    /// Drawn in a window (whose clear colour is the panels' fill, so they need none).
    native: bool,
    /// Samples a history holds before it thins.
    history_capacity: usize,
}

impl PendulabApp {
    fn with_link(preset: Preset, label: String, link: SimLink) -> Self {
        let state = preset.initial;
        let dof = preset.machine.dof();
        let kick = preset.machine.push_scale;
        Self {
            preset,
            preset_label: label,
            link,
            history: History::new(dof),
            params: ParamsPanel::new(kick),
            time: 0.0,
            status: RunStatus::Running,
            playing: false,
            pending_controller: false,
            state,
            reference: None,
            sim_error: None,
            speed: Speed::Times(1.0),
            window: Window::Last(10),
            axis: TimeAxis::default(),
            trail: VecDeque::new(),
            message: None,
            frames_drawn: 0,
            lessons: Default::default(),
            inspector: Default::default(),
            frame_cpu: None,
            inbox: Inbox::default(),
            recent: Vec::new(),
            show_timing: true,
            analysis: Default::default(),
            analysis_shown: false,
            prompt: None,
            section_pair: 0,
            sent: 0,
            toggled_at: 0,
            discard_before: 0,
            scrub: None,
            recording: None,
            #[cfg(target_arch = "wasm32")]
            web_inbox: web::WebInbox::default(),
            record_scene_only: false,
            #[cfg(not(target_arch = "wasm32"))]
            saving: Vec::new(),
            scene_rect: None,
            compare: None,
            compare_prompt: None,
            lqr_cache: LqrCache::default(),
            lqr_cache_compare: LqrCache::default(),
            camera: scene::Camera::default(),
            present: false,
            zoom_before_present: None,
            keys_shown: false,
            show_params: None,
            show_section: None,
            last_wide: None,
            drawn: Drawn::default(),
            frame_stats: None,
            governor: None,
            native: false,
            history_capacity: history::CAPACITY,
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
        let mut app = Self::with_link(preset, label, link);
        #[cfg(not(target_arch = "wasm32"))]
        {
            // Frames folders of recordings that a killed app left behind.
            recording::Recording::clean_stale();
            app.frame_stats = frame_stats::FrameStats::from_env();
        }
        app.governor = governor;
        app.native = true;
        if let Some((_, p)) = restored {
            app.speed = p.start_speed();
            app.window = p.window;
            app.recent = p.recent;
            app.lessons.done = p.lessons_done;
            if launch.preset.is_none() {
                app.params.kick = p.kick;
            }
        }
        if let Some(s) = launch.speed {
            app.speed = s;
        }
        app.link.send(Command::Speed(app.speed));
        if launch.play {
            app.link.send(Command::Play);
            app.playing = true;
        }
        if launch.present {
            app.set_presenting(&cc.egui_ctx, true);
        }
        if let Some(t) = launch.until {
            app.send(Command::RunUntil(t));
            app.playing = true;
        }
        if let Some(m) = launch.message {
            app.message = Some((m, true));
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
        Self::with_link(preset, label.to_string(), link)
    }

    /// An empty history of this app's capacity.
    fn fresh_history(&self, dof: usize) -> History {
        History::with_capacity(dof, self.history_capacity, history::SECTION_CAPACITY)
    }

    /// The time range the plots show when the user chose one (`None`: following the run).
    pub fn chosen_time_range(&self) -> Option<(f64, f64)> {
        self.axis.manual
    }

    /// The app with an inline simulation and a deterministic clock (tests, screenshots).
    /// Its history holds fewer samples than a window's ([`history::HEADLESS_CAPACITY`]):
    /// a picture shows a window of the run, and a screenshot at any time stays within a
    /// few tens of megabytes.
    pub fn headless(preset: Preset, label: &str) -> Self {
        let link = SimLink::inline(preset.clone());
        let mut app = Self::with_link(preset, label.to_string(), link);
        app.history_capacity = history::HEADLESS_CAPACITY;
        app.history = app.fresh_history(app.preset.machine.dof());
        app.show_timing = false;
        app.absorb();
        app
    }

    /// Simulate `seconds` more at once (headless app only); memory stays bounded by the
    /// history whatever the time.
    pub fn advance(&mut self, seconds: f64) {
        let mut batches = Vec::new();
        // Absorb chunk by chunk: the link hands each one over as it is made.
        let mut link = std::mem::replace(&mut self.link, SimLink::inline(self.preset.clone()));
        link.advance_inline(seconds, |b| {
            batches.push(b);
            if batches.len() >= 4 {
                for b in batches.drain(..) {
                    self.take(b);
                }
            }
        });
        self.link = link;
        for b in batches {
            self.take(b);
        }
    }

    /// The inline worker (headless app only), to inspect the simulation in tests.
    pub fn inline_worker(&self) -> Option<&worker::Worker> {
        self.link.local_worker()
    }

    /// Show the whole run in the plots.
    pub fn set_window_all(&mut self) {
        self.window = Window::All;
    }

    /// The speed setting.
    pub fn speed(&self) -> Speed {
        self.speed
    }

    /// Send a command to the simulation.
    pub fn command(&mut self, cmd: Command) {
        if let Command::Reset(p) = &cmd {
            self.preset = (**p).clone();
        }
        self.send(cmd);
    }

    /// Send a command, counting it.
    fn send(&mut self, cmd: Command) {
        if matches!(
            cmd,
            Command::Play | Command::Pause | Command::Step | Command::Reset(_)
        ) {
            self.toggled_at = self.sent + 1;
        }
        self.sent += 1;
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

    /// Load a machine's default preset.
    pub fn load_machine(&mut self, m: &MachineSpec) {
        if let Some(p) = pendulab_core::preset::shipped(m.default_preset) {
            let _ = self.load_preset_text(p.text, p.name);
        }
    }

    /// Run a second controller beside the first: the preset in force with `with`
    /// (overrides of `controller.*` or `model.*`). Both runs restart; a variant that
    /// cannot be is refused with the reason and nothing changes.
    pub fn compare_with(&mut self, with: &[String]) -> Result<(), String> {
        let c = compare::Comparison::new(&self.preset, with.to_vec())?;
        let p = c.preset.clone();
        self.scrub = None;
        self.history.clear();
        self.trail.clear();
        self.axis = TimeAxis::default();
        self.time = self.preset.start_time;
        self.state = self.preset.initial;
        self.message = Some((
            format!("comparing with {}: both runs restart together", c.label),
            false,
        ));
        self.compare = Some(c);
        self.send(Command::Compare(Some(Box::new(p))));
        self.absorb_batches_now();
        Ok(())
    }

    /// Stop the comparison (the first run goes on).
    pub fn stop_comparing(&mut self) {
        if self.compare.take().is_some() {
            self.send(Command::Compare(None));
            self.absorb_batches_now();
        }
    }

    fn compare_prompt_ui(&mut self, ctx: &egui::Context) {
        let Some(mut prompt) = self.compare_prompt.take() else {
            return;
        };
        match prompt.ui(ctx, &self.preset, self.compare.is_some()) {
            compare::CompareOutcome::Open => self.compare_prompt = Some(prompt),
            compare::CompareOutcome::Cancelled => {}
            compare::CompareOutcome::Remove => self.stop_comparing(),
            compare::CompareOutcome::Apply(with) => {
                if let Err(e) = self.compare_with(&with) {
                    prompt.error = Some(e);
                    self.compare_prompt = Some(prompt);
                }
            }
        }
    }

    fn reset_to(&mut self, preset: Preset) {
        if preset.machine.id != self.preset.machine.id {
            self.params = ParamsPanel::new(preset.machine.push_scale);
            self.section_pair = 0;
        } else {
            self.params.forget();
        }
        self.history = self.fresh_history(preset.machine.dof());
        self.preset = preset.clone();
        self.trail.clear();
        self.axis = TimeAxis::default();
        // The comparison follows the new settings with its own overrides, or ends.
        let rebased = self.compare.as_ref().map(|c| c.rebase(&preset));
        if let Some(Err(e)) = &rebased {
            self.message = Some((format!("the comparison ends: {e}"), true));
            self.compare = None;
            self.send(Command::Compare(None));
        }
        self.send(Command::Reset(Box::new(preset)));
        if let Some(Ok(c)) = rebased {
            let p = c.preset.clone();
            self.compare = Some(c);
            self.send(Command::Compare(Some(Box::new(p))));
        }
        self.absorb_batches_now();
    }

    fn absorb_batches_now(&mut self) {
        if matches!(self.link, SimLink::Inline { .. } | SimLink::Sliced { .. }) {
            self.absorb();
        }
    }

    /// Take in what the simulation produced.
    fn absorb(&mut self) {
        if let Some(b) = self.link.poll() {
            self.take(b);
        }
    }

    fn take(&mut self, mut b: worker::Batch) {
        if b.handled < self.discard_before {
            self.link.recycle(std::mem::take(&mut b.samples));
            return;
        }
        if b.reset {
            self.history.clear();
            self.trail.clear();
        }
        self.history.extend(&b.samples);
        self.history.extend_section(&b.section);
        self.history.extend_switches(&b.switches);
        if let Some(i) = b.inspection {
            self.inspector.result = Some(i);
        }
        if b.member.is_some() {
            self.inspector.member = b.member;
        }
        if let (Some(c), Some(rb)) = (self.compare.as_mut(), b.compare) {
            c.take(rb);
        }
        // The trail follows the machine's tip (a few hundred points of the latest).
        let n = b.samples.len();
        for s in b.samples.iter().skip(n.saturating_sub(4000)).step_by(10) {
            if s.state.iter().all(|v| v.is_finite()) {
                self.trail.push_back(scene::tip(&self.preset, &s.state));
            }
        }
        while self.trail.len() > 200 {
            self.trail.pop_front();
        }
        self.time = b.time;
        if let Some(st) = b.status {
            self.status = st;
        }
        if b.handled >= self.toggled_at {
            self.playing = b.playing;
        }
        self.pending_controller = b.pending_controller;
        if b.state.iter().all(|v| v.is_finite()) {
            self.state = b.state;
        }
        self.reference = b.reference.filter(|v| v.is_finite());
        self.sim_error = b.error;
        self.link.recycle(b.samples);
    }

    fn converged(&self) -> bool {
        converged(&self.preset, &self.history, &self.state)
    }

    /// The status badge's text.
    pub fn status_text(&self) -> String {
        if self.sim_error.is_some() {
            return "error".into();
        }
        match self.status {
            RunStatus::Fell { t } => format!("fell at t = {t:.3} s"),
            RunStatus::Limit { t, name } => format!("{} at t = {t:.3} s", name.replace('_', " ")),
            RunStatus::Diverged { t, .. } => format!("diverged at t = {t:.3} s"),
            _ if self.converged() => "converged".into(),
            _ if self.playing => "running".into(),
            _ => "paused".into(),
        }
    }

    fn toggle_play(&mut self) {
        // Playing goes on from the end of the run, not from a scrubbed moment.
        self.scrub = None;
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
        self.scrub = None;
        let p = self.preset.clone();
        self.reset_to(p);
    }

    fn apply(&mut self, changes: Vec<Change>) {
        for c in changes {
            match c {
                Change::Plant(values) => {
                    self.preset.plant = values.clone();
                    self.send(Command::Plant(values));
                }
                Change::Controller(p) => {
                    self.preset.controller = p.controller.clone();
                    self.preset.model = p.model.clone();
                    self.send(Command::Controller(p));
                }
                Change::Disturbances(list) => {
                    self.preset.disturbances = list.clone();
                    self.send(Command::Disturbances(list));
                }
                Change::Initial(p) => self.preset.initial = p.initial,
            }
        }
    }

    /// The history as the text of `trajectory.csv` and `section.csv`.
    pub fn csv_files(&self) -> (Vec<u8>, Vec<u8>) {
        use pendulab_lab::records::{section_header, section_row, trajectory_header, Row};
        let m = self.preset.machine;
        let mut traj = Row::default();
        let mut text = trajectory_header(m).into_bytes();
        text.push(b'\n');
        for (t, values) in self.history.samples() {
            traj.clear();
            traj.float(t);
            for v in values {
                traj.sep();
                traj.float(v);
            }
            traj.end();
            text.extend_from_slice(traj.bytes());
        }
        let np = self.preset.output_params();
        let mut section = section_header(m, np).into_bytes();
        section.push(b'\n');
        let mut row = Row::default();
        for p in &self.history.section {
            row.clear();
            section_row(&mut row, p, 2 * m.dof(), np, false);
            section.extend_from_slice(row.bytes());
        }
        (text, section)
    }

    /// Copy and paste (the system's clipboard), and every key of [`keys::BINDINGS`].
    fn keyboard(&mut self, ctx: &egui::Context) {
        let escape = ctx.input(|i| i.key_pressed(egui::Key::Escape));
        if self.keys_shown && (escape || keys::pressed(ctx).contains(&keys::Action::Keys)) {
            self.keys_shown = false;
            return;
        }
        // A window that asks for something takes the keys (Enter, Esc) itself.
        if self.prompt.is_some() || self.compare_prompt.is_some() {
            return;
        }
        if escape && self.present {
            self.set_presenting(ctx, false);
            return;
        }
        if ctx.egui_wants_keyboard_input() {
            return;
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
            ctx.copy_text(self.moment_text());
            self.message = Some((
                format!(
                    "copied the state at t = {} s as an [initial] table",
                    self.moment().t
                ),
                false,
            ));
        }
        if let Some(text) = paste {
            if let Err(e) = self.paste(&text) {
                self.message = Some((e, true));
            }
        }
        for action in keys::pressed(ctx) {
            self.act(ctx, action);
        }
    }

    /// Carry out a key's action (the top bar's buttons call the same).
    pub fn act(&mut self, ctx: &egui::Context, action: keys::Action) {
        use keys::Action as A;
        match action {
            A::PlayPause => self.toggle_play(),
            A::Step => self.step(),
            A::Reset => self.reset(),
            A::Back => self.scrub_by(-1.0),
            A::Forward => self.scrub_by(1.0),
            A::BackToEnd => self.unscrub(),
            A::ContinueHere => self.continue_here(),
            A::Open => self.ask(FileAction::Open),
            A::Save => self.ask(FileAction::Save),
            A::SaveMoment => self.ask(FileAction::SaveState),
            A::ExportCsv => self.ask(FileAction::ExportCsv),
            A::Screenshot => self.ask(FileAction::Screenshot),
            A::Record => self.toggle_recording(),
            A::Present => {
                let on = !self.present;
                self.set_presenting(ctx, on);
            }
            A::Keys => self.keys_shown = !self.keys_shown,
            A::ToggleParameters => {
                self.show_params = Some(!self.params_open(ctx));
            }
            A::ToggleSection => {
                self.show_section = Some(!self.section_open(ctx));
            }
            A::Analysis => self.analysis_shown = !self.analysis_shown,
            A::PreviousPreset | A::NextPreset => {
                let i = SHIPPED
                    .iter()
                    .position(|p| p.name == self.preset_label)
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
                let i = choices.iter().position(|s| *s == self.speed).unwrap_or(3);
                let j = if action == A::Faster {
                    (i + 1).min(choices.len() - 1)
                } else {
                    i.saturating_sub(1)
                };
                self.speed = choices[j];
                self.send(Command::Speed(self.speed));
                self.message = Some((format!("speed {}", self.speed.label()), false));
            }
            A::PlotWindow => {
                self.window = self.window.next();
                self.axis.manual = None;
            }
            A::Follow => {
                self.axis.manual = None;
                self.camera.fit();
            }
            A::KickLeft | A::KickRight => {
                let sign = if action == A::KickLeft { -1.0 } else { 1.0 };
                self.send(Command::Kick {
                    magnitude: sign * self.params.kick,
                    length: 0.05,
                });
            }
            A::Compare => {
                let text = self
                    .compare
                    .as_ref()
                    .map_or("controller.kind=lqr".to_string(), |c| c.with.join(", "));
                self.compare_prompt = Some(compare::ComparePrompt::new(&text));
            }
            A::CopyLink => self.copy_link(ctx),
            A::Lessons => self.lessons.open = !self.lessons.open,
            A::Inspector => self.inspector.open = !self.inspector.open,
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

    /// Presentation mode on or off: full screen, the scene and two plots, large type.
    pub fn set_presenting(&mut self, ctx: &egui::Context, on: bool) {
        if on == self.present {
            return;
        }
        self.present = on;
        if on {
            self.zoom_before_present = Some(ctx.zoom_factor());
            ctx.set_zoom_factor(ctx.zoom_factor() * PRESENT_ZOOM);
            ctx.send_viewport_cmd(egui::ViewportCommand::Fullscreen(true));
        } else {
            ctx.set_zoom_factor(self.zoom_before_present.take().unwrap_or(1.0));
            ctx.send_viewport_cmd(egui::ViewportCommand::Fullscreen(false));
        }
    }

    /// Is the window wide enough for the side panels beside the centre?
    fn wide(ctx: &egui::Context) -> bool {
        ctx.content_rect().width() >= layout::WIDE
    }

    /// Is the parameters panel open (the user's choice, else by the window's width)?
    pub fn params_open(&self, ctx: &egui::Context) -> bool {
        !self.present && self.show_params.unwrap_or_else(|| Self::wide(ctx))
    }

    /// Is the section and solver panel open?
    pub fn section_open(&self, ctx: &egui::Context) -> bool {
        !self.present && self.show_section.unwrap_or_else(|| Self::wide(ctx))
    }

    /// Is presentation mode on?
    pub fn presenting(&self) -> bool {
        self.present
    }

    /// Where the last frame put the scene, the plots and the panels (tests measure it).
    pub fn drawn(&self) -> &Drawn {
        &self.drawn
    }

    /// The keys overlay.
    fn keys_overlay(&mut self, ctx: &egui::Context) {
        if !self.keys_shown {
            return;
        }
        let mut open = true;
        egui::Window::new("Keys")
            .collapsible(false)
            .resizable(false)
            .open(&mut open)
            .anchor(egui::Align2::CENTER_CENTER, egui::Vec2::ZERO)
            .show(ctx, |ui| {
                egui::Grid::new("keys grid")
                    .num_columns(4)
                    .spacing([16.0, 4.0])
                    .show(ui, |ui| {
                        for (i, b) in keys::BINDINGS.iter().enumerate() {
                            ui.monospace(egui::RichText::new(b.label).strong());
                            ui.label(b.what);
                            if i % 2 == 1 {
                                ui.end_row();
                            }
                        }
                        ui.end_row();
                        ui.monospace(egui::RichText::new("Ctrl+C / Ctrl+V").strong());
                        ui.label("copy / paste the state (system clipboard)");
                        ui.monospace(egui::RichText::new("Esc").strong());
                        ui.label("close this, leave presentation mode");
                        ui.end_row();
                    });
                ui.label(
                    egui::RichText::new(
                        "In the scene: drag pushes the machine, Shift+drag pans, scroll zooms, double-click fits.",
                    )
                    .small()
                    .weak(),
                );
            });
        if !open {
            self.keys_shown = false;
        }
    }

    fn solver_panel(&mut self, ui: &mut egui::Ui) {
        ui.heading("Solver");
        let show_timing = self.show_timing;
        let lqr = self.lqr_cache.get(&self.preset);
        match &self.compare {
            None => run_figures(ui, &self.preset, &self.history, lqr, show_timing, None),
            Some(c) => {
                // Stacked, in a scroll area: the panel keeps its width.
                let other = self.lqr_cache_compare.get(&c.preset);
                egui::ScrollArea::vertical()
                    .id_salt("solver figures")
                    .show(ui, |ui| {
                        run_figures(
                            ui,
                            &self.preset,
                            &self.history,
                            lqr,
                            show_timing,
                            Some(("this run", plots::RUN_COLOURS[0])),
                        );
                        ui.separator();
                        run_figures(
                            ui,
                            &c.preset,
                            &c.history,
                            other,
                            show_timing,
                            Some((&c.label, plots::RUN_COLOURS[1])),
                        );
                    });
            }
        }
        if self.pending_controller {
            ui.label(egui::RichText::new("controller change waiting for the next t_k").italics());
        }
    }

    /// The session as eframe stores it (JSON of [`Persisted`]).
    pub fn save_state(&self) -> String {
        serde_json::to_string(&Persisted {
            preset_toml: self.preset.to_toml(),
            preset_label: self.preset_label.clone(),
            speed: self.speed,
            window: self.window,
            recent: self.recent.clone(),
            kick: self.params.kick,
            lessons_done: self.lessons.done.clone(),
        })
        .unwrap_or_default()
    }

    /// The scene of the moment shown (the latest, or the scrubbed one).
    fn scene_view(&mut self, ui: &mut egui::Ui) -> scene::SceneOutput {
        let m = self.moment();
        let trail: Vec<[f64; 2]> = if m.scrubbed {
            Vec::new()
        } else {
            self.trail.iter().copied().collect()
        };
        let hint = if m.scrubbed {
            Some("looking back: Continue from here branches, Play goes on from the end")
        } else {
            (!self.playing && self.time == self.preset.start_time && self.history.len() <= 1)
                .then_some("press Space (or Play) to start; drag the machine to push it")
        };
        let mut camera = self.camera;
        let out = scene::show(
            ui,
            &scene::SceneInput {
                preset: &self.preset,
                state: m.state,
                input: m.input,
                reference: m.reference,
                trail: &trail,
                push: m.push,
                hint,
                ghost: self.ghost(m.scrubbed.then_some(m.t)),
                family: &self.family_ghosts(m.t),
            },
            &mut camera,
        );
        self.camera = camera;
        out
    }

    /// The comparison's settings and state at the moment shown (`t`: a scrubbed time).
    fn ghost(&self, t: Option<f64>) -> Option<(&Preset, State)> {
        let c = self.compare.as_ref()?;
        let x = match t {
            Some(t) => c.history.index_at(t).map(|i| c.history.state_at(i))?,
            None => c.state,
        };
        Some((&c.preset, x))
    }

    /// Just the machine, filling `ui` (recordings of the scene for slides).
    pub fn scene_only(&mut self, ui: &mut egui::Ui) {
        let m = self.moment();
        let mut camera = self.camera;
        scene::show(
            ui,
            &scene::SceneInput {
                preset: &self.preset,
                state: m.state,
                input: m.input,
                reference: m.reference,
                trail: &[],
                push: m.push,
                hint: None,
                ghost: self.ghost(m.scrubbed.then_some(m.t)),
                family: &[],
            },
            &mut camera,
        );
        self.camera = camera;
    }

    /// The preset's description above the scene, in a fixed height so the layout does
    /// not move when another preset loads.
    fn description(&self, ui: &mut egui::Ui) {
        let text = if self.preset.description.is_empty() {
            self.preset.machine.about
        } else {
            &self.preset.description
        };
        let h = 2.0 * ui.text_style_height(&egui::TextStyle::Small) + 4.0;
        let (rect, resp) =
            ui.allocate_exact_size(egui::vec2(ui.available_width(), h), egui::Sense::hover());
        let mut child = ui.new_child(egui::UiBuilder::new().max_rect(rect));
        child.add(egui::Label::new(egui::RichText::new(text).small()).truncate());
        child.add(
            egui::Label::new(
                egui::RichText::new(format!(
                    "{}: {}",
                    self.preset.machine.name, self.preset.machine.about
                ))
                .small()
                .weak(),
            )
            .truncate(),
        );
        resp.on_hover_text(format!("{text}\n\n{}", self.preset.machine.source));
    }
}

/// Has a run converged: its section settled on the targets, and (for one target) the
/// machine is near it now too?
pub fn converged(preset: &Preset, history: &History, state: &State) -> bool {
    let m = preset.targets().len().max(1);
    let sec = &history.section;
    let Some(t) = preset.targets().get((sec.len() + m - 1) % m) else {
        return false;
    };
    let n = preset.machine.n_eta();
    let mut e = pendulab_core::model::eta(state) - t.eta();
    if !preset.limits().angles_bounded {
        for i in (0..n).step_by(2) {
            e[i] = pendulab_core::control::wrap_angle(e[i]);
        }
    }
    let now = pendulab_core::control::q_norm(&preset.eta_q(), &e, n);
    let tol = preset.simulation.tolerance;
    let near = m > 1 || now < 10.0 * tol;
    let errors: Vec<f64> = sec
        .iter()
        .rev()
        .take(m + 1)
        .rev()
        .map(|p| p.eta_error_q)
        .collect();
    preset.controller.kind != ControllerKind::None && near && stats::settled(&errors, m, tol)
}

/// The LQR of a preset, kept until its controller or model changes (solving its Riccati
/// equation every frame would be wasteful).
#[derive(Default)]
pub struct LqrCache {
    key: String,
    value: Option<Result<pendulab_core::control::Lqr, String>>,
}

impl LqrCache {
    /// The preset's LQR, if it runs one (an error says why there is none).
    pub fn get(&mut self, preset: &Preset) -> Option<&Result<pendulab_core::control::Lqr, String>> {
        if !preset.uses_lqr() {
            return None;
        }
        let key = format!(
            "{:?}{:?}{:?}",
            preset.controller, preset.model, preset.plant
        );
        if self.value.is_none() || key != self.key {
            self.key = key;
            self.value = Some(preset.build_lqr().map_err(|(_, e)| e));
        }
        self.value.as_ref()
    }
}

/// One run's controller figures: the last decision of an NMPC, the gain and closed-loop
/// eigenvalues of an LQR, a swing-up's mode.
fn run_figures(
    ui: &mut egui::Ui,
    preset: &Preset,
    history: &History,
    lqr: Option<&Result<pendulab_core::control::Lqr, String>>,
    show_timing: bool,
    title: Option<(&str, egui::Color32)>,
) {
    if let Some((t, c)) = title {
        ui.label(egui::RichText::new(t).color(c).strong());
    }
    let kind = preset.controller.kind;
    ui.label(format!("controller: {}", kind.name()));
    if kind == ControllerKind::SwingUp {
        let state = match history.switches.last() {
            Some(s) if s.to == pendulab_core::control::Mode::Catch => {
                format!(
                    "caught at t = {:.3} s ({})",
                    s.t,
                    preset.controller.catch.name()
                )
            }
            Some(s) => format!("swinging again since t = {:.3} s", s.t),
            None => "swinging (energy shaping)".to_string(),
        };
        ui.monospace(state);
        if history.switches.len() > 1 {
            ui.label(format!("{} switches", history.switches.len()));
        }
    }
    if let Some(l) = lqr {
        match l {
            Ok(l) => {
                let names = preset.machine.state_names();
                let k: Vec<String> = names
                    .iter()
                    .enumerate()
                    .map(|(i, name)| format!("{name} {:+.3e}", l.k[i]))
                    .collect();
                ui.label("gain K (u = u_f - K (x - x_f))");
                ui.add(egui::Label::new(egui::RichText::new(k.join("  ")).monospace()).wrap());
                let eig: Vec<String> = l
                    .eigenvalues
                    .iter()
                    .map(|(re, im)| {
                        if im.abs() < 1e-9 {
                            format!("{re:.3}")
                        } else {
                            format!("{re:.3}{im:+.3}i")
                        }
                    })
                    .collect();
                ui.label("closed-loop eigenvalues");
                ui.add(egui::Label::new(egui::RichText::new(eig.join("  ")).monospace()).wrap());
            }
            Err(e) => {
                ui.colored_label(egui::Color32::from_rgb(230, 70, 70), format!("no LQR: {e}"));
            }
        }
    }
    let decisions: Vec<_> = history.section.iter().filter_map(|s| s.decision).collect();
    let Some(last) = decisions.last() else {
        if preset.uses_nmpc() {
            ui.label("no NMPC decision yet");
        }
        return;
    };
    let unit = preset.machine.actuated().unit();
    let p: Vec<String> = (0..last.n_params)
        .map(|i| format!("{:+.5}", last.p[i]))
        .collect();
    let mut times: Vec<f64> = decisions.iter().map(|d| d.solve_us).collect();
    let max = times.iter().copied().fold(0.0, f64::max);
    let median = stats::median(&mut times);
    egui::Grid::new(ui.next_auto_id())
        .num_columns(2)
        .show(ui, |ui| {
            ui.label(format!("p ({unit})"));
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
            if show_timing {
                ui.monospace(format!(
                    "{:.1} us (median {:.1}, max {:.1})",
                    last.solve_us, median, max
                ));
            } else {
                ui.monospace("not shown in headless renders");
            }
            ui.end_row();
            ui.label("decisions");
            ui.monospace(format!("{}", decisions.len()));
            ui.end_row();
        });
}

/// The default preset (the first shipped one).
pub fn default_preset() -> Preset {
    Preset::from_toml(SHIPPED[0].text, SHIPPED[0].name, &[]).expect("shipped presets are valid")
}

impl eframe::App for PendulabApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        self.frame_cpu = frame.info().cpu_usage;
        #[cfg(target_arch = "wasm32")]
        web::PAGE_CTX.with(|c| {
            if c.borrow().is_none() {
                *c.borrow_mut() = Some(ctx.clone());
            }
        });
        self.absorb();
        self.poll_saves();
        for msg in self
            .inbox
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .drain(..)
        {
            self.message = Some(msg);
        }
        // Crossing the width at which the side panels fit resets the user's choice.
        let wide = Self::wide(&ctx);
        if self.last_wide != Some(wide) {
            self.last_wide = Some(wide);
            self.show_params = None;
            self.show_section = None;
        }
        self.keyboard(&ctx);
        self.prompt_ui(&ctx);
        self.compare_prompt_ui(&ctx);
        self.keys_overlay(&ctx);
        self.drawn = Drawn {
            window: ctx.content_rect(),
            ..Drawn::default()
        };

        if self.present {
            self.presentation_ui(ui);
        } else {
            self.window_ui(ui);
            self.lessons_window(&ctx);
            self.inspector_window(&ctx);
        }

        if let Some(r) = self.recording.as_mut().filter(|r| r.is_running()) {
            let ppp = ctx.pixels_per_point();
            let crop = self.scene_rect.map(|r| {
                egui::Rect::from_min_max(
                    (r.min.to_vec2() * ppp).to_pos2(),
                    (r.max.to_vec2() * ppp).to_pos2(),
                )
            });
            r.tick(&ctx, self.time, crop);
            ctx.request_repaint();
        }
        #[cfg(not(target_arch = "wasm32"))]
        if !self.saving.is_empty() {
            ctx.request_repaint_after(std::time::Duration::from_millis(100));
        }
        if self.playing && matches!(self.link, SimLink::Inline { .. } | SimLink::Sliced { .. }) {
            ctx.request_repaint();
        }
        if let Some(s) = self.frame_stats.as_mut() {
            s.frame(self.time, self.playing);
        }
        let governed = self.playing && self.speed != Speed::Max;
        if let Some(g) = self.governor.as_mut() {
            g.frame(governed);
        }
        self.frames_drawn += 1;
        #[cfg(target_arch = "wasm32")]
        self.publish_page_state();
    }

    fn clear_color(&self, visuals: &egui::Visuals) -> [f32; 4] {
        // The panels' own colour: the window's panels then draw no background, which on
        // a software rasteriser is most of a frame's cost (each full-window fill is one
        // more pass over every pixel).
        visuals.panel_fill.to_normalized_gamma_f32()
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        storage.set_string(STORAGE_KEY, self.save_state());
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
        app.speed = Speed::Times(2.0);
        app.window = Window::Last(30);
        let text = app.save_state();
        let (preset, stored) = restore(&text).expect("a saved session restores");
        assert_eq!(preset, app.preset);
        assert_eq!(stored.start_speed(), Speed::Times(2.0));
        assert_eq!(stored.window, Window::Last(30));
        assert!(restore("not json").is_none());
        let broken = text.replace("m1 = 0.18", "m1 = -1.0");
        assert_ne!(broken, text);
        assert!(
            restore(&broken).is_none(),
            "an invalid stored preset is refused"
        );
        app.speed = Speed::Max;
        let (_, stored) = restore(&app.save_state()).unwrap();
        assert_eq!(stored.speed, Speed::Max);
        assert_eq!(
            stored.start_speed(),
            Speed::Times(1.0),
            "a session never restarts at max speed"
        );
    }
}
