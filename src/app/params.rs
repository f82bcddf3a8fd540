//! The parameters panel: every field of the machine's description with its unit and
//! help, validated before it reaches the simulation.

use egui::{Color32, RichText, Ui};
use pendulab_core::disturbance::{Disturbance, DisturbanceKind};
use pendulab_core::preset::settings::{
    described, Domain, Per, Setting, Uses, Value, Widget, SETTINGS,
};
use pendulab_core::preset::{ControllerKind, Preset, PresetError};
use pendulab_core::Target;
use std::collections::HashMap;

/// A change the panel asks for.
#[derive(Clone, Debug)]
pub enum Change {
    /// Plant values (act at once).
    Plant(Vec<f64>),
    /// Controller settings or the controller's model (act at the next `t_k`).
    Controller(Box<Preset>),
    /// Disturbance list (acts at once).
    Disturbances(Vec<Disturbance>),
    /// Initial state (acts on Reset).
    Initial(Box<Preset>),
    /// Sensors, actuator, estimator (act at once: refitted at the state now).
    Sensing(Box<Preset>),
}

/// Edit buffers and errors of the panel's text fields.
#[derive(Default)]
pub struct ParamsPanel {
    buffers: HashMap<String, String>,
    /// Field key -> why its last value was refused.
    pub errors: HashMap<String, String>,
    /// Kick size (N m) for the kick buttons.
    pub kick: f64,
}

/// A number as the fields show it.
pub fn fmt(v: f64) -> String {
    let s = format!("{v}");
    if s.len() > 12 {
        format!("{v:.6e}")
    } else {
        s
    }
}

/// The readable values of a log slider: 1, 2, 5 per decade from 1e-4 to 1e4.
pub fn log_steps() -> Vec<f64> {
    let mut v = Vec::new();
    for e in -4..=4 {
        for m in [1.0, 2.0, 5.0] {
            let x = m * 10f64.powi(e);
            if x <= 1e4 {
                v.push(x);
            }
        }
    }
    v
}

/// The step nearest to `v` (in log scale).
pub fn nearest_step(steps: &[f64], v: f64) -> usize {
    steps
        .iter()
        .enumerate()
        .min_by(|a, b| {
            (a.1.ln() - v.ln())
                .abs()
                .total_cmp(&(b.1.ln() - v.ln()).abs())
        })
        .map_or(0, |(i, _)| i)
}

impl ParamsPanel {
    /// A panel with the machine's default kick size.
    pub fn new(kick: f64) -> Self {
        Self {
            kick,
            ..Default::default()
        }
    }

    /// Forget the edit buffers (a new preset or machine).
    pub fn forget(&mut self) {
        self.buffers.clear();
        self.errors.clear();
    }

    /// A labelled numeric text field; returns a new value when the user commits one
    /// that parses (the caller validates it).
    fn num(
        &mut self,
        ui: &mut Ui,
        key: &str,
        label: &str,
        unit: &str,
        tip: &str,
        value: f64,
    ) -> Option<f64> {
        let mut out = None;
        ui.horizontal(|ui| {
            let l = ui.label(label).on_hover_text(tip);
            let buf = self
                .buffers
                .entry(key.to_string())
                .or_insert_with(|| fmt(value));
            let has_error = self.errors.contains_key(key);
            let edit = egui::TextEdit::singleline(buf)
                .desired_width(80.0)
                .text_color_opt(has_error.then_some(Color32::from_rgb(230, 70, 70)));
            let resp = ui.add(edit).labelled_by(l.id).on_hover_text(tip);
            ui.label(RichText::new(unit).weak());
            if resp.lost_focus() {
                match buf.trim().parse::<f64>() {
                    Ok(v) if v != value || has_error => out = Some(v),
                    Ok(_) => {}
                    Err(_) => {
                        self.errors.insert(
                            key.to_string(),
                            format!("{label}: {:?} is not a number", buf.trim()),
                        );
                    }
                }
            } else if !resp.has_focus() && !has_error {
                // Follow the applied value when the user is not editing.
                *buf = fmt(value);
            }
        });
        if let Some(e) = self.errors.get(key) {
            ui.label(
                RichText::new(e)
                    .color(Color32::from_rgb(230, 70, 70))
                    .small(),
            );
        }
        out
    }

    /// Validate `candidate`; on success clear the field's error and return it.
    fn accept(&mut self, key: &str, candidate: Preset) -> Option<Preset> {
        match candidate.validate() {
            Ok(()) => {
                self.errors.remove(key);
                Some(candidate)
            }
            Err(e) => {
                let msg = match &e {
                    PresetError::Invalid { field, value, rule } => {
                        format!("{field} = {value} refused: {rule}")
                    }
                    other => other.to_string(),
                };
                self.errors.insert(key.to_string(), msg);
                None
            }
        }
    }

    /// Show the panel for the applied settings; returns the accepted changes.
    pub fn ui(&mut self, ui: &mut Ui, applied: &Preset) -> Vec<Change> {
        let mut changes = Vec::new();
        ui.label(
            RichText::new("Plant changes act at once; controller changes at the next decision instant t_k; initial-state changes on Reset.")
                .small()
                .weak(),
        );
        // A preset about what the controller sees shows that first.
        if applied.sensing.is_set() {
            egui::CollapsingHeader::new("Sensors & estimator (at once)")
                .default_open(true)
                .show(ui, |ui| self.sensing_ui(ui, applied, &mut changes));
        }
        egui::CollapsingHeader::new("Controller (at next t_k)")
            .default_open(true)
            .show(ui, |ui| self.controller_ui(ui, applied, &mut changes));
        egui::CollapsingHeader::new("Plant (at once)")
            .default_open(true)
            .show(ui, |ui| self.plant_ui(ui, applied, &mut changes));
        egui::CollapsingHeader::new("Controller's model (at next t_k)")
            .default_open(false)
            .show(ui, |ui| self.model_ui(ui, applied, &mut changes));
        egui::CollapsingHeader::new("Initial state (on Reset)")
            .default_open(false)
            .show(ui, |ui| self.initial_ui(ui, applied, &mut changes));
        if !applied.sensing.is_set() {
            egui::CollapsingHeader::new("Sensors & estimator (at once)")
                .default_open(false)
                .show(ui, |ui| self.sensing_ui(ui, applied, &mut changes));
        }
        egui::CollapsingHeader::new("Disturbances (at once)")
            .default_open(false)
            .show(ui, |ui| self.disturbance_ui(ui, applied, &mut changes));
        changes
    }

    /// Validate a controller (or sensing) change and queue it.
    fn push(&mut self, key: &str, p: Preset, changes: &mut Vec<Change>) {
        let sensing = ["sensors", "actuator", "estimator"]
            .iter()
            .any(|t| key.split('.').next() == Some(*t));
        if let Some(p) = self.accept(key, p) {
            changes.push(if sensing {
                Change::Sensing(Box::new(p))
            } else {
                Change::Controller(Box::new(p))
            });
        }
    }

    /// `[sensors]`, `[actuator]`, `[estimator]`: a sensor per state entry (measured or
    /// not, its resolution and noise), then the described settings of the three tables.
    fn sensing_ui(&mut self, ui: &mut Ui, applied: &Preset, changes: &mut Vec<Change>) {
        use pendulab_core::preset::settings::CHANNEL_FIELDS;
        use pendulab_core::sensing::Channel;
        let m = applied.machine;
        let names = m.state_names();
        let sensors = applied.sensing.sensors;
        ui.label(
            RichText::new("Unticked, a quantity is not measured; no sensor at all: the controller has the exact state.")
                .small()
                .weak(),
        );
        for (i, name) in names.iter().enumerate() {
            let channel = sensors.and_then(|s| s.channels[i]);
            let mut on = channel.is_some();
            let unit = if i % 2 == 0 {
                m.coordinates[i / 2].unit().to_string()
            } else {
                format!("{}/s", m.coordinates[i / 2].unit())
            };
            ui.horizontal(|ui| {
                if ui
                    .checkbox(&mut on, format!("{name} measured"))
                    .on_hover_text(format!("A sensor on {name} ([sensors.{name}])."))
                    .changed()
                {
                    let mut p = applied.clone();
                    let s = p.sensing.sensors.get_or_insert_with(Default::default);
                    s.channels[i] = on.then_some(Channel {
                        resolution: 0.0,
                        noise: 0.0,
                    });
                    if s.measured().next().is_none() {
                        p.sensing.sensors = None;
                    }
                    self.push(&format!("sensors.{name}"), p, changes);
                }
            });
            let Some(c) = channel else { continue };
            for f in CHANNEL_FIELDS {
                let key = format!("sensors.{name}.{}", f.name);
                let v = if f.name == "noise" {
                    c.noise
                } else {
                    c.resolution
                };
                let tip = format!("{} Range {} {unit}.", f.help, f.domain.text());
                if let Some(x) = self.num(ui, &key, &format!("  {}", f.label), &unit, &tip, v) {
                    let mut p = applied.clone();
                    if let Some(ch) = p
                        .sensing
                        .sensors
                        .as_mut()
                        .and_then(|s| s.channels[i].as_mut())
                    {
                        if f.name == "noise" {
                            ch.noise = x;
                        } else {
                            ch.resolution = x;
                        }
                    }
                    self.push(&key, p, changes);
                }
            }
        }
        let mut lag = applied.sensing.actuator.is_some();
        if ui
            .checkbox(&mut lag, "actuator (lag, delay, DAC)")
            .on_hover_text("[actuator]: what happens to the command on its way to the plant.")
            .changed()
        {
            let mut p = applied.clone();
            p.sensing.actuator = lag.then(Default::default);
            self.push("actuator", p, changes);
        }
        for s in SETTINGS.iter().filter(|s| {
            let table = s.key.split('.').next().unwrap_or("");
            (table == "sensors" && sensors.is_some())
                || (table == "actuator" && applied.sensing.actuator.is_some())
                || table == "estimator"
        }) {
            match s.widget {
                Widget::Text => self.setting_text(ui, s, applied, changes),
                Widget::Radio => self.setting_radio(ui, s, applied, changes),
                _ => {}
            }
        }
    }

    /// The controller's fields, drawn from their description
    /// ([`pendulab_core::preset::settings`]) in its order: those the controller in force
    /// reads, each with its widget; the targets last.
    fn controller_ui(&mut self, ui: &mut Ui, applied: &Preset, changes: &mut Vec<Change>) {
        let mut seen: Vec<Uses> = Vec::new();
        for s in SETTINGS
            .iter()
            .filter(|s| s.key.starts_with("controller.") && s.uses.applies(applied))
        {
            if s.widget == Widget::None {
                continue;
            }
            if !seen.contains(&s.uses) {
                seen.push(s.uses);
                self.group_header(ui, s.uses, applied, changes);
            }
            match s.widget {
                Widget::Own if s.key == "controller.targets" => {
                    self.targets_ui(ui, applied, changes)
                }
                Widget::Own | Widget::Text => self.setting_text(ui, s, applied, changes),
                Widget::Radio => self.setting_radio(ui, s, applied, changes),
                Widget::Slider | Widget::Drag => self.setting_whole(ui, s, applied, changes),
                Widget::Check => self.setting_check(ui, s, applied, changes),
                Widget::LogSlider => self.setting_log(ui, s, applied, changes),
                Widget::None => {}
            }
        }
    }

    /// What starts a group of the controller's fields: the swing-up's law, the LQR's
    /// (with its defaults), the NMPC that catches a swing-up.
    fn group_header(
        &mut self,
        ui: &mut Ui,
        uses: Uses,
        applied: &Preset,
        changes: &mut Vec<Change>,
    ) {
        let swinging = applied.controller.kind == ControllerKind::SwingUp;
        match uses {
            Uses::SwingUp => {
                ui.separator();
                ui.label(
                    "Swing-up: v = a sat(k (E_p - E_up) / dE sign(w)) - kp_s (q_a - q_a_f) - kd_s q_a'",
                );
            }
            Uses::Lqr => {
                ui.separator();
                let set = applied.controller.lqr_q.is_some() || applied.controller.lqr_r.is_some();
                ui.horizontal(|ui| {
                    ui.label(if swinging {
                        "The LQR that catches: u = u_f - K (x - x_f)"
                    } else {
                        "LQR: u = u_f - K (x - x_f)"
                    });
                    if set
                        && ui
                            .small_button("defaults")
                            .on_hover_text(described("controller.lqr_q").default)
                            .clicked()
                    {
                        let mut p = applied.clone();
                        (described("controller.lqr_q").set)(&mut p, Value::Unset);
                        (described("controller.lqr_r").set)(&mut p, Value::Unset);
                        self.push("controller.lqr_q", p, changes);
                    }
                });
            }
            Uses::Nmpc if swinging => {
                ui.label(RichText::new("The NMPC that catches:").small());
            }
            _ => {}
        }
    }

    /// The tooltip of a setting: what it is, its range and rule.
    fn tip(s: &Setting, m: &pendulab_core::MachineSpec) -> String {
        let rule = if s.rule.is_empty() {
            String::new()
        } else {
            format!("; {}", s.rule)
        };
        format!("{} Range {}{rule}.", s.help, s.range_on(m))
    }

    /// A setting's value with one entry changed (`entry`) or whole.
    fn edited(s: &Setting, applied: &Preset, entry: Option<usize>, v: Value) -> Preset {
        let mut p = applied.clone();
        let value = match (entry, (s.get)(applied), v) {
            (Some(i), Value::Numbers(mut list), Value::Number(x)) => {
                if let Some(e) = list.get_mut(i) {
                    *e = x;
                }
                Value::Numbers(list)
            }
            (_, _, v) => v,
        };
        (s.set)(&mut p, value);
        p
    }

    /// A number (or each entry of a list) in a text field.
    fn setting_text(
        &mut self,
        ui: &mut Ui,
        s: &Setting,
        applied: &Preset,
        changes: &mut Vec<Change>,
    ) {
        let m = applied.machine;
        let unit = s.unit.on(m);
        let tip = Self::tip(s, m);
        match (s.get)(applied) {
            Value::Numbers(list) => {
                let n = list.len();
                let per = match s.domain {
                    Domain::Numbers { per, .. } => per,
                    _ => Per::State,
                };
                for (i, v) in list.iter().enumerate() {
                    let key = format!("{}[{i}]", s.key);
                    let label = per.label(s.label, i, n, m);
                    if let Some(x) = self.num(ui, &key, &label, &unit, &tip, *v) {
                        let p = Self::edited(s, applied, Some(i), Value::Number(x));
                        self.push(&key, p, changes);
                    }
                }
            }
            v => {
                if let Some(x) = v
                    .number()
                    .and_then(|v| self.num(ui, s.key, s.label, &unit, &tip, v))
                {
                    let p = Self::edited(s, applied, None, Value::Number(x));
                    self.push(s.key, p, changes);
                }
            }
        }
    }

    /// One radio button per word (a controller kind only where the machine has it).
    fn setting_radio(
        &mut self,
        ui: &mut Ui,
        s: &Setting,
        applied: &Preset,
        changes: &mut Vec<Change>,
    ) {
        let Domain::Word(words) = s.domain else {
            return;
        };
        let Value::Word(now) = (s.get)(applied) else {
            return;
        };
        let tip = Self::tip(s, applied.machine);
        let mut chosen = now;
        ui.horizontal_wrapped(|ui| {
            ui.label(s.label).on_hover_text(&tip);
            for w in words {
                if s.key == "controller.kind"
                    && *w == ControllerKind::SwingUp.name()
                    && !applied.machine.can_swing_up()
                {
                    continue;
                }
                ui.radio_value(&mut chosen, *w, *w);
            }
        });
        if chosen != now {
            let p = Self::edited(s, applied, None, Value::Word(chosen));
            self.push(s.key, p, changes);
        }
    }

    /// A whole number: a slider over a short range, else a drag value. Neither clamps
    /// a value the user did not edit (a preset's 2000 prediction steps stay 2000).
    fn setting_whole(
        &mut self,
        ui: &mut Ui,
        s: &Setting,
        applied: &Preset,
        changes: &mut Vec<Change>,
    ) {
        let (Domain::Whole { lo, hi }, Some(now)) = (s.domain, (s.get)(applied).whole()) else {
            return;
        };
        let tip = Self::tip(s, applied.machine);
        let mut v = now;
        ui.horizontal(|ui| {
            let l = ui.label(s.label).on_hover_text(&tip);
            let edited = if s.widget == Widget::Slider {
                ui.add(egui::Slider::new(&mut v, lo..=hi).clamping(egui::SliderClamping::Edits))
            } else {
                ui.add(
                    egui::DragValue::new(&mut v)
                        .range(lo..=hi)
                        .clamp_existing_to_range(false),
                )
            }
            .labelled_by(l.id)
            .changed();
            if edited && v != now {
                let p = Self::edited(s, applied, None, Value::Whole(v));
                self.push(s.key, p, changes);
            }
        });
    }

    /// A flag: a checkbox.
    fn setting_check(
        &mut self,
        ui: &mut Ui,
        s: &Setting,
        applied: &Preset,
        changes: &mut Vec<Change>,
    ) {
        let Value::Flag(now) = (s.get)(applied) else {
            return;
        };
        let mut on = now;
        if ui
            .checkbox(&mut on, s.label)
            .on_hover_text(Self::tip(s, applied.machine))
            .changed()
        {
            let p = Self::edited(s, applied, None, Value::Flag(on));
            self.push(s.key, p, changes);
        }
    }

    /// Each entry of a list on a slider of readable values (1, 2, 5 per decade), its
    /// value beside it as it is (a value off the steps is shown, and kept until moved).
    fn setting_log(
        &mut self,
        ui: &mut Ui,
        s: &Setting,
        applied: &Preset,
        changes: &mut Vec<Change>,
    ) {
        let (Value::Numbers(list), Domain::Numbers { per, .. }) = ((s.get)(applied), s.domain)
        else {
            return;
        };
        let steps = log_steps();
        let n = list.len();
        for (i, v) in list.iter().enumerate() {
            let label = per.label(s.label, i, n, applied.machine);
            ui.horizontal(|ui| {
                let l = ui.label(&label).on_hover_text(format!(
                    "{} (steps of 1, 2, 5 per decade)",
                    Self::tip(s, applied.machine)
                ));
                let mut k = nearest_step(&steps, *v);
                let resp = ui
                    .add(egui::Slider::new(&mut k, 0..=steps.len() - 1).show_value(false))
                    .labelled_by(l.id);
                ui.monospace(fmt(*v));
                if resp.changed() && steps[k] != *v {
                    let p = Self::edited(s, applied, Some(i), Value::Number(steps[k]));
                    self.push(&format!("{}[{i}]", s.key), p, changes);
                }
            });
        }
    }

    /// The target sequence.
    fn targets_ui(&mut self, ui: &mut Ui, applied: &Preset, changes: &mut Vec<Change>) {
        let c = &applied.controller;
        let m = applied.machine;
        ui.separator();
        ui.label(if applied.uses_nmpc() {
            "Targets (xi_f, eta_f), one per interval, cycled:"
        } else {
            "Target (xi_f, eta_f): the equilibrium to hold"
        });
        let mut remove = None;
        let state_names = m.state_names();
        for (i, t) in c.targets.iter().enumerate() {
            ui.push_id(i, |ui| {
                ui.horizontal(|ui| {
                    ui.label(format!("#{}", i + 1));
                    if c.targets.len() > 1 && ui.small_button("remove").clicked() {
                        remove = Some(i);
                    }
                });
                for (j, name) in state_names.iter().enumerate().take(2 + t.n_eta) {
                    let (part, k) = if j < 2 { ("xi_f", j) } else { ("eta_f", j - 2) };
                    let key = format!("controller.targets[{i}].{part}[{k}]");
                    let label = format!("{name}_f");
                    let value = if j < 2 { t.xi_f[k] } else { t.eta_f[k] };
                    if let Some(v) = self.num(
                        ui,
                        &key,
                        &label,
                        m.state_unit(j),
                        "The state to reach at the end of the interval.",
                        value,
                    ) {
                        let mut p = applied.clone();
                        let tt = &mut p.controller.targets[i];
                        if j < 2 {
                            tt.xi_f[k] = v;
                        } else {
                            tt.eta_f[k] = v;
                        }
                        self.push(&key, p, changes);
                    }
                }
            });
        }
        // A target the controller's model cannot hold: said where it is set.
        for w in applied.target_warnings() {
            ui.add(
                egui::Label::new(
                    RichText::new(format!("warning: {w}"))
                        .small()
                        .color(Color32::from_rgb(230, 159, 0)),
                )
                .wrap(),
            );
        }
        if let Some(i) = remove {
            let mut p = applied.clone();
            p.controller.targets.remove(i);
            self.buffers
                .retain(|k, _| !k.starts_with("controller.targets"));
            self.push("controller.targets", p, changes);
        }
        if applied.uses_nmpc() && ui.button("add target").clicked() {
            let mut p = applied.clone();
            p.controller.targets.push(Target::origin(m.n_eta()));
            self.push("controller.targets", p, changes);
        }
    }

    fn plant_ui(&mut self, ui: &mut Ui, applied: &Preset, changes: &mut Vec<Change>) {
        let m = applied.machine;
        ui.label(RichText::new(m.source).small().weak());
        for (i, f) in m.plant_fields().iter().enumerate() {
            let key = format!("plant.{}", f.name);
            let tip = format!("{} Range {}.", f.help, f.range_text());
            if let Some(v) = self.num(ui, &key, f.name, f.unit, &tip, applied.plant[i]) {
                let mut p = applied.clone();
                p.plant[i] = v;
                if let Some(p) = self.accept(&key, p) {
                    changes.push(Change::Plant(p.plant.clone()));
                    // Fields of the model tied to the plant follow it at the next t_k.
                    changes.push(Change::Controller(Box::new(p)));
                }
            }
        }
    }

    fn model_ui(&mut self, ui: &mut Ui, applied: &Preset, changes: &mut Vec<Change>) {
        ui.label(
            RichText::new(
                "Each field is tied to the plant or set on its own (robustness studies).",
            )
            .small()
            .weak(),
        );
        let plant = applied.plant_params().to_vec();
        for (i, f) in applied.machine.params.iter().enumerate() {
            let key = format!("model.{}", f.name);
            let value = applied.model[i];
            ui.push_id(&key, |ui| {
                let mut tied = value.is_none();
                ui.horizontal(|ui| {
                    if ui
                        .checkbox(&mut tied, format!("{} tied to plant", f.name))
                        .changed()
                    {
                        let mut p = applied.clone();
                        p.model[i] = if tied { None } else { Some(plant[i]) };
                        if let Some(p) = self.accept(&key, p) {
                            changes.push(Change::Controller(Box::new(p)));
                        }
                    }
                    if let Some(v) = value {
                        let err = if plant[i] != 0.0 {
                            100.0 * (v - plant[i]) / plant[i].abs()
                        } else {
                            0.0
                        };
                        ui.label(RichText::new(format!("{err:+.1} % vs plant")).weak());
                    }
                });
                if let Some(v) = value {
                    if let Some(nv) = self.num(
                        ui,
                        &key,
                        f.name,
                        f.unit,
                        "The controller's own value of this parameter.",
                        v,
                    ) {
                        let mut p = applied.clone();
                        p.model[i] = Some(nv);
                        if let Some(p) = self.accept(&key, p) {
                            changes.push(Change::Controller(Box::new(p)));
                        }
                    }
                }
            });
        }
    }

    fn initial_ui(&mut self, ui: &mut Ui, applied: &Preset, changes: &mut Vec<Change>) {
        let m = applied.machine;
        for (i, name) in m.state_names().iter().enumerate() {
            let key = format!("initial.{name}");
            if let Some(v) = self.num(
                ui,
                &key,
                name,
                m.state_unit(i),
                "Initial state, used on Reset.",
                applied.initial[i],
            ) {
                let mut p = applied.clone();
                p.initial[i] = v;
                if let Some(p) = self.accept(&key, p) {
                    changes.push(Change::Initial(Box::new(p)));
                }
            }
        }
    }

    fn disturbance_ui(&mut self, ui: &mut Ui, applied: &Preset, changes: &mut Vec<Change>) {
        if let Some(v) = self.num(
            ui,
            "kick",
            "kick size",
            "N m",
            "Torque of the kick buttons on the first unactuated joint, applied for 50 ms.",
            self.kick,
        ) {
            if v.is_finite() && v.abs() <= 1e3 {
                self.kick = v;
                self.errors.remove("kick");
            } else {
                self.errors.insert(
                    "kick".into(),
                    format!("kick size = {v} refused: must be finite and at most 1000 N m"),
                );
            }
        }
        let noise = |kind| {
            applied
                .disturbances
                .iter()
                .find(|d| d.kind == kind && d.at == 0.0 && d.length == 0.0)
                .map_or(0.0, |d| d.magnitude)
        };
        let input = applied.machine.input;
        for (kind, key, label, unit, tip) in [
            (
                DisturbanceKind::ForceNoise,
                "noise.input",
                format!("{} noise", input.name),
                input.unit,
                "Standard deviation of Gaussian noise added to the input every step.",
            ),
            (
                DisturbanceKind::SensorNoise,
                "noise.sensor",
                "sensor noise".to_string(),
                "",
                "Standard deviation of Gaussian noise on each measured state entry.",
            ),
        ] {
            if let Some(v) = self.num(ui, key, &label, unit, tip, noise(kind)) {
                let mut p = applied.clone();
                p.disturbances
                    .retain(|d| !(d.kind == kind && d.at == 0.0 && d.length == 0.0));
                if v != 0.0 {
                    p.disturbances.push(Disturbance {
                        kind,
                        at: 0.0,
                        length: 0.0,
                        magnitude: v,
                        std: None,
                    });
                }
                if let Some(p) = self.accept(key, p) {
                    changes.push(Change::Disturbances(p.disturbances));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_steps_are_readable_and_the_nearest_is_found() {
        let s = log_steps();
        assert_eq!(s.first(), Some(&1e-4));
        assert_eq!(s.last(), Some(&1e4));
        assert_eq!(s.len(), 25);
        assert_eq!(s[nearest_step(&s, 0.1)], 0.1);
        assert_eq!(s[nearest_step(&s, 0.09)], 0.1);
        assert_eq!(s[nearest_step(&s, 3.0)], 2.0);
        // Neighbouring steps differ by at most 2.5 times.
        assert!(s.windows(2).all(|w| w[1] / w[0] <= 2.5 + 1e-9));
    }
}
