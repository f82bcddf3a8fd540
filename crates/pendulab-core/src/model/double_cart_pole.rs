//! The double inverted pendulum on a cart (A. Bogdanov, OGI report CSE-04-006, 2004):
//! a cart `x` pushed by `F` carrying two uniform links in a chain, with absolute angles
//! `theta1`, `theta2` from the vertical. Two degrees of under-actuation.

#[allow(unused_imports)]
use crate::prelude::*;
use super::{Equations, Trig, UnderactuatedSystem, Unused, MAX_DOF};
use crate::real::Real;

/// The double cart-pole: its lengths, gravity and the parameter products of its equations,
/// built by [`DoubleCartPole::from_values`] and read-only after.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DoubleCartPole {
    /// Lower link length (m), centre of mass at half length.
    l1: f64,
    /// Upper link length (m), centre of mass at half length.
    l2: f64,
    /// Gravity (m/s^2).
    g: f64,
    /// The parameter products the equations use, computed once.
    d: [f64; 6],
}

impl DoubleCartPole {
    parameter_getters!(
        /// Lower link length (m).
        l1,
        /// Upper link length (m).
        l2,
    );

    /// The parameters in the order of the machine description.
    pub fn from_values(v: &[f64]) -> Self {
        let (m0, m1, m2, l1, l2, g) = (v[0], v[1], v[2], v[3], v[4], v[5]);
        let d = [
            m0 + m1 + m2,
            m1 * l1 / 2.0 + m2 * l1,
            m2 * l2 / 2.0,
            m1 * l1 * l1 / 4.0 + m2 * l1 * l1 + m1 * l1 * l1 / 12.0,
            m2 * l1 * l2 / 2.0,
            m2 * l2 * l2 / 4.0 + m2 * l2 * l2 / 12.0,
        ];
        Self { l1, l2, g, d }
    }
}

impl UnderactuatedSystem for DoubleCartPole {
    const DOF: usize = 3;
    // The track is level and frictionless: neither the cart's position nor its speed
    // appears.
    const UNUSED: Unused = Unused {
        q_a: true,
        q_a_rate: true,
    };

    fn equations<T: Real>(
        &self,
        q: &[T; MAX_DOF],
        qd: &[T; MAX_DOF],
        trig: &mut Trig,
    ) -> Equations<T> {
        let [d1, d2, d3, d4, d5, d6] = self.d;
        let g = self.g;
        let (s1, c1) = q[1].sin_cos_of(0, trig);
        let (s2, c2) = q[2].sin_cos_of(1, trig);
        let (s12, c12) = (q[1] - q[2]).sin_cos_of(2, trig);
        let (w1, w2) = (qd[1], qd[2]);
        let mut e = Equations::zero();
        e.m[0][0] = T::cst(d1);
        e.m[0][1] = c1 * d2;
        e.m[0][2] = c2 * d3;
        e.m[1][0] = e.m[0][1];
        e.m[1][1] = T::cst(d4);
        e.m[1][2] = c12 * d5;
        e.m[2][0] = e.m[0][2];
        e.m[2][1] = e.m[1][2];
        e.m[2][2] = T::cst(d6);
        e.h[0] = -(s1 * w1 * w1 * d2) - s2 * w2 * w2 * d3;
        e.h[1] = s12 * w2 * w2 * d5 - s1 * (d2 * g);
        e.h[2] = -(s12 * w1 * w1 * d5) - s2 * (d3 * g);
        e
    }

    fn potential(&self, q: &[f64; MAX_DOF]) -> f64 {
        let [_, d2, d3, ..] = self.d;
        d2 * self.g * crate::math::cos(q[1]) + d3 * self.g * crate::math::cos(q[2])
    }
}
