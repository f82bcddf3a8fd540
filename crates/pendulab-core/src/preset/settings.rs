//! Every field of `[controller]`, `[simulation]`, `[sensors]`, `[actuator]` and
//! `[estimator]` described once (a sensor's own fields in [`CHANNEL_FIELDS`]), as the plant's
//! parameters are in [`crate::machine::MachineSpec`]: its key, the label the app shows,
//! its unit, the values it takes, the rule beyond its range, what it is, which
//! controllers read it and when a change acts. Validation checks the ranges from here,
//! the app's Parameters panel draws its fields from here, and `--set`'s help, the
//! README's table and the Python docstrings are written from here.

use super::{CatchKind, ControllerKind, Preset};
use crate::fmt::short;
use crate::machine::MachineSpec;

/// Which runs read a setting.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Uses {
    /// Every run.
    All,
    /// Every controller but `none`.
    Controlled,
    /// The NMPC, alone or as the swing-up's catch.
    Nmpc,
    /// The LQR, alone or as the swing-up's catch.
    Lqr,
    /// The energy swing-up.
    SwingUp,
    /// Runs with sensors, an actuator or an estimator set.
    Sensing,
}

impl Uses {
    /// Does `preset` read the setting?
    pub fn applies(self, preset: &Preset) -> bool {
        match self {
            Self::All => true,
            Self::Controlled => preset.controller.kind != ControllerKind::None,
            Self::Nmpc => preset.uses_nmpc(),
            Self::Lqr => preset.uses_lqr(),
            Self::SwingUp => preset.controller.kind == ControllerKind::SwingUp,
            Self::Sensing => preset.sensing.is_set(),
        }
    }

    /// Who reads it, in words (the README's and the help's column).
    pub fn words(self) -> &'static str {
        match self {
            Self::All => "every run",
            Self::Controlled => "every controller but none",
            Self::Nmpc => "nmpc (and a swing-up caught by it)",
            Self::Lqr => "lqr (and a swing-up caught by it)",
            Self::SwingUp => "swing-up",
            Self::Sensing => "runs with [sensors], [actuator] or [estimator]",
        }
    }
}

/// When a change made in the app acts on the run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Acts {
    /// At once.
    Now,
    /// At the next decision instant `t_k`.
    NextDecision,
    /// On Reset (a new run).
    Reset,
}

/// The unit of a setting, which may be the machine's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unit {
    /// A pure number.
    None,
    /// This unit on every machine.
    Of(&'static str),
    /// The actuated coordinate's (`m` or `rad`).
    Actuated,
    /// The actuated coordinate's per second squared.
    ActuatedPerS2,
    /// The input's (`N` or `N m`).
    Input,
}

impl Unit {
    /// The unit on machine `m` ("" for a pure number).
    pub fn on(self, m: &MachineSpec) -> String {
        match self {
            Self::None => String::new(),
            Self::Of(u) => u.to_string(),
            Self::Actuated => m.actuated().unit().to_string(),
            Self::ActuatedPerS2 => format!("{}/s^2", m.actuated().unit()),
            Self::Input => m.input.unit.to_string(),
        }
    }

    /// The unit in words, for any machine.
    pub fn words(self) -> &'static str {
        match self {
            Self::None => "",
            Self::Of(u) => u,
            Self::Actuated => "the actuated coordinate's unit",
            Self::ActuatedPerS2 => "the actuated unit per s^2",
            Self::Input => "the input's unit",
        }
    }
}

/// The values a setting takes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Domain {
    /// A number in `[lo, hi]` (`(lo, hi]` when `lo_open`).
    Number {
        /// Smallest value.
        lo: f64,
        /// Is `lo` itself refused?
        lo_open: bool,
        /// Largest value.
        hi: f64,
    },
    /// A list of numbers, each in `[lo, hi]` (`(lo, hi]` when `lo_open`), one per
    /// entry of `per`; how many the rule says.
    Numbers {
        /// What the entries are.
        per: Per,
        /// Smallest entry.
        lo: f64,
        /// Is `lo` itself refused?
        lo_open: bool,
        /// Largest entry.
        hi: f64,
    },
    /// A whole number in `[lo, hi]`.
    Whole {
        /// Smallest value.
        lo: u64,
        /// Largest value.
        hi: u64,
    },
    /// `true` or `false`.
    Flag,
    /// One of these words.
    Word(&'static [&'static str]),
    /// The target sequence (tables of `xi_f` and `eta_f`).
    Targets,
}

impl Domain {
    /// Is `v` inside the range (number domains)?
    pub fn accepts(&self, v: f64) -> bool {
        match *self {
            Self::Number { lo, lo_open, hi }
            | Self::Numbers {
                lo, lo_open, hi, ..
            } => v.is_finite() && v <= hi && (v > lo || (!lo_open && v == lo)),
            Self::Whole { lo, hi } => v.is_finite() && v >= lo as f64 && v <= hi as f64,
            _ => true,
        }
    }

    /// The range as people read it: `(0, 100]`, `[1, 100000]`, `true or false`.
    pub fn text(&self) -> String {
        match *self {
            Self::Number { lo, lo_open, hi }
            | Self::Numbers {
                lo, lo_open, hi, ..
            } => format!(
                "{}{}, {}]",
                if lo_open { "(" } else { "[" },
                short(lo),
                short(hi)
            ),
            Self::Whole { lo, hi } => format!("{lo} to {hi}"),
            Self::Flag => "true or false".into(),
            Self::Word(words) => words
                .iter()
                .map(|w| format!("\"{w}\""))
                .collect::<Vec<_>>()
                .join(", "),
            Self::Targets => "tables { xi_f = [q_a, q_a'], eta_f = [...] }".into(),
        }
    }
}

/// What the entries of a list setting are.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Per {
    /// Entries of `eta` (or two: angles and rates).
    Eta,
    /// Entries of the state.
    State,
}

impl Per {
    /// The label of entry `i` of `n`, after the setting's own (`Q angles`, `Q_lqr x`).
    pub fn label(self, label: &str, i: usize, n: usize, m: &MachineSpec) -> String {
        match self {
            Self::Eta if n == 2 => format!("{label} {}", ["angles", "rates"][i.min(1)]),
            Self::Eta => format!("{label} {}", m.eta_names().get(i).map_or("", |s| s)),
            Self::State => format!("{label} {}", m.state_names().get(i).map_or("", |s| s)),
        }
    }
}

/// How the app's Parameters panel edits a setting.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Widget {
    /// Not in the panel (set in the preset, by `--set` or from Python).
    None,
    /// A text field that takes a number.
    Text,
    /// A slider over the whole range (a few whole numbers).
    Slider,
    /// A number dragged or typed (a whole number with a wide range).
    Drag,
    /// A checkbox.
    Check,
    /// One radio button per word.
    Radio,
    /// A slider over readable values, 1, 2 and 5 per decade (one per entry).
    LogSlider,
    /// The panel's own editor (the targets, the LQR's weights).
    Own,
}

/// A setting's value in a preset.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// A number.
    Number(f64),
    /// A whole number.
    Whole(u64),
    /// A flag.
    Flag(bool),
    /// A word.
    Word(&'static str),
    /// A list of numbers.
    Numbers(Vec<f64>),
    /// Not set: the default the text names applies (the machine's, Bryson's rule).
    Unset,
    /// The target list (edited by its own editor).
    Targets,
}

/// One field of `[controller]` or `[simulation]`.
pub struct Setting {
    /// The dotted key of presets, `--set` and messages: `controller.tau_c`.
    pub key: &'static str,
    /// The label in the app.
    pub label: &'static str,
    /// Its unit.
    pub unit: Unit,
    /// The values it takes.
    pub domain: Domain,
    /// A rule beyond the range, in words ("" when none); validation checks it.
    pub rule: &'static str,
    /// The default, in words.
    pub default: &'static str,
    /// What it is (the panel's tooltip, the help, the README).
    pub help: &'static str,
    /// Which runs read it.
    pub uses: Uses,
    /// When a change in the app acts.
    pub acts: Acts,
    /// How the panel edits it.
    pub widget: Widget,
    /// Its value in force in a preset (a default the preset leaves unset resolved: the
    /// machine's, Bryson's rule).
    pub get: fn(&Preset) -> Value,
    /// Give it a value (`Value::Unset`: back to its default) in a preset; a value of
    /// the wrong kind is ignored (the panel edits each setting with its own kind).
    pub set: fn(&mut Preset, Value),
}

impl std::fmt::Debug for Setting {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Setting({})", self.key)
    }
}

impl Setting {
    /// The field's name within its table: `tau_c` for `controller.tau_c`.
    pub fn field(&self) -> &'static str {
        self.key.split_once('.').map_or(self.key, |(_, f)| f)
    }

    /// The range with its unit on machine `m`: `(0, 100] s`.
    pub fn range_on(&self, m: &MachineSpec) -> String {
        let unit = self.unit.on(m);
        format!("{} {unit}", self.domain.text())
            .trim_end()
            .to_string()
    }

    /// The range with its unit in words (for any machine).
    pub fn range_words(&self) -> String {
        format!("{} {}", self.domain.text(), self.unit.words())
            .trim_end()
            .to_string()
    }
}

/// A number domain `[lo, hi]`.
const fn closed(lo: f64, hi: f64) -> Domain {
    Domain::Number {
        lo,
        lo_open: false,
        hi,
    }
}

/// A number domain `(lo, hi]`.
const fn open(lo: f64, hi: f64) -> Domain {
    Domain::Number {
        lo,
        lo_open: true,
        hi,
    }
}

fn num(v: f64) -> Value {
    Value::Number(v)
}

impl Value {
    /// The number it holds (a whole number as a number), if it holds one.
    pub fn number(&self) -> Option<f64> {
        match self {
            Self::Number(v) => Some(*v),
            Self::Whole(v) => Some(*v as f64),
            _ => None,
        }
    }

    /// The whole number it holds, if it holds one (a number with no fraction counts).
    pub fn whole(&self) -> Option<u64> {
        match self {
            Self::Whole(v) => Some(*v),
            Self::Number(v) if v.fract() == 0.0 && *v >= 0.0 && *v <= u64::MAX as f64 => {
                Some(*v as u64)
            }
            _ => None,
        }
    }

    /// An optional number: `Some` for a number, `None` for `Unset`.
    fn optional(&self) -> Option<Option<f64>> {
        match self {
            Self::Unset => Some(None),
            v => v.number().map(Some),
        }
    }
}

/// Set an optional number field from `v`.
fn set_opt(field: &mut Option<f64>, v: Value) {
    if let Some(x) = v.optional() {
        *field = x;
    }
}

/// Set a number field from `v`.
fn set_num(field: &mut f64, v: Value) {
    if let Some(x) = v.number() {
        *field = x;
    }
}

/// Set a whole number field from `v`.
fn set_whole(field: &mut usize, v: Value) {
    if let Some(x) = v.whole() {
        *field = x as usize;
    }
}

/// The words of [`crate::sensing::EstimatorKind::ALL`].
const ESTIMATORS: &[&str] = &["exact", "difference", "kalman", "ekf"];

/// `[sensors]` of a preset, made if absent.
fn sensors(p: &mut Preset) -> &mut crate::sensing::SensorsConfig {
    p.sensing.sensors.get_or_insert_with(Default::default)
}

/// `[actuator]` of a preset, made if absent.
fn actuator(p: &mut Preset) -> &mut crate::sensing::ActuatorConfig {
    p.sensing.actuator.get_or_insert_with(Default::default)
}

/// `[estimator]` of a preset, made if absent (with the kind in force).
fn estimator(p: &mut Preset) -> &mut crate::sensing::EstimatorConfig {
    let kind = p.sensing.estimator_kind();
    p.sensing
        .estimator
        .get_or_insert_with(|| crate::sensing::EstimatorConfig {
            kind,
            ..Default::default()
        })
}

/// A field of a table that may be absent: its value, or `Unset`.
fn maybe<T>(table: Option<&T>, f: impl Fn(&T) -> f64) -> Value {
    table.map_or(Value::Unset, |t| num(f(t)))
}

/// One field of a sensor (`[sensors.<quantity>]`), described once for every quantity.
pub struct ChannelField {
    /// The field's name in the table.
    pub name: &'static str,
    /// The label in the app.
    pub label: &'static str,
    /// Its range (in the quantity's unit).
    pub domain: Domain,
    /// What it is.
    pub help: &'static str,
}

/// The fields of a sensor.
pub static CHANNEL_FIELDS: &[ChannelField] = &[
    ChannelField {
        name: "resolution",
        label: "resolution",
        domain: closed(0.0, 1e3),
        help: "Quantisation step in the quantity's unit (an encoder's 2 pi / counts; 0: none): a sample is resolution * round(value / resolution).",
    },
    ChannelField {
        name: "noise",
        label: "noise",
        domain: closed(0.0, 1e3),
        help: "Standard deviation of the Gaussian noise added before quantisation, in the quantity's unit (0: none).",
    },
];

/// The words of [`ControllerKind::ALL`].
const KINDS: &[&str] = &["nmpc", "lqr", "swing-up", "none"];
/// The words of the catch controllers.
const CATCHES: &[&str] = &["nmpc", "lqr"];

/// Every setting of `[controller]` and `[simulation]`, in the order the panel, the
/// help and the README list them.
pub static SETTINGS: &[Setting] = &[
    Setting {
        key: "controller.kind",
        label: "kind",
        unit: Unit::None,
        domain: Domain::Word(KINDS),
        rule: "swing-up only on a machine that can swing up",
        default: "\"nmpc\"",
        help: "nmpc: the paper's controller; lqr: u = u_f - K (x - x_f) on the linearisation at the first target; swing-up: energy shaping from hanging, then a catch controller; none: u = 0. A new kind takes effect on Reset.",
        uses: Uses::All,
        acts: Acts::Reset,
        widget: Widget::Radio,
        get: |p| Value::Word(p.controller.kind.name()),
        set: |p, v| {
            if let Value::Word(w) = v {
                if let Some(k) = ControllerKind::ALL.into_iter().find(|k| k.name() == w) {
                    p.controller.kind = k;
                }
            }
        },
    },
    Setting {
        key: "controller.tau_c",
        label: "tau_c",
        unit: Unit::Of("s"),
        domain: open(0.0, 100.0),
        rule: "more than two plant steps (2 dt) and a whole number of them",
        default: "0.5",
        help: "Decision period: time between decision instants t_k (without the NMPC, the period of the Poincare section).",
        uses: Uses::All,
        acts: Acts::NextDecision,
        widget: Widget::Text,
        get: |p| num(p.controller.tau_c),
        set: |p, v| set_num(&mut p.controller.tau_c, v),
    },
    Setting {
        key: "controller.catch",
        label: "catch with",
        unit: Unit::None,
        domain: Domain::Word(CATCHES),
        rule: "",
        default: "\"lqr\"",
        help: "The controller that takes over near the upright.",
        uses: Uses::SwingUp,
        acts: Acts::NextDecision,
        widget: Widget::Radio,
        get: |p| Value::Word(p.controller.catch.name()),
        set: |p, v| {
            if let Value::Word(w) = v {
                if let Some(k) = [CatchKind::Nmpc, CatchKind::Lqr].into_iter().find(|k| k.name() == w) {
                    p.controller.catch = k;
                }
            }
        },
    },
    Setting {
        key: "controller.catch_region",
        label: "catch_region",
        unit: Unit::None,
        domain: open(0.0, 1e3),
        rule: "",
        default: "the machine's",
        help: "Catch when ||wrap(eta) - eta_f||_Q (plus the actuated rate, and on two-link machines its angle) falls below this; swing again past angle_limit.",
        uses: Uses::SwingUp,
        acts: Acts::NextDecision,
        widget: Widget::Text,
        get: |p| num(p.swing_config().catch_region),
        set: |p, v| set_opt(&mut p.controller.catch_region, v),
    },
    Setting {
        key: "controller.swing_gain",
        label: "swing_gain",
        unit: Unit::None,
        domain: open(0.0, 1e4),
        rule: "",
        default: "the machine's",
        help: "Energy gain k: per unit of the relative energy error.",
        uses: Uses::SwingUp,
        acts: Acts::NextDecision,
        widget: Widget::Text,
        get: |p| num(p.swing_config().gain),
        set: |p, v| set_opt(&mut p.controller.swing_gain, v),
    },
    Setting {
        key: "controller.swing_accel",
        label: "swing_accel",
        unit: Unit::ActuatedPerS2,
        domain: open(0.0, 1e6),
        rule: "",
        default: "the machine's",
        help: "Largest commanded actuated acceleration a.",
        uses: Uses::SwingUp,
        acts: Acts::NextDecision,
        widget: Widget::Text,
        get: |p| num(p.swing_config().accel),
        set: |p, v| set_opt(&mut p.controller.swing_accel, v),
    },
    Setting {
        key: "controller.swing_kp",
        label: "swing_kp",
        unit: Unit::Of("1/s^2"),
        domain: closed(0.0, 1e6),
        rule: "",
        default: "the machine's",
        help: "Pull of the actuated coordinate back to its target while swinging.",
        uses: Uses::SwingUp,
        acts: Acts::NextDecision,
        widget: Widget::Text,
        get: |p| num(p.swing_config().kp),
        set: |p, v| set_opt(&mut p.controller.swing_kp, v),
    },
    Setting {
        key: "controller.swing_kd",
        label: "swing_kd",
        unit: Unit::Of("1/s"),
        domain: closed(0.0, 1e6),
        rule: "",
        default: "the machine's",
        help: "Damping of the actuated coordinate while swinging.",
        uses: Uses::SwingUp,
        acts: Acts::NextDecision,
        widget: Widget::Text,
        get: |p| num(p.swing_config().kd),
        set: |p, v| set_opt(&mut p.controller.swing_kd, v),
    },
    Setting {
        key: "controller.lqr_q",
        label: "Q_lqr",
        unit: Unit::None,
        domain: Domain::Numbers {
            per: Per::State,
            lo: 0.0,
            lo_open: false,
            hi: 1e9,
        },
        rule: "one entry per state entry in CSV order (Q is positive semi-definite)",
        default: "Bryson's rule on the machine's scales",
        help: "Diagonal weight of the LQR's cost on the state, one entry per state entry (CSV order).",
        uses: Uses::Lqr,
        acts: Acts::NextDecision,
        widget: Widget::Own,
        get: |p| Value::Numbers(p.lqr_weights().0),
        set: |p, v| match v {
            Value::Numbers(q) => p.controller.lqr_q = Some(q),
            Value::Unset => p.controller.lqr_q = None,
            _ => {}
        },
    },
    Setting {
        key: "controller.lqr_r",
        label: "R_lqr",
        unit: Unit::None,
        domain: open(0.0, 1e9),
        rule: "R is positive definite",
        default: "1 / input_limit^2",
        help: "Weight of the LQR's cost on the input.",
        uses: Uses::Lqr,
        acts: Acts::NextDecision,
        widget: Widget::Own,
        get: |p| num(p.lqr_weights().1),
        set: |p, v| set_opt(&mut p.controller.lqr_r, v),
    },
    Setting {
        key: "controller.family",
        label: "family",
        unit: Unit::None,
        domain: Domain::Word(crate::family::FAMILY_NAMES),
        rule: "",
        default: "\"hermite-bump\"",
        help: "The P-family of admissible trajectories for the actuated coordinate.",
        uses: Uses::Nmpc,
        acts: Acts::NextDecision,
        widget: Widget::None,
        get: |p| {
            Value::Word(
                crate::family::FAMILY_NAMES
                    .iter()
                    .copied()
                    .find(|f| *f == p.controller.family)
                    .unwrap_or("?"),
            )
        },
        set: |p, v| {
            if let Value::Word(w) = v {
                p.controller.family = w.to_string();
            }
        },
    },
    Setting {
        key: "controller.n_params",
        label: "np",
        unit: Unit::None,
        domain: Domain::Whole {
            lo: 1,
            hi: crate::family::MAX_PARAMS as u64,
        },
        rule: "",
        default: "1",
        help: "Number of free trajectory parameters p (fewer than the entries of eta: contraction; as many: dead-beat on the section).",
        uses: Uses::Nmpc,
        acts: Acts::NextDecision,
        widget: Widget::Slider,
        get: |p| Value::Whole(p.controller.n_params as u64),
        set: |p, v| set_whole(&mut p.controller.n_params, v),
    },
    Setting {
        key: "controller.p_bound",
        label: "p_bound",
        unit: Unit::Actuated,
        domain: open(0.0, 1e4),
        rule: "",
        default: "0.3",
        help: "Half-width of the parameter box: |p_i| <= p_bound.",
        uses: Uses::Nmpc,
        acts: Acts::NextDecision,
        widget: Widget::Text,
        get: |p| num(p.controller.p_bound),
        set: |p, v| set_num(&mut p.controller.p_bound, v),
    },
    Setting {
        key: "controller.q",
        label: "Q",
        unit: Unit::None,
        domain: Domain::Numbers {
            per: Per::Eta,
            lo: 1e-9,
            lo_open: false,
            hi: 1e9,
        },
        rule: "two weights (angles, rates: applied to every unactuated coordinate) or one per entry of eta in CSV order; Q = diag(q) is positive definite",
        default: "[1.0, 0.1]",
        help: "Diagonal of Q in ||eta - eta_f||_Q: the NMPC's cost and the section's measure.",
        uses: Uses::Controlled,
        acts: Acts::NextDecision,
        widget: Widget::LogSlider,
        get: |p| Value::Numbers(p.controller.q.clone()),
        set: |p, v| {
            if let Value::Numbers(q) = v {
                p.controller.q = q;
            }
        },
    },
    Setting {
        key: "controller.kp",
        label: "kp",
        unit: Unit::Of("1/s^2"),
        domain: closed(0.0, 1e6),
        rule: "",
        default: "400",
        help: "Tracking stiffness of v = q_a_ref'' + kd (q_a_ref' - q_a') + kp (q_a_ref - q_a).",
        uses: Uses::Nmpc,
        acts: Acts::NextDecision,
        widget: Widget::Text,
        get: |p| num(p.controller.kp),
        set: |p, v| set_num(&mut p.controller.kp, v),
    },
    Setting {
        key: "controller.kd",
        label: "kd",
        unit: Unit::Of("1/s"),
        domain: closed(0.0, 1e6),
        rule: "",
        default: "40",
        help: "Tracking damping.",
        uses: Uses::Nmpc,
        acts: Acts::NextDecision,
        widget: Widget::Text,
        get: |p| num(p.controller.kd),
        set: |p, v| set_num(&mut p.controller.kd, v),
    },
    Setting {
        key: "controller.prediction_steps",
        label: "prediction steps",
        unit: Unit::None,
        domain: Domain::Whole { lo: 1, hi: 100_000 },
        rule: "",
        default: "40",
        help: "RK4 steps of each prediction over tau_c.",
        uses: Uses::Nmpc,
        acts: Acts::NextDecision,
        widget: Widget::Drag,
        get: |p| Value::Whole(p.controller.prediction_steps as u64),
        set: |p, v| set_whole(&mut p.controller.prediction_steps, v),
    },
    Setting {
        key: "controller.max_iterations",
        label: "max iterations",
        unit: Unit::None,
        domain: Domain::Whole { lo: 1, hi: 1000 },
        rule: "",
        default: "30",
        help: "Most optimiser iterations per penalty stage of a decision.",
        uses: Uses::Nmpc,
        acts: Acts::NextDecision,
        widget: Widget::None,
        get: |p| Value::Whole(p.controller.max_iterations as u64),
        set: |p, v| set_whole(&mut p.controller.max_iterations, v),
    },
    Setting {
        key: "controller.stroke_margin",
        label: "stroke margin",
        unit: Unit::Actuated,
        domain: closed(0.0, 1e3),
        rule: "smaller than the actuated limit",
        default: "0.005",
        help: "Room kept between the predicted reference and the actuated limit.",
        uses: Uses::Nmpc,
        acts: Acts::NextDecision,
        widget: Widget::None,
        get: |p| num(p.controller.stroke_margin),
        set: |p, v| set_num(&mut p.controller.stroke_margin, v),
    },
    Setting {
        key: "controller.zoh_compensation",
        label: "ZOH compensation",
        unit: Unit::None,
        domain: Domain::Flag,
        rule: "",
        default: "false",
        help: "Compute v and Psi at the state the model predicts half a plant step ahead (the input is still held over the step).",
        uses: Uses::Nmpc,
        acts: Acts::NextDecision,
        widget: Widget::Check,
        get: |p| Value::Flag(p.controller.zoh_compensation),
        set: |p, v| {
            if let Value::Flag(b) = v {
                p.controller.zoh_compensation = b;
            }
        },
    },
    Setting {
        key: "controller.targets",
        label: "targets",
        unit: Unit::None,
        domain: Domain::Targets,
        rule: "one to 64; eta_f has one entry per entry of eta; inside the travel, speed and fall limits",
        default: "the upright at rest",
        help: "The target sequence (xi_f, eta_f), one per interval, cycled (the LQR holds the first).",
        uses: Uses::Controlled,
        acts: Acts::NextDecision,
        widget: Widget::Own,
        get: |_| Value::Targets,
        set: |_, _| {},
    },
    Setting {
        key: "simulation.dt",
        label: "dt",
        unit: Unit::Of("s"),
        domain: open(0.0, 0.05),
        rule: "at least 1e-6 s",
        default: "0.001",
        help: "The plant step: RK4 at dt, the input held over each step.",
        uses: Uses::All,
        acts: Acts::Reset,
        widget: Widget::None,
        get: |p| num(p.simulation.dt),
        set: |p, v| set_num(&mut p.simulation.dt, v),
    },
    Setting {
        key: "simulation.duration",
        label: "duration",
        unit: Unit::Of("s"),
        domain: open(0.0, 5e7),
        rule: "at most 1e9 plant steps (duration / dt)",
        default: "10",
        help: "Run length (the app runs until stopped).",
        uses: Uses::All,
        acts: Acts::Reset,
        widget: Widget::None,
        get: |p| num(p.simulation.duration),
        set: |p, v| set_num(&mut p.simulation.duration, v),
    },
    Setting {
        key: "simulation.seed",
        label: "seed",
        unit: Unit::None,
        domain: Domain::Whole {
            lo: 0,
            hi: u64::MAX,
        },
        rule: "",
        default: "1",
        help: "Seed of all noise.",
        uses: Uses::All,
        acts: Acts::Reset,
        widget: Widget::None,
        get: |p| Value::Whole(p.simulation.seed),
        set: |p, v| {
            if let Some(x) = v.whole() {
                p.simulation.seed = x;
            }
        },
    },
    Setting {
        key: "simulation.tolerance",
        label: "tolerance",
        unit: Unit::None,
        domain: open(0.0, 1e3),
        rule: "",
        default: "1e-3",
        help: "`converged` means each of the last section errors ||eta - eta_f||_Q is below this.",
        uses: Uses::All,
        acts: Acts::Reset,
        widget: Widget::None,
        get: |p| num(p.simulation.tolerance),
        set: |p, v| set_num(&mut p.simulation.tolerance, v),
    },    Setting {
        key: "sensors.rate",
        label: "sample period",
        unit: Unit::Of("s"),
        domain: open(0.0, 1.0),
        rule: "a whole number of plant steps, at most 100000",
        default: "dt",
        help: "Sensors sample every this many seconds (a whole number of plant steps). A preset with [sensors] has its state measured by a table [sensors.<quantity>] per measured quantity (theta, theta_dot, ...) with resolution and noise; an unlisted quantity is not measured.",
        uses: Uses::Sensing,
        acts: Acts::Now,
        widget: Widget::Text,
        get: |p| {
            let dt = p.simulation.dt;
            maybe(p.sensing.sensors.as_ref(), |s| s.rate.unwrap_or(dt))
        },
        set: |p, v| match v {
            Value::Unset => {
                if let Some(s) = &mut p.sensing.sensors {
                    s.rate = None;
                }
            }
            v => {
                if let Some(x) = v.number() {
                    let dt = p.simulation.dt;
                    let s = sensors(p);
                    if s.rate.unwrap_or(dt) != x {
                        s.rate = Some(x);
                    }
                }
            }
        },
    },
    Setting {
        key: "sensors.delay",
        label: "sensor delay",
        unit: Unit::Of("s"),
        domain: closed(0.0, 1.0),
        rule: "a whole number of plant steps, at most 100000",
        default: "0",
        help: "The controller has at t the sample taken at the latest sample instant at or before t - delay.",
        uses: Uses::Sensing,
        acts: Acts::Now,
        widget: Widget::Text,
        get: |p| maybe(p.sensing.sensors.as_ref(), |s| s.delay),
        set: |p, v| {
            if let Some(x) = v.number() {
                sensors(p).delay = x;
            }
        },
    },
    Setting {
        key: "sensors.seed",
        label: "sensor seed",
        unit: Unit::None,
        domain: Domain::Whole {
            lo: 0,
            hi: i64::MAX as u64,
        },
        rule: "",
        default: "1",
        help: "Seed of the sensors' own noise (the disturbances' draws do not change with it).",
        uses: Uses::Sensing,
        acts: Acts::Now,
        widget: Widget::None,
        get: |p| {
            p.sensing
                .sensors
                .as_ref()
                .map_or(Value::Unset, |s| Value::Whole(s.seed))
        },
        set: |p, v| {
            if let Some(x) = v.whole() {
                sensors(p).seed = x;
            }
        },
    },
    Setting {
        key: "actuator.lag",
        label: "actuator lag",
        unit: Unit::Of("s"),
        domain: closed(0.0, 10.0),
        rule: "",
        default: "0",
        help: "First-order lag of the input: lag * u' = u_cmd - u (0: none).",
        uses: Uses::Sensing,
        acts: Acts::Now,
        widget: Widget::Text,
        get: |p| maybe(p.sensing.actuator.as_ref(), |a| a.lag),
        set: |p, v| {
            if let Some(x) = v.number() {
                actuator(p).lag = x;
            }
        },
    },
    Setting {
        key: "actuator.delay",
        label: "actuator delay",
        unit: Unit::Of("s"),
        domain: closed(0.0, 1.0),
        rule: "a whole number of plant steps, at most 100000",
        default: "0",
        help: "The command reaches the plant this late (the drive holds 0 until the first one arrives).",
        uses: Uses::Sensing,
        acts: Acts::Now,
        widget: Widget::Text,
        get: |p| maybe(p.sensing.actuator.as_ref(), |a| a.delay),
        set: |p, v| {
            if let Some(x) = v.number() {
                actuator(p).delay = x;
            }
        },
    },
    Setting {
        key: "actuator.resolution",
        label: "actuator resolution",
        unit: Unit::Input,
        domain: closed(0.0, 1e3),
        rule: "",
        default: "0",
        help: "Quantisation of the command, like a DAC's (0: none).",
        uses: Uses::Sensing,
        acts: Acts::Now,
        widget: Widget::Text,
        get: |p| maybe(p.sensing.actuator.as_ref(), |a| a.resolution),
        set: |p, v| {
            if let Some(x) = v.number() {
                actuator(p).resolution = x;
            }
        },
    },
    Setting {
        key: "estimator.kind",
        label: "estimator",
        unit: Unit::None,
        domain: Domain::Word(ESTIMATORS),
        rule: "difference needs every position measured; kalman and ekf need [sensors], and kalman a target at rest that the model can hold",
        default: "\"difference\" with [sensors], \"exact\" without",
        help: "exact: the true state; difference: measured positions, velocities by backward differences through a low-pass of cutoff Hz; kalman: a linear Kalman filter on the controller's model at the target; ekf: an extended Kalman filter on the controller's nonlinear model. The filters predict across the sensor delay with the inputs they applied.",
        uses: Uses::Sensing,
        acts: Acts::Now,
        widget: Widget::Radio,
        get: |p| Value::Word(p.sensing.estimator_kind().name()),
        set: |p, v| {
            if let Value::Word(w) = v {
                if let Some(k) = crate::sensing::EstimatorKind::by_name(w) {
                    if p.sensing.estimator.is_some() || p.sensing.estimator_kind() != k {
                        estimator(p).kind = k;
                    }
                }
            }
        },
    },
    Setting {
        key: "estimator.cutoff",
        label: "cutoff",
        unit: Unit::Of("Hz"),
        domain: open(0.0, 1e5),
        rule: "",
        default: "50",
        help: "difference: the cut-off of the first-order low-pass on the differenced velocities.",
        uses: Uses::Sensing,
        acts: Acts::Now,
        widget: Widget::Text,
        get: |p| maybe(p.sensing.estimator.as_ref(), |e| e.cutoff),
        set: |p, v| {
            if let Some(x) = v.number() {
                estimator(p).cutoff = x;
            }
        },
    },
    Setting {
        key: "estimator.process_noise",
        label: "process noise",
        unit: Unit::None,
        domain: Domain::Numbers {
            per: Per::State,
            lo: 0.0,
            lo_open: false,
            hi: 1e6,
        },
        rule: "one number for every state entry, or one per state entry",
        default: "0.3 on every entry",
        help: "kalman, ekf: standard deviation of a white noise on each state entry's rate, per sqrt(s) (the model's error the filter allows for).",
        uses: Uses::Sensing,
        acts: Acts::Now,
        widget: Widget::None,
        get: |p| {
            p.sensing
                .estimator
                .as_ref()
                .filter(|e| !e.process_noise.is_empty())
                .map_or(Value::Unset, |e| Value::Numbers(e.process_noise.clone()))
        },
        set: |p, v| match v {
            Value::Numbers(list) => estimator(p).process_noise = list,
            Value::Unset => {
                if let Some(e) = &mut p.sensing.estimator {
                    e.process_noise.clear();
                }
            }
            _ => {}
        },
    },
];

/// The setting of this key.
pub fn setting(key: &str) -> Option<&'static Setting> {
    SETTINGS.iter().find(|s| s.key == key)
}

/// The setting of this key (a key this module describes: a typo is a bug).
pub fn described(key: &str) -> &'static Setting {
    setting(key).unwrap_or_else(|| panic!("{key} is not described in preset::settings"))
}

/// The first sentence of a help text (the `--set` help shows that much).
fn first_sentence(text: &str) -> &str {
    match text.find(". ") {
        Some(i) => &text[..=i],
        None => text,
    }
}

/// The `--set` help's list of the settings: key, range with unit, and what it is.
pub fn help() -> String {
    let mut out = String::new();
    for s in SETTINGS {
        let mut range = s.range_words();
        if !s.rule.is_empty() {
            range = format!("{range}; {}", s.rule);
        }
        out.push_str(&format!(
            "  {} = {}\n      {} (default {})\n",
            s.key,
            range,
            first_sentence(s.help),
            s.default
        ));
    }
    out
}

/// The README's rows of the settings (`| key | default | meaning and rule |`), in the
/// order of [`SETTINGS`]: a test checks the README holds exactly these.
pub fn markdown_rows() -> Vec<String> {
    SETTINGS
        .iter()
        .map(|s| {
            let mut rule = s.range_words();
            if !s.rule.is_empty() {
                rule = format!("{rule}; {}", s.rule);
            }
            let uses = match s.uses {
                Uses::All => String::new(),
                u => format!(" Read by {}.", u.words()),
            };
            format!(
                "| `{}` | {} | {} Values: {}.{} |",
                s.key,
                s.default,
                s.help.replace('|', "\\|"),
                rule.replace('|', "\\|"),
                uses
            )
        })
        .collect()
}

/// The keys of every setting in table `table` (`controller`, `simulation`).
pub fn keys_of(table: &str) -> Vec<&'static str> {
    SETTINGS
        .iter()
        .filter(|s| s.key.split('.').next() == Some(table))
        .map(|s| s.key)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_words_are_the_kinds_names() {
        let names: Vec<&str> = ControllerKind::ALL.iter().map(|k| k.name()).collect();
        assert_eq!(names, KINDS);
        assert_eq!(
            [CatchKind::Nmpc.name(), CatchKind::Lqr.name()].as_slice(),
            CATCHES
        );
    }

    #[test]
    fn every_field_of_the_two_tables_is_described_once() {
        let c = toml::Value::try_from(super::super::ControllerConfig {
            lqr_q: Some(vec![1.0]),
            lqr_r: Some(1.0),
            catch_region: Some(1.0),
            swing_gain: Some(1.0),
            swing_accel: Some(1.0),
            swing_kp: Some(1.0),
            swing_kd: Some(1.0),
            ..Default::default()
        })
        .unwrap();
        let s = toml::Value::try_from(super::super::SimulationConfig::default()).unwrap();
        for (table, value) in [("controller", c), ("simulation", s)] {
            let mut fields: Vec<String> = value
                .as_table()
                .unwrap()
                .keys()
                .map(|k| format!("{table}.{k}"))
                .collect();
            fields.sort();
            let mut described: Vec<String> = keys_of(table).iter().map(|k| k.to_string()).collect();
            described.sort();
            assert_eq!(fields, described, "{table}");
        }
        let mut keys: Vec<&str> = SETTINGS.iter().map(|s| s.key).collect();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), SETTINGS.len(), "a key described twice");
    }

    #[test]
    fn every_setting_reads_back_what_it_was_given_on_every_shipped_preset() {
        for shipped in super::super::SHIPPED {
            let p = Preset::load(shipped.name, &[]).unwrap();
            for s in SETTINGS {
                let v = (s.get)(&p);
                let mut q = p.clone();
                (s.set)(&mut q, v.clone());
                assert_eq!((s.get)(&q), v, "{} on {}", s.key, shipped.name);
                // A value the preset already had changes nothing else.
                let mut a = q.clone();
                (s.set)(&mut a, v.clone());
                assert_eq!(a, q, "{} on {}", s.key, shipped.name);
            }
            // An edited value is what is read back.
            let mut q = p.clone();
            (described("controller.tau_c").set)(&mut q, Value::Number(0.7));
            assert_eq!(q.controller.tau_c, 0.7);
            (described("controller.prediction_steps").set)(&mut q, Value::Whole(2000));
            assert_eq!(q.controller.prediction_steps, 2000);
        }
    }
}
