//! Controllers: the low-dimensional NMPC of the paper, and "none" (open loop).

mod nmpc;

pub use nmpc::{DecisionReport, Nmpc, NmpcConfig, Prediction, SolveStatus};

use crate::family::RefPoint;
use crate::model::{State, UnderactuatedSystem, Vec2};
use serde::{Deserialize, Serialize};

/// One target of the sequence: the sub-states to reach at the end of an interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Target {
    /// Actuated target `xi_f = (s, s')`.
    pub xi_f: [f64; 2],
    /// Unactuated target `eta_f = (theta, theta')`.
    pub eta_f: [f64; 2],
}

impl Target {
    /// The upright at rest with the slide centred.
    pub const ORIGIN: Self = Self {
        xi_f: [0.0, 0.0],
        eta_f: [0.0, 0.0],
    };

    /// `xi_f` as a vector.
    pub fn xi(&self) -> Vec2 {
        Vec2::from(self.xi_f)
    }

    /// `eta_f` as a vector.
    pub fn eta(&self) -> Vec2 {
        Vec2::from(self.eta_f)
    }
}

/// The controller of a simulation.
pub enum Controller<M: UnderactuatedSystem> {
    /// `F = 0`: the plant on its own. Decision instants are still marked every `tau_c`
    /// so that the Poincare section can be recorded.
    None {
        /// Section period (s).
        tau_c: f64,
    },
    /// The paper's low-dimensional NMPC.
    Nmpc(Box<Nmpc<M>>),
}

impl<M: UnderactuatedSystem> Controller<M> {
    /// Decision period `tau_c` (s).
    pub fn tau_c(&self) -> f64 {
        match self {
            Self::None { tau_c } => *tau_c,
            Self::Nmpc(n) => n.config.tau_c,
        }
    }

    /// Decide at a decision instant `t_k` from the measured state.
    pub fn decide(&mut self, x: &State, t: f64) -> Option<DecisionReport> {
        match self {
            Self::None { .. } => None,
            Self::Nmpc(n) => Some(n.decide(x, t)),
        }
    }

    /// Force to apply at `t` for the measured state, within the force limit.
    pub fn force(&self, x: &State, t: f64) -> f64 {
        match self {
            Self::None { .. } => 0.0,
            Self::Nmpc(n) => n.force(x, t),
        }
    }

    /// The current reference `s_ref` at `t`, if the controller tracks one.
    pub fn reference(&self, t: f64) -> Option<RefPoint> {
        match self {
            Self::None { .. } => None,
            Self::Nmpc(n) => Some(n.reference(t)),
        }
    }
}
