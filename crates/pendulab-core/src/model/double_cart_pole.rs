//! The double inverted pendulum on a cart (A. Bogdanov, OGI report CSE-04-006, 2004):
//! a cart `x` pushed by `F` carrying two uniform links in a chain, with absolute angles
//! `theta1`, `theta2` from the vertical. Two degrees of under-actuation.

#[allow(unused_imports)]
use crate::prelude::*;
use super::{Equations, PflJacobian, State, Trig, UnderactuatedSystem, Unused, MAX_DOF};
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
    /// The closed-form Jacobian's: `d4 d6`, `d2 g`, `d3 g`.
    k: [f64; 3],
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
        let k = [d[3] * d[5], d[1] * g, d[2] * g];
        Self { l1, l2, g, d, k }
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

    /// `Z` (the links' `theta1''`, `theta2''`) and its Jacobian in closed form, with the
    /// sines and cosines of `theta1` and `theta2` from `trig`: the links'
    /// rows `M_ua v + M_uu Z + h_u = 0` with `M_uu = [[d4, e], [e, d6]]`, `e = c12 d5`,
    /// solved by its determinant, and each derivative from `M_uu dZ = dr - dM_uu Z`
    /// (`tests/machines.rs` holds them to the dual numbers'). With `full`, also the input
    /// `u = d1 v + M_au Z + h_a` and its Jacobian.
    #[inline]
    fn pfl_jacobian_by(&self, x: &State, v: f64, trig: &mut Trig, full: bool) -> PflJacobian {
        let [d1, d2, d3, d4, d5, d6] = self.d;
        let [d4d6, d2g, d3g] = self.k;
        let (s1, c1) = trig.sin_cos_outlined(0, x[2]);
        let (s2, c2) = trig.sin_cos_outlined(1, x[4]);
        // The difference's by the subtraction formula: four products, not a third anchor.
        let (s12, c12) = (s1 * c2 - c1 * s2, c1 * c2 + s1 * s2);
        let (w1, w2) = (x[3], x[5]);
        // M_uu's off-diagonal e = c12 d5 and its derivative f = s12 d5 (d e / d theta1 =
        // -f, d e / d theta2 = f), and each product with them, formed once: on a board
        // every f64 operation is a call into software.
        let (e, f) = (c12 * d5, s12 * d5);
        let inv_det = 1.0 / (d4d6 - e * e);
        // M_uu^-1 = [[d6, -e], [-e, d4]] / det, its entries formed once.
        let (m11, m12, m22) = (d6 * inv_det, e * inv_det, d4 * inv_det);
        let solve = |r1: f64, r2: f64| (m11 * r1 - m12 * r2, m22 * r2 - m12 * r1);
        let (a1, a2) = (c1 * d2, c2 * d3);
        let (b1, b2) = (s1 * d2, s2 * d3);
        let (w1s, w2s) = (w1 * w1, w2 * w2);
        let (ew1s, ew2s, fw1s, fw2s) = (e * w1s, e * w2s, f * w1s, f * w2s);
        let (z1, z2) = solve(s1 * d2g - a1 * v - fw2s, s2 * d3g - a2 * v + fw1s);
        let t1 = solve(b1 * v - ew2s + c1 * d2g + f * z2, ew1s + f * z1);
        let t2 = solve(ew2s - f * z2, b2 * v - ew1s + c2 * d3g - f * z1);
        // The rates enter through the Coriolis terms alone: one side of each is zero.
        let (fw1, fw2) = (2.0 * f * w1, 2.0 * f * w2);
        let r1 = (-(m12 * fw1), m22 * fw1);
        let r2 = (-(m11 * fw2), m12 * fw2);
        let dv = solve(-a1, -a2);
        let mut out = PflJacobian {
            z: [z1, z2],
            dz_dv: [dv.0, dv.1],
            ..PflJacobian::default()
        };
        for (col, d) in [(2, t1), (3, r1), (4, t2), (5, r2)] {
            out.dz_dx[0][col] = d.0;
            out.dz_dx[1][col] = d.1;
        }
        if full {
            out.u = d1 * v + a1 * z1 + a2 * z2 - b1 * w1s - b2 * w2s;
            out.du_dx[2] = a1 * t1.0 + a2 * t1.1 - b1 * z1 - a1 * w1s;
            out.du_dx[3] = a1 * r1.0 + a2 * r1.1 - 2.0 * b1 * w1;
            out.du_dx[4] = a1 * t2.0 + a2 * t2.1 - b2 * z2 - a2 * w2s;
            out.du_dx[5] = a1 * r2.0 + a2 * r2.1 - 2.0 * b2 * w2;
            out.du_dv = d1 + a1 * dv.0 + a2 * dv.1;
        }
        out
    }
}
