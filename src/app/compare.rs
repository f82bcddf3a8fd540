//! *Compare with...*: a second controller beside the first, on its own copy of the
//! plant, from the same initial state, with the same disturbances and pushes.
//!
//! The comparison is the first run's preset with overrides of `controller.*` or
//! `model.*` (the syntax of `pendulab compare --with`), rebuilt by the worker on every
//! Reset, so both runs restart together. A branch (*Continue from here*) restarts it
//! from the first run's moment too. Its history, ghost, traces, section points and
//! solver figures are drawn in the second run colour. This module is its window; the
//! run itself is the run part's ([`super::run::Comparison`]).

use egui::{Color32, RichText};
use pendulab_core::preset::{split_list, Preset};

/// What the *Compare with...* window asks for.
pub enum CompareOutcome {
    /// Still open.
    Open,
    /// Closed without a change.
    Cancelled,
    /// Compare with these overrides.
    Apply(Vec<String>),
    /// Stop comparing.
    Remove,
}

/// The *Compare with...* window: quick choices and the overrides as text.
pub struct ComparePrompt {
    /// The overrides as typed (`controller.kind=lqr, controller.tau_c=0.8`).
    pub text: String,
    /// Why the last try was refused.
    pub error: Option<String>,
    focused: bool,
}

impl ComparePrompt {
    /// A window starting from `text`.
    pub fn new(text: &str) -> Self {
        Self {
            text: text.to_string(),
            error: None,
            focused: false,
        }
    }

    /// The overrides typed.
    pub fn overrides(&self) -> Vec<String> {
        split_list(&self.text)
    }

    /// Show the window: Enter compares with the text as it stands, Esc closes.
    pub fn ui(&mut self, ctx: &egui::Context, base: &Preset, comparing: bool) -> CompareOutcome {
        let mut outcome = CompareOutcome::Open;
        let mut open = true;
        let (enter_key, escape) = ctx.input(|i| {
            (
                i.key_pressed(egui::Key::Enter),
                i.key_pressed(egui::Key::Escape),
            )
        });
        egui::Window::new("Compare with...")
            .open(&mut open)
            .collapsible(false)
            .resizable(false)
            .default_width(460.0)
            .show(ctx, |ui| {
                ui.label("A second controller on its own copy of the plant, from the same state, with the same disturbances. Both runs restart together.");
                ui.horizontal_wrapped(|ui| {
                    ui.label("quick:");
                    let mut choices = vec![
                        ("LQR", "controller.kind=lqr"),
                        ("NMPC", "controller.kind=nmpc"),
                        ("open loop", "controller.kind=none"),
                    ];
                    if base.machine.can_swing_up() {
                        choices.insert(2, ("swing-up", "controller.kind=swing-up"));
                    }
                    for (name, text) in choices {
                        if ui.button(name).clicked() {
                            self.text = text.to_string();
                            self.error = None;
                        }
                    }
                });
                ui.label(RichText::new("overrides of controller.* or model.*, comma-separated (as pendulab compare --with):").small());
                let edit = ui.add(
                    egui::TextEdit::singleline(&mut self.text)
                        .desired_width(440.0)
                        .hint_text("controller.kind=lqr, controller.lqr_r=0.02"),
                );
                if !self.focused {
                    edit.request_focus();
                    self.focused = true;
                }
                let focus_elsewhere = ui.ctx().memory(|m| m.focused()).is_some_and(|id| id != edit.id);
                let enter = enter_key && (edit.has_focus() || edit.lost_focus() || !focus_elsewhere);
                if let Some(e) = &self.error {
                    ui.colored_label(Color32::from_rgb(230, 70, 70), e);
                }
                ui.horizontal(|ui| {
                    if ui.button("Compare").clicked() || enter {
                        outcome = CompareOutcome::Apply(self.overrides());
                    }
                    if comparing && ui.button("Stop comparing").clicked() {
                        outcome = CompareOutcome::Remove;
                    }
                    if ui.button("Cancel").clicked() {
                        outcome = CompareOutcome::Cancelled;
                    }
                });
            });
        if !open || escape {
            outcome = CompareOutcome::Cancelled;
        }
        outcome
    }
}
