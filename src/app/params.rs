//! The parameters panel: every field of the machine's description with its unit and
//! help, validated before it reaches the simulation.

use egui::{Color32, RichText, Ui};
use pendulab_core::disturbance::{Disturbance, DisturbanceKind};
use pendulab_core::family::MAX_PARAMS;
use pendulab_core::preset::{CatchKind, ControllerKind, Preset, PresetError};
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
}

/// One swing-up field: key, label, unit, help, value, and how to set it.
type SwingField = (
    &'static str,
    &'static str,
    &'static str,
    &'static str,
    f64,
    fn(&mut Preset, f64),
);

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
        egui::CollapsingHeader::new("Disturbances (at once)")
            .default_open(false)
            .show(ui, |ui| self.disturbance_ui(ui, applied, &mut changes));
        changes
    }

    /// Validate a controller change and queue it.
    fn push(&mut self, key: &str, p: Preset, changes: &mut Vec<Change>) {
        if let Some(p) = self.accept(key, p) {
            changes.push(Change::Controller(Box::new(p)));
        }
    }

    /// A numeric controller field: edit, validate, queue.
    #[allow(clippy::too_many_arguments)]
    fn controller_num(
        &mut self,
        ui: &mut Ui,
        applied: &Preset,
        changes: &mut Vec<Change>,
        (key, label, unit, tip): (&str, &str, &str, &str),
        value: f64,
        set: impl FnOnce(&mut Preset, f64),
    ) {
        if let Some(v) = self.num(ui, key, label, unit, tip, value) {
            let mut p = applied.clone();
            set(&mut p, v);
            self.push(key, p, changes);
        }
    }

    fn controller_ui(&mut self, ui: &mut Ui, applied: &Preset, changes: &mut Vec<Change>) {
        let c = &applied.controller;
        let m = applied.machine;
        ui.horizontal_wrapped(|ui| {
            ui.label("kind").on_hover_text(
                "nmpc: the paper's controller; lqr: u = u_f - K (x - x_f) on the linearisation at the first target; swing-up: energy shaping from hanging, then a catch controller; none: u = 0. A new kind takes effect on Reset.",
            );
            let mut kind = c.kind;
            for k in ControllerKind::ALL {
                if k == ControllerKind::SwingUp && !m.can_swing_up() {
                    continue;
                }
                ui.radio_value(&mut kind, k, k.name());
            }
            if kind != c.kind {
                let mut p = applied.clone();
                p.controller.kind = kind;
                self.push("controller.kind", p, changes);
            }
        });
        let tau_tip = if applied.uses_nmpc() {
            "Decision period: time between decision instants t_k (a whole number of plant steps, more than two)."
        } else {
            "Period of the Poincare section: the state is marked every tau_c (a whole number of plant steps, more than two)."
        };
        self.controller_num(
            ui,
            applied,
            changes,
            ("controller.tau_c", "tau_c", "s", tau_tip),
            c.tau_c,
            |p, v| p.controller.tau_c = v,
        );
        if c.kind == ControllerKind::None {
            return;
        }
        if c.kind == ControllerKind::SwingUp {
            self.swing_ui(ui, applied, changes);
        }
        if applied.uses_lqr() {
            self.lqr_ui(ui, applied, changes);
        }
        if applied.uses_nmpc() {
            self.nmpc_ui(ui, applied, changes);
        } else {
            self.q_ui(ui, applied, changes);
        }
        self.targets_ui(ui, applied, changes);
    }

    /// The NMPC's own fields.
    fn nmpc_ui(&mut self, ui: &mut Ui, applied: &Preset, changes: &mut Vec<Change>) {
        let c = &applied.controller;
        let m = applied.machine;
        let qa = m.actuated();
        if c.kind == ControllerKind::SwingUp {
            ui.label(RichText::new("The NMPC that catches:").small());
        }
        ui.horizontal(|ui| {
            let l = ui.label("np").on_hover_text(format!(
                "Number of free trajectory parameters p (fewer than {}: contraction; {}: dead-beat on the section).",
                m.n_eta(),
                m.n_eta()
            ));
            let mut np = c.n_params;
            ui.add(egui::Slider::new(&mut np, 1..=MAX_PARAMS)).labelled_by(l.id);
            if np != c.n_params {
                let mut p = applied.clone();
                p.controller.n_params = np;
                self.push("controller.n_params", p, changes);
            }
        });
        self.controller_num(
            ui,
            applied,
            changes,
            (
                "controller.p_bound",
                "p_bound",
                qa.unit(),
                "Half-width of the parameter box: |p_i| <= p_bound.",
            ),
            c.p_bound,
            |p, v| p.controller.p_bound = v,
        );
        self.q_ui(ui, applied, changes);
        self.controller_num(
            ui,
            applied,
            changes,
            (
                "controller.kp",
                "kp",
                "1/s^2",
                "Tracking stiffness of v = q_a_ref'' + kd (q_a_ref' - q_a') + kp (q_a_ref - q_a).",
            ),
            c.kp,
            |p, v| p.controller.kp = v,
        );
        self.controller_num(
            ui,
            applied,
            changes,
            ("controller.kd", "kd", "1/s", "Tracking damping."),
            c.kd,
            |p, v| p.controller.kd = v,
        );
        ui.horizontal(|ui| {
            let l = ui
                .label("prediction steps")
                .on_hover_text("RK4 steps of each prediction over tau_c.");
            let mut n = c.prediction_steps;
            ui.add(egui::DragValue::new(&mut n).range(1..=1000))
                .labelled_by(l.id);
            if n != c.prediction_steps {
                let mut p = applied.clone();
                p.controller.prediction_steps = n;
                self.push("controller.prediction_steps", p, changes);
            }
        });
        let mut zoh = c.zoh_compensation;
        if ui
            .checkbox(&mut zoh, "ZOH compensation")
            .on_hover_text("Compute v and Psi at the state the model predicts half a plant step ahead (the input is still held over the step).")
            .changed()
        {
            let mut p = applied.clone();
            p.controller.zoh_compensation = zoh;
            self.push("controller.zoh_compensation", p, changes);
        }
    }

    /// The LQR's weights (their defaults shown until set).
    fn lqr_ui(&mut self, ui: &mut Ui, applied: &Preset, changes: &mut Vec<Change>) {
        ui.separator();
        let (q, r) = applied.lqr_weights();
        let set = applied.controller.lqr_q.is_some() || applied.controller.lqr_r.is_some();
        ui.horizontal(|ui| {
            ui.label(if applied.controller.kind == ControllerKind::SwingUp {
                "The LQR that catches: u = u_f - K (x - x_f)"
            } else {
                "LQR: u = u_f - K (x - x_f)"
            });
            if set
                && ui
                    .small_button("defaults")
                    .on_hover_text("Bryson's rule on the machine's scales")
                    .clicked()
            {
                let mut p = applied.clone();
                p.controller.lqr_q = None;
                p.controller.lqr_r = None;
                self.push("controller.lqr_q", p, changes);
            }
        });
        let names = applied.machine.state_names();
        for (i, name) in names.iter().enumerate() {
            let key = format!("controller.lqr_q[{i}]");
            let q0 = q.clone();
            self.controller_num(
                ui,
                applied,
                changes,
                (
                    &key,
                    &format!("Q_lqr {name}"),
                    "",
                    "Diagonal weight of the LQR's cost on this state entry (CSV order).",
                ),
                q[i],
                move |p, v| {
                    let mut w = q0;
                    w[i] = v;
                    p.controller.lqr_q = Some(w);
                },
            );
        }
        self.controller_num(
            ui,
            applied,
            changes,
            (
                "controller.lqr_r",
                "R_lqr",
                "",
                "Weight of the LQR's cost on the input (default 1 / input_limit^2).",
            ),
            r,
            |p, v| p.controller.lqr_r = Some(v),
        );
    }

    /// The swing-up's fields (their machine defaults shown until set).
    fn swing_ui(&mut self, ui: &mut Ui, applied: &Preset, changes: &mut Vec<Change>) {
        ui.separator();
        ui.label(
            "Swing-up: v = a sat(k (E_p - E_up) / dE sign(w)) - kp_s (q_a - q_a_f) - kd_s q_a'",
        );
        let c = &applied.controller;
        let sw = applied.swing_config();
        let qa = applied.machine.actuated();
        ui.horizontal(|ui| {
            ui.label("catch with")
                .on_hover_text("The controller that takes over near the upright.");
            let mut catch = c.catch;
            for k in [CatchKind::Nmpc, CatchKind::Lqr] {
                ui.radio_value(&mut catch, k, k.name());
            }
            if catch != c.catch {
                let mut p = applied.clone();
                p.controller.catch = catch;
                self.push("controller.catch", p, changes);
            }
        });
        let accel_unit = format!("{}/s^2", qa.unit());
        let fields: [SwingField; 5] = [
            ("controller.catch_region", "catch_region", "", "Catch when ||wrap(eta) - eta_f||_Q (plus the actuated rate, and on two-link machines its angle) falls below this; swing again past angle_limit.", sw.catch_region, |p, v| p.controller.catch_region = Some(v)),
            ("controller.swing_gain", "swing_gain", "", "Energy gain k: per unit of the relative energy error.", sw.gain, |p, v| p.controller.swing_gain = Some(v)),
            ("controller.swing_accel", "swing_accel", "", "Largest commanded actuated acceleration a.", sw.accel, |p, v| p.controller.swing_accel = Some(v)),
            ("controller.swing_kp", "swing_kp", "1/s^2", "Pull of the actuated coordinate back to its target while swinging.", sw.kp, |p, v| p.controller.swing_kp = Some(v)),
            ("controller.swing_kd", "swing_kd", "1/s", "Damping of the actuated coordinate while swinging.", sw.kd, |p, v| p.controller.swing_kd = Some(v)),
        ];
        for (key, label, unit, tip, value, set) in fields {
            let unit = if key == "controller.swing_accel" {
                accel_unit.as_str()
            } else {
                unit
            };
            self.controller_num(ui, applied, changes, (key, label, unit, tip), value, set);
        }
    }

    /// `Q`: the section's weight (and the NMPC's cost, and a swing-up's catch region).
    fn q_ui(&mut self, ui: &mut Ui, applied: &Preset, changes: &mut Vec<Change>) {
        let c = &applied.controller;
        let names = applied.machine.eta_names();
        let steps = log_steps();
        for i in 0..c.q.len() {
            let label = if c.q.len() == 2 {
                ["Q angles", "Q rates"][i].to_string()
            } else {
                format!("Q {}", names[i])
            };
            ui.horizontal(|ui| {
                let l = ui.label(&label).on_hover_text("Diagonal of Q in ||eta - eta_f||_Q: the NMPC's cost and the section's measure (steps of 1, 2, 5 per decade).");
                let mut k = nearest_step(&steps, c.q[i]);
                let resp = ui
                    .add(
                        egui::Slider::new(&mut k, 0..=steps.len() - 1)
                            .show_value(false),
                    )
                    .labelled_by(l.id);
                ui.monospace(fmt(c.q[i]));
                if resp.changed() && steps[k] != c.q[i] {
                    let mut p = applied.clone();
                    p.controller.q[i] = steps[k];
                    self.push(&format!("controller.q[{i}]"), p, changes);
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
