//! External disturbances: torque impulses and steps on the pendulum, seeded noise on
//! the actuator force and on the measured state.

use crate::model::State;
use crate::rng::Rng;
use serde::{Deserialize, Serialize};

/// What a disturbance does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DisturbanceKind {
    /// A torque pulse of `magnitude` N m on the pendulum over `[at, at + length]`.
    Impulse,
    /// A constant torque of `magnitude` N m on the pendulum from `at` (for `length`, or
    /// to the end if `length` is 0).
    Step,
    /// Gaussian noise of standard deviation `magnitude` N added to the force each step.
    ForceNoise,
    /// Gaussian noise on the measured state, standard deviations `std` (or `magnitude`
    /// for all four components).
    SensorNoise,
}

/// One disturbance (a `[[disturbance]]` table of a preset).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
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
    /// Torque (N m), force standard deviation (N), or sensor standard deviation.
    #[serde(default)]
    pub magnitude: f64,
    /// Sensor noise standard deviations for `(s, s', theta, theta')`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub std: Option<[f64; 4]>,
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

    /// External torque on the unactuated joint at `t` (N m).
    pub fn torque(&self, t: f64) -> f64 {
        self.list
            .iter()
            .filter(|d| matches!(d.kind, DisturbanceKind::Impulse | DisturbanceKind::Step))
            .filter(|d| d.active(t))
            .map(|d| d.magnitude)
            .sum()
    }

    /// Force noise at `t` (N); draws from the generator only while a noise source is active.
    pub fn force_noise(&mut self, t: f64) -> f64 {
        let mut f = 0.0;
        for d in &self.list {
            if d.kind == DisturbanceKind::ForceNoise && d.active(t) && d.magnitude > 0.0 {
                f += d.magnitude * self.rng.normal();
            }
        }
        f
    }

    /// The state as the sensors report it at `t`.
    pub fn measure(&mut self, x: &State, t: f64) -> State {
        let mut m = *x;
        for d in &self.list {
            if d.kind == DisturbanceKind::SensorNoise && d.active(t) {
                let std = d.std.unwrap_or([d.magnitude; 4]);
                for (i, s) in std.iter().enumerate() {
                    if *s > 0.0 {
                        m[i] += s * self.rng.normal();
                    }
                }
            }
        }
        m
    }
}
