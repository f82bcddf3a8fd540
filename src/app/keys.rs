//! Every top-bar and scene action has a key. One table, [`BINDINGS`], is what the
//! keyboard handler reads, what every tooltip says and what the overlay on `?` lists,
//! so a key can never be handled without being documented or the other way round.
//!
//! Keys are plain letters, brackets and function keys that no browser keeps for itself
//! (F9 records; Ctrl+S and Ctrl+O would save or open the web page instead).

use egui::{Key, Modifiers};

/// What a key does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Action {
    /// Play or pause.
    PlayPause,
    /// Advance one `tau_c`.
    Step,
    /// Back to the initial state.
    Reset,
    /// Look back one `tau_c`.
    Back,
    /// Look forward one `tau_c`.
    Forward,
    /// Leave the scrubbed moment.
    BackToEnd,
    /// A fresh run from the scrubbed moment.
    ContinueHere,
    /// Open a preset file.
    Open,
    /// Save the settings as a preset.
    Save,
    /// Export the history as CSV.
    ExportCsv,
    /// A PNG of the window.
    Screenshot,
    /// The settings and the moment shown as a preset.
    SaveMoment,
    /// Start or stop recording.
    Record,
    /// Presentation mode on or off.
    Present,
    /// The keys overlay.
    Keys,
    /// Show or hide the parameters panel.
    ToggleParameters,
    /// Show or hide the section and solver panel.
    ToggleSection,
    /// The Live and Analysis tabs.
    Analysis,
    /// The previous shipped preset.
    PreviousPreset,
    /// The next shipped preset.
    NextPreset,
    /// A faster speed.
    Faster,
    /// A slower speed.
    Slower,
    /// The next plot window (5 s, 10 s, 30 s, all).
    PlotWindow,
    /// Follow the run in the plots and fit the scene again.
    Follow,
    /// A kick to the left (negative torque).
    KickLeft,
    /// A kick to the right.
    KickRight,
    /// The *Compare with...* window.
    Compare,
    /// Light or dark.
    Theme,
    /// The link of this experiment to the clipboard.
    CopyLink,
    /// The link of this experiment at this moment (`until=t`) to the clipboard.
    CopyLinkHere,
    /// The Lessons window.
    Lessons,
    /// The inspector (inside a decision).
    Inspector,
}

/// A key, its modifiers, how it is written, and what it does.
#[derive(Clone, Copy, Debug)]
pub struct Binding {
    /// The action.
    pub action: Action,
    /// The key.
    pub key: Key,
    /// Modifiers that must be held (none for most).
    pub modifiers: Modifiers,
    /// The key as the user reads it.
    pub label: &'static str,
    /// What it does, in a few words.
    pub what: &'static str,
}

const fn bind(action: Action, key: Key, label: &'static str, what: &'static str) -> Binding {
    Binding {
        action,
        key,
        modifiers: Modifiers::NONE,
        label,
        what,
    }
}

const fn bind_shift(action: Action, key: Key, label: &'static str, what: &'static str) -> Binding {
    Binding {
        modifiers: Modifiers::SHIFT,
        ..bind(action, key, label, what)
    }
}

/// Every key of the app, in the order the overlay lists them.
pub const BINDINGS: &[Binding] = &[
    bind(Action::PlayPause, Key::Space, "Space", "play or pause"),
    bind(Action::Step, Key::S, "S", "step exactly one tau_c"),
    bind(Action::Reset, Key::R, "R", "reset to the initial state"),
    bind(
        Action::Back,
        Key::ArrowLeft,
        "Left",
        "look back one tau_c (pauses)",
    ),
    bind(
        Action::Forward,
        Key::ArrowRight,
        "Right",
        "look forward one tau_c",
    ),
    bind(
        Action::BackToEnd,
        Key::End,
        "End",
        "back to the end of the run",
    ),
    bind(
        Action::ContinueHere,
        Key::C,
        "C",
        "continue from the moment shown (a branch)",
    ),
    bind(Action::Faster, Key::Plus, "+", "faster"),
    bind(Action::Slower, Key::Minus, "-", "slower"),
    bind(
        Action::KickLeft,
        Key::Comma,
        ",",
        "kick the first unactuated joint left",
    ),
    bind(Action::KickRight, Key::Period, ".", "kick it right"),
    bind(
        Action::PreviousPreset,
        Key::PageUp,
        "PageUp",
        "previous shipped preset",
    ),
    bind(
        Action::NextPreset,
        Key::PageDown,
        "PageDown",
        "next shipped preset",
    ),
    bind(Action::Open, Key::O, "O", "open a preset file"),
    bind(Action::Save, Key::W, "W", "write the settings as a preset"),
    bind(
        Action::SaveMoment,
        Key::M,
        "M",
        "save this moment as a preset",
    ),
    bind(
        Action::ExportCsv,
        Key::E,
        "E",
        "export trajectory.csv and section.csv",
    ),
    bind(Action::Screenshot, Key::I, "I", "save a screenshot (image)"),
    bind(Action::Record, Key::F9, "F9", "start or stop recording"),
    bind(
        Action::Compare,
        Key::X,
        "X",
        "compare with a second controller",
    ),
    bind(Action::Analysis, Key::A, "A", "the Live and Analysis tabs"),
    bind(
        Action::PlotWindow,
        Key::P,
        "P",
        "plot window: 5 s, 10 s, 30 s, all",
    ),
    bind(
        Action::Follow,
        Key::F,
        "F",
        "follow the run and fit the scene",
    ),
    bind(
        Action::ToggleParameters,
        Key::OpenBracket,
        "[",
        "show or hide the parameters",
    ),
    bind(
        Action::ToggleSection,
        Key::CloseBracket,
        "]",
        "show or hide the section and solver",
    ),
    bind(
        Action::Present,
        Key::F5,
        "F5",
        "presentation mode (Esc leaves)",
    ),
    bind(Action::Theme, Key::T, "T", "light or dark"),
    bind(Action::Lessons, Key::G, "G", "the lessons (a guided tour)"),
    bind(
        Action::Inspector,
        Key::D,
        "D",
        "inside a decision (the inspector)",
    ),
    bind(
        Action::CopyLink,
        Key::L,
        "L",
        "copy the link of this experiment",
    ),
    bind_shift(
        Action::CopyLinkHere,
        Key::L,
        "Shift+L",
        "copy the link at this moment (until=t)",
    ),
    bind(
        Action::Keys,
        Key::Questionmark,
        "?",
        "this list of keys (or F1)",
    ),
];

/// The binding of `action`.
pub fn binding(action: Action) -> &'static Binding {
    BINDINGS
        .iter()
        .find(|b| b.action == action)
        .expect("every action has a key")
}

/// A tooltip: what the control does, and its key.
pub fn tip(action: Action, what: &str) -> String {
    format!("{what} ({})", binding(action).label)
}

/// The actions whose keys were pressed this frame (none while a text field has focus).
pub fn pressed(ctx: &egui::Context) -> Vec<Action> {
    if ctx.egui_wants_keyboard_input() {
        return Vec::new();
    }
    ctx.input(|i| {
        let mut out: Vec<Action> = BINDINGS
            .iter()
            .filter(|b| {
                // Shifted keys (`?`, `+`) arrive with Shift held on most layouts.
                let mods_ok = if b.modifiers.is_none() {
                    !i.modifiers.command && !i.modifiers.alt
                } else {
                    i.modifiers.matches_logically(b.modifiers)
                };
                mods_ok && i.key_pressed(b.key)
            })
            .map(|b| b.action)
            .collect();
        // Alternatives: F1 for the keys, `=` (unshifted `+`) for faster, Shift+/ for `?`.
        if !i.modifiers.command && i.key_pressed(Key::F1) {
            out.push(Action::Keys);
        }
        if !i.modifiers.command && i.key_pressed(Key::Equals) {
            out.push(Action::Faster);
        }
        if i.modifiers.shift && i.key_pressed(Key::Slash) {
            out.push(Action::Keys);
        }
        // Shift+L is its own key, not L as well.
        if out.contains(&Action::CopyLinkHere) {
            out.retain(|a| *a != Action::CopyLink);
        }
        out.dedup();
        out
    })
}

/// The keys overlay (`?`), while `shown`; closing it clears `shown`.
pub fn overlay(ctx: &egui::Context, shown: &mut bool) {
    if !*shown {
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
                        for (i, b) in BINDINGS.iter().enumerate() {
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
                        ui.label("close this, the inspector or the Lessons window; leave presentation mode");
                        ui.end_row();
                        ui.monospace(egui::RichText::new("Ctrl + / Ctrl -").strong());
                        ui.label("zoom the whole window in / out (Ctrl 0: back)");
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
        *shown = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

    #[test]
    fn every_action_has_one_key_and_no_key_does_two_things() {
        let mut keys = HashSet::new();
        let mut actions = HashSet::new();
        for b in BINDINGS {
            assert!(
                keys.insert((b.key, b.modifiers.shift)),
                "{:?} bound twice",
                b.key
            );
            assert!(actions.insert(b.action), "{:?} has two keys", b.action);
        }
        assert_eq!(binding(Action::Record).key, Key::F9);
        assert_eq!(tip(Action::Step, "Step"), "Step (S)");
    }
}
