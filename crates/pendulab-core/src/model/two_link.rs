//! Two links in a vertical plane: `q1` the shoulder angle from upright, `q2` the elbow
//! angle relative to link 1. The acrobot is actuated at the elbow (`q = (q2, q1)`), the
//! pendubot at the shoulder (`q = (q1, q2)`).

#[allow(unused_imports)]
use crate::prelude::*;
use super::{Equations, PflJacobian, State, Trig, UnderactuatedSystem, MAX_DOF};
use crate::real::Real;

/// Parameters of a two-link arm, built by [`TwoLinkParams::from_values`] and read-only
/// after (its parameter products are computed from them once).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoLinkParams {
    /// Link 1 mass (kg).
    m1: f64,
    /// Link 2 mass (kg).
    m2: f64,
    /// Length of link 1 (m).
    l1: f64,
    /// Length of link 2 (m; drawing only).
    l2: f64,
    /// Shoulder to link 1's centre of mass (m).
    lc1: f64,
    /// Elbow to link 2's centre of mass (m).
    lc2: f64,
    /// Inertia of link 1 about the shoulder (kg m^2).
    i1: f64,
    /// Inertia of link 2 about the elbow (kg m^2).
    i2: f64,
    /// Viscous friction at the shoulder (N m s).
    b1: f64,
    /// Viscous friction at the elbow (N m s).
    b2: f64,
    /// Gravity (m/s^2).
    g: f64,
    /// The products of parameters the equations use, computed once (a board pays some
    /// 70 instructions for each f64 operation; the same expressions, so the same bits).
    derived: Derived,
}

/// Parameter products of [`TwoLinkParams::native`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Derived {
    /// `m2 l1 lc2`.
    k: f64,
    /// `2 m2 l1 lc2`.
    k2: f64,
    /// `i1 + i2 + m2 l1^2`.
    m11: f64,
    /// `(m1 lc1 + m2 l1) g`.
    g1: f64,
    /// `m2 g lc2`.
    g2: f64,
}

impl TwoLinkParams {
    parameter_getters!(
        /// Link 1 mass (kg).
        m1,
        /// Link 2 mass (kg).
        m2,
        /// Length of link 1 (m).
        l1,
        /// Length of link 2 (m).
        l2,
        /// Shoulder to link 1's centre of mass (m).
        lc1,
        /// Elbow to link 2's centre of mass (m).
        lc2,
        /// Inertia of link 1 about the shoulder (kg m^2).
        i1,
        /// Inertia of link 2 about the elbow (kg m^2).
        i2,
    );

    /// The parameters in the order of the machine description.
    pub fn from_values(v: &[f64]) -> Self {
        Self {
            m1: v[0],
            m2: v[1],
            l1: v[2],
            l2: v[3],
            lc1: v[4],
            lc2: v[5],
            i1: v[6],
            i2: v[7],
            b1: v[8],
            b2: v[9],
            g: v[10],
            derived: Derived::default(),
        }
        .derive()
    }

    /// With its parameter products.
    fn derive(mut self) -> Self {
        let p = self;
        let k = p.m2 * p.l1 * p.lc2;
        self.derived = Derived {
            k,
            k2: 2.0 * k,
            m11: p.i1 + p.i2 + p.m2 * p.l1 * p.l1,
            g1: (p.m1 * p.lc1 + p.m2 * p.l1) * p.g,
            g2: p.m2 * p.g * p.lc2,
        };
        self
    }

    /// `M` and `h` in the native order `(q1, q2)`.
    /// Angles (`trig`'s numbering): `q1`, `q2`, `q1 + q2`.
    fn native<T: Real>(
        &self,
        [q1, q2, w1, w2]: [T; 4],
        trig: &mut Trig,
    ) -> ([[T; 2]; 2], [T; 2]) {
        let p = self;
        let Derived { k, k2, m11, g1, g2 } = p.derived;
        let (s2, c2) = q2.sin_cos_of(1, trig);
        let s1 = q1.sin_cos_of(0, trig).0;
        let s12 = (q1 + q2).sin_cos_of(2, trig).0;
        let m11 = c2 * k2 + m11;
        let m12 = c2 * k + p.i2;
        let m22 = T::cst(p.i2);
        let h1 = -(s2 * w1 * w2 * k2) - s2 * w2 * w2 * k - s1 * g1 - s12 * g2 + w1 * p.b1;
        let h2 = s2 * w1 * w1 * k - s12 * g2 + w2 * p.b2;
        ([[m11, m12], [m12, m22]], [h1, h2])
    }

    /// The pendubot's `Z` (the elbow's `q2''`) and its Jacobian in closed form, in its
    /// state order `(q1, q1', q2, q2')`, with `(sin, cos)` of `q1`, `q2` and `q1 + q2`
    /// given: the elbow's row `m12 v + i2 Z + h2 = 0` has the constant `M_uu = i2`
    /// (`tests/machines.rs` holds them to the dual numbers'). With `full`, also the input
    /// `u = m11 v + m12 Z + h1` and its Jacobian.
    #[inline]
    fn pendubot_jacobian(
        &self,
        x: &State,
        v: f64,
        [(s1, c1), (s2, c2), (s12, c12)]: [(f64, f64); 3],
        full: bool,
    ) -> PflJacobian {
        let p = self;
        let Derived { k, k2, m11, g1, g2 } = p.derived;
        let (w1, w2) = (x[1], x[3]);
        let inv = 1.0 / p.i2;
        let m12 = c2 * k + p.i2;
        let w1s = w1 * w1;
        let mut out = PflJacobian::default();
        let z = (s12 * g2 - m12 * v - s2 * w1s * k - w2 * p.b2) * inv;
        out.z[0] = z;
        out.dz_dx[0][0] = c12 * g2 * inv;
        out.dz_dx[0][1] = -(2.0 * s2 * w1 * k) * inv;
        out.dz_dx[0][2] = (s2 * k * v - c2 * w1s * k + c12 * g2) * inv;
        out.dz_dx[0][3] = -p.b2 * inv;
        out.dz_dv[0] = -m12 * inv;
        if full {
            let m11 = c2 * k2 + m11;
            let w2s = w2 * w2;
            out.u = m11 * v + m12 * z - s2 * w1 * w2 * k2 - s2 * w2s * k - s1 * g1 - s12 * g2
                + w1 * p.b1;
            out.du_dx[0] = m12 * out.dz_dx[0][0] - c1 * g1 - c12 * g2;
            out.du_dx[1] = m12 * out.dz_dx[0][1] - s2 * w2 * k2 + p.b1;
            out.du_dx[2] = m12 * out.dz_dx[0][2] - s2 * k2 * v - s2 * k * z
                - c2 * w1 * w2 * k2
                - c2 * w2s * k
                - c12 * g2;
            out.du_dx[3] = m12 * out.dz_dx[0][3] - s2 * w1 * k2 - 2.0 * s2 * w2 * k;
            out.du_dv = m11 + m12 * out.dz_dv[0];
        }
        out
    }

    /// `V(q1, q2)`.
    fn native_potential(&self, q1: f64, q2: f64) -> f64 {
        let p = self;
        (p.m1 * p.lc1 + p.m2 * p.l1) * p.g * crate::math::cos(q1)
            + p.m2 * p.g * p.lc2 * crate::math::cos(q1 + q2)
    }
}

/// The acrobot: actuated at the elbow, `q = (q2, q1)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Acrobot(pub TwoLinkParams);

/// The pendubot: actuated at the shoulder, `q = (q1, q2)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pendubot(pub TwoLinkParams);

impl UnderactuatedSystem for Acrobot {
    const DOF: usize = 2;

    fn equations<T: Real>(
        &self,
        q: &[T; MAX_DOF],
        qd: &[T; MAX_DOF],
        trig: &mut Trig,
    ) -> Equations<T> {
        // Our order is (q2, q1): swap rows and columns of the native form.
        let (m, h) = self.0.native([q[1], q[0], qd[1], qd[0]], trig);
        let mut e = Equations::zero();
        e.m[0][0] = m[1][1];
        e.m[0][1] = m[1][0];
        e.m[1][0] = m[0][1];
        e.m[1][1] = m[0][0];
        e.h[0] = h[1];
        e.h[1] = h[0];
        e
    }

    fn potential(&self, q: &[f64; MAX_DOF]) -> f64 {
        self.0.native_potential(q[1], q[0])
    }
}

impl UnderactuatedSystem for Pendubot {
    const DOF: usize = 2;

    fn equations<T: Real>(
        &self,
        q: &[T; MAX_DOF],
        qd: &[T; MAX_DOF],
        trig: &mut Trig,
    ) -> Equations<T> {
        let (m, h) = self.0.native([q[0], q[1], qd[0], qd[1]], trig);
        let mut e = Equations::zero();
        e.m[0][0] = m[0][0];
        e.m[0][1] = m[0][1];
        e.m[1][0] = m[1][0];
        e.m[1][1] = m[1][1];
        e.h[0] = h[0];
        e.h[1] = h[1];
        e
    }

    fn potential(&self, q: &[f64; MAX_DOF]) -> f64 {
        self.0.native_potential(q[0], q[1])
    }

    #[inline(always)]
    fn pfl_jacobian_by(&self, x: &State, v: f64, trig: &mut Trig, full: bool) -> PflJacobian {
        // The numbering of `TwoLinkParams::native`; out of line: three anchors inlined at
        // each call site would not fit a board.
        let sc = [
            trig.sin_cos_outlined(0, x[0]),
            trig.sin_cos_outlined(1, x[2]),
            trig.sin_cos_outlined(2, x[0] + x[2]),
        ];
        self.0.pendubot_jacobian(x, v, sc, full)
    }
}
