//! The parameters panel: every field with its unit and tooltip, validated before it
//! reaches the simulation.

use egui::{Color32, RichText, Ui};
use pendulab_core::disturbance::{Disturbance, DisturbanceKind};
use pendulab_core::preset::{ControllerKind, PlantConfig, Preset, PresetError};
use pendulab_core::Target;
use std::collections::HashMap;

/// A change the panel asks for.
#[derive(Clone, Debug)]
pub enum Change {
    /// Plant parameters or limits (act at once).
    Plant(PlantConfig),
    /// Controller settings or the controller's model (act at the next `t_k`).
    Controller(Box<Preset>),
    /// Disturbance list (acts at once).
    Disturbances(Vec<Disturbance>),
    /// Initial state (acts on Reset).
    Initial(Box<Preset>),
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

fn fmt(v: f64) -> String {
    let s = format!("{v}");
    if s.len() > 12 {
        format!("{v:.6e}")
    } else {
        s
    }
}

impl ParamsPanel {
    /// A panel with the default kick size.
    pub fn new() -> Self {
        Self {
            kick: 0.2,
            ..Default::default()
        }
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
            let committed = resp.lost_focus();
            if committed {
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

    fn controller_ui(&mut self, ui: &mut Ui, applied: &Preset, changes: &mut Vec<Change>) {
        let c = &applied.controller;
        let mut push = |this: &mut Self, key: &str, p: Preset| {
            if let Some(p) = this.accept(key, p) {
                changes.push(Change::Controller(Box::new(p)));
            }
        };
        ui.horizontal(|ui| {
            ui.label("kind")
                .on_hover_text("nmpc: the paper's controller; none: F = 0 (takes effect on Reset)");
            let mut kind = c.kind;
            ui.radio_value(&mut kind, ControllerKind::Nmpc, "nmpc");
            ui.radio_value(&mut kind, ControllerKind::None, "none");
            if kind != c.kind {
                let mut p = applied.clone();
                p.controller.kind = kind;
                push(self, "controller.kind", p);
            }
        });
        if let Some(v) = self.num(ui, "controller.tau_c", "tau_c", "s", "Decision period: time between decision instants t_k (a whole number of plant steps, more than two).", c.tau_c) {
            let mut p = applied.clone();
            p.controller.tau_c = v;
            push(self, "controller.tau_c", p);
        }
        ui.horizontal(|ui| {
            let l = ui.label("np").on_hover_text("Number of free trajectory parameters p (1: contraction, 2: dead-beat on the section).");
            let mut np = c.n_params;
            ui.add(egui::Slider::new(&mut np, 1..=3)).labelled_by(l.id);
            if np != c.n_params {
                let mut p = applied.clone();
                p.controller.n_params = np;
                push(self, "controller.n_params", p);
            }
        });
        if let Some(v) = self.num(
            ui,
            "controller.p_bound",
            "p_bound",
            "m",
            "Half-width of the parameter box: |p_i| <= p_bound.",
            c.p_bound,
        ) {
            let mut p = applied.clone();
            p.controller.p_bound = v;
            push(self, "controller.p_bound", p);
        }
        for (i, name) in ["Q theta", "Q theta'"].into_iter().enumerate() {
            ui.horizontal(|ui| {
                let l = ui.label(name).on_hover_text(
                    "Diagonal of Q in the cost ||eta(t_k+1) - eta_f||^2_Q (log slider).",
                );
                let mut q = c.q[i];
                ui.add(egui::Slider::new(&mut q, 1e-3..=1e3).logarithmic(true))
                    .labelled_by(l.id);
                if q != c.q[i] {
                    let mut p = applied.clone();
                    p.controller.q[i] = q;
                    push(self, &format!("controller.q[{i}]"), p);
                }
            });
        }
        if let Some(v) = self.num(
            ui,
            "controller.kp",
            "kp",
            "1/s^2",
            "Tracking stiffness of v = s_ref'' + kd (s_ref' - s') + kp (s_ref - s).",
            c.kp,
        ) {
            let mut p = applied.clone();
            p.controller.kp = v;
            push(self, "controller.kp", p);
        }
        if let Some(v) = self.num(ui, "controller.kd", "kd", "1/s", "Tracking damping.", c.kd) {
            let mut p = applied.clone();
            p.controller.kd = v;
            push(self, "controller.kd", p);
        }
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
                push(self, "controller.prediction_steps", p);
            }
        });
        ui.separator();
        ui.label("Targets (xi_f, eta_f), one per interval, cycled:");
        let mut remove = None;
        for (i, t) in c.targets.iter().enumerate() {
            ui.push_id(i, |ui| {
                ui.horizontal(|ui| {
                    ui.label(format!("#{}", i + 1));
                    if c.targets.len() > 1 && ui.small_button("remove").clicked() {
                        remove = Some(i);
                    }
                });
                let fields = [
                    (
                        "xi_f",
                        0,
                        "s_f",
                        "m",
                        "Slide position to reach at the end of the interval.",
                    ),
                    ("xi_f", 1, "s_f'", "m/s", "Slide velocity to reach."),
                    ("eta_f", 0, "theta_f", "rad", "Pendulum angle to reach."),
                    ("eta_f", 1, "theta_f'", "rad/s", "Pendulum rate to reach."),
                ];
                for (part, j, label, unit, tip) in fields {
                    let key = format!("controller.targets[{i}].{part}[{j}]");
                    let value = if part == "xi_f" {
                        t.xi_f[j]
                    } else {
                        t.eta_f[j]
                    };
                    if let Some(v) = self.num(ui, &key, label, unit, tip, value) {
                        let mut p = applied.clone();
                        let tt = &mut p.controller.targets[i];
                        if part == "xi_f" {
                            tt.xi_f[j] = v;
                        } else {
                            tt.eta_f[j] = v;
                        }
                        push(self, &key, p);
                    }
                }
            });
        }
        if let Some(i) = remove {
            let mut p = applied.clone();
            p.controller.targets.remove(i);
            self.buffers
                .retain(|k, _| !k.starts_with("controller.targets"));
            push(self, "controller.targets", p);
        }
        if ui.button("add target").clicked() {
            let mut p = applied.clone();
            p.controller.targets.push(Target::ORIGIN);
            push(self, "controller.targets", p);
        }
    }

    fn plant_ui(&mut self, ui: &mut Ui, applied: &Preset, changes: &mut Vec<Change>) {
        ui.label(
            RichText::new("pendulab's nominal ECP 505 (not maker figures)")
                .small()
                .weak(),
        );
        let pl = applied.plant;
        let fields: [(&str, &str, &str, &str, f64); 12] = [
            (
                "m1",
                "m1",
                "kg",
                "Mass of the sliding balance rod with its end weights.",
                pl.m1,
            ),
            (
                "m2",
                "m2",
                "kg",
                "Mass of the pendulum rod with its counterweights.",
                pl.m2,
            ),
            (
                "l0",
                "l0",
                "m",
                "Pivot to the sliding rod's axis, along the pendulum.",
                pl.l0,
            ),
            (
                "lc",
                "lc",
                "m",
                "Pivot to the pendulum rod's centre of mass (negative: below the pivot).",
                pl.lc,
            ),
            (
                "j1",
                "J1",
                "kg m^2",
                "Inertia of the sliding rod about its own centre.",
                pl.j1,
            ),
            (
                "j2",
                "J2",
                "kg m^2",
                "Inertia of the pendulum rod about its own centre.",
                pl.j2,
            ),
            ("g", "g", "m/s^2", "Gravity.", pl.g),
            (
                "friction_s",
                "friction s",
                "N s/m",
                "Viscous friction on the slide.",
                pl.friction_s,
            ),
            (
                "friction_theta",
                "friction theta",
                "N m s/rad",
                "Viscous friction on the pivot.",
                pl.friction_theta,
            ),
            (
                "slide_limit",
                "slide limit",
                "m",
                "Travel of the slide: the limit switches stop the run there.",
                pl.slide_limit,
            ),
            (
                "force_limit",
                "force limit",
                "N",
                "Largest force of the actuator.",
                pl.force_limit,
            ),
            (
                "angle_limit",
                "angle limit",
                "rad",
                "The run counts as fallen beyond this angle.",
                pl.angle_limit,
            ),
        ];
        for (name, label, unit, tip, value) in fields {
            let key = format!("plant.{name}");
            if let Some(v) = self.num(ui, &key, label, unit, tip, value) {
                let mut p = applied.clone();
                set_plant_field(&mut p.plant, name, v);
                if let Some(p) = self.accept(&key, p) {
                    changes.push(Change::Plant(p.plant));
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
        let plant = applied.plant.params();
        let plant_values = [
            plant.m1,
            plant.m2,
            plant.l0,
            plant.lc,
            plant.j1,
            plant.j2,
            plant.g,
            plant.friction_s,
            plant.friction_theta,
        ];
        for (i, (name, value)) in applied.model.fields().into_iter().enumerate() {
            let key = format!("model.{name}");
            ui.push_id(&key, |ui| {
                let mut tied = value.is_none();
                ui.horizontal(|ui| {
                    if ui
                        .checkbox(&mut tied, format!("{name} tied to plant"))
                        .changed()
                    {
                        let mut p = applied.clone();
                        set_model_field(
                            &mut p,
                            name,
                            if tied { None } else { Some(plant_values[i]) },
                        );
                        if let Some(p) = self.accept(&key, p) {
                            changes.push(Change::Controller(Box::new(p)));
                        }
                    }
                    if let Some(v) = value {
                        let err = if plant_values[i] != 0.0 {
                            100.0 * (v - plant_values[i]) / plant_values[i].abs()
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
                        name,
                        "",
                        "The controller's own value of this parameter.",
                        v,
                    ) {
                        let mut p = applied.clone();
                        set_model_field(&mut p, name, Some(nv));
                        if let Some(p) = self.accept(&key, p) {
                            changes.push(Change::Controller(Box::new(p)));
                        }
                    }
                }
            });
        }
    }

    fn initial_ui(&mut self, ui: &mut Ui, applied: &Preset, changes: &mut Vec<Change>) {
        let i = applied.initial;
        let fields = [
            ("s", "s", "m", i.s),
            ("s_dot", "s'", "m/s", i.s_dot),
            ("theta", "theta", "rad", i.theta),
            ("theta_dot", "theta'", "rad/s", i.theta_dot),
        ];
        for (name, label, unit, value) in fields {
            let key = format!("initial.{name}");
            if let Some(v) = self.num(
                ui,
                &key,
                label,
                unit,
                "Initial state, used on Reset.",
                value,
            ) {
                let mut p = applied.clone();
                match name {
                    "s" => p.initial.s = v,
                    "s_dot" => p.initial.s_dot = v,
                    "theta" => p.initial.theta = v,
                    _ => p.initial.theta_dot = v,
                }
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
            "Torque of the kick buttons, applied for 50 ms.",
            self.kick,
        ) {
            if v.is_finite() && v.abs() <= 10.0 {
                self.kick = v;
                self.errors.remove("kick");
            } else {
                self.errors.insert(
                    "kick".into(),
                    format!("kick size = {v} refused: must be finite and at most 10 N m"),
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
        for (kind, key, label, unit, tip) in [
            (
                DisturbanceKind::ForceNoise,
                "noise.force",
                "force noise",
                "N",
                "Standard deviation of Gaussian noise added to F every step.",
            ),
            (
                DisturbanceKind::SensorNoise,
                "noise.sensor",
                "sensor noise",
                "",
                "Standard deviation of Gaussian noise on each measured state component.",
            ),
        ] {
            if let Some(v) = self.num(ui, key, label, unit, tip, noise(kind)) {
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

fn set_plant_field(p: &mut PlantConfig, name: &str, v: f64) {
    match name {
        "m1" => p.m1 = v,
        "m2" => p.m2 = v,
        "l0" => p.l0 = v,
        "lc" => p.lc = v,
        "j1" => p.j1 = v,
        "j2" => p.j2 = v,
        "g" => p.g = v,
        "friction_s" => p.friction_s = v,
        "friction_theta" => p.friction_theta = v,
        "slide_limit" => p.slide_limit = v,
        "force_limit" => p.force_limit = v,
        _ => p.angle_limit = v,
    }
}

fn set_model_field(p: &mut Preset, name: &str, v: Option<f64>) {
    let m = &mut p.model;
    match name {
        "m1" => m.m1 = v,
        "m2" => m.m2 = v,
        "l0" => m.l0 = v,
        "lc" => m.lc = v,
        "j1" => m.j1 = v,
        "j2" => m.j2 = v,
        "g" => m.g = v,
        "friction_s" => m.friction_s = v,
        _ => m.friction_theta = v,
    }
}
