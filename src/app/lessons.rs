//! The *Lessons* window: a lesson's text rendered from its Markdown, *Start this step*
//! loading the step's settings, the step's check on the settings in force (run again
//! whenever they change), *Show solution*, and the steps done (remembered between
//! sessions).
//!
//! The check is the step's `expect` on the `summary.json` of the settings in force, run
//! as `pendulab run` would (off the UI thread on the desktop); what the student
//! changes in the app (parameters, the preset, a solution) is what is checked.

use super::files::FileAction;
use super::request::Request;
use super::run::RunView;
use egui::{Color32, RichText, Ui};
use pendulab_core::preset::Preset;
use pendulab_core::simulation::RunStatus;
use pendulab_lab::lesson::{summary_of, verdict, Lesson, Step, Verdict};
use std::collections::BTreeMap;

/// Where a step's check is.
#[derive(Debug)]
pub enum Check {
    /// No step started.
    Idle,
    /// Running on these settings.
    Running {
        /// The settings being checked.
        preset: Box<Preset>,
        /// The result, when the thread sends it.
        #[cfg(not(target_arch = "wasm32"))]
        rx: std::sync::mpsc::Receiver<Result<Verdict, String>>,
    },
    /// Checked on these settings.
    Done {
        /// The settings checked.
        preset: Box<Preset>,
        /// What the check found (or why it could not run).
        result: Result<Verdict, String>,
    },
}

/// The lessons and where the student is.
pub struct Lessons {
    /// The lessons on offer: the shipped ones (read when the window first opens), then
    /// files opened.
    pub lessons: Vec<Lesson>,
    /// Have the shipped lessons been read?
    loaded: bool,
    /// The lesson shown.
    pub current: usize,
    /// Its step shown.
    pub step: usize,
    /// The step whose check runs on the live settings (lesson, step), once started.
    pub active: Option<(usize, usize)>,
    /// Steps done, by lesson source.
    pub done: BTreeMap<String, Vec<usize>>,
    /// The active step's check.
    pub check: Check,
    /// The window is open.
    pub open: bool,
}

impl Default for Lessons {
    fn default() -> Self {
        Self {
            lessons: Vec::new(),
            loaded: false,
            current: 0,
            step: 0,
            active: None,
            done: BTreeMap::new(),
            check: Check::Idle,
            open: false,
        }
    }
}

impl Lessons {
    /// Read the shipped lessons, once (each step's settings are validated, so not at
    /// every start of the app).
    pub fn load_shipped(&mut self) {
        if self.loaded {
            return;
        }
        self.loaded = true;
        let shipped =
            pendulab_lab::lesson::SHIPPED
                .iter()
                .filter_map(|l| match Lesson::shipped(l) {
                    Ok(l) => Some(l),
                    Err(e) => {
                        log::error!("shipped lesson {}: {e}", l.name);
                        None
                    }
                });
        let opened = std::mem::take(&mut self.lessons);
        self.lessons = shipped.chain(opened).collect();
    }

    /// Is this step done?
    pub fn is_done(&self, lesson: usize, step: usize) -> bool {
        self.lessons
            .get(lesson)
            .and_then(|l| self.done.get(&l.source))
            .is_some_and(|d| d.contains(&step))
    }

    fn mark_done(&mut self, lesson: usize, step: usize) {
        if let Some(l) = self.lessons.get(lesson) {
            let d = self.done.entry(l.source.clone()).or_default();
            if !d.contains(&step) {
                d.push(step);
                d.sort_unstable();
            }
        }
    }

    /// Add a lesson (a teacher's file) and show it.
    pub fn add(&mut self, lesson: Lesson) {
        self.load_shipped();
        match self.lessons.iter().position(|l| l.source == lesson.source) {
            Some(i) => {
                self.lessons[i] = lesson;
                self.current = i;
            }
            None => {
                self.lessons.push(lesson);
                self.current = self.lessons.len() - 1;
            }
        }
        self.step = 0;
        self.open = true;
    }

    fn step_of(&self, (l, s): (usize, usize)) -> Option<&Step> {
        self.lessons.get(l)?.steps.get(s)
    }

    /// Where the active step stands with the run in force at time `t`.
    pub fn standing(&self, run: &RunView, t: f64) -> Standing {
        let Check::Done {
            preset,
            result: Ok(v),
        } = &self.check
        else {
            return Standing::Checking;
        };
        if **preset != *run.preset() {
            return Standing::Checking;
        }
        if !v.holds {
            return Standing::NotYet;
        }
        if !run.fresh {
            return Standing::Reset;
        }
        let duration = run.preset().simulation.duration;
        let ended = !matches!(run.status, RunStatus::Running);
        if ended || t >= duration - 1e-9 {
            Standing::Done
        } else {
            Standing::Play(duration)
        }
    }

    /// The lesson `name` (a shipped lesson's name, or a file's) at step `step` (from 1),
    /// shown and started: the request loads its settings.
    pub fn open_at(&mut self, name: &str, step: usize) -> Result<Request, String> {
        self.load_shipped();
        let i = self
            .lessons
            .iter()
            .position(|l| lesson_name(&l.source) == name || l.source == name)
            .ok_or_else(|| {
                format!(
                    "lesson={}: no such lesson (pendulab lesson list names them)",
                    pendulab_lab::input::shown(name)
                )
            })?;
        let n = self.lessons[i].steps.len();
        if !(1..=n).contains(&step) {
            return Err(format!("step={step}: the lesson {name} has steps 1 to {n}"));
        }
        self.current = i;
        self.step = step - 1;
        self.open = true;
        self.start(i, step - 1)
    }

    /// Start step `s` of lesson `l`: the request loads its settings.
    fn start(&mut self, l: usize, s: usize) -> Result<Request, String> {
        let step = self.lessons[l].steps[s].clone();
        let p = Preset::load(&step.preset, &step.start_overrides()).map_err(|e| e.to_string())?;
        self.active = Some((l, s));
        self.check = Check::Idle;
        Ok(Request::Load(
            Box::new(p),
            format!("lesson: {}", step.title),
        ))
    }

    /// What `window.pendulab.state().lesson` says: the lesson shown, its step (from 1)
    /// and whether it is done; null when the window is closed.
    pub fn page_state(&self) -> serde_json::Value {
        match self.lessons.get(self.current).filter(|_| self.open) {
            Some(l) => serde_json::json!({
                "name": lesson_name(&l.source),
                "step": self.step + 1,
                "done": self.is_done(self.current, self.step),
            }),
            None => serde_json::Value::Null,
        }
    }

    /// Run the active step's check on `preset` if it has not been checked on it yet;
    /// take a finished check's result.
    pub fn poll(&mut self, preset: &Preset) {
        let Some(active) = self.active else {
            return;
        };
        #[cfg(not(target_arch = "wasm32"))]
        if let Check::Running { rx, .. } = &self.check {
            if let Ok(result) = rx.try_recv() {
                if let Check::Running { preset, .. } =
                    std::mem::replace(&mut self.check, Check::Idle)
                {
                    self.check = Check::Done { preset, result };
                }
            }
        }
        let current = match &self.check {
            Check::Running { preset: p, .. } | Check::Done { preset: p, .. } => **p == *preset,
            Check::Idle => false,
        };
        if current {
            return;
        }
        let Some(step) = self.step_of(active).cloned() else {
            return;
        };
        let checked = Box::new(preset.clone());
        let preset = preset.clone();
        // The student's settings may ask for any run: its work is bounded first.
        let run = move || {
            pendulab_lab::lesson::work(&preset, None)?;
            verdict(&step, &summary_of(&preset, None))
        };
        #[cfg(not(target_arch = "wasm32"))]
        {
            let (tx, rx) = std::sync::mpsc::channel();
            std::thread::Builder::new()
                .name("pendulab-lesson-check".into())
                .spawn(move || {
                    let _ = tx.send(run());
                })
                .expect("the check's thread starts");
            self.check = Check::Running {
                preset: checked,
                rx,
            };
        }
        // The browser has one thread: a step's run takes a fraction of a second there.
        #[cfg(target_arch = "wasm32")]
        {
            self.check = Check::Done {
                preset: checked,
                result: run(),
            };
        }
    }
}

/// A lesson's name as links and `pendulab lesson` write it: its file name without `.md`.
pub fn lesson_name(source: &str) -> &str {
    let file = source.rsplit(['/', '\\']).next().unwrap_or(source);
    file.strip_suffix(".md").unwrap_or(file)
}

/// Where the active step stands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Standing {
    /// Its check runs (or has not run on the settings in force yet).
    Checking,
    /// The settings in force do not pass its check.
    NotYet,
    /// They pass, but the run shown was changed while it ran: Reset to see it.
    Reset,
    /// They pass: play the run to this time (its duration) to see it.
    Play(f64),
    /// They pass and the run has been played to its end: the step is done.
    Done,
}

impl Lessons {
    /// The Lessons window, when open, checking the active step on the settings in force
    /// (`run`, at time `t`): a step is done once the student has played a run of settings
    /// that pass its check to its end. What the student asks for comes back as requests.
    pub fn window(&mut self, ctx: &egui::Context, run: &RunView, t: f64) -> Option<Request> {
        let preset = run.preset();
        self.poll(preset);
        let standing = self.standing(run, t);
        if let (Standing::Done, Some(a)) = (standing, self.active) {
            self.mark_done(a.0, a.1);
        }
        if matches!(self.check, Check::Running { .. }) {
            ctx.request_repaint_after(std::time::Duration::from_millis(100));
        }
        if !self.open {
            return None;
        }
        self.load_shipped();
        let mut open = true;
        let mut ask = None;
        let width = (ctx.content_rect().width() * 0.32).clamp(300.0, 460.0);
        egui::Window::new("Lessons")
            .open(&mut open)
            .default_width(width)
            .default_height(ctx.content_rect().height() * 0.7)
            .anchor(egui::Align2::RIGHT_TOP, [-12.0, 60.0])
            .show(ctx, |ui| ask = self.ui(ui, standing));
        self.open = open;
        ask
    }

    fn ui(&mut self, ui: &mut Ui, standing: Standing) -> Option<Request> {
        let mut ask = None;
        let l = self;
        if l.lessons.is_empty() {
            ui.label("no lessons");
            return None;
        }
        ui.horizontal(|ui| {
            let title = l.lessons[l.current].title.replace('`', "");
            let label = ui.label("lesson");
            egui::ComboBox::from_id_salt("lesson")
                .width(ui.available_width() - 70.0)
                .selected_text(title)
                .show_ui(ui, |ui| {
                    for i in 0..l.lessons.len() {
                        let n = l.lessons[i].steps.len();
                        let done = (0..n).filter(|&s| l.is_done(i, s)).count();
                        let text = format!("{} ({done}/{n})", l.lessons[i].title.replace('`', ""));
                        if ui.selectable_label(i == l.current, text).clicked() {
                            l.current = i;
                            l.step = 0;
                        }
                    }
                })
                .response
                .labelled_by(label.id);
            if ui
                .button("Open...")
                .on_hover_text("Open a lesson file (Markdown)")
                .clicked()
            {
                ask = Some(Request::File(FileAction::OpenLesson));
            }
        });
        let lesson = l.lessons[l.current].clone();
        let n = lesson.steps.len();
        l.step = l.step.min(n - 1);
        ui.horizontal(|ui| {
            if ui.add_enabled(l.step > 0, egui::Button::new("<")).clicked() {
                l.step -= 1;
            }
            ui.label(format!("step {} of {n}", l.step + 1));
            if ui
                .add_enabled(l.step + 1 < n, egui::Button::new(">"))
                .clicked()
            {
                l.step += 1;
            }
            for s in 0..n {
                let mark = if l.is_done(l.current, s) { "done" } else { "-" };
                let text = RichText::new(mark).small();
                let text = if s == l.step {
                    text.strong()
                } else {
                    text.weak()
                };
                if ui.selectable_label(s == l.step, text).clicked() {
                    l.step = s;
                }
            }
        });
        ui.separator();
        let step = lesson.steps[l.step].clone();
        let here = (l.current, l.step);
        let active = l.active == Some(here);
        ui.heading(&step.title);
        ui.horizontal_wrapped(|ui| {
            if ui
                .button(if active {
                    "Restart this step"
                } else {
                    "Start this step"
                })
                .on_hover_text(format!(
                    "Load {} with {}",
                    step.preset,
                    if step.set.is_empty() {
                        "its own settings".to_string()
                    } else {
                        step.set.join(", ")
                    }
                ))
                .clicked()
            {
                ask = Some(
                    l.start(here.0, here.1)
                        .unwrap_or_else(|e| Request::Message(e, true)),
                );
            }
            if let Some(sol) = step.solution_overrides().filter(|_| active) {
                if ui
                    .button("Show solution")
                    .on_hover_text(step.solution.clone().unwrap_or_default().join(", "))
                    .clicked()
                {
                    match Preset::load(&step.preset, &sol) {
                        Ok(p) => {
                            ask = Some(Request::Load(
                                Box::new(p),
                                format!("lesson: {} (solution)", step.title),
                            ))
                        }
                        Err(e) => ask = Some(Request::Message(e.to_string(), true)),
                    }
                }
            }
        });
        if active {
            let green = Color32::from_rgb(60, 170, 90);
            let (text, colour) = match (&l.check, standing) {
                (Check::Done { result: Err(e), .. }, _) => {
                    (format!("cannot check: {e}"), Color32::from_rgb(220, 70, 60))
                }
                (Check::Done { result: Ok(v), .. }, Standing::Done) => {
                    (format!("done: {v}"), green)
                }
                (Check::Done { result: Ok(v), .. }, Standing::NotYet) => {
                    (format!("not yet: {v}"), crate::palette::WARNING)
                }
                (Check::Done { result: Ok(v), .. }, Standing::Reset) => (
                    format!("these settings pass ({v}): press R (Reset) to see it"),
                    green,
                ),
                (Check::Done { result: Ok(v), .. }, Standing::Play(d)) => (
                    format!(
                        "these settings pass ({v}): play the run to t = {} s to see it",
                        pendulab_core::fmt::number(d)
                    ),
                    green,
                ),
                _ => ("checking...".to_string(), Color32::GRAY),
            };
            ui.label(RichText::new(text).color(colour))
                .on_hover_text(format!("expect: {}", step.expect_text));
        } else {
            ui.label(
                RichText::new(format!("expect: {}", step.expect_text))
                    .small()
                    .weak(),
            );
        }
        ui.separator();
        egui::ScrollArea::vertical()
            .id_salt("lesson text")
            .show(ui, |ui| {
                if l.step == 0 && !lesson.intro.is_empty() {
                    super::markdown::show(ui, &lesson.intro);
                    ui.separator();
                }
                super::markdown::show(ui, &step.text);
            });
        ask
    }
}
