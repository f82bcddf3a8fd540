//! Presets: the single description of a run (machine and plant, the controller's
//! model, controller, initial state, simulation settings, disturbances).
//!
//! - [`schema`]: the TOML layout, parsed against the machine's description (its
//!   `[plant]`, `[model]` and `[initial]` fields come from the [`MachineSpec`]);
//! - [`validate`]: every rule and range, with messages naming the field, the value and
//!   the rule;
//! - [`overrides`]: `--set KEY=VALUE`;
//! - [`settings`]: every field of `[controller]` and `[simulation]` described once
//!   (key, label, unit, range and rule, help, which controllers read it);
//! - [`shipped`]: the presets embedded in the binary, and loading files.
//!
//! Every field has a default (the machine's nominal plant under the default NMPC), so
//! a preset only states what differs.

pub mod diff;
pub mod overrides;
pub mod schema;
pub mod settings;
pub mod shipped;
pub mod validate;

pub use overrides::{apply_override, split_list, variant_label};
pub use schema::{CatchKind, ControllerConfig, ControllerKind, SimulationConfig};
pub use shipped::{shipped, ShippedPreset, SHIPPED};

use crate::control::{Controller, Lqr, NmpcConfig, SwingUpConfig, Target};
use crate::disturbance::Disturbance;
use crate::family::{self, TrajectoryFamily};
use crate::machine::{self, CoordKind, MachineSpec, SwingDefaults};
use crate::model::{Model, State, MAX_DOF, MAX_ETA};
use crate::onboard::{
    CatchSettings, ControllerSettings, EstimatorSettings, LqrSettings, NmpcSettings,
    SensingSettings, Settings as OnboardSettings,
};
use crate::sensing::{Actuator, EstimatorConfig, EstimatorKind, SensingConfig, Sensors};
use crate::simulation::{BoundKind, Limits, SectionRule, SensingLoop, Setup, Simulation};
use thiserror::Error;

/// A filter's prior variance on every state entry before its first sample: wide
/// against any sensor's noise, so the first samples decide.
pub const PRIOR_VARIANCE: f64 = 1.0;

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
    /// A name that is no shipped preset (and no file of that name exists).
    #[error(
        "unknown preset `{name}`: {suggestion}(`pendulab presets` lists the {count} shipped ones)"
    )]
    Unknown {
        /// The name given.
        name: String,
        /// The nearest shipped names, as "did you mean `a` or `b`? ", or empty.
        suggestion: String,
        /// How many presets are shipped.
        count: usize,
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
    /// `[sensors]`, `[actuator]`, `[estimator]` (none set: the controller sees the
    /// exact state and its input reaches the plant as it is).
    pub sensing: SensingConfig,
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
            sensing: SensingConfig::default(),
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

    /// A variant of this preset for a comparison: the same machine, plant, initial state,
    /// disturbances and settings, with `overrides` applied. Only the controller
    /// (`controller.*`) and its model (`model.*`) may differ: anything else would not be
    /// the same experiment.
    pub fn variant(&self, overrides: &[String]) -> Result<Preset, PresetError> {
        for o in overrides {
            let Some((key, value)) = o.split_once('=') else {
                return Err(PresetError::Invalid {
                    field: "variant".into(),
                    value: format!("{o:?}"),
                    rule: "expected KEY=VALUE, e.g. controller.kind=lqr".into(),
                });
            };
            let key = key.trim();
            if !(key.starts_with("controller.") || key.starts_with("model.")) {
                return Err(PresetError::Invalid {
                    field: key.into(),
                    value: value.trim().into(),
                    rule: "a comparison changes the controller (controller.*) or the controller's model (model.*); this would make it another experiment".into(),
                });
            }
        }
        let source = format!("{} with {}", self.name, overrides.join(","));
        Preset::from_toml(&self.to_toml(), &source, overrides)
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

    /// The limits in force (a swing-up turns through the bottom: its angles are unbounded).
    pub fn limits(&self) -> Limits {
        let mut l = self.machine.limits(&self.plant);
        l.angles_bounded = self.controller.kind != ControllerKind::SwingUp;
        l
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

    /// Why the NMPC cannot settle on its target: a single target that is no equilibrium
    /// of the controller's model (its unactuated coordinates accelerate with the actuated
    /// one held at `xi_f`, or it asks an unactuated rate to stay non-zero). The run is
    /// accepted, and then cycles with period `tau_c` about the target instead of
    /// settling; each warning names the entry. A target sequence (a limit cycle) passes
    /// through its targets and is not checked.
    pub fn target_warnings(&self) -> Vec<String> {
        let targets = self.targets();
        if !self.uses_nmpc() || targets.len() != 1 {
            return Vec::new();
        }
        let t = &targets[0];
        let m = self.machine;
        let mut x = crate::model::State::zeros();
        x[0] = t.xi_f[0];
        x[1] = t.xi_f[1];
        for i in 0..t.n_eta {
            x[2 + i] = t.eta_f[i];
        }
        let model = self.controller_model();
        let z = model.pfl(&x, 0.0).z;
        let names = m.state_names();
        let qa = m.actuated();
        let mut out = Vec::new();
        for (i, c) in m.unactuated().iter().enumerate() {
            let rate = t.eta_f[2 * i + 1];
            if rate != 0.0 {
                out.push(format!(
                    "controller.targets.0: eta_f's {} = {rate} is no equilibrium: a moving {} cannot be held, so the run cycles with period tau_c instead of settling",
                    names[3 + 2 * i],
                    c.name
                ));
            } else if z[i].abs() > 1e-6 {
                out.push(format!(
                    "controller.targets.0: no equilibrium of the model: at {} = {}, {} accelerates at {:.3e} {}/s^2 with {} held, so the run cycles with period tau_c instead of settling",
                    qa.name,
                    t.xi_f[0],
                    c.name,
                    z[i],
                    c.unit(),
                    qa.name
                ));
            }
        }
        out
    }

    /// Has a run of these settings converged by now, given its section points so far
    /// and its state now: the summary's rule ([`crate::stats::settled`] on the last
    /// section errors), and, with one target, the machine near it now too (a live view
    /// must not call a run converged the instant a push throws it off). Without a
    /// controller nothing converges.
    pub fn converged_now(&self, section: &[crate::SectionPoint], state: &State) -> bool {
        let m = self.targets().len().max(1);
        let Some(t) = self.targets().get((section.len() + m - 1) % m) else {
            return false;
        };
        let n = self.machine.n_eta();
        let mut e = crate::model::eta(state) - t.eta();
        if !self.limits().angles_bounded {
            for i in (0..n).step_by(2) {
                e[i] = crate::control::wrap_angle(e[i]);
            }
        }
        let now = crate::control::q_norm(&self.eta_q(), &e, n);
        let tol = self.simulation.tolerance;
        let near = m > 1 || now < 10.0 * tol;
        let errors: Vec<f64> = section
            .iter()
            .rev()
            .take(m + 1)
            .rev()
            .map(|p| p.eta_error_q)
            .collect();
        self.controller.kind != ControllerKind::None
            && near
            && crate::stats::settled(&errors, m, tol)
    }

    /// Does the NMPC run (alone, or as the swing-up's catch)?
    pub fn uses_nmpc(&self) -> bool {
        match self.controller.kind {
            ControllerKind::Nmpc => true,
            ControllerKind::SwingUp => self.controller.catch == CatchKind::Nmpc,
            ControllerKind::None | ControllerKind::Lqr => false,
        }
    }

    /// Does the LQR run (alone, or as the swing-up's catch)?
    pub fn uses_lqr(&self) -> bool {
        match self.controller.kind {
            ControllerKind::Lqr => true,
            ControllerKind::SwingUp => self.controller.catch == CatchKind::Lqr,
            ControllerKind::None | ControllerKind::Nmpc => false,
        }
    }

    /// Trajectory parameter columns written for this preset (0 unless the NMPC runs).
    pub fn output_params(&self) -> usize {
        if self.uses_nmpc() {
            self.controller.n_params
        } else {
            0
        }
    }

    /// The equilibrium the LQR holds: the first target's `xi_f` and `eta_f`.
    pub fn lqr_target_state(&self) -> State {
        let t = &self.controller.targets[0];
        let mut x = State::zeros();
        x[0] = t.xi_f[0];
        x[1] = t.xi_f[1];
        for i in 0..self.machine.n_eta() {
            x[2 + i] = t.eta_f[i];
        }
        x
    }

    /// The LQR weights in force: `lqr_q` and `lqr_r`, or their defaults, Bryson's rule
    /// on the machine's scales: `1 / (limit / 2)^2` on a stroke (1 on a free actuated
    /// angle, 0 on a cyclic one), 100 on the unactuated angles (0.1 rad counts like the
    /// full input), 1 on the rates, `1 / (limit / 4)^2` on a wheel's speed, and
    /// `r = 1 / input_limit^2`.
    pub fn lqr_weights(&self) -> (Vec<f64>, f64) {
        let limits = self.limits();
        let m = self.machine;
        let q = self.controller.lqr_q.clone().unwrap_or_else(|| {
            let mut q = Vec::with_capacity(2 * m.dof());
            for (j, c) in m.coordinates.iter().enumerate() {
                let (pos, rate) = if j == 0 {
                    let bound = limits.actuated;
                    let pos = if c.cyclic {
                        0.0
                    } else if let Some(b) = bound.filter(|b| b.kind == BoundKind::Stroke) {
                        4.0 / (b.value * b.value)
                    } else {
                        1.0
                    };
                    let rate = match bound.filter(|b| b.kind == BoundKind::Speed) {
                        Some(b) => 16.0 / (b.value * b.value),
                        None => 1.0,
                    };
                    (pos, rate)
                } else if c.kind == CoordKind::Angle {
                    (100.0, 1.0)
                } else {
                    (1.0, 1.0)
                };
                q.push(pos);
                q.push(rate);
            }
            q
        });
        let r = self
            .controller
            .lqr_r
            .unwrap_or(1.0 / (limits.input * limits.input));
        (q, r)
    }

    /// The LQR of the controller's model at the first target; `Err` names the field at
    /// fault and says why there is none (not an equilibrium, not stabilisable).
    pub fn build_lqr(&self) -> Result<Lqr, (&'static str, String)> {
        let x_f = self.lqr_target_state();
        let cyclic = self.machine.actuated().cyclic;
        let at_target = "controller.targets[0]";
        for (j, c) in self.machine.coordinates.iter().enumerate() {
            if x_f[2 * j + 1] != 0.0 && !(j == 0 && cyclic) {
                return Err((at_target, format!(
                    "the target moves ({}_dot = {}): the LQR needs an equilibrium, a target at rest{}",
                    c.name,
                    x_f[2 * j + 1],
                    if cyclic { " (only a wheel may spin)" } else { "" }
                )));
            }
        }
        let model = self.controller_model();
        crate::control::equilibrium_input(model.as_ref(), &x_f).map_err(|e| (at_target, e))?;
        let (q, r) = self.lqr_weights();
        Lqr::new(model.as_ref(), &x_f, &q, r, cyclic).map_err(|e| {
            let field = match e.cause {
                crate::control::LqrCause::InputWeight => "controller.lqr_r",
                crate::control::LqrCause::StateWeight => "controller.lqr_q",
            };
            (field, e.why)
        })
    }

    /// The swing-up defaults of this machine (the preset must allow a swing-up).
    fn swing_defaults(&self) -> SwingDefaults {
        self.machine.swing_up.unwrap_or(SwingDefaults {
            gain: 1.0,
            accel: 1.0,
            kp: 0.0,
            kd: 0.0,
            catch_region: 0.1,
            actuated: crate::control::CatchActuated::Return,
        })
    }

    /// The swing-up settings in force (the preset's, or the machine's defaults).
    pub fn swing_config(&self) -> SwingUpConfig {
        let c = &self.controller;
        let d = self.swing_defaults();
        let mut wraps = [false; MAX_DOF];
        for (j, coord) in self.machine.coordinates.iter().enumerate() {
            let stroked = j == 0
                && self
                    .limits()
                    .actuated
                    .is_some_and(|b| b.kind == BoundKind::Stroke);
            wraps[j] = coord.kind == CoordKind::Angle && !coord.cyclic && !stroked;
        }
        SwingUpConfig {
            gain: c.swing_gain.unwrap_or(d.gain),
            accel: c.swing_accel.unwrap_or(d.accel),
            kp: c.swing_kp.unwrap_or(d.kp),
            kd: c.swing_kd.unwrap_or(d.kd),
            catch_region: c.catch_region.unwrap_or(d.catch_region),
            q: self.eta_q(),
            target: c.targets[0],
            wraps,
            input_limit: self.limits().input,
            actuated: d.actuated,
            release_angle: self.limits().angle,
            cyclic: self.machine.actuated().cyclic,
            stroke: self
                .limits()
                .actuated
                .filter(|b| b.kind == BoundKind::Stroke)
                .map(|b| b.value),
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

    /// The controller as a board is sent it (the preset must be valid): the desktop
    /// builds its own from the same settings ([`Preset::build_controller`]).
    pub fn controller_settings(&self) -> ControllerSettings {
        let nmpc = || NmpcSettings {
            config: self.nmpc_config(),
            family: self.controller.family.clone(),
        };
        let lqr = || LqrSettings {
            lqr: self
                .build_lqr()
                .expect("validated presets have an LQR at their target"),
            tau_c: self.controller.tau_c,
        };
        match self.controller.kind {
            ControllerKind::None => ControllerSettings::None {
                tau_c: self.controller.tau_c,
            },
            ControllerKind::Nmpc => ControllerSettings::Nmpc(nmpc()),
            ControllerKind::Lqr => ControllerSettings::Lqr(lqr()),
            ControllerKind::SwingUp => ControllerSettings::SwingUp {
                config: self.swing_config(),
                catch: match self.controller.catch {
                    CatchKind::Nmpc => CatchSettings::Nmpc(nmpc()),
                    CatchKind::Lqr => CatchSettings::Lqr(lqr()),
                },
            },
        }
    }

    /// The controller (the preset must be valid).
    pub fn build_controller(&self) -> Controller {
        self.controller_settings()
            .build(self.machine, &self.model_params())
            .expect("validated presets name a known family and np")
    }

    /// Everything a board needs to run this preset's controller (the preset must be
    /// valid).
    pub fn onboard_settings(&self) -> OnboardSettings {
        OnboardSettings {
            machine: self.machine.id.to_string(),
            model: self.model_params(),
            controller: self.controller_settings(),
            sensing: self.sensing_settings(),
            input_limit: self.limits().input,
            dt: self.simulation.dt,
        }
    }

    /// The controller's side of the sensing settings (the preset must be valid).
    pub fn sensing_settings(&self) -> Option<SensingSettings> {
        let s = &self.sensing;
        if !s.is_set() {
            return None;
        }
        let dt = self.simulation.dt;
        let n = 2 * self.machine.dof();
        let kind = s.estimator_kind();
        let estimator = match kind {
            EstimatorKind::Exact => EstimatorSettings::Exact,
            EstimatorKind::Difference => EstimatorSettings::Difference {
                cutoff: s
                    .estimator
                    .as_ref()
                    .map_or(EstimatorConfig::default().cutoff, |e| e.cutoff),
            },
            EstimatorKind::Kalman | EstimatorKind::Ekf => {
                let x_f = self.lqr_target_state();
                let linear_at = (kind == EstimatorKind::Kalman).then(|| {
                    let model = self.controller_model();
                    let u_f = crate::control::equilibrium_input(model.as_ref(), &x_f).expect(
                        "validated presets have an equilibrium at a Kalman filter's target",
                    );
                    (x_f.into(), u_f)
                });
                let mut variance = [0.0; crate::model::STATE_LEN];
                for v in variance.iter_mut().take(n) {
                    *v = PRIOR_VARIANCE;
                }
                EstimatorSettings::Filter {
                    linear_at,
                    process_noise: s.process_noise(n),
                    prior_mean: x_f.into(),
                    prior_variance: variance,
                }
            }
        };
        Some(SensingSettings {
            sensors: s.sensors,
            estimator,
            command_delay: s
                .actuator
                .as_ref()
                .map(|a| crate::sensing::steps(a.delay, dt)),
            dac: s.actuator.as_ref().map(|a| a.resolution),
        })
    }

    /// How the section is scored.
    pub fn section_rule(&self) -> SectionRule {
        SectionRule {
            q: self.eta_q(),
            n_eta: self.machine.n_eta(),
            targets: match self.controller.kind {
                ControllerKind::None => vec![Target::origin(self.machine.n_eta())],
                _ => self.controller.targets.clone(),
            },
            tolerance: self.simulation.tolerance,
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
            sensing: self.sensing_loop(),
        })
    }

    /// The sensors, actuator and estimator at run time (the preset must be valid).
    pub fn sensing_loop(&self) -> Option<SensingLoop> {
        self.sensing_loop_from(&self.initial, 0)
    }

    /// The sensors, actuator and estimator fitted at plant step `step` of a run, the
    /// machine at `state` (a change made while it runs).
    pub fn sensing_loop_from(&self, state: &State, step: u64) -> Option<SensingLoop> {
        let s = &self.sensing;
        if !s.is_set() {
            return None;
        }
        let dt = self.simulation.dt;
        let sensors = s.sensors.map(|c| Sensors::from_step(c, dt, state, step));
        let actuator = s.actuator.as_ref().map(|a| Actuator::new(a, dt));
        let estimator = self.sensing_settings().expect("set above").build_estimator(
            self.machine,
            &self.model_params(),
            dt,
        );
        Some(SensingLoop {
            sensors,
            actuator,
            estimator,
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
