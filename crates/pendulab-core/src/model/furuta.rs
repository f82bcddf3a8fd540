//! The Furuta (rotary) pendulum, Quanser QUBE-Servo 2: a horizontal arm, `theta`, driven
//! by a motor, and a pendulum, `alpha`, hinged at the arm's tip.

#[allow(unused_imports)]
use crate::prelude::*;
use super::{Equations, PflJacobian, State, Trig, UnderactuatedSystem, Unused, MAX_DOF};
use crate::real::Real;

/// Parameters of the Furuta pendulum, built by [`Furuta::from_values`] and read-only after
/// (its constants are computed from them once).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Furuta {
    /// Arm mass (kg).
    mr: f64,
    /// Arm length (m).
    lr: f64,
    /// Pendulum mass (kg).
    mp: f64,
    /// Pendulum length (m), centre of mass at half length.
    lp: f64,
    /// Viscous friction on the arm (N m s).
    friction_arm: f64,
    /// Viscous friction on the pendulum hinge (N m s).
    friction_pendulum: f64,
    /// Gravity (m/s^2).
    g: f64,
    /// `(a0, Ja, k, mgl)`, computed once (the same expressions, so the same bits; a board
    /// pays for every f64 operation, and these have four divisions).
    constants: (f64, f64, f64, f64),
}

impl Furuta {
    parameter_getters!(
        /// Arm length (m).
        lr,
        /// Pendulum length (m).
        lp,
    );

    /// The parameters in the order of the machine description.
    pub fn from_values(v: &[f64]) -> Self {
        Self {
            mr: v[0],
            lr: v[1],
            mp: v[2],
            lp: v[3],
            friction_arm: v[4],
            friction_pendulum: v[5],
            g: v[6],
            constants: (0.0, 0.0, 0.0, 0.0),
        }
        .derive()
    }

    /// With its constants.
    fn derive(mut self) -> Self {
        let a0 = self.mr * self.lr * self.lr / 12.0 + self.mp * self.lr * self.lr;
        let ja = self.mp * self.lp * self.lp / 12.0 + self.mp * self.lp * self.lp / 4.0;
        let k = self.mp * self.lr * self.lp / 2.0;
        let mgl = self.mp * self.g * self.lp / 2.0;
        self.constants = (a0, ja, k, mgl);
        self
    }

    /// `(a0, Ja, k, mgl)` of the notes.
    fn constants(&self) -> (f64, f64, f64, f64) {
        self.constants
    }

    /// `Z` and its Jacobian with `(sin, cos)` of `alpha` given, in closed form: the
    /// pendulum's row `c k theta'' + Ja alpha'' + h_1 = 0` has a constant `M_uu = Ja`, so
    /// `Z = s c theta'^2 + (mgl s - c k v - fp alpha') / Ja` (a fifth of the dual numbers'
    /// arithmetic; `tests/machines.rs` holds them to those).
    #[inline(always)]
    fn z_jacobian(&self, x: &State, v: f64, (s, c): (f64, f64)) -> PflJacobian {
        let (_, ja, k, mgl) = self.constants;
        let (td, ad) = (x[1], x[3]);
        let inv = 1.0 / ja;
        let (sc, td2) = (s * c, td * td);
        let fp = self.friction_pendulum * inv;
        let mut out = PflJacobian::default();
        out.z[0] = sc * td2 + (mgl * s - k * c * v) * inv - fp * ad;
        out.dz_dx[0][1] = 2.0 * sc * td;
        out.dz_dx[0][2] = (c * c - s * s) * td2 + (mgl * c + k * s * v) * inv;
        out.dz_dx[0][3] = -fp;
        out.dz_dv[0] = -(k * c) * inv;
        out
    }

    /// [`Self::z_jacobian`] with the input `u = M_aa v + M_au Z + h_a` and its Jacobian.
    #[inline(always)]
    fn full_jacobian(&self, x: &State, v: f64, (s, c): (f64, f64)) -> PflJacobian {
        let (a0, ja, k, _) = self.constants;
        let (td, ad) = (x[1], x[3]);
        let fa = self.friction_arm;
        let mut out = self.z_jacobian(x, v, (s, c));
        let z = out.z[0];
        let (sc, ck, ja2) = (s * c, c * k, 2.0 * ja);
        let m00 = s * s * ja + a0;
        out.u = m00 * v + ck * z + ja2 * sc * td * ad - k * s * ad * ad + fa * td;
        out.du_dx[1] = ck * out.dz_dx[0][1] + ja2 * sc * ad + fa;
        out.du_dx[2] = ja2 * sc * v - k * s * z
            + ck * out.dz_dx[0][2]
            + ja2 * (c * c - s * s) * td * ad
            - k * c * ad * ad;
        out.du_dx[3] = ck * out.dz_dx[0][3] + ja2 * sc * td - 2.0 * k * s * ad;
        out.du_dv = m00 + ck * out.dz_dv[0];
        out
    }
}

impl UnderactuatedSystem for Furuta {
    const DOF: usize = 2;
    // The arm turns about a vertical axis: its angle does not appear (its speed does).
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
        let (a0, ja, k, mgl) = self.constants();
        let (s, c) = q[1].sin_cos_of(0, trig);
        let (td, ad) = (qd[0], qd[1]);
        let mut e = Equations::zero();
        e.m[0][0] = s * s * ja + a0;
        e.m[0][1] = c * k;
        e.m[1][0] = e.m[0][1];
        e.m[1][1] = T::cst(ja);
        e.h[0] = s * c * td * ad * (2.0 * ja) - s * ad * ad * k + td * self.friction_arm;
        e.h[1] = -(s * c * td * td * ja) - s * mgl + ad * self.friction_pendulum;
        e
    }

    fn potential(&self, q: &[f64; MAX_DOF]) -> f64 {
        self.constants().3 * crate::math::cos(q[1])
    }

    #[inline(always)]
    fn pfl_jacobian_by(&self, x: &State, v: f64, trig: &mut Trig, full: bool) -> PflJacobian {
        let sc = trig.sin_cos_outlined(0, x[2]);
        if full {
            self.full_jacobian(x, v, sc)
        } else {
            self.z_jacobian(x, v, sc)
        }
    }
}
