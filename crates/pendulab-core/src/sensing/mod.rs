//! What the controller sees of the plant, and what the plant gets of the controller:
//! sensors that sample the state at their own rate, late by a delay, with seeded
//! Gaussian noise and quantisation; an actuator that delays, quantises and lags the
//! command; and the estimators ([`estimator`]) that make the state the controller uses
//! from the measurements.
//!
//! The contract: the measurement the controller has at step `k` is the sample taken at
//! the latest sample instant at or before `k - delay` (instants are the multiples of
//! the sample period from the start; before the first such sample arrives the
//! controller has a reading of the initial state); a sample is the true value plus
//! noise, then quantised to `resolution * round(value / resolution)`.

#[allow(unused_imports)]
use crate::prelude::*;
pub mod estimator;

pub use estimator::{Estimator, EstimatorKind};

use crate::model::{State, STATE_LEN};
use crate::rng::Rng;
use crate::store::Ring;
#[cfg(feature = "std")]
use std::collections::VecDeque;

/// Most plant steps a sensor or actuator delay, or a sample period, may span (its
/// buffers are sized once, up front).
pub const MAX_STEPS: u64 = 100_000;

/// One measured quantity (a coordinate, or a coordinate's rate).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Channel {
    /// Quantisation step in the quantity's unit (0: none).
    pub resolution: f64,
    /// Standard deviation of the Gaussian noise (0: none).
    pub noise: f64,
}

impl Channel {
    /// A reading of `v`: plus noise, then quantised.
    #[inline]
    pub fn read(&self, v: f64, rng: &mut Rng) -> f64 {
        let mut y = v;
        if self.noise > 0.0 {
            y += self.noise * rng.normal();
        }
        quantise(y, self.resolution)
    }

    /// The variance a filter assumes for this channel: the noise's, or a uniform
    /// quantisation error's (`resolution^2 / 12`) where there is no noise.
    pub fn variance(&self) -> f64 {
        let v = if self.noise > 0.0 {
            self.noise * self.noise
        } else {
            self.resolution * self.resolution / 12.0
        };
        // An exact channel still gets a little room, so the filter's gain stays finite.
        v.max(1e-18)
    }
}

/// `resolution * round(v / resolution)` (`v` itself for a resolution of 0).
#[inline]
pub fn quantise(v: f64, resolution: f64) -> f64 {
    if resolution > 0.0 {
        resolution * (v / resolution).round()
    } else {
        v
    }
}

/// `[sensors]`: how the state is measured.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SensorsConfig {
    /// Sample period (s; `None`: every plant step).
    pub rate: Option<f64>,
    /// Delay between a sample and its use (s).
    pub delay: f64,
    /// Seed of the sensors' own noise.
    pub seed: u64,
    /// The sensor on each state entry (CSV order; `None`: not measured).
    pub channels: [Option<Channel>; STATE_LEN],
}

impl Default for SensorsConfig {
    fn default() -> Self {
        Self {
            rate: None,
            delay: 0.0,
            seed: 1,
            channels: [None; STATE_LEN],
        }
    }
}

impl SensorsConfig {
    /// Is state entry `i` measured?
    pub fn measures(&self, i: usize) -> bool {
        self.channels.get(i).is_some_and(|c| c.is_some())
    }

    /// The sample period in plant steps of `dt` (one at least).
    pub fn every(&self, dt: f64) -> u64 {
        self.rate.map_or(1, |r| steps(r, dt)).max(1)
    }

    /// The state entries measured, in CSV order.
    pub fn measured(&self) -> impl Iterator<Item = usize> + '_ {
        (0..STATE_LEN).filter(|&i| self.measures(i))
    }
}

/// `[actuator]`: what happens to the command on its way to the plant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ActuatorConfig {
    /// First-order lag `lag * u' = u_cmd - u` (s; 0: none).
    pub lag: f64,
    /// Delay of the command (s).
    pub delay: f64,
    /// Quantisation of the command, like a DAC's (0: none).
    pub resolution: f64,
}

/// `[estimator]`: how the controller's state is made from the measurements.
#[cfg(feature = "std")]
#[derive(Clone, Debug, PartialEq)]
pub struct EstimatorConfig {
    /// Which estimator.
    pub kind: EstimatorKind,
    /// `difference`: the low-pass cut-off of the differenced velocities (Hz).
    pub cutoff: f64,
    /// `kalman`, `ekf`: the standard deviation of a white noise on each state's rate
    /// (per `sqrt(s)`): one number for every entry, or one per entry; empty: the default.
    pub process_noise: Vec<f64>,
}

#[cfg(feature = "std")]
impl Default for EstimatorConfig {
    fn default() -> Self {
        Self {
            kind: EstimatorKind::Difference,
            cutoff: 50.0,
            process_noise: Vec::new(),
        }
    }
}

/// The default process noise on every state entry (per `sqrt(s)`): on the ECP 505 with
/// encoders it gave a `theta_dot` error 17 times smaller than `[1e-3, 1]` did.
pub const DEFAULT_PROCESS_NOISE: [f64; 2] = [0.3, 0.3];

/// The sensors, actuator and estimator of a preset (each absent when not set).
#[cfg(feature = "std")]
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SensingConfig {
    /// `[sensors]`.
    pub sensors: Option<SensorsConfig>,
    /// `[actuator]`.
    pub actuator: Option<ActuatorConfig>,
    /// `[estimator]`.
    pub estimator: Option<EstimatorConfig>,
}

#[cfg(feature = "std")]
impl SensingConfig {
    /// Is anything set (then the files gain their measured, estimated and command
    /// columns)?
    pub fn is_set(&self) -> bool {
        self.sensors.is_some() || self.actuator.is_some() || self.estimator.is_some()
    }

    /// The estimator in force: the one set, else `difference` with sensors and `exact`
    /// without.
    pub fn estimator_kind(&self) -> EstimatorKind {
        match (&self.estimator, &self.sensors) {
            (Some(e), _) => e.kind,
            (None, Some(_)) => EstimatorKind::Difference,
            (None, None) => EstimatorKind::Exact,
        }
    }

    /// The process noise per state entry (`n` entries) in force.
    pub fn process_noise(&self, n: usize) -> [f64; STATE_LEN] {
        let given = self
            .estimator
            .as_ref()
            .map(|e| e.process_noise.as_slice())
            .unwrap_or(&[]);
        let mut out = [0.0; STATE_LEN];
        for (i, o) in out.iter_mut().enumerate().take(n) {
            *o = match given.len() {
                0 => DEFAULT_PROCESS_NOISE[i % 2],
                1 => given[0],
                _ => given.get(i).copied().unwrap_or(0.0),
            };
        }
        out
    }
}

#[cfg(feature = "std")]
impl SensingConfig {
    #[cfg(feature = "std")]
    /// The numeric settings a study may vary on this preset (its tables that are set):
    /// `sensors.rate`, `sensors.delay`, `sensors.<quantity>.resolution` and `.noise` of
    /// each measured quantity, `actuator.lag`, `actuator.delay`, `actuator.resolution`.
    pub fn study_keys(&self, state_names: &[String]) -> Vec<String> {
        let mut keys = Vec::new();
        if let Some(s) = &self.sensors {
            keys.extend(["sensors.rate".to_string(), "sensors.delay".to_string()]);
            for i in s.measured() {
                for f in ["resolution", "noise"] {
                    keys.push(format!("sensors.{}.{f}", state_names[i]));
                }
            }
        }
        if self.actuator.is_some() {
            for f in ["lag", "delay", "resolution"] {
                keys.push(format!("actuator.{f}"));
            }
        }
        keys
    }

    #[cfg(feature = "std")]
    /// The value of a numeric setting `key` (see [`Self::study_keys`]) on a run of plant
    /// step `dt`, to change in place; `None` if this preset has no such setting.
    pub fn value_mut(&mut self, key: &str, state_names: &[String], dt: f64) -> Option<&mut f64> {
        let parts: Vec<&str> = key.split('.').collect();
        match parts.as_slice() {
            ["sensors", "rate"] => {
                let s = self.sensors.as_mut()?;
                Some(s.rate.get_or_insert(dt))
            }
            ["sensors", "delay"] => Some(&mut self.sensors.as_mut()?.delay),
            ["sensors", q, f] => {
                let i = state_names.iter().position(|n| n == q)?;
                let c = self.sensors.as_mut()?.channels[i].as_mut()?;
                match *f {
                    "resolution" => Some(&mut c.resolution),
                    "noise" => Some(&mut c.noise),
                    _ => None,
                }
            }
            ["actuator", f] => {
                let a = self.actuator.as_mut()?;
                match *f {
                    "lag" => Some(&mut a.lag),
                    "delay" => Some(&mut a.delay),
                    "resolution" => Some(&mut a.resolution),
                    _ => None,
                }
            }
            _ => None,
        }
    }
}

/// Is `key` a setting counted in whole plant steps (a delay or a sample period)?
pub fn in_whole_steps(key: &str) -> bool {
    matches!(key, "sensors.rate" | "sensors.delay" | "actuator.delay")
}

/// Whole plant steps in `s` seconds (the validation has checked it is whole).
pub fn steps(s: f64, dt: f64) -> u64 {
    ((s / dt).round() as u64).min(MAX_STEPS)
}

/// The sensors at run time: samples taken, held back by the delay, delivered (the
/// plant's side: not on a board).
#[cfg(feature = "std")]
#[derive(Clone, Debug)]
pub struct Sensors {
    config: SensorsConfig,
    every: u64,
    delay: u64,
    rng: Rng,
    waiting: VecDeque<(u64, State)>,
    current: State,
    instant: u64,
    start: u64,
}

#[cfg(feature = "std")]
impl Sensors {
    /// Sensors on a run of plant step `dt` from state `initial` at its first step.
    pub fn new(config: SensorsConfig, dt: f64, initial: &State) -> Self {
        Self::from_step(config, dt, initial, 0)
    }

    /// Sensors fitted at plant step `start` with the machine at `state` (a change made
    /// during a run): sample instants count from `start`.
    pub fn from_step(config: SensorsConfig, dt: f64, state: &State, start: u64) -> Self {
        let every = config.every(dt);
        let delay = steps(config.delay, dt);
        let mut rng = Rng::new(config.seed);
        let current = Self::sample(&config, state, &mut rng);
        Self {
            config,
            every,
            delay,
            rng,
            // Every sample in flight fits: no allocation while the run steps.
            waiting: VecDeque::with_capacity((delay / every) as usize + 2),
            current,
            instant: start,
            start,
        }
    }

    fn sample(config: &SensorsConfig, x: &State, rng: &mut Rng) -> State {
        let mut z = State::zeros();
        for (i, c) in config.channels.iter().enumerate() {
            if let Some(c) = c {
                z[i] = c.read(x[i], rng);
            }
        }
        z
    }

    /// At plant step `k` with true state `x`: sample if `k` is a sample instant, and
    /// deliver what the delay lets through; `true` if a sample arrived.
    pub fn step(&mut self, k: u64, x: &State) -> bool {
        if k >= self.start && (k - self.start) % self.every == 0 {
            let z = Self::sample(&self.config, x, &mut self.rng);
            self.waiting.push_back((k, z));
        }
        let mut arrived = false;
        while let Some(&(j, z)) = self.waiting.front() {
            if j + self.delay > k {
                break;
            }
            self.waiting.pop_front();
            self.current = z;
            self.instant = j;
            arrived = true;
        }
        arrived
    }

    /// The measurement in hand (unmeasured entries 0).
    pub fn measurement(&self) -> &State {
        &self.current
    }

    /// The plant step its sample was taken at.
    pub fn instant(&self) -> u64 {
        self.instant
    }

    /// The configuration.
    pub fn config(&self) -> &SensorsConfig {
        &self.config
    }

    /// Sample period in plant steps.
    pub fn every(&self) -> u64 {
        self.every
    }

    /// Delay in plant steps.
    pub fn delay(&self) -> u64 {
        self.delay
    }
}

/// A delay line of whole plant steps, holding `before` until its first value is due.
#[derive(Clone, Debug)]
pub struct DelayLine {
    steps: usize,
    line: Ring<f64>,
    before: f64,
}

impl DelayLine {
    /// A delay of `steps` plant steps that gives `before` until then.
    pub fn new(steps: u64, before: f64) -> Self {
        Self {
            steps: steps as usize,
            line: Ring::with_capacity(steps as usize + 1),
            before,
        }
    }

    /// Put in this step's value; get the one `steps` steps old.
    #[inline]
    pub fn push(&mut self, v: f64) -> f64 {
        self.line.push_back(v);
        if self.line.len() > self.steps {
            self.line.pop_front().unwrap_or(self.before)
        } else {
            self.before
        }
    }
}

/// The actuator at run time.
#[derive(Clone, Debug)]
pub struct Actuator {
    resolution: f64,
    delay: DelayLine,
    /// `exp(-dt / lag)` (0 without a lag).
    decay: f64,
    output: f64,
}

impl Actuator {
    /// An actuator on a run of plant step `dt`, at rest (output 0).
    pub fn new(config: &ActuatorConfig, dt: f64) -> Self {
        Self {
            resolution: config.resolution,
            delay: DelayLine::new(steps(config.delay, dt), 0.0),
            decay: if config.lag > 0.0 {
                crate::math::exp(-dt / config.lag)
            } else {
                0.0
            },
            output: 0.0,
        }
    }

    /// The DAC's resolution (0: none).
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// The command as the DAC gives it.
    #[inline]
    pub fn quantise(&self, u: f64) -> f64 {
        quantise(u, self.resolution)
    }

    /// Take this step's (quantised) command; give the input held over this step. The
    /// lag is integrated exactly for a command held over each step, so the input at
    /// step `k` after a step command `c` from rest is `c (1 - exp(-k dt / lag))`.
    #[inline]
    pub fn step(&mut self, command: f64) -> f64 {
        let c = self.delay.push(command);
        if self.decay == 0.0 {
            return c;
        }
        let u = self.output;
        self.output = c + (u - c) * self.decay;
        u
    }
}

/// What the controller saw at one plant step (a trajectory row's extra columns).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Seen {
    /// The measurement in hand (unmeasured entries 0).
    pub measured: State,
    /// The state the controller used.
    pub estimate: State,
    /// The controller's command (before the actuator's delay and lag).
    pub command: f64,
}
