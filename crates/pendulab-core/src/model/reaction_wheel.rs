//! The reaction-wheel pendulum (pendulab's nominal values in the range of the 1-D Cubli,
//! Gajamohan et al., IROS 2012): a body on a pivot, `phi`, carrying a wheel spun by a
//! motor on the body; `psi` is the wheel's angle relative to the body (actuated, cyclic).

#[allow(unused_imports)]
use crate::prelude::*;
use super::{Equations, Trig, UnderactuatedSystem, Unused, MAX_DOF};
use crate::real::Real;

/// Parameters of the reaction-wheel pendulum.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReactionWheel {
    /// Body mass (kg).
    pub mb: f64,
    /// Wheel mass (kg).
    pub mw: f64,
    /// Pivot to wheel axis (m).
    pub l: f64,
    /// Pivot to the body's centre of mass (m).
    pub lb: f64,
    /// Body inertia about the pivot (kg m^2).
    pub jb: f64,
    /// Wheel inertia about its axis (kg m^2).
    pub jw: f64,
    /// Viscous friction on the pivot (N m s).
    pub friction_body: f64,
    /// Viscous friction on the wheel's bearing (N m s).
    pub friction_wheel: f64,
    /// Gravity (m/s^2).
    pub g: f64,
}

impl ReactionWheel {
    /// The parameters in the order of the machine description.
    pub fn from_values(v: &[f64]) -> Self {
        Self {
            mb: v[0],
            mw: v[1],
            l: v[2],
            lb: v[3],
            jb: v[4],
            jw: v[5],
            friction_body: v[6],
            friction_wheel: v[7],
            g: v[8],
        }
    }

    /// `(mb lb + mw l) g`.
    pub fn mgl(&self) -> f64 {
        (self.mb * self.lb + self.mw * self.l) * self.g
    }
}

impl UnderactuatedSystem for ReactionWheel {
    const DOF: usize = 2;
    // The wheel is balanced: its angle does not appear (its speed does, through
    // friction_wheel).
    const UNUSED: Unused = Unused {
        q_a: true,
        q_a_rate: false,
    };

    fn equations<T: Real>(
        &self,
        q: &[T; MAX_DOF],
        qd: &[T; MAX_DOF],
        trig: &mut Trig,
    ) -> Equations<T> {
        let j0 = self.jb + self.mw * self.l * self.l;
        let mut e = Equations::zero();
        e.m[0][0] = T::cst(self.jw);
        e.m[0][1] = T::cst(self.jw);
        e.m[1][0] = T::cst(self.jw);
        e.m[1][1] = T::cst(j0 + self.jw);
        e.h[0] = qd[0] * self.friction_wheel;
        e.h[1] = -(q[1].sin_cos_of(0, trig).0 * self.mgl()) + qd[1] * self.friction_body;
        e
    }

    fn potential(&self, q: &[f64; MAX_DOF]) -> f64 {
        self.mgl() * crate::math::cos(q[1])
    }
}
