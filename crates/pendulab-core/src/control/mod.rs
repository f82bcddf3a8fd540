//! Controllers: the low-dimensional NMPC of the paper, the classic answers it is
//! compared with (the LQR of the linearisation, energy swing-up with a catch), and
//! "none" (open loop).

#[allow(unused_imports)]
use crate::prelude::*;
mod lqr;
mod nmpc;
mod swing_up;

#[cfg(feature = "std")]
pub use lqr::{eigenvalues, equilibrium_input, solve_care, LqrError, Riccati};
pub use lqr::{Lqr, LqrCause};
pub use nmpc::{
    DecisionReport, Iterate, Nmpc, NmpcConfig, NmpcControl, PathNode, Prediction, SolveStatus,
    BOARD_TARGETS,
};
pub use swing_up::{wrap_angle, CatchActuated, Mode, SwingUp, SwingUpConfig};

use crate::family::RefPoint;
use crate::model::{Eta, State, Vec2, MAX_ETA};
use crate::store::{seq_of, Own, Seq};
use serde::{Deserialize, Serialize};

/// One target of the sequence: the sub-states to reach at the end of an interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "TargetToml", into = "TargetToml")]
pub struct Target {
    /// Actuated target `xi_f = (q_a, q_a')`.
    pub xi_f: [f64; 2],
    /// Unactuated target `eta_f` in CSV order (entries past `n_eta` are zero).
    pub eta_f: [f64; MAX_ETA],
    /// Entries of `eta_f` given (2 or 4).
    pub n_eta: usize,
}

/// A target as written in a preset.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TargetToml {
    xi_f: [f64; 2],
    eta_f: Seq<f64, MAX_ETA>,
}

/// A target's `eta_f` of the wrong length (its length).
#[derive(Debug)]
pub struct EtaLength(usize);

impl core::fmt::Display for EtaLength {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "eta_f has {} entries; it needs one per entry of eta (2 with one unactuated coordinate, 4 with two)",
            self.0
        )
    }
}

impl TryFrom<TargetToml> for Target {
    type Error = EtaLength;
    fn try_from(t: TargetToml) -> Result<Self, EtaLength> {
        if !matches!(t.eta_f.len(), 2 | 4) {
            return Err(EtaLength(t.eta_f.len()));
        }
        let mut eta_f = [0.0; MAX_ETA];
        eta_f[..t.eta_f.len()].copy_from_slice(&t.eta_f);
        Ok(Self {
            xi_f: t.xi_f,
            eta_f,
            n_eta: t.eta_f.len(),
        })
    }
}

impl From<Target> for TargetToml {
    fn from(t: Target) -> Self {
        Self {
            xi_f: t.xi_f,
            eta_f: seq_of(&t.eta_f[..t.n_eta]),
        }
    }
}

impl Target {
    /// The upright at rest with the actuated coordinate at 0.
    pub const fn origin(n_eta: usize) -> Self {
        Self {
            xi_f: [0.0, 0.0],
            eta_f: [0.0; MAX_ETA],
            n_eta,
        }
    }

    /// The ECP 505's upright at rest (one unactuated coordinate).
    pub const ORIGIN: Self = Self::origin(2);

    /// `xi_f` as a vector.
    pub fn xi(&self) -> Vec2 {
        Vec2::from(self.xi_f)
    }

    /// `eta_f` as a vector.
    pub fn eta(&self) -> Eta {
        Eta::from(self.eta_f)
    }
}

/// `||e||_Q` with `Q = diag(q)` on the first `n` entries of `e`.
#[inline]
pub fn q_norm(q: &[f64; MAX_ETA], e: &Eta, n: usize) -> f64 {
    (0..n).map(|i| q[i] * e[i] * e[i]).sum::<f64>().sqrt()
}

/// The controller of a simulation.
pub enum Controller {
    /// `u = 0`: the plant on its own. Decision instants are still marked every `tau_c`
    /// so that the Poincare section can be recorded.
    None {
        /// Section period (s).
        tau_c: f64,
    },
    /// The paper's low-dimensional NMPC.
    Nmpc(Own<dyn NmpcControl>),
    /// `u = u_f - K (x - x_f)`; the section is still marked every `tau_c`.
    Lqr {
        /// The regulator.
        lqr: Own<Lqr>,
        /// Section period (s).
        tau_c: f64,
    },
    /// Energy swing-up, then a catch controller.
    SwingUp(Own<SwingUp>),
    /// A controller from outside pendulab (a Python callable): asked for the input once
    /// per plant step; the section is still marked every `tau_c`.
    External {
        /// The controller.
        control: Own<dyn ExternalControl>,
        /// Section period (s).
        tau_c: f64,
    },
}

/// A controller written outside pendulab: the input for the measured state at `t`,
/// asked once per plant step and held over it (saturated by the simulation like any
/// other controller's). A failure is a non-finite input; the controller keeps its own
/// account of why.
pub trait ExternalControl: Send {
    /// The input at `t` for the measured state `x` (before saturation).
    fn input(&self, x: &State, t: f64) -> f64;
}

impl Controller {
    /// Decision period `tau_c` (s).
    pub fn tau_c(&self) -> f64 {
        match self {
            Self::None { tau_c } | Self::Lqr { tau_c, .. } | Self::External { tau_c, .. } => *tau_c,
            Self::Nmpc(n) => n.config().tau_c,
            Self::SwingUp(s) => s.catch.tau_c(),
        }
    }

    /// The controller's kind as a preset names it (`controller.kind`).
    pub fn kind_name(&self) -> &'static str {
        match self {
            Self::None { .. } => "none",
            Self::Nmpc(_) => "nmpc",
            Self::Lqr { .. } => "lqr",
            Self::SwingUp(_) => "swing-up",
            Self::External { .. } => "external",
        }
    }

    /// Look at the measured state before a plant step: `Some(mode)` when a swing-up
    /// controller switched between swinging and catching.
    pub fn update(&mut self, x: &State) -> Option<Mode> {
        match self {
            Self::SwingUp(s) => s.update(x),
            _ => None,
        }
    }

    /// Decide at a decision instant `t_k` from the measured state.
    pub fn decide(&mut self, x: &State, t: f64) -> Option<DecisionReport> {
        match self {
            Self::None { .. } | Self::Lqr { .. } | Self::External { .. } => None,
            Self::Nmpc(n) => Some(n.decide(x, t)),
            Self::SwingUp(s) => s.decide(x, t),
        }
    }

    /// The input the controller asks for at `t` for the measured state (before
    /// saturation; not finite if the controller failed).
    pub fn input(&self, x: &State, t: f64) -> f64 {
        match self {
            Self::None { .. } => 0.0,
            Self::Nmpc(n) => n.input(x, t),
            Self::Lqr { lqr, .. } => lqr.input(x),
            Self::SwingUp(s) => s.input(x, t),
            Self::External { control, .. } => control.input(x, t),
        }
    }

    /// [`Controller::input`] and [`Controller::reference`] at `t` together (the NMPC's
    /// reference computed once: a board pays for each evaluation of the family).
    pub fn input_and_reference(&self, x: &State, t: f64) -> (f64, Option<RefPoint>) {
        match self {
            Self::Nmpc(n) => {
                let (u, r) = n.input_tracking(x, t);
                (u, Some(r))
            }
            Self::SwingUp(s) => s.input_and_reference(x, t),
            _ => (self.input(x, t), self.reference(t)),
        }
    }

    /// The current reference for `q_a` at `t`, if the controller tracks one.
    pub fn reference(&self, t: f64) -> Option<RefPoint> {
        match self {
            Self::None { .. } | Self::Lqr { .. } | Self::External { .. } => None,
            Self::Nmpc(n) => Some(n.reference(t)),
            Self::SwingUp(s) => s.reference(t),
        }
    }

    /// The NMPC, if this is one or catches with one.
    pub fn nmpc(&self) -> Option<&dyn NmpcControl> {
        match self {
            Self::Nmpc(n) => Some(n.as_ref()),
            Self::SwingUp(s) => s.catch.nmpc(),
            Self::None { .. } | Self::Lqr { .. } | Self::External { .. } => None,
        }
    }

    /// The state the NMPC decides from when this controller measures `x` (a swing-up's
    /// catch sees whole turns taken off).
    pub fn nmpc_view(&self, x: &State) -> State {
        match self {
            Self::SwingUp(s) => s.view(x),
            _ => *x,
        }
    }

    /// The NMPC to change, if this is one or catches with one.
    pub fn nmpc_mut(&mut self) -> Option<&mut dyn NmpcControl> {
        match self {
            Self::Nmpc(n) => Some(n.as_mut()),
            Self::SwingUp(s) => s.catch.nmpc_mut(),
            Self::None { .. } | Self::Lqr { .. } | Self::External { .. } => None,
        }
    }

    /// The LQR, if this is one or catches with one.
    pub fn lqr(&self) -> Option<&Lqr> {
        match self {
            Self::Lqr { lqr, .. } => Some(lqr),
            Self::SwingUp(s) => s.catch.lqr(),
            Self::None { .. } | Self::Nmpc(_) | Self::External { .. } => None,
        }
    }

    /// The swing-up controller, if this is one.
    pub fn swing_up(&self) -> Option<&SwingUp> {
        match self {
            Self::SwingUp(s) => Some(s),
            _ => None,
        }
    }
}
