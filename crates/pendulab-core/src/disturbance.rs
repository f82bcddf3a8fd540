//! External disturbances: torque impulses and steps on the first unactuated joint,
//! seeded noise on the input and on the measured state.

use crate::model::State;
use crate::rng::Rng;
use serde::{Deserialize, Serialize};

/// What a disturbance does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DisturbanceKind {
    /// A torque pulse of `magnitude` N m on the first unactuated joint over
    /// `[at, at + length]`.
    Impulse,
    /// A constant torque of `magnitude` N m on the first unactuated joint from `at` (for
    /// `length`, or to the end if `length` is 0).
    Step,
    /// Gaussian noise of standard deviation `magnitude` (N or N m) added to the input
    /// each step.
    ForceNoise,
    /// Gaussian noise on the measured state, standard deviations `std` (one per state
    /// entry, CSV order) or `magnitude` for every entry.
    SensorNoise,
}

/// One disturbance (a `[[disturbance]]` table of a preset).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Disturbance {
    /// Which kind.
    pub kind: DisturbanceKind,
    /// Start time (s).
    #[serde(default)]
    pub at: f64,
    /// Duration (s); 0 means "to the end of the run" for steps and noise.
    #[serde(default = "default_length")]
    pub length: f64,
    /// Torque (N m), input noise standard deviation (N or N m), or sensor standard
    /// deviation.
    #[serde(default)]
    pub magnitude: f64,
    /// Sensor noise only: standard deviations of each state entry (CSV order).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub std: Option<Vec<f64>>,
}

fn default_length() -> f64 {
    0.05
}

impl Disturbance {
    /// Is the disturbance acting at `t`?
    pub fn active(&self, t: f64) -> bool {
        let open_ended = self.length <= 0.0 && self.kind != DisturbanceKind::Impulse;
        t >= self.at && (open_ended || t < self.at + self.length)
    }
}

/// All disturbances of a run, with the seeded generator that drives the noise.
#[derive(Clone, Debug)]
pub struct Disturbances {
    /// The scheduled disturbances.
    pub list: Vec<Disturbance>,
    rng: Rng,
}

impl Disturbances {
    /// Disturbances with noise seeded by `seed`.
    pub fn new(list: Vec<Disturbance>, seed: u64) -> Self {
        Self {
            list,
            rng: Rng::new(seed),
        }
    }

    /// External torque on the first unactuated joint at `t` (N m).
    pub fn torque(&self, t: f64) -> f64 {
        self.list
            .iter()
            .filter(|d| matches!(d.kind, DisturbanceKind::Impulse | DisturbanceKind::Step))
            .filter(|d| d.active(t))
            .map(|d| d.magnitude)
            .sum()
    }

    /// Input noise at `t`; draws from the generator only while a noise source is active.
    pub fn force_noise(&mut self, t: f64) -> f64 {
        let mut f = 0.0;
        for d in &self.list {
            if d.kind == DisturbanceKind::ForceNoise && d.active(t) && d.magnitude > 0.0 {
                f += d.magnitude * self.rng.normal();
            }
        }
        f
    }

    /// The state as the sensors report it at `t` (noise on the first `n` entries).
    pub fn measure(&mut self, x: &State, t: f64, n: usize) -> State {
        let mut m = *x;
        for d in &self.list {
            if d.kind == DisturbanceKind::SensorNoise && d.active(t) {
                for i in 0..n {
                    let s = d
                        .std
                        .as_ref()
                        .map_or(d.magnitude, |v| v.get(i).copied().unwrap_or(0.0));
                    if s > 0.0 {
                        m[i] += s * self.rng.normal();
                    }
                }
            }
        }
        m
    }
}
