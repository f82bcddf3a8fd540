//! The views: what is looked at and how. The scene (its camera), the time plots (their
//! window and axis), the Poincare section (its plane), and the timeline (the moment
//! shown: the latest, or one scrubbed back to). They read the runs and hand back what
//! the user asks for; they keep no run data of their own.
//!
//! A branch (*Continue from here*) is a fresh run from the moment shown: the exact
//! state the history holds at that time (full precision), started at that time, with
//! the settings in force; the controller starts fresh there (its first decision at
//! once, warm start `p = 0`, the target sequence from its first target), the noise
//! generator starts from the seed, and the preset's scheduled disturbances keep their
//! times. That is exactly what `run` does with the preset *Save as preset...* writes
//! (`initial.t` and the state). A comparison running beside branches from the same
//! moment of the first run.

use super::history::Channel;
use super::keys::{tip, Action};
use super::layout;
use super::plots::{self, Overlay, PlotKind, TimeAxis, Window};
use super::request::Request;
use super::run::Run;
use super::scene;
use super::worker::Command;
use egui::{Rect, RichText, Ui};
use pendulab_core::model::State;
use pendulab_core::preset::Preset;

/// A moment of the run as the views show it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Moment {
    /// Its time (s).
    pub t: f64,
    /// The state then.
    pub state: State,
    /// The input then.
    pub input: f64,
    /// The reference then, if tracked.
    pub reference: Option<f64>,
    /// The external torque then.
    pub push: f64,
    /// Is it a scrubbed moment (not the latest)?
    pub scrubbed: bool,
}

/// Where the last frame put things (points), for tests and the layout's figures.
#[derive(Clone, Debug)]
pub struct Drawn {
    /// The window.
    pub window: Rect,
    /// The scene.
    pub scene: Option<Rect>,
    /// The time plots' area.
    pub plots: Option<Rect>,
    /// The time plots drawn.
    pub plot_kinds: Vec<PlotKind>,
    /// The scrubber's line(s).
    pub scrubber: Option<Rect>,
    /// The parameters panel, if open.
    pub params: Option<Rect>,
    /// The section and solver panel, if open.
    pub section: Option<Rect>,
    /// The centre panel.
    pub centre: Option<Rect>,
    /// Where the section's plot put its points (screen from plot coordinates).
    pub section_transform: Option<egui_plot::PlotTransform>,
    /// Pixels per metre the scene drew the machine at.
    pub scene_scale: Option<f32>,
}

impl Default for Drawn {
    fn default() -> Self {
        Self {
            window: Rect::NOTHING,
            scene: None,
            plots: None,
            plot_kinds: Vec::new(),
            scrubber: None,
            params: None,
            section: None,
            centre: None,
            section_transform: None,
            scene_scale: None,
        }
    }
}

/// The inspected decision's marks on the live views.
#[derive(Default)]
pub struct Marks {
    /// Over the plots and the section.
    pub overlay: Option<Overlay>,
    /// The family's actuated positions at the moment shown (the scene's ghosts).
    pub family: Vec<f64>,
}

/// The views' state.
pub struct Views {
    /// The user's zoom and pan of the scene.
    pub camera: scene::Camera,
    /// The time the plots show.
    pub window: Window,
    /// The plots' time axis (a range the user chose, the hover).
    pub axis: TimeAxis,
    /// Which unactuated coordinate the section shows.
    pub section_pair: usize,
    /// The scrubbed time, when the views show a moment of the history.
    pub scrub: Option<f64>,
    /// Where the last frame put things.
    pub drawn: Drawn,
}

impl Default for Views {
    fn default() -> Self {
        Self {
            camera: scene::Camera::default(),
            window: Window::Last(10),
            axis: TimeAxis::default(),
            section_pair: 0,
            scrub: None,
            drawn: Drawn::default(),
        }
    }
}

impl Views {
    /// A new run of another machine: what belonged to the old one's coordinates goes.
    pub fn new_machine(&mut self) {
        self.section_pair = 0;
    }

    /// Follow the run from its start again (a new run).
    pub fn restart(&mut self) {
        self.axis = TimeAxis::default();
        self.scrub = None;
    }

    /// The moment the views show: the scrubbed one, or the latest.
    pub fn moment(&self, run: &Run) -> Moment {
        let h = &run.main.history;
        if let Some(i) = self.scrub.and_then(|t| h.index_at(t)) {
            return Moment {
                t: h.time(i),
                state: h.state_at(i),
                input: h.value(Channel::Input, i),
                reference: run
                    .preset()
                    .uses_nmpc()
                    .then(|| h.value(Channel::Reference, i)),
                push: h.value(Channel::Push, i),
                scrubbed: true,
            };
        }
        Moment {
            t: run.time,
            state: run.main.state,
            input: h.last(Channel::Input).unwrap_or(0.0),
            reference: run.main.reference,
            push: h.last(Channel::Push).unwrap_or(0.0),
            scrubbed: false,
        }
    }

    /// The scrubbed time to show `t` at (within the history held), if there is one.
    pub fn scrub_time(&self, run: &Run, t: f64) -> Option<f64> {
        let (lo, hi) = run.main.history.time_span()?;
        Some(t.clamp(lo, hi))
    }

    /// The settings in force with the moment shown as the initial state and start time.
    pub fn moment_preset(&self, run: &Run) -> Preset {
        let m = self.moment(run);
        let mut p = run.preset().clone();
        p.initial = m.state;
        p.start_time = m.t;
        p
    }

    /// The moment as a TOML `[initial]` table, with the machine and the preset in a comment.
    pub fn moment_text(&self, run: &Run) -> String {
        let m = self.moment(run);
        let preset = run.preset();
        let machine = preset.machine;
        // Each number in its shortest exact form, plain or scientific (`4.0787e-33`, not
        // 32 zeros), so that a paste gives the same bits back.
        let float = |v: f64| {
            let t = pendulab_core::fmt::short(v);
            if t.contains(['.', 'e', 'i', 'n']) {
                t
            } else {
                format!("{t}.0")
            }
        };
        let mut text = format!(
            "# pendulab: the {} (plant.machine = \"{}\") at t = {} s, preset \"{}\"\n[initial]\n",
            machine.name,
            machine.id,
            // The moment as people read it: a run's time is a sum of plant steps.
            pendulab_core::fmt::short((m.t * 1e9).round() / 1e9),
            preset.name.replace('\n', " "),
        );
        if m.t != 0.0 {
            text.push_str(&format!("t = {}\n", float(m.t)));
        }
        for (name, v) in machine.state_names().iter().zip(m.state.iter()) {
            text.push_str(&format!("{name} = {}\n", float(*v)));
        }
        text
    }

    /// The comparison's settings and state at the moment shown (`t`: a scrubbed time).
    fn ghost(run: &Run, t: Option<f64>) -> Option<(&Preset, State)> {
        let c = run.compare.as_ref()?;
        let x = match t {
            Some(t) => c
                .view
                .history
                .index_at(t)
                .map(|i| c.view.history.state_at(i))?,
            None => c.view.state,
        };
        Some((c.view.preset(), x))
    }

    /// The scene of the moment shown, with the trail, the hint and the marks.
    fn scene_ui(
        &mut self,
        ui: &mut Ui,
        run: &Run,
        family: &[f64],
        large: bool,
        out: &mut Vec<Request>,
    ) {
        let m = self.moment(run);
        let trail: Vec<[f64; 2]> = if m.scrubbed {
            Vec::new()
        } else {
            run.main.trail.iter().copied().collect()
        };
        let hint = if m.scrubbed {
            Some("looking back: Continue from here branches, Play goes on from the end")
        } else {
            (!run.playing && run.time == run.preset().start_time && run.main.history.len() <= 1)
                .then_some("press Space (or Play) to start; drag the machine to push it")
        };
        let shown = scene::show(
            ui,
            &scene::SceneInput {
                preset: run.preset(),
                state: m.state,
                input: m.input,
                reference: m.reference,
                trail: &trail,
                push: m.push,
                hint,
                ghost: Self::ghost(run, m.scrubbed.then_some(m.t)),
                estimate: run.main.estimate.filter(|_| !m.scrubbed),
                family,
                large,
            },
            &mut self.camera,
        );
        self.drawn.scene_scale = Some(shown.scale);
        if let Some(t) = shown.drag_torque {
            out.push(Request::Run(Command::UserTorque(t)));
        }
    }

    /// Just the machine, filling `ui` (recordings of the scene for slides).
    pub fn scene_only(&mut self, ui: &mut Ui, run: &Run) {
        let m = self.moment(run);
        scene::show(
            ui,
            &scene::SceneInput {
                preset: run.preset(),
                state: m.state,
                input: m.input,
                reference: m.reference,
                trail: &[],
                push: m.push,
                hint: None,
                ghost: Self::ghost(run, m.scrubbed.then_some(m.t)),
                estimate: run.main.estimate.filter(|_| !m.scrubbed),
                family: &[],
                large: false,
            },
            &mut self.camera,
        );
    }

    /// The scene, the scrubber (if `scrubber`) and the time plots `kinds` in `body`.
    pub fn body_ui(
        &mut self,
        ui: &mut Ui,
        run: &Run,
        body: &layout::Body,
        kinds: Vec<PlotKind>,
        scrubber: bool,
        marks: &Marks,
    ) -> Vec<Request> {
        let mut out = Vec::new();
        self.drawn.scene = Some(body.scene);
        let mut scene_ui = ui.new_child(egui::UiBuilder::new().max_rect(body.scene));
        self.scene_ui(&mut scene_ui, run, &marks.family, body.large, &mut out);
        if scrubber {
            self.drawn.scrubber = Some(body.scrubber);
            let mut s = ui.new_child(egui::UiBuilder::new().max_rect(body.scrubber));
            self.scrubber_ui(&mut s, run, &mut out);
        }
        self.drawn.plots = Some(body.plots);
        self.drawn.plot_kinds = kinds.clone();
        // Room on the right for half of the last time label.
        let mut frame = body.plots;
        frame.max.x -= 14.0;
        let mut p = ui.new_child(egui::UiBuilder::new().max_rect(frame));
        p.set_clip_rect(body.plots.intersect(ui.clip_rect()));
        let cursor = self.scrub.map(|_| self.moment(run).t);
        plots::time_plots(
            &mut p,
            &plots::TimePlots {
                history: &run.main.history,
                preset: run.preset(),
                now: run.time,
                window: self.window,
                cursor,
                other: other(run),
                kinds: &kinds,
                overlay: marks.overlay.as_ref(),
            },
            &mut self.axis,
        );
        ui.advance_cursor_after_rect(body.plots.union(body.scene));
        out
    }

    /// The Poincare section in the chosen plane, leaving `reserve` points below it (at
    /// least 160 high).
    pub fn section_ui(&mut self, ui: &mut Ui, run: &Run, reserve: f32, marks: &Marks) {
        let unact = run.preset().machine.unactuated();
        if unact.len() > 1 {
            ui.horizontal(|ui| {
                ui.label("plane");
                for (i, c) in unact.iter().enumerate() {
                    ui.selectable_value(&mut self.section_pair, i, format!("{0}, {0}'", c.name));
                }
            });
        }
        let height = (ui.available_height() - reserve).max(160.0);
        let cursor = self.scrub.map(|_| self.moment(run).t);
        self.drawn.section_transform = plots::section_plot(
            ui,
            &plots::SectionPlot {
                history: &run.main.history,
                preset: run.preset(),
                height,
                pair: self.section_pair.min(unact.len() - 1),
                cursor,
                other: other(run),
                overlay: marks.overlay.as_ref(),
            },
        );
    }

    /// The scrubber: a slider over the held history, with the moment's actions.
    fn scrubber_ui(&mut self, ui: &mut Ui, run: &Run, out: &mut Vec<Request>) {
        let Some((lo, hi)) = run.main.history.time_span() else {
            ui.label(
                RichText::new("the time scrubber appears once the run has begun")
                    .small()
                    .weak(),
            );
            return;
        };
        let one_line = layout::scrub_lines(ui.available_width()) == 1;
        // Room for the time and the buttons beside the slider (three when scrubbed).
        let buttons = if self.scrub.is_some() { 540.0 } else { 270.0 };
        ui.horizontal(|ui| {
            let mut t = self.scrub.unwrap_or(run.time).clamp(lo, hi);
            let l = ui.label("time").on_hover_text(tip(
                Action::Back,
                "Drag to look back through the run (it pauses); Left/Right step one decision interval",
            ));
            let room = if one_line { buttons } else { 110.0 };
            ui.spacing_mut().slider_width = (ui.available_width() - room).max(60.0);
            let r = ui
                .add(egui::Slider::new(&mut t, lo..=hi.max(lo + 1e-9)).show_value(false))
                .labelled_by(l.id);
            if r.changed() {
                out.push(Request::ScrubTo(t));
            }
            ui.monospace(format!("{:9.3} s", self.moment(run).t));
            if one_line {
                self.scrubber_buttons(ui, out);
            }
        });
        if !one_line {
            ui.horizontal(|ui| self.scrubber_buttons(ui, out));
        }
    }

    fn scrubber_buttons(&mut self, ui: &mut Ui, out: &mut Vec<Request>) {
        if self.scrub.is_some() {
            if ui
                .button("Continue from here")
                .on_hover_text(tip(Action::ContinueHere, "A fresh run from this moment (the history after it is dropped): change a setting, then Play"))
                .clicked()
            {
                out.push(Request::ContinueHere);
            }
            if ui
                .button("Back to the end")
                .on_hover_text(tip(Action::BackToEnd, "Show the latest moment again"))
                .clicked()
            {
                self.scrub = None;
            }
        }
        if ui
            .button("Save as preset...")
            .on_hover_text(tip(
                Action::SaveMoment,
                "The settings and this moment's state as a preset that `pendulab run` reproduces",
            ))
            .clicked()
        {
            out.push(Request::Act(Action::SaveMoment));
        }
    }
}

/// The comparison, drawn beside the main run in the plots and the section.
fn other(run: &Run) -> Option<plots::Other<'_>> {
    run.compare.as_ref().map(|c| plots::Other {
        history: &c.view.history,
        label: &c.label,
    })
}

/// The preset's description above the scene, in a fixed height so the layout does not
/// move when another preset loads; under it what the settings change from the preset
/// they came from (`modified`), else the machine.
pub fn description(ui: &mut Ui, preset: &Preset, modified: &[String]) {
    let text = if preset.description.is_empty() {
        preset.machine.about
    } else {
        &preset.description
    };
    let h = 2.0 * ui.text_style_height(&egui::TextStyle::Small) + 4.0;
    let (rect, resp) =
        ui.allocate_exact_size(egui::vec2(ui.available_width(), h), egui::Sense::hover());
    let mut child = ui.new_child(egui::UiBuilder::new().max_rect(rect));
    child.add(egui::Label::new(RichText::new(text).small()).truncate());
    let machine = format!("{}: {}", preset.machine.name, preset.machine.about);
    if modified.is_empty() {
        child.add(egui::Label::new(RichText::new(&machine).small().weak()).truncate());
        resp.on_hover_text(format!("{text}\n\n{}", preset.machine.source));
    } else {
        child.add(
            egui::Label::new(
                RichText::new(changed_line(modified))
                    .small()
                    .color(crate::palette::WARNING),
            )
            .truncate(),
        );
        resp.on_hover_text(format!(
            "{text}\n\nchanged from the preset:\n{}\n\n{machine}",
            modified.join("\n")
        ));
    }
}

/// "changed: controller.tau_c = 0.9, plant.mp = 0.15" (the first few, then a count).
pub fn changed_line(modified: &[String]) -> String {
    const SHOWN: usize = 4;
    let mut line = format!(
        "changed: {}",
        modified
            .iter()
            .take(SHOWN)
            .map(String::as_str)
            .collect::<Vec<_>>()
            .join(", ")
    );
    if modified.len() > SHOWN {
        line.push_str(&format!(" and {} more", modified.len() - SHOWN));
    }
    line
}
