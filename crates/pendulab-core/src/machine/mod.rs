//! Machines as data: one [`MachineSpec`] per machine describes its coordinates, its
//! parameters (names, units, defaults, ranges, help), its limits, its input, what
//! "fallen" means and how to draw it. Validation, `--set`, the app's panels, CSV headers,
//! plot labels and the analyses all read it; nothing else lists a machine's fields.
//!
//! Adding a machine is one model file in `model/` (its equations), one description file
//! here (its [`MachineSpec`], with its place in the catalogue, and drawing) and its
//! presets in `presets/`: the build script makes each file a module, each description a
//! line of [`MACHINES`] and each preset a shipped one.

// Without `std` a description's drawing is left out of its spec (a board's flash holds no
// pictures), so the drawing functions are unused there.
#![cfg_attr(not(feature = "std"), allow(dead_code))]

#[allow(unused_imports)]
use crate::prelude::*;
#[cfg(feature = "std")]
pub mod draw;

use crate::control::{NmpcConfig, NmpcControl};
use crate::family::TrajectoryFamily;
use crate::limits::{ActuatedBound, BoundKind, Limits};
use crate::model::{Model, UnderactuatedSystem};
use crate::store::{own_as, Own};

#[cfg(feature = "std")]
pub use draw::{DrawInput, Role, Scene, Shape, View};

// The description files as modules, and `MACHINES` (written by the build script).
include!(concat!(env!("OUT_DIR"), "/machines.rs"));

/// The machine of this id.
pub fn by_id(id: &str) -> Option<&'static MachineSpec> {
    MACHINES.iter().copied().find(|m| m.id == id)
}

#[cfg(feature = "std")]
/// The ids of every machine, comma-separated (for messages).
pub fn ids() -> String {
    MACHINES.iter().map(|m| m.id).collect::<Vec<_>>().join(", ")
}

/// What kind of quantity a coordinate is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CoordKind {
    /// A position (m).
    Linear,
    /// An angle (rad).
    Angle,
}

/// One generalised coordinate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coordinate {
    /// Name in presets and CSV headers (its rate is `<name>_dot`).
    pub name: &'static str,
    /// What it is, for people.
    pub label: &'static str,
    /// Position or angle.
    pub kind: CoordKind,
    /// Only its rate matters (a wheel): the family's end position floats.
    pub cyclic: bool,
}

impl Coordinate {
    /// `m` or `rad`.
    pub fn unit(&self) -> &'static str {
        match self.kind {
            CoordKind::Linear => "m",
            CoordKind::Angle => "rad",
        }
    }

    /// `m/s` or `rad/s`.
    pub fn rate_unit(&self) -> &'static str {
        match self.kind {
            CoordKind::Linear => "m/s",
            CoordKind::Angle => "rad/s",
        }
    }

    /// Largest rate accepted in an initial state or a target, in its unit.
    pub fn max_rate(&self) -> f64 {
        match self.kind {
            CoordKind::Linear => 100.0,
            CoordKind::Angle => 100.0,
        }
    }
}

/// The input on the actuated coordinate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Input {
    /// Column name: `force` or `torque`.
    pub name: &'static str,
    /// Symbol in labels: `F` or `tau`.
    pub symbol: &'static str,
    /// `N` or `N m`.
    pub unit: &'static str,
}

/// One numeric field of `[plant]` (and, for physical parameters, of `[model]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Param {
    /// Name in presets, `--set` and the panels.
    pub name: &'static str,
    /// Unit.
    pub unit: &'static str,
    /// Nominal value.
    pub default: f64,
    /// Smallest value accepted.
    pub min: f64,
    /// Is `min` itself refused?
    pub min_open: bool,
    /// Largest value accepted.
    pub max: f64,
    /// What it is.
    pub help: &'static str,
}

impl Param {
    /// A field with an explicit range `[min, max]` (`min_open`: `(min, max]`).
    pub const fn new(
        name: &'static str,
        unit: &'static str,
        default: f64,
        (min, min_open, max): (f64, bool, f64),
        help: &'static str,
    ) -> Self {
        Self {
            name,
            unit,
            default,
            min,
            min_open,
            max,
            help,
        }
    }

    /// A mass in `[1e-6, 1e4]` kg.
    pub const fn mass(name: &'static str, default: f64, help: &'static str) -> Self {
        Self::new(name, "kg", default, (1e-6, false, 1e4), help)
    }

    /// A length in `[1e-4, 100]` m.
    pub const fn length(name: &'static str, default: f64, help: &'static str) -> Self {
        Self::new(name, "m", default, (1e-4, false, 100.0), help)
    }

    /// An inertia in `[1e-9, 1e4]` kg m^2.
    pub const fn inertia(name: &'static str, default: f64, help: &'static str) -> Self {
        Self::new(name, "kg m^2", default, (1e-9, false, 1e4), help)
    }

    /// Gravity in `[0.01, 100]` m/s^2.
    pub const fn gravity(default: f64) -> Self {
        Self::new(
            "g",
            "m/s^2",
            default,
            (0.01, false, 100.0),
            "Gravity (Earth: 9.81 m/s^2).",
        )
    }

    /// A viscous friction coefficient in `[0, 1e3]`.
    pub const fn friction(
        name: &'static str,
        unit: &'static str,
        default: f64,
        help: &'static str,
    ) -> Self {
        Self::new(name, unit, default, (0.0, false, 1e3), help)
    }

    /// The fall angle on every unactuated angle, in `(0, pi]` rad.
    pub const fn angle_limit(default: f64) -> Self {
        Self::new(
            "angle_limit",
            "rad",
            default,
            (0.0, true, core::f64::consts::PI),
            "The run counts as fallen when an unactuated angle passes this.",
        )
    }

    #[cfg(feature = "std")]
    /// The range as people read it, e.g. `(0, 1e4] kg`.
    pub fn range_text(&self) -> String {
        format!(
            "{}{}, {}] {}",
            if self.min_open { "(" } else { "[" },
            self.min,
            self.max,
            self.unit
        )
        .trim_end()
        .to_string()
    }

    /// Is `v` inside the range?
    pub fn accepts(&self, v: f64) -> bool {
        v.is_finite() && v <= self.max && (v > self.min || (!self.min_open && v == self.min))
    }
}

/// The limit on the actuated coordinate, if the machine has one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ActuatedLimit {
    /// None (a freely turning arm or joint).
    None,
    /// A stroke or track `|q_a| < limit`: reaching it ends the run.
    Stroke(Param),
    /// A speed `|q_a'| < limit` (a wheel's motor): reaching it ends the run.
    Speed(Param),
}

/// Builds an NMPC over a model with these parameters.
pub type NmpcBuilder = fn(&[f64], Own<dyn TrajectoryFamily>, NmpcConfig) -> Own<dyn NmpcControl>;

/// Build the machine's models and controller (generic code, one instance per machine).
#[derive(Clone, Copy)]
pub struct Builders {
    /// The model with these physical parameters.
    pub model: fn(&[f64]) -> Own<dyn Model>,
    /// The NMPC over a model with these parameters.
    pub nmpc: NmpcBuilder,
}

/// A system that can be built from its description's parameter values.
pub trait FromParams: UnderactuatedSystem {
    /// The system with these physical parameters (in the description's order).
    fn from_params(values: &[f64]) -> Self;
}

/// A model that can be rebuilt with other parameters (an NMPC's live change).
pub trait Rebuild: Sized {
    /// The same machine with these parameters.
    fn rebuilt(&self, values: &[f64]) -> Self;
}

impl<M: FromParams> Rebuild for M {
    fn rebuilt(&self, values: &[f64]) -> Self {
        M::from_params(values)
    }
}

impl Rebuild for crate::model::DynModel {
    fn rebuilt(&self, values: &[f64]) -> Self {
        crate::model::DynModel::rebuilt(self, values)
    }
}

fn build_model<M: FromParams>(values: &[f64]) -> Own<dyn Model> {
    own_as!(M::from_params(values), dyn Model)
}

#[cfg(feature = "std")]
fn build_nmpc<M: FromParams>(
    values: &[f64],
    family: Own<dyn TrajectoryFamily>,
    config: NmpcConfig,
) -> Own<dyn NmpcControl> {
    // The settings fix the section map's linearisation: shared by every controller built
    // with them (an analysis builds thousands, one per starting state).
    let key = format!(
        "{} {:?} {} {} {:?}",
        core::any::type_name::<M>(),
        values.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        family.name(),
        family.n_params(),
        config
    );
    own_as!(
        crate::control::Nmpc::with_cached_linearisation(
            M::from_params(values),
            family,
            config,
            key
        ),
        dyn NmpcControl
    )
}

/// Without `std` (a board), the NMPC over the machine behind [`DynModel`]: one instance
/// of the controller's code for every machine, so the flash holds it once.
///
/// [`DynModel`]: crate::model::DynModel
#[cfg(not(feature = "std"))]
fn build_nmpc<M: FromParams>(
    values: &[f64],
    family: Own<dyn TrajectoryFamily>,
    config: NmpcConfig,
) -> Own<dyn NmpcControl> {
    own_as!(
        crate::control::Nmpc::new(
            crate::model::DynModel::new(build_model::<M>, values),
            family,
            config
        ),
        dyn NmpcControl
    )
}

impl Builders {
    /// The builders of system `M`.
    pub const fn of<M: FromParams>() -> Self {
        Self {
            model: build_model::<M>,
            nmpc: build_nmpc::<M>,
        }
    }
}

/// Everything pendulab knows about one machine.
pub struct MachineSpec {
    /// Id in presets: `plant.machine = "..."`.
    pub id: &'static str,
    /// Its place in the catalogue (menus, `pendulab presets`): ascending, the default
    /// machine 0.
    pub order: u32,
    /// Display name.
    pub name: &'static str,
    /// What the machine is, in a sentence or two.
    pub about: &'static str,
    /// Where its equations and numbers come from.
    pub source: &'static str,
    /// Coordinates, actuated first.
    pub coordinates: &'static [Coordinate],
    /// The input on the actuated coordinate.
    pub input: Input,
    /// Column name of the external torque on the first unactuated joint.
    pub push_column: &'static str,
    /// Physical parameters (in `[plant]` and `[model]`), in this order.
    pub params: &'static [Param],
    /// Limit on the actuated coordinate.
    pub actuated_limit: ActuatedLimit,
    /// Limit on the input (saturation).
    pub input_limit: Param,
    /// Fall angle on the unactuated angles.
    pub angle_limit: Param,
    /// Rules between parameters (beyond each one's range), on physical values (the
    /// desktop checks them; a board takes checked settings).
    #[cfg(feature = "std")]
    pub check: fn(&[f64]) -> Result<(), String>,
    /// Models and controller.
    pub builders: Builders,
    /// The picture at one instant (not on a board, which draws nothing).
    #[cfg(feature = "std")]
    pub draw: fn(&DrawInput<'_>) -> Scene,
    /// The shipped preset the app loads when this machine is picked.
    pub default_preset: &'static str,
    /// The two parameters a robustness grid varies by default.
    pub robustness_axes: [&'static str; 2],
    /// A push the controller recovers from (N m on the first unactuated joint): the
    /// app's default kick and the scale of a mouse drag.
    pub push_scale: f64,
    /// The energy swing-up's defaults, if the machine can swing up from hanging.
    pub swing_up: Option<SwingDefaults>,
}

/// Defaults of the energy swing-up on a machine (see [`crate::control::SwingUp`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwingDefaults {
    /// Energy gain `k` (dimensionless).
    pub gain: f64,
    /// Largest actuated acceleration `a` (unit/s^2).
    pub accel: f64,
    /// Pull of the actuated coordinate back to its target (1/s^2).
    pub kp: f64,
    /// Damping of the actuated coordinate (1/s).
    pub kd: f64,
    /// The catch region on `||wrap(eta) - eta_f||_Q`.
    pub catch_region: f64,
    /// What the catch does with the actuated coordinate.
    pub actuated: crate::control::CatchActuated,
}

impl core::fmt::Debug for MachineSpec {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "MachineSpec({})", self.id)
    }
}

impl PartialEq for MachineSpec {
    fn eq(&self, other: &Self) -> bool {
        self.id == other.id
    }
}

impl MachineSpec {
    /// Degrees of freedom.
    pub fn dof(&self) -> usize {
        self.coordinates.len()
    }

    /// Entries of `eta`.
    pub fn n_eta(&self) -> usize {
        2 * (self.dof() - 1)
    }

    /// The actuated coordinate.
    pub fn actuated(&self) -> &Coordinate {
        &self.coordinates[0]
    }

    /// The unactuated coordinates.
    pub fn unactuated(&self) -> &[Coordinate] {
        &self.coordinates[1..]
    }

    #[cfg(feature = "std")]
    /// Every `[plant]` field: the physical parameters, then the limits.
    pub fn plant_fields(&self) -> Vec<Param> {
        let mut v = self.params.to_vec();
        match self.actuated_limit {
            ActuatedLimit::None => {}
            ActuatedLimit::Stroke(p) | ActuatedLimit::Speed(p) => v.push(p),
        }
        v.push(self.input_limit);
        v.push(self.angle_limit);
        v
    }

    #[cfg(feature = "std")]
    /// The nominal `[plant]` values, in [`Self::plant_fields`] order.
    pub fn default_plant(&self) -> Vec<f64> {
        self.plant_fields().iter().map(|p| p.default).collect()
    }

    #[cfg(feature = "std")]
    /// Index of a `[plant]` field.
    pub fn plant_index(&self, name: &str) -> Option<usize> {
        self.plant_fields().iter().position(|p| p.name == name)
    }

    /// Index of a physical parameter.
    pub fn param_index(&self, name: &str) -> Option<usize> {
        self.params.iter().position(|p| p.name == name)
    }

    /// The limits given `[plant]` values.
    pub fn limits(&self, plant: &[f64]) -> Limits {
        let n = self.params.len();
        let (actuated, rest) = match self.actuated_limit {
            ActuatedLimit::None => (None, n),
            ActuatedLimit::Stroke(p) => (
                Some(ActuatedBound {
                    kind: BoundKind::Stroke,
                    name: p.name,
                    value: plant[n],
                }),
                n + 1,
            ),
            ActuatedLimit::Speed(p) => (
                Some(ActuatedBound {
                    kind: BoundKind::Speed,
                    name: p.name,
                    value: plant[n],
                }),
                n + 1,
            ),
        };
        Limits {
            actuated,
            input: plant[rest],
            angle: plant[rest + 1],
            angles_bounded: true,
        }
    }

    #[cfg(feature = "std")]
    /// State column names in CSV order: `q_a, q_a_dot, q_na1, q_na1_dot, ...`.
    pub fn state_names(&self) -> Vec<String> {
        self.coordinates
            .iter()
            .flat_map(|c| [c.name.to_string(), format!("{}_dot", c.name)])
            .collect()
    }

    /// The unit of state entry `i`.
    pub fn state_unit(&self, i: usize) -> &'static str {
        let c = &self.coordinates[i / 2];
        if i % 2 == 0 {
            c.unit()
        } else {
            c.rate_unit()
        }
    }

    #[cfg(feature = "std")]
    /// `eta` entry names in CSV order.
    pub fn eta_names(&self) -> Vec<String> {
        self.state_names().split_off(2)
    }

    /// The model with these physical parameters.
    pub fn model(&self, params: &[f64]) -> Own<dyn Model> {
        (self.builders.model)(params)
    }

    /// Can this machine swing up from hanging (`controller.kind = "swing-up"`)?
    pub fn can_swing_up(&self) -> bool {
        self.swing_up.is_some()
    }

    #[cfg(feature = "std")]
    /// The ids of the machines that can swing up, comma-separated (for messages).
    pub fn swing_up_ids() -> String {
        MACHINES
            .iter()
            .filter(|m| m.can_swing_up())
            .map(|m| m.id)
            .collect::<Vec<_>>()
            .join(", ")
    }
}
