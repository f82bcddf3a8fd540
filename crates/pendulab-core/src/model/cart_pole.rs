//! The cart-pole (OpenAI gym CartPole-v1 after Barto, Sutton & Anderson 1983): a cart
//! on a track, `x`, pushed by `F`, carrying a uniform pole, `theta`, hinged on it.

#[allow(unused_imports)]
use crate::prelude::*;
use super::{Equations, Trig, UnderactuatedSystem, Unused, MAX_DOF};
use crate::real::Real;

/// Parameters of the cart-pole.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartPole {
    /// Cart mass (kg).
    pub mc: f64,
    /// Pole mass (kg).
    pub mp: f64,
    /// Half the pole length: pivot to centre of mass (m).
    pub l: f64,
    /// Gravity (m/s^2).
    pub g: f64,
    /// Viscous friction on the cart (N s/m).
    pub friction_x: f64,
    /// Viscous friction on the hinge (N m s/rad).
    pub friction_theta: f64,
}

impl CartPole {
    /// The parameters in the order of the machine description.
    pub fn from_values(v: &[f64]) -> Self {
        Self {
            mc: v[0],
            mp: v[1],
            l: v[2],
            g: v[3],
            friction_x: v[4],
            friction_theta: v[5],
        }
    }
}

impl UnderactuatedSystem for CartPole {
    const DOF: usize = 2;
    // The track is level: the cart's position does not appear (its speed does, through
    // friction_x).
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
        let p = self;
        let (sn, cs) = q[1].sin_cos_of(0, trig);
        let mut e = Equations::zero();
        e.m[0][0] = T::cst(p.mc + p.mp);
        e.m[0][1] = cs * (p.mp * p.l);
        e.m[1][0] = e.m[0][1];
        e.m[1][1] = T::cst(4.0 / 3.0 * p.mp * p.l * p.l);
        e.h[0] = -(sn * qd[1] * qd[1] * (p.mp * p.l)) + qd[0] * p.friction_x;
        e.h[1] = -(sn * (p.mp * p.g * p.l)) + qd[1] * p.friction_theta;
        e
    }

    fn potential(&self, q: &[f64; MAX_DOF]) -> f64 {
        self.mp * self.g * self.l * crate::math::cos(q[1])
    }
}
