//! The side panels: the Parameters panel on the left (every field of the settings in
//! force), the Poincare section and the solver's figures on the right, and whether each
//! is shown (the user's choice, else by the window's width).

use super::keys::{tip, Action};
use super::layout;
use super::params::ParamsPanel;
use super::request::Request;
use super::run::Run;
use super::solver::Solver;
use super::views::{Marks, Views};
use egui::{RichText, Ui};

/// The side panels' state.
#[derive(Default)]
pub struct Panels {
    /// The Parameters panel (its edit buffers and errors, the kick size).
    pub params: ParamsPanel,
    /// The solver's figures.
    pub solver: Solver,
    /// The user's choice of showing the Parameters panel (`None`: by the window's width).
    pub show_params: Option<bool>,
    /// The user's choice of showing the section panel.
    pub show_section: Option<bool>,
    /// Was the window wide the last frame (crossing the width resets the choices)?
    last_wide: Option<bool>,
}

/// Is the window wide enough for the side panels beside the centre?
pub fn wide(ctx: &egui::Context) -> bool {
    ctx.content_rect().width() >= layout::WIDE
}

impl Panels {
    /// Panels with the machine's default kick size.
    pub fn new(kick: f64) -> Self {
        Self {
            params: ParamsPanel::new(kick),
            ..Default::default()
        }
    }

    /// Crossing the width at which the side panels fit resets the user's choice.
    pub fn follow_width(&mut self, ctx: &egui::Context) {
        let w = wide(ctx);
        if self.last_wide != Some(w) {
            self.last_wide = Some(w);
            self.show_params = None;
            self.show_section = None;
        }
    }

    /// Is the Parameters panel open (the user's choice, else by the window's width)?
    pub fn params_open(&self, ctx: &egui::Context) -> bool {
        self.show_params.unwrap_or_else(|| wide(ctx))
    }

    /// Is the section panel open?
    pub fn section_open(&self, ctx: &egui::Context) -> bool {
        self.show_section.unwrap_or_else(|| wide(ctx))
    }

    /// The Parameters panel's content.
    pub fn params_ui(&mut self, ui: &mut Ui, run: &Run) -> Vec<Request> {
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
        let mut changes = Vec::new();
        egui::ScrollArea::vertical().show(ui, |ui| {
            changes = self.params.ui(ui, run.preset());
        });
        if changes.is_empty() {
            Vec::new()
        } else {
            vec![Request::Edit(changes)]
        }
    }

    /// The section panel's content: the section with its plane and the solver's figures.
    pub fn section_ui(
        &mut self,
        ui: &mut Ui,
        run: &Run,
        views: &mut Views,
        marks: &Marks,
        timing: bool,
    ) {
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
        views.section_ui(ui, run, 190.0, marks);
        ui.separator();
        egui::ScrollArea::vertical()
            .id_salt("solver panel")
            .show(ui, |ui| self.solver.ui(ui, run, timing));
    }
}
