//! The window's panels: the top bar, the message line, the side panels (or their tab
//! strip on a narrow window), and the centre laid out by [`super::layout`]; and
//! presentation mode (the scene, two plots and the preset's description, large).

use super::keys::{tip, Action};
use super::layout;
use super::plots::{self, PlotKind};
use super::worker::Command;
use super::PendulabApp;
use egui::{Color32, Rect, RichText, Ui};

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
        }
    }
}

const ERROR: Color32 = Color32::from_rgb(230, 70, 70);

impl PendulabApp {
    /// A panel's frame: without a fill in a window (the clear colour is the fill), with
    /// one when rendered offscreen (whose canvas starts transparent). The pixels are the
    /// same either way.
    fn panel_frame(&self, ui: &Ui, central: bool) -> egui::Frame {
        let f = if central {
            egui::Frame::central_panel(ui.style())
        } else {
            egui::Frame::side_top_panel(ui.style())
        };
        if self.native {
            f.fill(Color32::TRANSPARENT)
        } else {
            f
        }
    }

    /// The whole window (not presenting).
    pub(super) fn window_ui(&mut self, ui: &mut Ui) {
        let ctx = ui.ctx().clone();
        egui::Panel::top("top bar")
            .frame(self.panel_frame(ui, false))
            .show(ui, |ui| self.top_bar(ui));
        egui::Panel::top("message")
            .frame(self.panel_frame(ui, false))
            .show(ui, |ui| self.message_line(ui));
        let params_open = self.params_open(&ctx);
        let section_open = self.section_open(&ctx);
        let width = ctx.content_rect().width();
        if params_open {
            let r = egui::Panel::left("parameters")
                .frame(self.panel_frame(ui, false))
                .resizable(true)
                .default_size(300.0_f32.min(0.34 * width))
                .show(ui, |ui| {
                    ui.horizontal(|ui| {
                        ui.heading("Parameters");
                        if ui
                            .small_button("hide")
                            .on_hover_text(tip(Action::ToggleParameters, "Hide this panel"))
                            .clicked()
                        {
                            self.show_params = Some(false);
                        }
                    });
                    egui::ScrollArea::vertical().show(ui, |ui| {
                        let preset = self.preset.clone();
                        let changes = self.params.ui(ui, &preset);
                        self.apply(changes);
                    });
                });
            self.drawn.params = Some(r.response.rect);
        }
        if section_open {
            let r = egui::Panel::right("section")
                .frame(self.panel_frame(ui, false))
                .resizable(true)
                .default_size(340.0_f32.min(0.36 * width))
                .show(ui, |ui| self.section_panel(ui));
            self.drawn.section = Some(r.response.rect);
        }
        egui::CentralPanel::default()
            .frame(self.panel_frame(ui, true))
            .show(ui, |ui| {
                self.drawn.centre = Some(ui.max_rect());
                self.centre_ui(ui, params_open, section_open);
            });
    }

    /// The message line: the simulation's error, the last message, or the key hint.
    fn message_line(&mut self, ui: &mut Ui) {
        ui.horizontal(|ui| {
            if let Some(err) = &self.sim_error {
                ui.add(egui::Label::new(RichText::new(err).color(ERROR)).truncate());
            } else if let Some((msg, is_err)) = self.message.clone() {
                let colour = if is_err {
                    ERROR
                } else {
                    ui.visuals().weak_text_color()
                };
                if ui.small_button("dismiss").clicked() {
                    self.message = None;
                }
                ui.add(egui::Label::new(RichText::new(msg).color(colour)).truncate());
            } else {
                ui.add(
                    egui::Label::new(
                        RichText::new(
                            "Space: play/pause   S: step one tau_c   R: reset   Left/Right: look back one tau_c   F9: record   F5: present   ?: every key   drag the machine to push it",
                        )
                        .small()
                        .weak(),
                    )
                    .truncate(),
                );
            }
        });
    }

    /// The right panel: the section with its plane and the solver's figures.
    fn section_panel(&mut self, ui: &mut Ui) {
        ui.horizontal(|ui| {
            ui.heading("Poincare section");
            if ui
                .small_button("hide")
                .on_hover_text(tip(Action::ToggleSection, "Hide this panel"))
                .clicked()
            {
                self.show_section = Some(false);
            }
        });
        ui.add(
            egui::Label::new(
                RichText::new(
                    "eta(t_k) at each decision instant; contraction towards eta_f means stability",
                )
                .small()
                .weak(),
            )
            .wrap(),
        );
        let unact = self.preset.machine.unactuated();
        if unact.len() > 1 {
            ui.horizontal(|ui| {
                ui.label("plane");
                for (i, c) in unact.iter().enumerate() {
                    ui.selectable_value(&mut self.section_pair, i, format!("{0}, {0}'", c.name));
                }
            });
        }
        let h = (ui.available_height() - 190.0).max(160.0);
        let cursor = self.scrub.map(|_| self.moment().t);
        let overlay = self.inspector_overlay();
        let other = self.compare.as_ref().map(|c| plots::Other {
            history: &c.history,
            label: &c.label,
        });
        self.drawn.section_transform = plots::section_plot(
            ui,
            &self.history,
            &self.preset,
            h,
            self.section_pair.min(unact.len() - 1),
            cursor,
            other,
            overlay.as_ref(),
        );
        ui.separator();
        egui::ScrollArea::vertical()
            .id_salt("solver panel")
            .show(ui, |ui| self.solver_panel(ui));
    }

    /// The centre: tabs and actions, the comparison's line, the description, then the
    /// scene, scrubber and plots where [`layout::body`] puts them.
    fn centre_ui(&mut self, ui: &mut Ui, params_open: bool, section_open: bool) {
        ui.horizontal_wrapped(|ui| {
            ui.selectable_value(&mut self.analysis_shown, false, "Live")
                .on_hover_text(tip(Action::Analysis, "The live run"));
            ui.selectable_value(&mut self.analysis_shown, true, "Analysis")
                .on_hover_text(tip(Action::Analysis, "Stability and robustness studies"));
            ui.separator();
            // The side panels' tab strip.
            if ui
                .selectable_label(params_open, "Parameters")
                .on_hover_text(tip(Action::ToggleParameters, "Show or hide the parameters"))
                .clicked()
            {
                self.show_params = Some(!params_open);
            }
            if ui
                .selectable_label(self.lessons.open, "Lessons")
                .on_hover_text(tip(Action::Lessons, "Guided steps through the method"))
                .clicked()
            {
                self.lessons.open = !self.lessons.open;
            }
            if ui
                .selectable_label(self.inspector.open, "Decision")
                .on_hover_text(tip(
                    Action::Inspector,
                    "Inside a decision: the cost over the box, the family, the prediction",
                ))
                .clicked()
            {
                self.inspector.open = !self.inspector.open;
            }
            if ui
                .selectable_label(section_open, "Section")
                .on_hover_text(tip(
                    Action::ToggleSection,
                    "Show or hide the Poincare section and the solver",
                ))
                .clicked()
            {
                self.show_section = Some(!section_open);
            }
            ui.separator();
            let about = if self.preset.description.is_empty() {
                self.preset.machine.about.to_string()
            } else {
                self.preset.description.clone()
            };
            ui.add(egui::Label::new(RichText::new(&self.preset.name).strong()).truncate())
                .on_hover_text(about);
            ui.separator();
            let kick = self.params.kick;
            let what = format!("{kick} N m on the first unactuated joint for 50 ms");
            if ui
                .button("kick <")
                .on_hover_text(tip(Action::KickLeft, &what))
                .clicked()
            {
                self.send(Command::Kick {
                    magnitude: -kick,
                    length: 0.05,
                });
            }
            if ui
                .button("kick >")
                .on_hover_text(tip(Action::KickRight, &what))
                .clicked()
            {
                self.send(Command::Kick {
                    magnitude: kick,
                    length: 0.05,
                });
            }
            if ui
                .button("Compare with...")
                .on_hover_text(tip(
                    Action::Compare,
                    "Run a second controller beside this one, from the same state",
                ))
                .clicked()
            {
                let ctx = ui.ctx().clone();
                self.act(&ctx, Action::Compare);
            }
        });
        if let Some(c) = &self.compare {
            let colour = plots::RUN_COLOURS[1];
            let mut stop = false;
            ui.horizontal_wrapped(|ui| {
                ui.label(
                    RichText::new("this run")
                        .color(plots::RUN_COLOURS[0])
                        .strong(),
                );
                ui.label(RichText::new(self.status_text()).small());
                ui.label("vs");
                ui.label(RichText::new(&c.label).color(colour).strong())
                    .on_hover_text(c.with.join(", "));
                ui.label(
                    RichText::new(c.status_text(self.playing))
                        .small()
                        .color(colour),
                );
                stop = ui.small_button("stop comparing").clicked();
            });
            if stop {
                self.stop_comparing();
            }
        }
        if self.analysis_shown {
            let preset = self.preset.clone();
            let (case, export) = self.analysis.ui(ui, &preset);
            if export {
                self.ask(super::files::FileAction::ExportStudy);
            }
            if let Some(case) = case {
                // A clicked cell becomes the live run.
                self.preset_label = "analysis case".into();
                self.reset_to(case);
                self.analysis_shown = false;
            }
            return;
        }
        let window = ui.ctx().content_rect().size();
        // A short window keeps its height for the scene (the name's tooltip has it).
        if window.y >= 560.0 {
            self.description(ui);
        }
        let area = ui.available_rect_before_wrap();
        let body = layout::body(area, window, 4);
        self.body_ui(ui, &body, PlotKind::fitting(body.n_plots), true);
    }

    /// The scene, the scrubber (if `scrubber`) and the time plots `kinds` in `body`.
    fn body_ui(&mut self, ui: &mut Ui, body: &layout::Body, kinds: Vec<PlotKind>, scrubber: bool) {
        self.scene_rect = Some(body.scene);
        self.drawn.scene = Some(body.scene);
        let mut scene_ui = ui.new_child(egui::UiBuilder::new().max_rect(body.scene));
        let out = self.scene_view(&mut scene_ui);
        if let Some(t) = out.drag_torque {
            self.send(Command::UserTorque(t));
        }
        if scrubber {
            self.drawn.scrubber = Some(body.scrubber);
            let mut s = ui.new_child(egui::UiBuilder::new().max_rect(body.scrubber));
            self.scrubber_ui(&mut s);
        }
        self.drawn.plots = Some(body.plots);
        self.drawn.plot_kinds = kinds.clone();
        // Room on the right for half of the last time label.
        let mut frame = body.plots;
        frame.max.x -= 14.0;
        let mut p = ui.new_child(egui::UiBuilder::new().max_rect(frame));
        p.set_clip_rect(body.plots.intersect(ui.clip_rect()));
        let cursor = self.scrub.map(|_| self.moment().t);
        let overlay = self.inspector_overlay();
        let other = self.compare.as_ref().map(|c| plots::Other {
            history: &c.history,
            label: &c.label,
        });
        plots::time_plots(
            &mut p,
            &self.history,
            &self.preset,
            self.time,
            self.window,
            &mut self.axis,
            cursor,
            other,
            &kinds,
            overlay.as_ref(),
        );
        ui.advance_cursor_after_rect(body.plots.union(body.scene));
    }

    /// Presentation mode: the preset's name and description as a caption, the scene
    /// and two plots, the time and status; Esc leaves.
    pub(super) fn presentation_ui(&mut self, ui: &mut Ui) {
        egui::CentralPanel::default()
            .frame(self.panel_frame(ui, true))
            .show(ui, |ui| {
                self.drawn.centre = Some(ui.max_rect());
                let text = if self.preset.description.is_empty() {
                    self.preset.machine.about.to_string()
                } else {
                    self.preset.description.clone()
                };
                ui.horizontal(|ui| {
                    ui.label(RichText::new(&self.preset.name).heading().strong());
                    ui.label(
                        RichText::new(format!("t = {:.2} s   {}", self.time, self.status_text()))
                            .heading()
                            .monospace(),
                    );
                });
                ui.add(egui::Label::new(RichText::new(text).size(15.0)).wrap());
                ui.add_space(4.0);
                let mut area = ui.available_rect_before_wrap();
                area.max.y -= 18.0;
                let window = ui.ctx().content_rect().size();
                let body = layout::body(area, window, 2);
                let kinds = if body.n_plots >= 2 {
                    vec![PlotKind::Unactuated, PlotKind::Input]
                } else {
                    vec![PlotKind::Unactuated]
                };
                self.body_ui(ui, &body, kinds, false);
                ui.painter().text(
                    egui::pos2(area.left(), area.bottom() + 2.0),
                    egui::Align2::LEFT_TOP,
                    "Esc leaves presentation   Space play/pause   R reset   ? keys",
                    egui::FontId::proportional(11.0),
                    ui.visuals().weak_text_color(),
                );
            });
    }
}
