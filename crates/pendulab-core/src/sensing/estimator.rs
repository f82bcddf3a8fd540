//! The estimators that make the controller's state from the measurements:
//!
//! - `exact`: the true state (what every controller had before sensors existed);
//! - `difference`: measured positions as they are, velocities by backward differences
//!   of successive samples through a first-order low-pass (measured rates as they are);
//! - `kalman`: a linear Kalman filter on the controller's model linearised at the
//!   target, discretised exactly per plant step with the input held over it;
//! - `ekf`: an extended Kalman filter on the controller's own nonlinear model (its RK4
//!   step, with the step's exact Jacobian from the dual-number linearisation at each
//!   RK4 stage).
//!
//! Both filters update at each sample with one scalar update per measured channel
//! (Joseph form; the channels' noises are independent) and predict across the known
//! sensor delay, and any actuator delay, with the commands they saw applied. Nothing
//! here allocates once built.

#[cfg(feature = "std")]
use super::Sensors;
use super::{steps, DelayLine, SensorsConfig};
use crate::model::{Model, State, Vec3, STATE_LEN};
#[allow(unused_imports)]
use crate::prelude::*;
use crate::store::{own, Own, Ring};
use nalgebra::SMatrix;

/// A state-sized square matrix (a covariance, a transition).
pub type StateMatrix = SMatrix<f64, STATE_LEN, STATE_LEN>;

/// Which estimator (`estimator.kind`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum EstimatorKind {
    /// The true state.
    #[default]
    Exact,
    /// Backward differences through a low-pass.
    Difference,
    /// A linear Kalman filter at the target.
    Kalman,
    /// An extended Kalman filter on the controller's model.
    Ekf,
}

impl EstimatorKind {
    /// Every kind, in the order menus list them.
    pub const ALL: [Self; 4] = [Self::Exact, Self::Difference, Self::Kalman, Self::Ekf];

    /// The kind's name in presets, files and labels.
    pub fn name(self) -> &'static str {
        match self {
            Self::Exact => "exact",
            Self::Difference => "difference",
            Self::Kalman => "kalman",
            Self::Ekf => "ekf",
        }
    }

    /// The kind of this name.
    pub fn by_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Does it predict with a model (and so need one)?
    pub fn is_filter(self) -> bool {
        matches!(self, Self::Kalman | Self::Ekf)
    }
}

/// A filter's belief before its first measurement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prior {
    /// The mean.
    pub mean: State,
    /// The variance of each entry (independent).
    pub variance: [f64; STATE_LEN],
}

/// The linearisation a `kalman` filter predicts with: `x' = x_f + Ad (x - x_f) + Bd (u - u_f)`.
#[derive(Clone, Debug)]
struct Linear {
    ad: StateMatrix,
    bd: State,
    x_f: State,
    u_f: f64,
}

/// A Kalman or extended Kalman filter.
#[derive(Clone)]
struct Filter {
    model: Own<dyn Model>,
    linear: Option<Linear>,
    /// The state's entries, `2 dof`: the matrices' leading `n x n` block is all the
    /// filter reads and writes (the rest stays zero).
    n: usize,
    dt: f64,
    /// Estimate at the instant of the last sample used.
    x: State,
    p: StateMatrix,
    instant: u64,
    /// Process noise variance per plant step.
    qd: [f64; STATE_LEN],
    /// Measurement variances (0 where not measured).
    r: [f64; STATE_LEN],
}

impl Filter {
    fn propagate(&self, x: &State, u: f64) -> State {
        match &self.linear {
            Some(l) => {
                let n = self.n;
                let dx: [f64; STATE_LEN] =
                    core::array::from_fn(|j| if j < n { x[j] - l.x_f[j] } else { 0.0 });
                let du = u - l.u_f;
                let mut out = l.x_f;
                for i in 0..n {
                    let mut acc = 0.0;
                    for j in 0..n {
                        acc += l.ad[(i, j)] * dx[j];
                    }
                    out[i] = (out[i] + acc) + l.bd[i] * du;
                }
                out
            }
            None => self.model.step(x, u, &Vec3::zeros(), self.dt),
        }
    }

    fn predict(&mut self, u: f64) {
        let n = self.n;
        let f = match &self.linear {
            Some(l) => l.ad,
            None => step_jacobian(self.model.as_ref(), &self.x, u, self.dt),
        };
        self.x = self.propagate(&self.x, u);
        // F P F^T is symmetric: its upper triangle from (F P) F^T, mirrored.
        let fp = mul_block(&f, &self.p, n);
        for i in 0..n {
            for j in i..n {
                let mut acc = 0.0;
                for k in 0..n {
                    acc += fp[(i, k)] * f[(j, k)];
                }
                self.p[(i, j)] = acc;
                self.p[(j, i)] = acc;
            }
            self.p[(i, i)] += self.qd[i];
        }
    }

    fn update(&mut self, z: &State) {
        let n = self.n;
        for i in 0..n {
            let r = self.r[i];
            if r == 0.0 {
                continue;
            }
            let s = self.p[(i, i)] + r;
            let mut k = State::zeros();
            for row in 0..n {
                k[row] = self.p[(row, i)] / s;
            }
            let y = z[i] - self.x[i];
            for row in 0..n {
                self.x[row] += k[row] * y;
            }
            // Joseph form, (I - k e_i^T) P (I - k e_i^T)^T + r k k^T: stays symmetric
            // positive semi-definite whatever the gain. Its factors differ from the
            // identity in one column, so each product is a rank-one change (n^2, not
            // n^3): first rows, A P = P - k P_i., then columns,
            // (A P) A^T + r k k^T = A P + (r k - (A P)_.i) k^T, whose upper triangle is
            // mirrored (the result is symmetric).
            let pi: [f64; STATE_LEN] = core::array::from_fn(|c| self.p[(i, c)]);
            // Only the entries read below: the upper triangle and column i.
            let mut ap = self.p;
            for row in 0..n {
                for c in row..n {
                    ap[(row, c)] -= k[row] * pi[c];
                }
                if row > i {
                    ap[(row, i)] -= k[row] * pi[i];
                }
            }
            let w: [f64; STATE_LEN] = core::array::from_fn(|row| r * k[row] - ap[(row, i)]);
            for row in 0..n {
                for c in row..n {
                    let v = ap[(row, c)] + w[row] * k[c];
                    self.p[(row, c)] = v;
                    self.p[(c, row)] = v;
                }
            }
        }
    }
}

/// `a b` on the leading `n x n` block, the rest zero: a 2-DOF machine's filter works on
/// 4 x 4 of its 6 x 6 storage, 64 products where the whole would take 216.
fn mul_block(a: &StateMatrix, b: &StateMatrix, n: usize) -> StateMatrix {
    let mut c = StateMatrix::zeros();
    for j in 0..n {
        for i in 0..n {
            let mut acc = 0.0;
            for k in 0..n {
                acc += a[(i, k)] * b[(k, j)];
            }
            c[(i, j)] = acc;
        }
    }
    c
}

/// `I + a s` on the leading `n x n` block (the rest zero).
fn eye_plus(a: &StateMatrix, s: f64, n: usize) -> StateMatrix {
    let mut c = StateMatrix::zeros();
    for j in 0..n {
        for i in 0..n {
            c[(i, j)] = a[(i, j)] * s;
        }
        c[(j, j)] += 1.0;
    }
    c
}

/// The `difference` estimator's memory.
#[derive(Clone, Debug)]
struct Difference {
    n: usize,
    dt: f64,
    cutoff: f64,
    /// The low-pass's `1 - exp(-2 pi f T)` for the usual sample gap.
    alpha: f64,
    every: u64,
    rates: [bool; STATE_LEN],
    previous: Option<(u64, State)>,
    estimate: State,
}

impl Difference {
    fn take(&mut self, instant: u64, z: &State) {
        let mut est = self.estimate;
        for c in 0..self.n / 2 {
            est[2 * c] = z[2 * c];
            if self.rates[2 * c + 1] {
                est[2 * c + 1] = z[2 * c + 1];
            } else if let Some((j, prev)) = self.previous.filter(|(j, _)| *j < instant) {
                let gap = instant - j;
                let period = gap as f64 * self.dt;
                let raw = (z[2 * c] - prev[2 * c]) / period;
                let alpha = if gap == self.every {
                    self.alpha
                } else {
                    1.0 - crate::math::exp(-2.0 * core::f64::consts::PI * self.cutoff * period)
                };
                est[2 * c + 1] += alpha * (raw - est[2 * c + 1]);
            }
        }
        self.estimate = est;
        self.previous = Some((instant, *z));
    }
}

#[derive(Clone)]
enum Inner {
    Exact,
    Difference(Difference),
    Filter(Own<Filter>),
}

/// An estimator at run time (see the module's text).
#[derive(Clone)]
pub struct Estimator {
    kind: EstimatorKind,
    inner: Inner,
    /// The inputs assumed over the last plant steps, oldest first.
    inputs: Ring<f64>,
    keep: usize,
    /// The known actuator delay between a command and its input.
    command_delay: DelayLine,
    now: State,
    started: bool,
}

impl Estimator {
    fn with(kind: EstimatorKind, inner: Inner, keep: usize) -> Self {
        Self {
            kind,
            inner,
            inputs: Ring::with_capacity(keep),
            keep,
            command_delay: DelayLine::new(0, 0.0),
            now: State::zeros(),
            started: false,
        }
    }

    /// The true state, as without sensors.
    pub fn exact() -> Self {
        Self::with(EstimatorKind::Exact, Inner::Exact, 0)
    }

    /// Backward differences through a low-pass of `cutoff` Hz on a machine of `n` state
    /// entries.
    pub fn difference(sensors: &SensorsConfig, n: usize, dt: f64, cutoff: f64) -> Self {
        let every = sensors.every(dt);
        let mut rates = [false; STATE_LEN];
        for (i, r) in rates.iter_mut().enumerate() {
            *r = sensors.measures(i);
        }
        let period = every as f64 * dt;
        let inner = Inner::Difference(Difference {
            n,
            dt,
            cutoff,
            alpha: 1.0 - crate::math::exp(-2.0 * core::f64::consts::PI * cutoff * period),
            every,
            rates,
            previous: None,
            estimate: State::zeros(),
        });
        Self::with(EstimatorKind::Difference, inner, 0)
    }

    /// A filter on `model`: `linear_at = Some((x_f, u_f))` for the linear Kalman filter
    /// at that equilibrium, `None` for the EKF. `process_noise` is the standard
    /// deviation per `sqrt(s)` of a white noise on each state entry's rate.
    pub fn filter(
        model: Own<dyn Model>,
        linear_at: Option<(State, f64)>,
        sensors: &SensorsConfig,
        dt: f64,
        process_noise: &[f64; STATE_LEN],
        prior: Prior,
    ) -> Self {
        let n = 2 * model.dof();
        let linear = linear_at.map(|(x_f, u_f)| {
            let (a, b) = model.linearisation_exact(&x_f, u_f);
            let (ad, bd) = discretise(&a, &b, dt);
            Linear { ad, bd, x_f, u_f }
        });
        let mut qd = [0.0; STATE_LEN];
        let mut r = [0.0; STATE_LEN];
        for i in 0..n {
            qd[i] = process_noise[i] * process_noise[i] * dt;
            r[i] = sensors.channels[i].map_or(0.0, |c| c.variance());
        }
        let every = sensors.every(dt);
        let keep = (steps(sensors.delay, dt) + every) as usize + 2;
        let kind = if linear.is_some() {
            EstimatorKind::Kalman
        } else {
            EstimatorKind::Ekf
        };
        let inner = Inner::Filter(own(Filter {
            model,
            linear,
            n,
            dt,
            x: prior.mean,
            p: StateMatrix::from_fn(|i, j| {
                if i == j && i < n {
                    prior.variance[i]
                } else {
                    0.0
                }
            }),
            instant: 0,
            qd,
            r,
        }));
        Self::with(kind, inner, keep)
    }

    /// The commands reach the plant `delay` plant steps late (a known actuator delay).
    pub fn with_command_delay(mut self, delay: u64) -> Self {
        self.command_delay = DelayLine::new(delay, 0.0);
        self.keep += delay as usize;
        self.inputs = Ring::with_capacity(self.keep);
        self
    }

    /// Which estimator.
    pub fn kind(&self) -> EstimatorKind {
        self.kind
    }

    #[cfg(feature = "std")]
    /// The estimate at plant step `k`: `truth` is the true state (the exact estimator's
    /// answer), `sensors` the measurements, `arrived` whether a sample arrived now.
    pub fn estimate(
        &mut self,
        k: u64,
        truth: &State,
        sensors: Option<&Sensors>,
        arrived: bool,
    ) -> State {
        let sample = sensors.map(|s| (s.measurement(), s.instant()));
        self.estimate_from(k, truth, sample, arrived)
    }

    /// [`Estimator::estimate`] from the sensors' last sample and its instant (what a
    /// board is sent), `None` without sensors.
    pub fn estimate_from(
        &mut self,
        k: u64,
        truth: &State,
        sample: Option<(&State, u64)>,
        arrived: bool,
    ) -> State {
        let started = self.started;
        let fresh = arrived || !started;
        self.started = true;
        let Some((z, j)) = sample else {
            self.now = *truth;
            return self.now;
        };
        let inputs = &self.inputs;
        let now = match &mut self.inner {
            Inner::Exact => *truth,
            Inner::Difference(d) => {
                if fresh {
                    d.take(j, z);
                }
                d.estimate
            }
            Inner::Filter(f) => {
                if !started {
                    // Fitted during a run: the prior is of the first sample's instant.
                    f.instant = j;
                }
                if fresh {
                    if j > f.instant {
                        for i in f.instant..j {
                            f.predict(input_at(inputs, i, k));
                        }
                        f.instant = j;
                    }
                    f.update(z);
                    let mut x = f.x;
                    for i in j..k {
                        x = f.propagate(&x, input_at(inputs, i, k));
                    }
                    x
                } else if k > 0 {
                    f.propagate(&self.now, input_at(inputs, k - 1, k))
                } else {
                    self.now
                }
            }
        };
        self.now = now;
        now
    }

    /// The command the controller sent at this plant step (after the input limit and
    /// the DAC): the input the estimator assumes over the step, late by the actuator's
    /// known delay.
    pub fn applied(&mut self, command: f64) {
        if self.keep == 0 {
            return;
        }
        let u = self.command_delay.push(command);
        if self.inputs.len() == self.keep {
            self.inputs.pop_front();
        }
        self.inputs.push_back(u);
    }

    /// A filter's estimate and covariance at the instant of the last sample it used,
    /// and that instant (plant steps).
    pub fn filter_state(&self) -> Option<(State, StateMatrix, u64)> {
        match &self.inner {
            Inner::Filter(f) => Some((f.x, f.p, f.instant)),
            _ => None,
        }
    }
}

/// The input assumed over plant step `i`, asked at step `k` (`i < k`; 0 before the
/// start).
#[inline]
fn input_at(inputs: &Ring<f64>, i: u64, k: u64) -> f64 {
    let back = (k - i) as usize;
    let len = inputs.len();
    if back == 0 || back > len {
        0.0
    } else {
        inputs[len - back]
    }
}

/// The exact Jacobian of one RK4 step of `model` at `(x, u)`: the stages' Jacobians
/// chained, each stage's `A` exact (dual numbers).
///
/// On the leading `2 dof` block: past it the matrix is zero.
pub fn step_jacobian(model: &dyn Model, x: &State, u: f64, dt: f64) -> StateMatrix {
    let n = 2 * model.dof();
    let ext = Vec3::zeros();
    let (a1, _) = model.linearisation_exact(x, u);
    let k1 = model.derivative(x, u, &ext);
    let x2 = x + k1 * (0.5 * dt);
    let (a2, _) = model.linearisation_exact(&x2, u);
    let j2 = mul_block(&a2, &eye_plus(&a1, 0.5 * dt, n), n);
    let k2 = model.derivative(&x2, u, &ext);
    let x3 = x + k2 * (0.5 * dt);
    let (a3, _) = model.linearisation_exact(&x3, u);
    let j3 = mul_block(&a3, &eye_plus(&j2, 0.5 * dt, n), n);
    let k3 = model.derivative(&x3, u, &ext);
    let x4 = x + k3 * dt;
    let (a4, _) = model.linearisation_exact(&x4, u);
    let j4 = mul_block(&a4, &eye_plus(&j3, dt, n), n);
    let mut sum = StateMatrix::zeros();
    for j in 0..n {
        for i in 0..n {
            sum[(i, j)] = a1[(i, j)] + j2[(i, j)] * 2.0 + j3[(i, j)] * 2.0 + j4[(i, j)];
        }
    }
    eye_plus(&sum, dt / 6.0, n)
}

/// `Ad = exp(A dt)` and `Bd = (integral_0^dt exp(A s) ds) B`: Taylor series on a step
/// scaled below 1/2 in norm, then squared back (`Phi(2h) = Phi(h)^2`,
/// `Gamma(2h) = Gamma(h) + Phi(h) Gamma(h)`).
pub fn discretise(a: &StateMatrix, b: &State, dt: f64) -> (StateMatrix, State) {
    let norm = a.abs().row_sum().max() * dt;
    let mut squarings = 0;
    while norm / f64::from(1u32 << squarings) > 0.5 && squarings < 30 {
        squarings += 1;
    }
    let h = dt / f64::from(1u32 << squarings);
    let eye = StateMatrix::identity();
    let mut phi = eye;
    let mut gamma = eye * h;
    let mut term = eye;
    for k in 1..=20 {
        term = term * a * (h / k as f64);
        phi += term;
        gamma += term * (h / (k + 1) as f64);
    }
    for _ in 0..squarings {
        gamma += phi * gamma;
        phi = phi * phi;
    }
    (phi, gamma * b)
}
