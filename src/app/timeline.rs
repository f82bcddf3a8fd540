//! The time scrubber and what a moment of the run can become: a branch (*Continue from
//! here*), a preset (*Save as preset...*), or text to share (copy and paste).
//!
//! A branch is a fresh run from that moment: the exact state the history holds at that
//! time (full precision), started at that time, with the settings in force; the
//! controller starts fresh there (its first decision at once, warm start `p = 0`, the
//! target sequence from its first target), the noise generator starts from the seed, and
//! the preset's scheduled disturbances keep their times. That is exactly what `run` does
//! with the preset *Save as preset...* writes (`initial.t` and the state). A comparison
//! running beside branches from the same moment of the first run.

use super::history::Channel;
use super::worker::Command;
use super::PendulabApp;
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

impl PendulabApp {
    /// The moment the views show: the scrubbed one, or the latest.
    pub fn moment(&self) -> Moment {
        if let Some(i) = self.scrub.and_then(|t| self.history.index_at(t)) {
            let h = &self.history;
            return Moment {
                t: h.time(i),
                state: h.state_at(i),
                input: h.value(Channel::Input, i),
                reference: self
                    .preset
                    .uses_nmpc()
                    .then(|| h.value(Channel::Reference, i)),
                push: h.value(Channel::Push, i),
                scrubbed: true,
            };
        }
        Moment {
            t: self.time,
            state: self.state,
            input: self.history.last(Channel::Input).unwrap_or(0.0),
            reference: self.reference,
            push: self.history.last(Channel::Push).unwrap_or(0.0),
            scrubbed: false,
        }
    }

    /// Show the run at time `t` (within the history held), pausing it.
    pub fn scrub_to(&mut self, t: f64) {
        let Some((lo, hi)) = self.history.time_span() else {
            return;
        };
        if self.playing {
            self.command(Command::Pause);
            self.playing = false;
        }
        self.scrub = Some(t.clamp(lo, hi));
    }

    /// Step the scrubbed moment by `decisions` decision intervals (negative: back).
    pub fn scrub_by(&mut self, decisions: f64) {
        let from = self.scrub.unwrap_or(self.time);
        self.scrub_to(from + decisions * self.preset.controller.tau_c);
    }

    /// Leave the scrubbed moment (the views show the latest again).
    pub fn unscrub(&mut self) {
        self.scrub = None;
    }

    /// The settings in force with the moment shown as the initial state and start time.
    pub fn moment_preset(&self) -> Preset {
        let m = self.moment();
        let mut p = self.preset.clone();
        p.initial = m.state;
        p.start_time = m.t;
        p
    }

    /// *Continue from here*: a fresh run from the scrubbed moment; the history after it
    /// is dropped.
    pub fn continue_here(&mut self) {
        let Some(_) = self.scrub else {
            return;
        };
        let p = self.moment_preset();
        if let Err(e) = p.validate() {
            self.message = Some((
                format!("cannot continue from t = {:.3} s: {e}", p.start_time),
                true,
            ));
            return;
        }
        let t = p.start_time;
        self.history.truncate_from(t);
        if let Some(c) = self.compare.as_mut() {
            // The comparison branches from the first run's moment too.
            c.history.truncate_from(t);
        }
        self.trail.clear();
        self.scrub = None;
        self.time = t;
        self.state = p.initial;
        self.preset = p.clone();
        self.params.forget();
        self.discard_before = self.sent + 1;
        self.command(Command::Continue(Box::new(p)));
        self.absorb_batches_now();
        self.message = Some((
            format!("continuing from t = {t:.3} s: change any setting, then Play"),
            false,
        ));
    }

    /// The moment as a TOML `[initial]` table, with the machine and the preset in a comment.
    pub fn moment_text(&self) -> String {
        let m = self.moment();
        let machine = self.preset.machine;
        let table = pendulab_core::preset::schema::initial_table(machine, &m.state, m.t);
        let mut root = toml::Table::new();
        root.insert("initial".into(), toml::Value::Table(table));
        format!(
            "# pendulab: the {} (plant.machine = \"{}\") at t = {} s, preset \"{}\"\n{}",
            machine.name,
            machine.id,
            m.t,
            self.preset.name.replace('\n', " "),
            toml::to_string(&root).unwrap_or_default()
        )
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
            .preset
            .to_toml()
            .parse()
            .map_err(|e: toml::de::Error| refuse(e.to_string()))?;
        root.insert("initial".into(), toml::Value::Table(initial));
        let text = toml::to_string(&root).map_err(|e| refuse(e.to_string()))?;
        let p =
            Preset::from_toml(&text, "the clipboard", &[]).map_err(|e| refuse(e.to_string()))?;
        self.preset.initial = p.initial;
        self.preset.start_time = p.start_time;
        self.params.forget();
        self.message = Some((
            format!(
                "pasted the state at t = {} s into the initial state: Reset starts from it",
                p.start_time
            ),
            false,
        ));
        Ok(())
    }

    /// The scrubber: a slider over the held history, with the moment's actions.
    pub(super) fn scrubber_ui(&mut self, ui: &mut egui::Ui) {
        let Some((lo, hi)) = self.history.time_span() else {
            ui.label(
                egui::RichText::new("the time scrubber appears once the run has begun")
                    .small()
                    .weak(),
            );
            return;
        };
        let one_line = super::layout::scrub_lines(ui.available_width()) == 1;
        // Room for the time and the buttons beside the slider (three when scrubbed).
        let buttons = if self.scrub.is_some() { 540.0 } else { 270.0 };
        ui.horizontal(|ui| {
            let mut t = self.scrub.unwrap_or(self.time).clamp(lo, hi);
            let l = ui.label("time").on_hover_text(super::keys::tip(
                super::keys::Action::Back,
                "Drag to look back through the run (it pauses); Left/Right step one decision interval",
            ));
            let room = if one_line { buttons } else { 110.0 };
            ui.spacing_mut().slider_width = (ui.available_width() - room).max(60.0);
            let r = ui
                .add(egui::Slider::new(&mut t, lo..=hi.max(lo + 1e-9)).show_value(false))
                .labelled_by(l.id);
            if r.changed() {
                self.scrub_to(t);
            }
            ui.monospace(format!("{:9.3} s", self.moment().t));
            if one_line {
                self.scrubber_buttons(ui);
            }
        });
        if !one_line {
            ui.horizontal(|ui| self.scrubber_buttons(ui));
        }
    }

    fn scrubber_buttons(&mut self, ui: &mut egui::Ui) {
        use super::keys::{tip, Action};
        if self.scrub.is_some() {
            if ui
                .button("Continue from here")
                .on_hover_text(tip(Action::ContinueHere, "A fresh run from this moment (the history after it is dropped): change a setting, then Play"))
                .clicked()
            {
                self.continue_here();
            }
            if ui
                .button("Back to the end")
                .on_hover_text(tip(Action::BackToEnd, "Show the latest moment again"))
                .clicked()
            {
                self.unscrub();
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
            self.ask(super::files::FileAction::SaveState);
        }
    }
}
