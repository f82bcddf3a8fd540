//! Energy swing-up with a catch: the textbook energy-shaping law on the collocated PFL
//! (Spong 1995; Astrom & Furuta 2000; Underactuated Robotics, ch. 3) pumps the
//! unactuated coordinates' energy to the upright's, then a catch controller (the NMPC
//! or the LQR) takes over inside a region around the upright, and hands back if an
//! angle falls past the machine's `angle_limit`.
//!
//! The law commands the actuated acceleration `v = q_a''` and applies `u = Psi(x, v)`:
//!
//! ```text
//! E_p = q_na'^T M22 q_na' / 2 + V(q) - (M11(q) - M11(q_up)) q_a'^2 / 2
//! w   = M21^T q_na'                            dE_p/dt = -w v (+ Coriolis terms)
//! v   = a sat(k (E_p - E_up) / dE sign(w)) - kp (q_a - q_a_f) - kd (q_a' - q_a_f'),  |v| <= a
//! ```
//!
//! so the energy error shrinks while the actuated coordinate is pulled back to its
//! target (`kp = 0` for a cyclic coordinate: a wheel only has its speed damped). On a
//! track the law brakes at full acceleration once stopping would pass 90 % of it. `dE` is
//! the energy between the upright and the state with every unactuated angle turned by
//! pi, which makes `k` dimensionless; `sign(0) = 1` starts a pendulum hanging at rest.

use super::{Controller, DecisionReport, Target};
use crate::family::RefPoint;
use crate::model::{Model, State, MAX_DOF, MAX_ETA};
#[allow(unused_imports)]
use crate::prelude::*;
use crate::store::{own, Own};
use core::f64::consts::{PI, TAU};

/// What the catch does with the actuated coordinate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum CatchActuated {
    /// The catch controller brings it back to its target from wherever it is (a cart
    /// on its track, a wheel's speed).
    Return,
    /// It is a free angle whose position does not matter (a Furuta arm): the catch
    /// holds it where it was caught.
    HoldWhereCaught,
    /// It shapes the upright (a two-link machine's elbow or shoulder): the catch region
    /// weighs it too, with the angle and rate weights of `Q`.
    PartOfUpright,
}

/// Settings of the swing-up law.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SwingUpConfig {
    /// Energy gain `k` (dimensionless: per unit of the relative energy error).
    pub gain: f64,
    /// Largest commanded actuated acceleration `a` (the coordinate's unit per s^2).
    pub accel: f64,
    /// Stiffness pulling the actuated coordinate back to its target (1/s^2).
    pub kp: f64,
    /// Damping of the actuated coordinate (1/s).
    pub kd: f64,
    /// The catch region: `||wrap(eta) - eta_f||_Q < catch_region`.
    pub catch_region: f64,
    /// `Q` on eta (the section's weight).
    pub q: [f64; MAX_ETA],
    /// The upright to reach (the first target).
    pub target: Target,
    /// Which coordinates are angles that may turn through (wrapped for the catch).
    pub wraps: [bool; MAX_DOF],
    /// The input limit (the law's `Psi` is saturated there by the plant).
    pub input_limit: f64,
    /// What the catch does with the actuated coordinate.
    pub actuated: CatchActuated,
    /// The actuated coordinate is cyclic (a wheel).
    pub cyclic: bool,
    /// A stroke or track `|q_a| < stroke` the swing must stay inside, if any.
    pub stroke: Option<f64>,
    /// The catch gives up, and the swing resumes, when an unactuated angle (or an
    /// actuated one that shapes the upright) is further than this from its target: the
    /// machine's `angle_limit`, which no longer ends a swing-up run.
    pub release_angle: f64,
}

/// Which controller is in charge.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Mode {
    /// The energy law.
    Swing,
    /// The catch controller.
    Catch,
}

impl Mode {
    /// The mode's name in files and panels.
    pub fn name(self) -> &'static str {
        match self {
            Self::Swing => "swing",
            Self::Catch => "catch",
        }
    }
}

/// The swing-up controller.
pub struct SwingUp {
    /// The controller's own model.
    pub model: Own<dyn Model>,
    /// Settings.
    pub config: SwingUpConfig,
    /// The controller that balances once caught (NMPC or LQR).
    pub catch: Own<Controller>,
    mode: Mode,
    /// Whole turns taken off each coordinate while caught, fixed at the catch so the
    /// catch controller sees a continuous state.
    offset: State,
    e_up: f64,
    e_scale: f64,
}

/// `a - b` wrapped into `(-pi, pi]`.
pub fn wrap_angle(d: f64) -> f64 {
    let r = (d + PI).rem_euclid(TAU) - PI;
    if r <= -PI {
        r + TAU
    } else {
        r
    }
}

impl SwingUp {
    /// The law over `model`, catching with `catch`.
    pub fn new(model: Own<dyn Model>, config: SwingUpConfig, catch: Controller) -> Self {
        let dof = model.dof();
        let mut up = State::zeros();
        up[0] = config.target.xi_f[0];
        for j in 1..dof {
            up[2 * j] = config.target.eta_f[2 * (j - 1)];
        }
        let e_up = model.potential_energy(&up);
        let mut down = up;
        for j in 1..dof {
            down[2 * j] += PI;
        }
        let e_scale = (e_up - model.potential_energy(&down)).abs().max(1e-12);
        Self {
            model,
            config,
            catch: own(catch),
            mode: Mode::Swing,
            offset: State::zeros(),
            e_up,
            e_scale,
        }
    }

    /// Who is in charge.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The energy `E_p` of the unactuated coordinates with the actuated one held.
    pub fn energy(&self, x: &State) -> f64 {
        let m = self.model.mass_matrix(x);
        let dof = self.model.dof();
        let mut t = 0.0;
        for i in 1..dof {
            for j in 1..dof {
                t += 0.5 * m[(i, j)] * x[2 * i + 1] * x[2 * j + 1];
            }
        }
        // The actuated coordinate's motion changes the unactuated ones' effective
        // potential where M11 depends on them (the Furuta arm's spin flings its pendulum
        // outwards): the Jacobi integral of the held-speed motion counts it.
        let mut at_target = *x;
        for j in 1..dof {
            at_target[2 * j] = self.config.target.eta_f[2 * (j - 1)];
        }
        let m11_up = self.model.mass_matrix(&at_target)[(0, 0)];
        t - 0.5 * (m[(0, 0)] - m11_up) * x[1] * x[1] + self.model.potential_energy(x)
    }

    /// The upright's energy `E_up`.
    pub fn target_energy(&self) -> f64 {
        self.e_up
    }

    /// `x` with each wrapping coordinate brought within half a turn of the target.
    fn wrapped(&self, x: &State) -> State {
        let mut w = *x;
        for j in 0..self.model.dof() {
            if self.config.wraps[j] {
                let f = self.target_position(j);
                w[2 * j] = f + wrap_angle(x[2 * j] - f);
            }
        }
        w
    }

    fn target_position(&self, j: usize) -> f64 {
        if j == 0 {
            self.config.target.xi_f[0]
        } else {
            self.config.target.eta_f[2 * (j - 1)]
        }
    }

    /// `||wrap(eta) - eta_f||_Q`, plus the actuated rate's error with `Q`'s rate weight
    /// (not a wheel's: only the catch controller manages its speed), plus the actuated
    /// position's with the angle weight where it shapes the upright.
    pub fn region_error(&self, x: &State) -> f64 {
        let w = self.wrapped(x);
        let n = 2 * (self.model.dof() - 1);
        let mut e = crate::model::eta(&w) - self.config.target.eta();
        for v in e.iter_mut().skip(n) {
            *v = 0.0;
        }
        let mut sq = super::q_norm(&self.config.q, &e, n).powi(2);
        let t = &self.config.target;
        if !self.config.cyclic {
            sq += self.config.q[1] * (w[1] - t.xi_f[1]).powi(2);
        }
        if self.config.actuated == CatchActuated::PartOfUpright {
            sq += self.config.q[0] * (w[0] - t.xi_f[0]).powi(2);
        }
        sq.sqrt()
    }

    /// The state the catch controller sees (whole turns taken off).
    pub fn view(&self, x: &State) -> State {
        x - self.offset
    }

    /// Switch modes on the measured state; `Some(mode)` when it changed.
    pub fn update(&mut self, x: &State) -> Option<Mode> {
        let e = self.region_error(x);
        match self.mode {
            Mode::Swing if e < self.config.catch_region => {
                let w = self.wrapped(x);
                self.offset = x - w;
                if self.config.actuated == CatchActuated::HoldWhereCaught {
                    self.offset[0] = x[0] - self.config.target.xi_f[0];
                }
                self.mode = Mode::Catch;
                Some(Mode::Catch)
            }
            Mode::Catch if self.fallen(x) => {
                self.mode = Mode::Swing;
                Some(Mode::Swing)
            }
            _ => None,
        }
    }

    /// Is an angle that shapes the upright past the release angle?
    pub fn fallen(&self, x: &State) -> bool {
        let w = self.wrapped(x);
        let first = if self.config.actuated == CatchActuated::PartOfUpright {
            0
        } else {
            1
        };
        (first..self.model.dof())
            .any(|j| (w[2 * j] - self.target_position(j)).abs() > self.config.release_angle)
    }

    /// The energy law's actuated acceleration `v` at `x`.
    pub fn swing_acceleration(&self, x: &State) -> f64 {
        let c = &self.config;
        let m = self.model.mass_matrix(x);
        let mut w = 0.0;
        for j in 1..self.model.dof() {
            w += m[(0, j)] * x[2 * j + 1];
        }
        let s = if w < 0.0 { -1.0 } else { 1.0 };
        let rel = (self.energy(x) - self.e_up) / self.e_scale;
        let pump = c.accel * (c.gain * rel * s).clamp(-1.0, 1.0);
        let xw = self.wrapped(x);
        let v = pump - c.kp * (xw[0] - c.target.xi_f[0]) - c.kd * (x[1] - c.target.xi_f[1]);
        let v = v.clamp(-c.accel, c.accel);
        match c.stroke {
            // Brake at full acceleration once stopping would take the cart past 90 % of
            // its track: the swing never runs into the limit.
            Some(stroke) if x[1] != 0.0 => {
                let stop = x[0] + x[1] * x[1].abs() / (2.0 * c.accel);
                if stop.abs() >= 0.9 * stroke && stop * x[1] > 0.0 {
                    -c.accel * x[1].signum()
                } else {
                    v
                }
            }
            _ => v,
        }
    }

    /// Decide at `t_k`: the catch controller's decision while caught.
    pub fn decide(&mut self, x: &State, t: f64) -> Option<DecisionReport> {
        match self.mode {
            Mode::Catch => {
                let v = self.view(x);
                self.catch.decide(&v, t)
            }
            Mode::Swing => None,
        }
    }

    /// The input at `t` (before saturation).
    pub fn input(&self, x: &State, t: f64) -> f64 {
        match self.mode {
            Mode::Catch => self.catch.input(&self.view(x), t),
            Mode::Swing => self.model.pfl_input(x, self.swing_acceleration(x)),
        }
    }

    /// The catch controller's reference while caught (in the plant's turns).
    pub fn reference(&self, t: f64) -> Option<RefPoint> {
        match self.mode {
            Mode::Catch => self.catch.reference(t).map(|r| self.in_plant_turns(r)),
            Mode::Swing => None,
        }
    }

    /// [`SwingUp::input`] and [`SwingUp::reference`] together (the catch's reference
    /// computed once).
    pub fn input_and_reference(&self, x: &State, t: f64) -> (f64, Option<RefPoint>) {
        match self.mode {
            Mode::Catch => {
                let (u, r) = self.catch.input_and_reference(&self.view(x), t);
                (u, r.map(|r| self.in_plant_turns(r)))
            }
            Mode::Swing => (self.input(x, t), None),
        }
    }

    /// A reference of the catch controller's view in the plant's turns.
    fn in_plant_turns(&self, mut r: RefPoint) -> RefPoint {
        r.pos += self.offset[0];
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angles_wrap_into_half_open_turn() {
        for (d, w) in [
            (0.0, 0.0),
            (PI, PI),
            (-PI, PI),
            (3.0 * PI, PI),
            (TAU + 0.5, 0.5),
            (-TAU - 0.5, -0.5),
            (7.0, 7.0 - TAU),
        ] {
            assert!(
                (wrap_angle(d) - w).abs() < 1e-12,
                "{d}: {} vs {w}",
                wrap_angle(d)
            );
        }
    }
}
