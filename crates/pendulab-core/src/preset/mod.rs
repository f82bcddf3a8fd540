//! Presets: the single description of a run (machine and plant, the controller's
//! model, controller, initial state, simulation settings, disturbances).
//!
//! - [`schema`]: the TOML layout, parsed against the machine's description (its
//!   `[plant]`, `[model]` and `[initial]` fields come from the [`MachineSpec`]);
//! - [`validate`]: every rule and range, with messages naming the field, the value and
//!   the rule;
//! - [`overrides`]: `--set KEY=VALUE`;
//! - [`shipped`]: the presets embedded in the binary, and loading files.
//!
//! Every field has a default (the machine's nominal plant under the default NMPC), so
//! a preset only states what differs.

pub mod overrides;
pub mod schema;
pub mod shipped;
pub mod validate;

pub use overrides::apply_override;
pub use schema::{ControllerConfig, ControllerKind, SimulationConfig};
pub use shipped::{shipped, ShippedPreset, SHIPPED};

use crate::control::{Controller, NmpcConfig, Target};
use crate::disturbance::Disturbance;
use crate::family::{self, TrajectoryFamily};
use crate::machine::{self, MachineSpec};
use crate::model::{Model, State, MAX_ETA};
use crate::simulation::{BoundKind, Limits, SectionRule, Setup, Simulation};
use thiserror::Error;

/// Everything that can be wrong with a preset.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PresetError {
    /// The text is not valid TOML.
    #[error("{source_name}:{line}:{column}: {message}")]
    Syntax {
        /// File or preset name.
        source_name: String,
        /// Line (1-based).
        line: usize,
        /// Column (1-based).
        column: usize,
        /// The parser's message.
        message: String,
    },
    /// A field is unknown, missing or of the wrong type.
    #[error("{source_name}{line}: field `{field}`: {message}", line = line.map(|l| format!(":{l}")).unwrap_or_default())]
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
    /// A file that exists but cannot be a preset (not a regular file, too large).
    #[error("{path}: {reason}")]
    File {
        /// The path given.
        path: String,
        /// Why it is refused.
        reason: String,
    },
}

/// A whole preset, resolved on its machine.
#[derive(Clone, Debug, PartialEq)]
pub struct Preset {
    /// Display name.
    pub name: String,
    /// What the preset shows.
    pub description: String,
    /// The machine (`plant.machine`).
    pub machine: &'static MachineSpec,
    /// `[plant]`: the machine's parameters and limits, in
    /// [`MachineSpec::plant_fields`] order.
    pub plant: Vec<f64>,
    /// `[model]`: the controller's own value of each physical parameter, or `None`
    /// where it equals the plant's.
    pub model: Vec<Option<f64>>,
    /// The controller.
    pub controller: ControllerConfig,
    /// `[initial]`: the initial state (CSV order).
    pub initial: State,
    /// `initial.t`: the time the run starts at (s; a branch from a moment of a run).
    pub start_time: f64,
    /// Simulation settings.
    pub simulation: SimulationConfig,
    /// Disturbances.
    pub disturbances: Vec<Disturbance>,
}

impl Default for Preset {
    fn default() -> Self {
        Self::nominal(machine::MACHINES[0])
    }
}

impl Preset {
    /// The machine's nominal plant under the default NMPC, at rest upright.
    pub fn nominal(machine: &'static MachineSpec) -> Self {
        let controller = ControllerConfig {
            targets: vec![Target::origin(machine.n_eta())],
            ..ControllerConfig::default()
        };
        Self {
            name: machine.name.into(),
            description: String::new(),
            machine,
            plant: machine.default_plant(),
            model: vec![None; machine.params.len()],
            controller,
            initial: State::zeros(),
            start_time: 0.0,
            simulation: SimulationConfig::default(),
            disturbances: Vec::new(),
        }
    }

    /// Parse, override and validate a preset's text. `source_name` names it in errors.
    pub fn from_toml(
        text: &str,
        source_name: &str,
        overrides: &[String],
    ) -> Result<Self, PresetError> {
        let preset = schema::parse(text, source_name, overrides)?;
        preset.validate()?;
        Ok(preset)
    }

    /// A shipped preset by name, or a file by path, with overrides, validated.
    pub fn load(name_or_path: &str, overrides: &[String]) -> Result<Self, PresetError> {
        let (text, source) = shipped::read(name_or_path)?;
        Self::from_toml(&text, &source, overrides)
    }

    /// The preset as TOML text (what Save writes).
    pub fn to_toml(&self) -> String {
        schema::to_toml(self)
    }

    /// A `[plant]` value by name.
    pub fn plant_value(&self, name: &str) -> Option<f64> {
        self.machine.plant_index(name).map(|i| self.plant[i])
    }

    /// Set a `[plant]` value by name; `false` if the machine has no such field.
    pub fn set_plant(&mut self, name: &str, v: f64) -> bool {
        match self.machine.plant_index(name) {
            Some(i) => {
                self.plant[i] = v;
                true
            }
            None => false,
        }
    }

    /// The plant's physical parameters (description order).
    pub fn plant_params(&self) -> &[f64] {
        &self.plant[..self.machine.params.len()]
    }

    /// The controller's model parameters: its own where set, the plant's elsewhere.
    pub fn model_params(&self) -> Vec<f64> {
        self.model
            .iter()
            .zip(self.plant_params())
            .map(|(m, p)| m.unwrap_or(*p))
            .collect()
    }

    /// The limits in force.
    pub fn limits(&self) -> Limits {
        self.machine.limits(&self.plant)
    }

    /// `Q` per entry of eta (two weights mean angles and rates for every coordinate).
    pub fn eta_q(&self) -> [f64; MAX_ETA] {
        let n = self.machine.n_eta();
        let q = &self.controller.q;
        let mut out = [0.0; MAX_ETA];
        for (i, o) in out.iter_mut().enumerate().take(n) {
            *o = if q.len() == n { q[i] } else { q[i % 2] };
        }
        out
    }

    /// The plant model.
    pub fn plant_model(&self) -> Box<dyn Model> {
        self.machine.model(self.plant_params())
    }

    /// The controller's model.
    pub fn controller_model(&self) -> Box<dyn Model> {
        self.machine.model(&self.model_params())
    }

    /// The target sequence.
    pub fn targets(&self) -> &[Target] {
        &self.controller.targets
    }

    /// Trajectory parameter columns written for this preset (0 in open loop).
    pub fn output_params(&self) -> usize {
        match self.controller.kind {
            ControllerKind::Nmpc => self.controller.n_params,
            ControllerKind::None => 0,
        }
    }

    /// The NMPC settings.
    pub fn nmpc_config(&self) -> NmpcConfig {
        let c = &self.controller;
        let limits = self.limits();
        let bound = |k| limits.actuated.filter(|b| b.kind == k).map(|b| b.value);
        NmpcConfig {
            tau_c: c.tau_c,
            n_params: c.n_params,
            p_bound: c.p_bound,
            q: self.eta_q(),
            targets: c.targets.clone(),
            kp: c.kp,
            kd: c.kd,
            prediction_steps: c.prediction_steps,
            max_iterations: c.max_iterations,
            stroke_limit: bound(BoundKind::Stroke),
            speed_limit: bound(BoundKind::Speed),
            input_limit: limits.input,
            stroke_margin: c.stroke_margin,
            cyclic: self.machine.actuated().cyclic,
            zoh_compensation: c.zoh_compensation,
            dt: self.simulation.dt,
        }
    }

    /// The trajectory family (the preset must be valid).
    pub fn family(&self) -> Box<dyn TrajectoryFamily> {
        family::by_name(&self.controller.family, self.controller.n_params)
            .expect("validated presets name a known family and np")
    }

    /// The controller (the preset must be valid).
    pub fn build_controller(&self) -> Controller {
        match self.controller.kind {
            ControllerKind::None => Controller::None {
                tau_c: self.controller.tau_c,
            },
            ControllerKind::Nmpc => Controller::Nmpc((self.machine.builders.nmpc)(
                &self.model_params(),
                self.family(),
                self.nmpc_config(),
            )),
        }
    }

    /// How the section is scored.
    pub fn section_rule(&self) -> SectionRule {
        SectionRule {
            q: self.eta_q(),
            n_eta: self.machine.n_eta(),
            targets: match self.controller.kind {
                ControllerKind::Nmpc => self.controller.targets.clone(),
                ControllerKind::None => vec![Target::origin(self.machine.n_eta())],
            },
        }
    }

    /// The simulation this preset describes (the preset must be valid).
    pub fn build(&self) -> Simulation {
        Simulation::new(Setup {
            plant: self.plant_model(),
            limits: self.limits(),
            controller: self.build_controller(),
            disturbances: self.disturbances.clone(),
            seed: self.simulation.seed,
            initial: self.initial,
            dt: self.simulation.dt,
            start: self.start_time,
            duration: self.simulation.duration,
            section: self.section_rule(),
        })
    }

    /// The value of an `[initial]` field by name (`<coordinate>` or `<coordinate>_dot`).
    pub fn initial_value(&self, name: &str) -> Option<f64> {
        self.machine
            .state_names()
            .iter()
            .position(|n| n == name)
            .map(|i| self.initial[i])
    }

    /// Set an `[initial]` field by name; `false` if the machine has no such field.
    pub fn set_initial(&mut self, name: &str, v: f64) -> bool {
        match self.machine.state_names().iter().position(|n| n == name) {
            Some(i) => {
                self.initial[i] = v;
                true
            }
            None => false,
        }
    }
}
