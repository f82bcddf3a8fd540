//! The TOML layout of a preset. `[controller]`, `[simulation]` and `[[disturbance]]`
//! have fixed fields (serde); `[plant]`, `[model]` and `[initial]` are read against the
//! machine's description, so their fields are whatever that machine has.

use super::{Preset, PresetError};
use crate::control::Target;
use crate::disturbance::Disturbance;
use crate::machine::{self, MachineSpec};
use crate::model::State;
use crate::sensing::{ActuatorConfig, Channel, EstimatorConfig, EstimatorKind, SensorsConfig};
use serde::{Deserialize, Serialize};

/// Which controller runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// The low-dimensional NMPC.
    #[default]
    Nmpc,
    /// No control: `u = 0`.
    None,
    /// The LQR of the controller model's linearisation at the first target.
    Lqr,
    /// Energy swing-up, then the `catch` controller near the upright.
    SwingUp,
}

impl ControllerKind {
    /// Every kind, in the order menus list them.
    pub const ALL: [Self; 4] = [Self::Nmpc, Self::Lqr, Self::SwingUp, Self::None];

    /// The kind's name in presets, files and labels.
    pub fn name(self) -> &'static str {
        match self {
            Self::Nmpc => "nmpc",
            Self::None => "none",
            Self::Lqr => "lqr",
            Self::SwingUp => "swing-up",
        }
    }
}

/// The controller that catches a swing-up near the upright.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CatchKind {
    /// The NMPC with the preset's NMPC fields.
    Nmpc,
    /// The LQR with `lqr_q` and `lqr_r`.
    #[default]
    Lqr,
}

impl CatchKind {
    /// The kind's name in presets and labels.
    pub fn name(self) -> &'static str {
        match self {
            Self::Nmpc => "nmpc",
            Self::Lqr => "lqr",
        }
    }
}

/// The controller (`[controller]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerConfig {
    /// "nmpc", "lqr", "swing-up" or "none".
    pub kind: ControllerKind,
    /// Decision period `tau_c` (s), a whole number of plant steps.
    pub tau_c: f64,
    /// Trajectory family name.
    pub family: String,
    /// Free parameters `np` (1 to 4).
    pub n_params: usize,
    /// Parameter box half-width (in the actuated coordinate's unit).
    pub p_bound: f64,
    /// Diagonal of `Q`: two weights (angles, rates; for every unactuated coordinate) or
    /// one per entry of eta in CSV column order.
    pub q: Vec<f64>,
    /// Target sequence, cycled one per interval (default: upright at rest).
    pub targets: Vec<Target>,
    /// Tracking stiffness (1/s^2).
    pub kp: f64,
    /// Tracking damping (1/s).
    pub kd: f64,
    /// RK4 steps per prediction.
    pub prediction_steps: usize,
    /// Most optimiser iterations per decision.
    pub max_iterations: usize,
    /// Room kept between the predicted reference and the actuated limit (its unit).
    pub stroke_margin: f64,
    /// Compute `v` and `Psi` half a plant step ahead (zero-order-hold compensation).
    pub zoh_compensation: bool,
    /// LQR: diagonal weight on the full state, CSV column order (default: see
    /// [`Preset::lqr_weights`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lqr_q: Option<Vec<f64>>,
    /// LQR: weight on the input (default `1 / input_limit^2`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lqr_r: Option<f64>,
    /// Swing-up: the controller that catches near the upright.
    pub catch: CatchKind,
    /// Swing-up: catch when `||wrap(eta) - eta_f||_Q` falls below this; swing again
    /// when an angle falls past `plant.angle_limit` (default: the machine's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub catch_region: Option<f64>,
    /// Swing-up: energy gain `k` (dimensionless; default: the machine's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub swing_gain: Option<f64>,
    /// Swing-up: largest actuated acceleration (unit/s^2; default: the machine's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub swing_accel: Option<f64>,
    /// Swing-up: pull of the actuated coordinate to its target (1/s^2; default: the machine's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub swing_kp: Option<f64>,
    /// Swing-up: damping of the actuated coordinate (1/s; default: the machine's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub swing_kd: Option<f64>,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            kind: ControllerKind::Nmpc,
            tau_c: 0.5,
            family: "hermite-bump".into(),
            n_params: 1,
            p_bound: 0.3,
            q: vec![1.0, 0.1],
            targets: vec![Target::ORIGIN],
            kp: 400.0,
            kd: 40.0,
            prediction_steps: 40,
            max_iterations: 30,
            stroke_margin: 0.005,
            zoh_compensation: false,
            lqr_q: None,
            lqr_r: None,
            catch: CatchKind::Lqr,
            catch_region: None,
            swing_gain: None,
            swing_accel: None,
            swing_kp: None,
            swing_kd: None,
        }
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

/// The tables a preset may have.
const TABLES: &[&str] = &[
    "name",
    "description",
    "plant",
    "model",
    "controller",
    "initial",
    "simulation",
    "disturbance",
    "sensors",
    "actuator",
    "estimator",
];

/// Line and column (1-based) of byte offset `at` in `text`.
fn line_col(text: &str, at: usize) -> (usize, usize) {
    let before = &text[..at.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, column)
}

/// The line of `key` inside table `table` of the text ("" for the top level), if found.
fn locate(text: &str, table: &str, key: &str) -> Option<usize> {
    let mut current = String::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.starts_with('[') {
            current = line
                .trim_matches(|c| c == '[' || c == ']')
                .trim()
                .to_string();
            if !key.is_empty() || current != table {
                continue;
            }
            return Some(i + 1);
        }
        let Some((k, _)) = line.split_once('=') else {
            continue;
        };
        let k = k.trim().trim_matches('"');
        if current == table && k == key {
            return Some(i + 1);
        }
        if current.is_empty() && k == format!("{table}.{key}") {
            return Some(i + 1);
        }
    }
    None
}

/// An override key as a field path: `controller.targets.0.eta_f` is
/// `controller.targets[0].eta_f`.
fn as_field_path(key: &str) -> String {
    let mut out = String::new();
    for seg in key.split('.') {
        if seg.parse::<usize>().is_ok() {
            out.push_str(&format!("[{seg}]"));
        } else {
            if !out.is_empty() {
                out.push('.');
            }
            out.push_str(seg);
        }
    }
    out
}

/// Parser state: the text (for line numbers), its name and the overridden keys (whose
/// faults are not in the text).
struct Ctx<'a> {
    text: &'a str,
    source: &'a str,
    overridden: Vec<String>,
}

impl Ctx<'_> {
    fn field(&self, table: &str, key: &str, message: String) -> PresetError {
        let field = if key.is_empty() {
            table.to_string()
        } else if table.is_empty() {
            key.to_string()
        } else {
            format!("{table}.{key}")
        };
        let from_override = self.overridden.iter().any(|k| {
            field == *k
                || field.starts_with(&format!("{k}."))
                || k.starts_with(&format!("{field}."))
        });
        PresetError::Field {
            source_name: self.source.into(),
            line: if from_override {
                None
            } else {
                locate(self.text, table, key)
            },
            field,
            message,
        }
    }

    /// A number (TOML integer or float).
    fn number(&self, table: &str, key: &str, v: &toml::Value) -> Result<f64, PresetError> {
        match v {
            toml::Value::Float(f) => Ok(*f),
            toml::Value::Integer(i) => Ok(*i as f64),
            other => Err(self.field(
                table,
                key,
                format!("expected a number, found {}", other.type_str()),
            )),
        }
    }

    /// Deserialize a typed part with the path of any fault.
    fn typed<T: serde::de::DeserializeOwned>(
        &self,
        table: &str,
        v: toml::Value,
    ) -> Result<T, PresetError> {
        serde_path_to_error::deserialize(v).map_err(|e| {
            let path = e.path().to_string();
            let key = if path == "." { String::new() } else { path };
            let message = e.into_inner().to_string();
            let first = message.lines().next().unwrap_or_default().trim_end();
            let last = key.rsplit('.').next().unwrap_or_default().to_string();
            let mut err = self.field(table, &key, crate::fmt::message(first));
            if let PresetError::Field { line, field, .. } = &mut err {
                let overridden = self
                    .overridden
                    .iter()
                    .any(|k| k.starts_with(field.as_str()) || field.starts_with(k.as_str()));
                if line.is_none() && !last.is_empty() && !overridden {
                    *line = locate(self.text, table, &last);
                }
            }
            err
        })
    }
}

fn table_of(ctx: &Ctx<'_>, root: &mut toml::Table, name: &str) -> Result<toml::Table, PresetError> {
    match root.remove(name) {
        None => Ok(toml::Table::new()),
        Some(toml::Value::Table(t)) => Ok(t),
        Some(other) => Err(ctx.field(
            "",
            name,
            format!("expected a table, found {}", other.type_str()),
        )),
    }
}

/// Parse a preset's text with overrides against its machine (not yet validated).
pub fn parse(text: &str, source: &str, overrides: &[String]) -> Result<Preset, PresetError> {
    let mut root: toml::Table = text.parse().map_err(|e: toml::de::Error| {
        let (line, column) = e.span().map_or((1, 1), |s| line_col(text, s.start));
        PresetError::Syntax {
            source_name: source.into(),
            line,
            column,
            message: e.message().trim().replace('\n', " "),
        }
    })?;
    for spec in overrides {
        super::apply_override(&mut root, spec)?;
    }
    let ctx = Ctx {
        text,
        source,
        overridden: overrides
            .iter()
            .filter_map(|o| o.split_once('=').map(|(k, _)| as_field_path(k.trim())))
            .collect(),
    };
    if let Some(k) = root.keys().find(|k| !TABLES.contains(&k.as_str())) {
        return Err(ctx.field(
            "",
            k,
            format!("unknown field; a preset has {}", TABLES.join(", ")),
        ));
    }
    let name = match root.remove("name") {
        Some(toml::Value::String(s)) => s,
        Some(other) => {
            return Err(ctx.field(
                "",
                "name",
                format!("expected a string, found {}", other.type_str()),
            ))
        }
        None => return Err(ctx.field("", "name", "missing field `name`".into())),
    };
    let description = match root.remove("description") {
        None => String::new(),
        Some(toml::Value::String(s)) => s,
        Some(other) => {
            return Err(ctx.field(
                "",
                "description",
                format!("expected a string, found {}", other.type_str()),
            ))
        }
    };

    let mut plant = table_of(&ctx, &mut root, "plant")?;
    let machine: &'static MachineSpec = match plant.remove("machine") {
        None => machine::MACHINES[0],
        Some(toml::Value::String(id)) => machine::by_id(&id).ok_or_else(|| {
            ctx.field(
                "plant",
                "machine",
                format!("unknown machine {id:?}; known: {}", machine::ids()),
            )
        })?,
        Some(other) => {
            return Err(ctx.field(
                "plant",
                "machine",
                format!("expected a string, found {}", other.type_str()),
            ))
        }
    };
    let mut preset = Preset::nominal(machine);
    preset.name = name;
    preset.description = description;

    let fields = machine.plant_fields();
    let names = |f: &[crate::machine::Param]| {
        crate::fmt::list(&f.iter().map(|p| p.name).collect::<Vec<_>>())
    };
    for (k, v) in &plant {
        let i = machine.plant_index(k).ok_or_else(|| {
            ctx.field(
                "plant",
                k,
                format!(
                    "unknown field of machine `{}`; its fields: machine, {}",
                    machine.id,
                    names(&fields)
                ),
            )
        })?;
        preset.plant[i] = ctx.number("plant", k, v)?;
    }

    let model = table_of(&ctx, &mut root, "model")?;
    for (k, v) in &model {
        let i = machine.param_index(k).ok_or_else(|| {
            ctx.field(
                "model",
                k,
                format!(
                    "unknown parameter of machine `{}`; the controller's model has {}",
                    machine.id,
                    names(machine.params)
                ),
            )
        })?;
        preset.model[i] = Some(ctx.number("model", k, v)?);
    }

    let initial = table_of(&ctx, &mut root, "initial")?;
    let state_names = machine.state_names();
    for (k, v) in &initial {
        if k == "t" {
            preset.start_time = ctx.number("initial", k, v)?;
            continue;
        }
        let i = state_names.iter().position(|n| n == k).ok_or_else(|| {
            ctx.field(
                "initial",
                k,
                format!(
                    "unknown field of machine `{}`; its state is {} (and t, the start time)",
                    machine.id,
                    crate::fmt::list(&state_names)
                ),
            )
        })?;
        preset.initial[i] = ctx.number("initial", k, v)?;
    }

    let controller = table_of(&ctx, &mut root, "controller")?;
    let has_targets = controller.contains_key("targets");
    preset.controller = ctx.typed("controller", toml::Value::Table(controller))?;
    if !has_targets {
        preset.controller.targets = vec![Target::origin(machine.n_eta())];
    }
    let simulation = table_of(&ctx, &mut root, "simulation")?;
    preset.simulation = ctx.typed("simulation", toml::Value::Table(simulation))?;
    if let Some(list) = root.remove("disturbance") {
        preset.disturbances = ctx.typed::<Vec<Disturbance>>("disturbance", list)?;
    }
    if root.contains_key("sensors") {
        let t = table_of(&ctx, &mut root, "sensors")?;
        preset.sensing.sensors = Some(parse_sensors(&ctx, machine, &t)?);
    }
    if root.contains_key("actuator") {
        let t = table_of(&ctx, &mut root, "actuator")?;
        let mut a = ActuatorConfig::default();
        for (k, v) in &t {
            let field = match k.as_str() {
                "lag" => &mut a.lag,
                "delay" => &mut a.delay,
                "resolution" => &mut a.resolution,
                _ => {
                    return Err(ctx.field(
                        "actuator",
                        k,
                        "unknown field; [actuator] has lag, delay, resolution".into(),
                    ))
                }
            };
            *field = ctx.number("actuator", k, v)?;
        }
        preset.sensing.actuator = Some(a);
    }
    if root.contains_key("estimator") {
        let t = table_of(&ctx, &mut root, "estimator")?;
        let mut e = EstimatorConfig::default();
        if preset.sensing.sensors.is_none() {
            e.kind = EstimatorKind::Exact;
        }
        for (k, v) in &t {
            match k.as_str() {
                "kind" => {
                    let words = EstimatorKind::ALL.map(|k| k.name());
                    e.kind = v.as_str().and_then(EstimatorKind::by_name).ok_or_else(|| {
                        ctx.field(
                            "estimator",
                            k,
                            format!(
                                "expected one of {}, found {v}",
                                words.map(|w| format!("\"{w}\"")).join(", ")
                            ),
                        )
                    })?;
                }
                "cutoff" => e.cutoff = ctx.number("estimator", k, v)?,
                "process_noise" => {
                    e.process_noise = match v {
                        toml::Value::Array(items) => items
                            .iter()
                            .map(|x| ctx.number("estimator", k, x))
                            .collect::<Result<_, _>>()?,
                        x => vec![ctx.number("estimator", k, x)?],
                    }
                }
                _ => {
                    return Err(ctx.field(
                        "estimator",
                        k,
                        "unknown field; [estimator] has kind, cutoff, process_noise".into(),
                    ))
                }
            }
        }
        preset.sensing.estimator = Some(e);
    }
    Ok(preset)
}

/// `[sensors]`: `rate`, `delay`, `seed` and a table per measured quantity (a state
/// entry's name: `theta`, `theta_dot`) with `resolution` and `noise`.
fn parse_sensors(
    ctx: &Ctx<'_>,
    machine: &MachineSpec,
    t: &toml::Table,
) -> Result<SensorsConfig, PresetError> {
    let names = machine.state_names();
    let mut c = SensorsConfig::default();
    for (k, v) in t {
        match k.as_str() {
            "rate" => c.rate = Some(ctx.number("sensors", k, v)?),
            "delay" => c.delay = ctx.number("sensors", k, v)?,
            "seed" => {
                c.seed = match v {
                    toml::Value::Integer(i) if *i >= 0 => *i as u64,
                    other => {
                        return Err(ctx.field(
                            "sensors",
                            k,
                            format!("expected a whole number >= 0, found {other}"),
                        ))
                    }
                }
            }
            name => {
                let Some(i) = names.iter().position(|n| n == name) else {
                    return Err(ctx.field(
                        "sensors",
                        k,
                        format!(
                            "unknown field; [sensors] has rate, delay, seed and a table per measured quantity of machine `{}`: {}",
                            machine.id,
                            crate::fmt::list(&names)
                        ),
                    ));
                };
                let table = format!("sensors.{name}");
                let toml::Value::Table(ch) = v else {
                    return Err(ctx.field(
                        "sensors",
                        k,
                        format!(
                            "expected a table {{ resolution, noise }}, found {}",
                            v.type_str()
                        ),
                    ));
                };
                let mut channel = Channel {
                    resolution: 0.0,
                    noise: 0.0,
                };
                for (f, x) in ch {
                    let slot = match f.as_str() {
                        "resolution" => &mut channel.resolution,
                        "noise" => &mut channel.noise,
                        _ => {
                            return Err(ctx.field(
                                &table,
                                f,
                                "unknown field; a sensor has resolution, noise".into(),
                            ))
                        }
                    };
                    *slot = ctx.number(&table, f, x)?;
                }
                c.channels[i] = Some(channel);
            }
        }
    }
    Ok(c)
}

/// The sensing tables as TOML (those that are set).
fn sensing_tables(p: &Preset, root: &mut toml::Table) {
    let s = &p.sensing;
    if let Some(c) = &s.sensors {
        let mut t = toml::Table::new();
        if let Some(r) = c.rate {
            t.insert("rate".into(), float(r));
        }
        t.insert("delay".into(), float(c.delay));
        t.insert(
            "seed".into(),
            toml::Value::Integer(c.seed.min(i64::MAX as u64) as i64),
        );
        for (name, ch) in p.machine.state_names().iter().zip(&c.channels) {
            if let Some(ch) = ch {
                let mut x = toml::Table::new();
                x.insert("resolution".into(), float(ch.resolution));
                x.insert("noise".into(), float(ch.noise));
                t.insert(name.clone(), toml::Value::Table(x));
            }
        }
        root.insert("sensors".into(), toml::Value::Table(t));
    }
    if let Some(a) = &s.actuator {
        let mut t = toml::Table::new();
        t.insert("lag".into(), float(a.lag));
        t.insert("delay".into(), float(a.delay));
        t.insert("resolution".into(), float(a.resolution));
        root.insert("actuator".into(), toml::Value::Table(t));
    }
    if let Some(e) = &s.estimator {
        let mut t = toml::Table::new();
        t.insert("kind".into(), toml::Value::String(e.kind.name().into()));
        t.insert("cutoff".into(), float(e.cutoff));
        if !e.process_noise.is_empty() {
            t.insert(
                "process_noise".into(),
                toml::Value::Array(e.process_noise.iter().map(|v| float(*v)).collect()),
            );
        }
        root.insert("estimator".into(), toml::Value::Table(t));
    }
}

/// A number as TOML, keeping integers-valued floats floats.
fn float(v: f64) -> toml::Value {
    toml::Value::Float(v)
}

/// The preset as TOML text.
pub fn to_toml(p: &Preset) -> String {
    let mut root = toml::Table::new();
    root.insert("name".into(), toml::Value::String(p.name.clone()));
    if !p.description.is_empty() {
        root.insert(
            "description".into(),
            toml::Value::String(p.description.clone()),
        );
    }
    let m = p.machine;
    let mut plant = toml::Table::new();
    plant.insert("machine".into(), toml::Value::String(m.id.into()));
    for (f, v) in m.plant_fields().iter().zip(&p.plant) {
        plant.insert(f.name.into(), float(*v));
    }
    root.insert("plant".into(), toml::Value::Table(plant));
    let mut model = toml::Table::new();
    for (f, v) in m.params.iter().zip(&p.model) {
        if let Some(v) = v {
            model.insert(f.name.into(), float(*v));
        }
    }
    root.insert("model".into(), toml::Value::Table(model));
    root.insert(
        "controller".into(),
        toml::Value::try_from(&p.controller).expect("the controller serialises"),
    );
    root.insert(
        "initial".into(),
        toml::Value::Table(initial_table(m, &p.initial, p.start_time)),
    );
    root.insert(
        "simulation".into(),
        toml::Value::try_from(p.simulation).expect("the settings serialise"),
    );
    if !p.disturbances.is_empty() {
        root.insert(
            "disturbance".into(),
            toml::Value::try_from(&p.disturbances).expect("disturbances serialise"),
        );
    }
    sensing_tables(p, &mut root);
    toml::to_string(&root).expect("a preset always serialises")
}

/// A state and its time as an `[initial]` table (`t` only when it is not 0).
pub fn initial_table(machine: &MachineSpec, x: &State, t: f64) -> toml::Table {
    let mut table = toml::Table::new();
    if t != 0.0 {
        table.insert("t".into(), float(t));
    }
    for (name, v) in machine.state_names().iter().zip(x.iter()) {
        table.insert(name.clone(), float(*v));
    }
    table
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_are_one_based() {
        let text = "a = 1\nbc = [\n";
        assert_eq!(line_col(text, 0), (1, 1));
        assert_eq!(line_col(text, 8), (2, 3));
    }

    #[test]
    fn override_keys_become_field_paths() {
        assert_eq!(
            as_field_path("controller.targets.0.eta_f"),
            "controller.targets[0].eta_f"
        );
        assert_eq!(as_field_path("plant.m1"), "plant.m1");
    }

    #[test]
    fn keys_are_located_in_their_table() {
        let text = "name = \"x\"\n[plant]\nm1 = 1\n[model]\nm1 = 2\n";
        assert_eq!(locate(text, "plant", "m1"), Some(3));
        assert_eq!(locate(text, "model", "m1"), Some(5));
        assert_eq!(locate(text, "initial", "s"), None);
    }
}
