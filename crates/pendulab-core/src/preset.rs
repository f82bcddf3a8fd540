//! Presets: the TOML schema, `--set` overrides, validation, and the shipped presets.
//!
//! A preset is the single description of a run: plant, the controller's model,
//! controller, initial state, simulation settings and disturbances. Every field has a
//! default (the nominal ECP 505 under the default NMPC) so a preset only states what
//! differs. [`Preset::validate`] checks every rule and names the field, the value and
//! the rule when one is broken.

use crate::control::{Controller, Nmpc, NmpcConfig, Target};
use crate::disturbance::{Disturbance, DisturbanceKind};
use crate::family::{self, TrajectoryFamily, FAMILY_NAMES, MAX_PARAMS};
use crate::model::{Ecp505, Ecp505Params, State};
use crate::simulation::{Limits, Simulation};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Everything that can be wrong with a preset.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PresetError {
    /// The text is not valid TOML.
    #[error("{source_name}: {message}")]
    Syntax {
        /// File or preset name.
        source_name: String,
        /// The parser's message (with line and column).
        message: String,
    },
    /// A field is unknown, missing or of the wrong type.
    #[error("{source_name}{line}: field `{field}`: {message}", line = line.map(|l| format!(" (line {l})")).unwrap_or_default())]
    Field {
        /// File or preset name.
        source_name: String,
        /// Dotted path of the field.
        field: String,
        /// Line of the offending text, when known.
        line: Option<usize>,
        /// What is wrong.
        message: String,
    },
    /// A value breaks a rule.
    #[error("`{field}` = {value}: {rule}")]
    Invalid {
        /// Dotted path of the field.
        field: String,
        /// The value given.
        value: String,
        /// The rule it breaks.
        rule: String,
    },
    /// A `--set KEY=VALUE` override that cannot be applied.
    #[error("--set {spec}: {message}")]
    Override {
        /// The override as given.
        spec: String,
        /// What is wrong.
        message: String,
    },
    /// Neither a shipped preset nor a readable file.
    #[error("unknown preset `{name}`: not a shipped preset ({shipped}) and not a readable file ({reason})")]
    Unknown {
        /// The name given.
        name: String,
        /// Shipped preset names.
        shipped: String,
        /// Why the file could not be read.
        reason: String,
    },
}

/// The plant: physical parameters and limits (`[plant]`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlantConfig {
    /// Mass of the sliding rod with its end weights (kg).
    pub m1: f64,
    /// Mass of the pendulum rod with its counterweights (kg).
    pub m2: f64,
    /// Pivot to sliding-rod axis (m).
    pub l0: f64,
    /// Pivot to pendulum centre of mass, positive upward (m).
    pub lc: f64,
    /// Inertia of the sliding rod about its centre (kg m^2).
    pub j1: f64,
    /// Inertia of the pendulum rod about its centre (kg m^2).
    pub j2: f64,
    /// Gravity (m/s^2).
    pub g: f64,
    /// Viscous friction on the slide (N s/m).
    pub friction_s: f64,
    /// Viscous friction on the pivot (N m s/rad).
    pub friction_theta: f64,
    /// Slide travel limit (m).
    pub slide_limit: f64,
    /// Actuator force limit (N).
    pub force_limit: f64,
    /// Fall angle (rad).
    pub angle_limit: f64,
}

impl Default for PlantConfig {
    fn default() -> Self {
        let p = Ecp505Params::NOMINAL;
        let l = Limits::default();
        Self {
            m1: p.m1,
            m2: p.m2,
            l0: p.l0,
            lc: p.lc,
            j1: p.j1,
            j2: p.j2,
            g: p.g,
            friction_s: p.friction_s,
            friction_theta: p.friction_theta,
            slide_limit: l.slide_limit,
            force_limit: l.force_limit,
            angle_limit: l.angle_limit,
        }
    }
}

impl PlantConfig {
    /// The physical parameters.
    pub fn params(&self) -> Ecp505Params {
        Ecp505Params {
            m1: self.m1,
            m2: self.m2,
            l0: self.l0,
            lc: self.lc,
            j1: self.j1,
            j2: self.j2,
            g: self.g,
            friction_s: self.friction_s,
            friction_theta: self.friction_theta,
        }
    }

    /// The limits.
    pub fn limits(&self) -> Limits {
        Limits {
            slide_limit: self.slide_limit,
            force_limit: self.force_limit,
            angle_limit: self.angle_limit,
        }
    }
}

/// The controller's model (`[model]`): any field left out equals the plant's.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModelConfig {
    /// `m1` (kg).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub m1: Option<f64>,
    /// `m2` (kg).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub m2: Option<f64>,
    /// `l0` (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub l0: Option<f64>,
    /// `lc` (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lc: Option<f64>,
    /// `J1` (kg m^2).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub j1: Option<f64>,
    /// `J2` (kg m^2).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub j2: Option<f64>,
    /// `g` (m/s^2).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub g: Option<f64>,
    /// Slide friction (N s/m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub friction_s: Option<f64>,
    /// Pivot friction (N m s/rad).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub friction_theta: Option<f64>,
}

impl ModelConfig {
    /// The model's parameters, taking the plant's where a field is unset.
    pub fn resolve(&self, plant: &Ecp505Params) -> Ecp505Params {
        Ecp505Params {
            m1: self.m1.unwrap_or(plant.m1),
            m2: self.m2.unwrap_or(plant.m2),
            l0: self.l0.unwrap_or(plant.l0),
            lc: self.lc.unwrap_or(plant.lc),
            j1: self.j1.unwrap_or(plant.j1),
            j2: self.j2.unwrap_or(plant.j2),
            g: self.g.unwrap_or(plant.g),
            friction_s: self.friction_s.unwrap_or(plant.friction_s),
            friction_theta: self.friction_theta.unwrap_or(plant.friction_theta),
        }
    }

    /// Named fields, for validation and for the GUI (`name`, value if set).
    pub fn fields(&self) -> [(&'static str, Option<f64>); 9] {
        [
            ("m1", self.m1),
            ("m2", self.m2),
            ("l0", self.l0),
            ("lc", self.lc),
            ("j1", self.j1),
            ("j2", self.j2),
            ("g", self.g),
            ("friction_s", self.friction_s),
            ("friction_theta", self.friction_theta),
        ]
    }
}

/// Which controller runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// The low-dimensional NMPC.
    #[default]
    Nmpc,
    /// No control: `F = 0`.
    None,
}

/// The controller (`[controller]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerConfig {
    /// "nmpc" or "none".
    pub kind: ControllerKind,
    /// Decision period `tau_c` (s), a whole number of plant steps.
    pub tau_c: f64,
    /// Trajectory family name.
    pub family: String,
    /// Free parameters `np` (1 to 3).
    pub n_params: usize,
    /// Parameter box half-width (m).
    pub p_bound: f64,
    /// Diagonal of `Q`.
    pub q: [f64; 2],
    /// Target sequence, cycled one per interval.
    pub targets: Vec<Target>,
    /// Tracking stiffness (1/s^2).
    pub kp: f64,
    /// Tracking damping (1/s).
    pub kd: f64,
    /// RK4 steps per prediction.
    pub prediction_steps: usize,
    /// Most optimiser iterations per decision.
    pub max_iterations: usize,
    /// Stroke kept free of the predicted reference for tracking error (m).
    pub stroke_margin: f64,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        let n = NmpcConfig::default();
        Self {
            kind: ControllerKind::Nmpc,
            tau_c: n.tau_c,
            family: "hermite-bump".into(),
            n_params: n.n_params,
            p_bound: n.p_bound,
            q: n.q,
            targets: n.targets,
            kp: n.kp,
            kd: n.kd,
            prediction_steps: n.prediction_steps,
            max_iterations: n.max_iterations,
            stroke_margin: n.stroke_margin,
        }
    }
}

/// The initial state (`[initial]`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InitialConfig {
    /// `s` (m).
    pub s: f64,
    /// `s'` (m/s).
    pub s_dot: f64,
    /// `theta` (rad).
    pub theta: f64,
    /// `theta'` (rad/s).
    pub theta_dot: f64,
}

impl InitialConfig {
    /// As a state vector.
    pub fn state(&self) -> State {
        State::new(self.s, self.s_dot, self.theta, self.theta_dot)
    }
}

/// Simulation settings (`[simulation]`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimulationConfig {
    /// Plant step (s).
    pub dt: f64,
    /// Run length (s).
    pub duration: f64,
    /// Seed of all noise.
    pub seed: u64,
    /// `converged` means each of the last `m` section errors `||eta - eta_f||_Q` is below this.
    pub tolerance: f64,
}

impl Default for SimulationConfig {
    fn default() -> Self {
        Self {
            dt: 0.001,
            duration: 10.0,
            seed: 1,
            tolerance: 1e-3,
        }
    }
}

/// A whole preset file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Preset {
    /// Display name.
    pub name: String,
    /// What the preset shows.
    #[serde(default)]
    pub description: String,
    /// The plant.
    #[serde(default)]
    pub plant: PlantConfig,
    /// The controller's model of the plant.
    #[serde(default)]
    pub model: ModelConfig,
    /// The controller.
    #[serde(default)]
    pub controller: ControllerConfig,
    /// Initial state.
    #[serde(default)]
    pub initial: InitialConfig,
    /// Simulation settings.
    #[serde(default)]
    pub simulation: SimulationConfig,
    /// Disturbances.
    #[serde(default, rename = "disturbance", skip_serializing_if = "Vec::is_empty")]
    pub disturbances: Vec<Disturbance>,
}

impl Default for Preset {
    fn default() -> Self {
        Self {
            name: "ECP 505".into(),
            description: String::new(),
            plant: PlantConfig::default(),
            model: ModelConfig::default(),
            controller: ControllerConfig::default(),
            initial: InitialConfig::default(),
            simulation: SimulationConfig::default(),
            disturbances: Vec::new(),
        }
    }
}

/// A preset shipped with pendulab (embedded in the binary).
#[derive(Clone, Copy, Debug)]
pub struct ShippedPreset {
    /// Name used on the command line and in the app.
    pub name: &'static str,
    /// TOML text.
    pub text: &'static str,
}

macro_rules! shipped {
    ($($name:literal),* $(,)?) => {
        &[$(ShippedPreset { name: $name, text: include_str!(concat!("../../../presets/", $name, ".toml")) }),*]
    };
}

/// Every shipped preset; the first is the app's default.
pub const SHIPPED: &[ShippedPreset] = shipped!(
    "ecp505-stabilize",
    "ecp505-deadbeat",
    "ecp505-robust",
    "ecp505-disturbance",
    "ecp505-limit-cycle",
    "ecp505-open-loop",
);

/// The shipped preset of this name.
pub fn shipped(name: &str) -> Option<&'static ShippedPreset> {
    SHIPPED.iter().find(|p| p.name == name)
}

/// The first line of a parser message (the rest repeats the path).
fn first_line(message: &str) -> String {
    message
        .lines()
        .next()
        .unwrap_or_default()
        .trim_end()
        .to_string()
}

/// Line number (1-based) of byte offset `at` in `text`.
fn line_of(text: &str, at: usize) -> usize {
    text[..at.min(text.len())].matches('\n').count() + 1
}

impl Preset {
    /// Parse, override and validate a preset's text. `source_name` names it in errors.
    pub fn from_toml(
        text: &str,
        source_name: &str,
        overrides: &[String],
    ) -> Result<Self, PresetError> {
        let mut table: toml::Table =
            text.parse()
                .map_err(|e: toml::de::Error| PresetError::Syntax {
                    source_name: source_name.into(),
                    message: e.to_string().trim_end().to_string(),
                })?;
        for spec in overrides {
            apply_override(&mut table, spec)?;
        }
        let preset: Preset =
            serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
                let field = e.path().to_string();
                // The line, from the text itself when the fault is in the file.
                let line = toml::from_str::<Preset>(text)
                    .err()
                    .and_then(|te| te.span())
                    .map(|span| line_of(text, span.start));
                PresetError::Field {
                    source_name: source_name.into(),
                    field,
                    line,
                    message: first_line(&e.into_inner().to_string()),
                }
            })?;
        preset.validate()?;
        Ok(preset)
    }

    /// A shipped preset by name, or a file by path, with overrides, validated.
    pub fn load(name_or_path: &str, overrides: &[String]) -> Result<Self, PresetError> {
        if let Some(p) = shipped(name_or_path) {
            return Self::from_toml(p.text, p.name, overrides);
        }
        match std::fs::read_to_string(name_or_path) {
            Ok(text) => Self::from_toml(&text, name_or_path, overrides),
            Err(e) => Err(PresetError::Unknown {
                name: name_or_path.into(),
                shipped: SHIPPED
                    .iter()
                    .map(|p| p.name)
                    .collect::<Vec<_>>()
                    .join(", "),
                reason: e.to_string(),
            }),
        }
    }

    /// The preset as TOML text (what Save writes).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a preset always serialises")
    }

    /// Check every rule; the first broken one is returned.
    pub fn validate(&self) -> Result<(), PresetError> {
        let p = &self.plant;
        positive("plant.m1", p.m1, "a mass must be positive")?;
        positive("plant.m2", p.m2, "a mass must be positive")?;
        positive(
            "plant.l0",
            p.l0,
            "a length from the pivot to the slide must be positive",
        )?;
        finite("plant.lc", p.lc)?;
        positive("plant.j1", p.j1, "an inertia must be positive")?;
        positive("plant.j2", p.j2, "an inertia must be positive")?;
        positive("plant.g", p.g, "gravity must be positive")?;
        non_negative(
            "plant.friction_s",
            p.friction_s,
            "friction cannot be negative",
        )?;
        non_negative(
            "plant.friction_theta",
            p.friction_theta,
            "friction cannot be negative",
        )?;
        positive(
            "plant.slide_limit",
            p.slide_limit,
            "the slide travel must be positive",
        )?;
        positive(
            "plant.force_limit",
            p.force_limit,
            "the force limit must be positive",
        )?;
        positive(
            "plant.angle_limit",
            p.angle_limit,
            "the fall angle must be positive",
        )?;
        rule(
            "plant.angle_limit",
            p.angle_limit,
            p.angle_limit <= std::f64::consts::PI,
            "the fall angle must be at most pi rad",
        )?;

        for (name, value) in self.model.fields() {
            if let Some(v) = value {
                let field = format!("model.{name}");
                if name.starts_with("friction") {
                    non_negative(&field, v, "friction cannot be negative")?;
                } else if name == "lc" {
                    finite(&field, v)?;
                } else {
                    positive(
                        &field,
                        v,
                        "masses, lengths, inertias and gravity must be positive",
                    )?;
                }
            }
        }

        let s = &self.simulation;
        positive("simulation.dt", s.dt, "the plant step must be positive")?;
        rule(
            "simulation.dt",
            s.dt,
            s.dt <= 0.05,
            "the plant step must be at most 0.05 s",
        )?;
        positive(
            "simulation.duration",
            s.duration,
            "the duration must be positive",
        )?;
        rule(
            "simulation.duration",
            s.duration,
            s.duration / s.dt <= 1e9,
            "at most 1e9 plant steps (duration / dt)",
        )?;
        positive(
            "simulation.tolerance",
            s.tolerance,
            "the convergence tolerance must be positive",
        )?;

        let c = &self.controller;
        positive("controller.tau_c", c.tau_c, "tau_c must be positive")?;
        rule(
            "controller.tau_c",
            c.tau_c,
            c.tau_c > 2.0 * s.dt,
            &format!(
                "tau_c must be more than two plant steps (2 dt = {} s)",
                2.0 * s.dt
            ),
        )?;
        let ratio = c.tau_c / s.dt;
        rule(
            "controller.tau_c",
            c.tau_c,
            (ratio - ratio.round()).abs() <= 1e-6 * ratio.max(1.0),
            &format!(
                "tau_c must be a whole number of plant steps (dt = {} s)",
                s.dt
            ),
        )?;
        if c.kind == ControllerKind::Nmpc {
            if !FAMILY_NAMES.contains(&c.family.as_str()) {
                return Err(invalid(
                    "controller.family",
                    format!("{:?}", c.family),
                    format!(
                        "unknown trajectory family; known: {}",
                        FAMILY_NAMES.join(", ")
                    ),
                ));
            }
            if !(1..=MAX_PARAMS).contains(&c.n_params) {
                return Err(invalid(
                    "controller.n_params",
                    c.n_params.to_string(),
                    format!("np must be between 1 and {MAX_PARAMS}"),
                ));
            }
            positive(
                "controller.p_bound",
                c.p_bound,
                "the parameter box must have positive width",
            )?;
            for (i, q) in c.q.iter().enumerate() {
                positive(
                    &format!("controller.q[{i}]"),
                    *q,
                    "Q = diag(q) must be positive definite: every entry must be > 0",
                )?;
            }
            if c.targets.is_empty() {
                return Err(invalid(
                    "controller.targets",
                    "[]".into(),
                    "at least one target is needed".into(),
                ));
            }
            for (i, t) in c.targets.iter().enumerate() {
                for (j, v) in t.xi_f.iter().chain(t.eta_f.iter()).enumerate() {
                    let name = if j < 2 { "xi_f" } else { "eta_f" };
                    finite(&format!("controller.targets[{i}].{name}[{}]", j % 2), *v)?;
                }
                rule(
                    &format!("controller.targets[{i}].xi_f[0]"),
                    t.xi_f[0],
                    t.xi_f[0].abs() < p.slide_limit,
                    "the target slide position must lie inside the travel limits",
                )?;
                rule(
                    &format!("controller.targets[{i}].eta_f[0]"),
                    t.eta_f[0],
                    t.eta_f[0].abs() < p.angle_limit,
                    "the target angle must lie inside the fall angle",
                )?;
            }
            non_negative("controller.kp", c.kp, "kp cannot be negative")?;
            non_negative("controller.kd", c.kd, "kd cannot be negative")?;
            if !(1..=100_000).contains(&c.prediction_steps) {
                return Err(invalid(
                    "controller.prediction_steps",
                    c.prediction_steps.to_string(),
                    "must be between 1 and 100000".into(),
                ));
            }
            if !(1..=1000).contains(&c.max_iterations) {
                return Err(invalid(
                    "controller.max_iterations",
                    c.max_iterations.to_string(),
                    "must be between 1 and 1000".into(),
                ));
            }
            non_negative(
                "controller.stroke_margin",
                c.stroke_margin,
                "cannot be negative",
            )?;
            rule(
                "controller.stroke_margin",
                c.stroke_margin,
                c.stroke_margin < p.slide_limit,
                "must be smaller than plant.slide_limit",
            )?;
        }

        let i = &self.initial;
        finite("initial.s", i.s)?;
        finite("initial.s_dot", i.s_dot)?;
        finite("initial.theta", i.theta)?;
        finite("initial.theta_dot", i.theta_dot)?;
        rule(
            "initial.s",
            i.s,
            i.s.abs() < p.slide_limit,
            "the slide must start inside its travel limits",
        )?;
        rule(
            "initial.theta",
            i.theta,
            i.theta.abs() <= p.angle_limit,
            "the pendulum must start within the fall angle",
        )?;

        for (k, d) in self.disturbances.iter().enumerate() {
            let f = |name: &str| format!("disturbance[{k}].{name}");
            non_negative(&f("at"), d.at, "a disturbance cannot start before t = 0")?;
            non_negative(&f("length"), d.length, "a duration cannot be negative")?;
            finite(&f("magnitude"), d.magnitude)?;
            match d.kind {
                DisturbanceKind::Impulse => {
                    positive(&f("length"), d.length, "an impulse needs a positive length")?
                }
                DisturbanceKind::ForceNoise | DisturbanceKind::SensorNoise => non_negative(
                    &f("magnitude"),
                    d.magnitude,
                    "a noise standard deviation cannot be negative",
                )?,
                DisturbanceKind::Step => {}
            }
            if let Some(std) = d.std {
                for (j, v) in std.iter().enumerate() {
                    non_negative(
                        &f(&format!("std[{j}]")),
                        *v,
                        "a noise standard deviation cannot be negative",
                    )?;
                }
            }
        }
        Ok(())
    }

    /// The plant model.
    pub fn plant_model(&self) -> Ecp505 {
        Ecp505::new(self.plant.params())
    }

    /// The controller's model.
    pub fn controller_model(&self) -> Ecp505 {
        Ecp505::new(self.model.resolve(&self.plant.params()))
    }

    /// The NMPC settings.
    pub fn nmpc_config(&self) -> NmpcConfig {
        let c = &self.controller;
        NmpcConfig {
            tau_c: c.tau_c,
            n_params: c.n_params,
            p_bound: c.p_bound,
            q: c.q,
            targets: c.targets.clone(),
            kp: c.kp,
            kd: c.kd,
            prediction_steps: c.prediction_steps,
            max_iterations: c.max_iterations,
            slide_limit: self.plant.slide_limit,
            force_limit: self.plant.force_limit,
            stroke_margin: c.stroke_margin,
        }
    }

    /// The trajectory family (the preset must be valid).
    pub fn family(&self) -> Box<dyn TrajectoryFamily> {
        family::by_name(&self.controller.family, self.controller.n_params)
            .expect("validated presets name a known family and np")
    }

    /// The controller (the preset must be valid).
    pub fn build_controller(&self) -> Controller<Ecp505> {
        match self.controller.kind {
            ControllerKind::None => Controller::None {
                tau_c: self.controller.tau_c,
            },
            ControllerKind::Nmpc => Controller::Nmpc(Box::new(Nmpc::new(
                self.controller_model(),
                self.family(),
                self.nmpc_config(),
            ))),
        }
    }

    /// The simulation this preset describes (the preset must be valid).
    pub fn build(&self) -> Simulation<Ecp505> {
        let targets = match self.controller.kind {
            ControllerKind::Nmpc => self.controller.targets.clone(),
            ControllerKind::None => vec![Target::ORIGIN],
        };
        Simulation::new(
            self.plant_model(),
            self.plant.limits(),
            self.build_controller(),
            self.disturbances.clone(),
            self.simulation.seed,
            self.initial.state(),
            self.simulation.dt,
            self.simulation.duration,
            self.controller.q,
            targets,
        )
    }
}

fn invalid(field: &str, value: String, rule: String) -> PresetError {
    PresetError::Invalid {
        field: field.into(),
        value,
        rule,
    }
}

fn finite(field: &str, v: f64) -> Result<(), PresetError> {
    rule(field, v, v.is_finite(), "must be a finite number")
}

fn positive(field: &str, v: f64, why: &str) -> Result<(), PresetError> {
    finite(field, v)?;
    rule(field, v, v > 0.0, why)
}

fn non_negative(field: &str, v: f64, why: &str) -> Result<(), PresetError> {
    finite(field, v)?;
    rule(field, v, v >= 0.0, why)
}

fn rule(field: &str, v: f64, ok: bool, why: &str) -> Result<(), PresetError> {
    if ok {
        Ok(())
    } else {
        Err(invalid(field, format!("{v}"), why.into()))
    }
}

/// Apply one `KEY=VALUE` override (dotted TOML path; numeric segments index arrays).
pub fn apply_override(table: &mut toml::Table, spec: &str) -> Result<(), PresetError> {
    let err = |message: String| PresetError::Override {
        spec: spec.into(),
        message,
    };
    let (key, raw) = spec
        .split_once('=')
        .ok_or_else(|| err("expected KEY=VALUE, e.g. plant.m2=1.7".into()))?;
    let (key, raw) = (key.trim(), raw.trim());
    if key.is_empty() || key.split('.').any(str::is_empty) {
        return Err(err(
            "the key must be a dotted path such as controller.tau_c".into(),
        ));
    }
    // A TOML literal if it parses as one (numbers, booleans, arrays, inline tables),
    // otherwise a bare string (so `controller.kind=none` works).
    let value = match format!("v = {raw}").parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").expect("just parsed"),
        Err(_) => toml::Value::String(raw.to_string()),
    };
    let segments: Vec<&str> = key.split('.').collect();
    let mut node = table;
    for (i, seg) in segments.iter().enumerate() {
        let last = i + 1 == segments.len();
        let next_is_index = !last && segments[i + 1].parse::<usize>().is_ok();
        if last {
            node.insert((*seg).to_string(), value);
            return Ok(());
        }
        let entry = node.entry(seg.to_string()).or_insert_with(|| {
            if next_is_index {
                toml::Value::Array(Vec::new())
            } else {
                toml::Value::Table(toml::Table::new())
            }
        });
        if next_is_index {
            let idx: usize = segments[i + 1].parse().expect("checked above");
            let toml::Value::Array(arr) = entry else {
                return Err(err(format!(
                    "`{}` is not an array",
                    segments[..=i].join(".")
                )));
            };
            if idx > arr.len() {
                return Err(err(format!(
                    "index {idx} is past the end of `{}` (length {})",
                    segments[..=i].join("."),
                    arr.len()
                )));
            }
            if idx == arr.len() {
                arr.push(toml::Value::Table(toml::Table::new()));
            }
            if i + 2 == segments.len() {
                arr[idx] = value;
                return Ok(());
            }
            let toml::Value::Table(t) = &mut arr[idx] else {
                return Err(err(format!(
                    "`{}` is not a table",
                    segments[..=i + 1].join(".")
                )));
            };
            // Continue below the indexed element: skip the index segment.
            return apply_rest(t, &segments[i + 2..], value, spec);
        }
        let toml::Value::Table(t) = entry else {
            return Err(err(format!(
                "`{}` is not a table",
                segments[..=i].join(".")
            )));
        };
        node = t;
    }
    Ok(())
}

/// The rest of an override path below an array element.
fn apply_rest(
    table: &mut toml::Table,
    rest: &[&str],
    value: toml::Value,
    spec: &str,
) -> Result<(), PresetError> {
    let key = rest.join(".");
    let raw = toml::to_string(&toml::Table::from_iter([("v".to_string(), value)]))
        .expect("a value serialises");
    let raw = raw.trim_start_matches("v = ").trim_end();
    apply_override(table, &format!("{key}={raw}")).map_err(|e| match e {
        PresetError::Override { message, .. } => PresetError::Override {
            spec: spec.into(),
            message,
        },
        other => other,
    })
}
