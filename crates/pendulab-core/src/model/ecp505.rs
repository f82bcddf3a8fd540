//! The ECP 505 inverted pendulum: a pendulum balanced by a rod sliding on its top
//! (`shared/ecp505-model.md`), `q = (s, theta)`.

#[allow(unused_imports)]
use crate::prelude::*;
use super::{Equations, Pfl, PflJacobian, State, Trig, UnderactuatedSystem, Vec3, MAX_DOF};
use crate::real::Real;

/// Physical parameters of the ECP 505 (see `shared/ecp505-model.md`, section 4).
///
/// The defaults are pendulab's nominal ECP 505, not maker figures: the maker publishes
/// the parameter names but no numbers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ecp505Params {
    /// Mass of the sliding balance rod with its end weights (kg).
    pub m1: f64,
    /// Mass of the pendulum rod with its counterweights (kg).
    pub m2: f64,
    /// Pivot to sliding-rod axis, along the pendulum (m).
    pub l0: f64,
    /// Pivot to the pendulum rod's centre of mass, positive upward (m).
    pub lc: f64,
    /// Inertia of the sliding rod about its own centre of mass (kg m^2).
    pub j1: f64,
    /// Inertia of the pendulum rod about its own centre of mass (kg m^2).
    pub j2: f64,
    /// Gravity (m/s^2).
    pub g: f64,
    /// Viscous friction on the slide (N s/m).
    pub friction_s: f64,
    /// Viscous friction on the pivot (N m s/rad).
    pub friction_theta: f64,
}

impl Default for Ecp505Params {
    fn default() -> Self {
        Self::NOMINAL
    }
}

impl Ecp505Params {
    /// pendulab's nominal ECP 505.
    pub const NOMINAL: Self = Self {
        m1: 0.2,
        m2: 1.8,
        l0: 0.33,
        lc: -0.03,
        j1: 0.004,
        j2: 0.0035,
        g: 9.81,
        friction_s: 0.0,
        friction_theta: 0.0,
    };

    /// The parameters in the order of the machine description.
    pub fn from_values(v: &[f64]) -> Self {
        Self {
            m1: v[0],
            m2: v[1],
            l0: v[2],
            lc: v[3],
            j1: v[4],
            j2: v[5],
            g: v[6],
            friction_s: v[7],
            friction_theta: v[8],
        }
    }

    /// `J0(s) = J1 + J2 + m2 lc^2 + m1 (l0^2 + s^2)`.
    pub fn j0(&self, s: f64) -> f64 {
        self.j1 + self.j2 + self.m2 * self.lc * self.lc + self.m1 * (self.l0 * self.l0 + s * s)
    }

    /// Poles of the linearisation `theta/F` at the upright (roots of the denominator in
    /// `s^2`), as `(lambda_unstable, omega_oscillatory)` in rad/s; `None` if the upright is
    /// not a saddle-centre for these parameters.
    pub fn linear_poles(&self) -> Option<(f64, f64)> {
        let a = self.j0(0.0) - self.m1 * self.l0 * self.l0;
        let b = (self.m1 * self.l0 - self.m2 * self.lc) * self.g;
        let c = -self.m1 * self.g * self.g;
        let disc = b * b - 4.0 * a * c;
        if disc < 0.0 {
            return None;
        }
        let r1 = (-b + disc.sqrt()) / (2.0 * a);
        let r2 = (-b - disc.sqrt()) / (2.0 * a);
        (r1 > 0.0 && r2 < 0.0).then(|| (r1.sqrt(), (-r2).sqrt()))
    }
}

/// The ECP 505 model with the exact Lagrange equations of the model notes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ecp505 {
    params: Ecp505Params,
    /// Products of parameters used in every evaluation, computed once.
    k: Derived,
}

/// Parameter products the hot paths use.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Derived {
    /// `(m1 l0 + m2 lc) g`
    ag: f64,
    /// `m1 g`
    m1g: f64,
    /// `m1 l0`
    m1l0: f64,
    /// `J0(0) = J1 + J2 + m2 lc^2 + m1 l0^2`
    j00: f64,
}

impl Ecp505 {
    /// A model with the given parameters.
    pub fn new(params: Ecp505Params) -> Self {
        let p = &params;
        let k = Derived {
            ag: (p.m1 * p.l0 + p.m2 * p.lc) * p.g,
            m1g: p.m1 * p.g,
            m1l0: p.m1 * p.l0,
            j00: p.j0(0.0),
        };
        Self { params, k }
    }

    /// The physical parameters.
    pub fn params(&self) -> &Ecp505Params {
        &self.params
    }

    /// The nominal ECP 505.
    pub fn nominal() -> Self {
        Self::new(Ecp505Params::NOMINAL)
    }
}

impl UnderactuatedSystem for Ecp505 {
    const DOF: usize = 2;

    fn equations<T: Real>(
        &self,
        q: &[T; MAX_DOF],
        qd: &[T; MAX_DOF],
        trig: &mut Trig,
    ) -> Equations<T> {
        let p = &self.params;
        let (s, th) = (q[0], q[1]);
        let (sd, td) = (qd[0], qd[1]);
        let (sn, cs) = th.sin_cos_of(0, trig);
        let mut e = Equations::zero();
        e.m[0][0] = T::cst(p.m1);
        e.m[0][1] = T::cst(p.m1 * p.l0);
        e.m[1][0] = T::cst(p.m1 * p.l0);
        e.m[1][1] = s * s * p.m1 + p.j0(0.0);
        e.h[0] = -(s * td * td * p.m1) - sn * p.m1 * p.g + sd * p.friction_s;
        e.h[1] = s * sd * td * (2.0 * p.m1)
            - sn * ((p.m1 * p.l0 + p.m2 * p.lc) * p.g)
            - s * cs * (p.m1 * p.g)
            + td * p.friction_theta;
        e
    }

    fn potential(&self, q: &[f64; MAX_DOF]) -> f64 {
        let p = &self.params;
        let (s, th) = (q[0], q[1]);
        let (sn, cs) = crate::math::sin_cos(th);
        p.m1 * p.g * (p.l0 * cs - s * sn) + p.m2 * p.g * p.lc * cs
    }

    fn accelerations(&self, x: &State, u: f64, ext: &Vec3) -> Vec3 {
        self.accelerations_sc(x, u, ext, crate::math::sin_cos(x[2]))
    }

    #[inline(always)]
    fn accelerations_along(
        &self,
        x: &State,
        u: f64,
        ext: &Vec3,
        node: bool,
        trig: &mut Trig,
    ) -> Vec3 {
        self.accelerations_sc(x, u, ext, trig.at_stage(node).sin_cos(0, x[2]))
    }

    #[inline]
    fn linearise(&self, x: &State, v: f64) -> Pfl {
        self.linearise_sc(x, v, crate::math::sin_cos(x[2]))
    }

    #[inline(always)]
    fn linearise_at_stage(&self, x: &State, v: f64, node: bool, trig: &mut Trig) -> Pfl {
        self.linearise_sc(x, v, trig.at_stage(node).sin_cos(0, x[2]))
    }

    #[inline(always)]
    fn pfl_jacobian_by(&self, x: &State, v: f64, trig: &mut Trig, full: bool) -> PflJacobian {
        let sc = trig.sin_cos(0, x[2]);
        if full {
            self.full_jacobian(x, v, sc)
        } else {
            self.z_jacobian(x, v, sc)
        }
    }
}

impl Ecp505 {
    /// The PFL with `(sin, cos)` of `theta` given.
    #[inline(always)]
    fn linearise_sc(&self, x: &State, v: f64, (sn, cs): (f64, f64)) -> Pfl {
        let (p, k) = (&self.params, &self.k);
        let (s, sd, td) = (x[0], x[1], x[3]);
        let num = k.ag * sn + k.m1g * s * cs
            - 2.0 * p.m1 * s * sd * td
            - p.friction_theta * td
            - k.m1l0 * v;
        let z = num / (k.j00 + p.m1 * s * s);
        let u = p.m1 * v + k.m1l0 * z - p.m1 * s * td * td - k.m1g * sn + p.friction_s * sd;
        Pfl { z: [z, 0.0], u }
    }

    /// The accelerations with `(sin, cos)` of `theta` given.
    #[inline(always)]
    fn accelerations_sc(&self, x: &State, u: f64, ext: &Vec3, (sn, cs): (f64, f64)) -> Vec3 {
        let p = &self.params;
        let (s, sd, td) = (x[0], x[1], x[3]);
        let h1 = -p.m1 * s * td * td - p.m1 * p.g * sn + p.friction_s * sd;
        let h2 =
            2.0 * p.m1 * s * sd * td - (p.m1 * p.l0 + p.m2 * p.lc) * p.g * sn - p.m1 * p.g * s * cs
                + p.friction_theta * td;
        let (b1, b2) = (u + ext[0] - h1, ext[1] - h2);
        let (m11, m12, m22) = (p.m1, p.m1 * p.l0, p.j0(s));
        let inv_det = 1.0 / (m11 * m22 - m12 * m12);
        Vec3::new(
            (m22 * b1 - m12 * b2) * inv_det,
            (m11 * b2 - m12 * b1) * inv_det,
            0.0,
        )
    }

    /// `Z` and its Jacobian with `(sin, cos)` of `theta` given.
    #[inline(always)]
    fn z_jacobian(&self, x: &State, v: f64, (sn, cs): (f64, f64)) -> PflJacobian {
        let (p, k) = (&self.params, &self.k);
        let (s, sd, td) = (x[0], x[1], x[3]);
        let inv_j0 = 1.0 / (k.j00 + p.m1 * s * s);
        let two_m1 = 2.0 * p.m1;
        let num =
            k.ag * sn + k.m1g * s * cs - two_m1 * s * sd * td - p.friction_theta * td - k.m1l0 * v;
        let z = num * inv_j0;
        let mut out = PflJacobian::default();
        out.z[0] = z;
        out.dz_dx[0][0] = (k.m1g * cs - two_m1 * sd * td - z * two_m1 * s) * inv_j0;
        out.dz_dx[0][1] = -two_m1 * s * td * inv_j0;
        out.dz_dx[0][2] = (k.ag * cs - k.m1g * s * sn) * inv_j0;
        out.dz_dx[0][3] = (-two_m1 * s * sd - p.friction_theta) * inv_j0;
        out.dz_dv[0] = -k.m1l0 * inv_j0;
        out
    }

    /// The PFL with the Jacobian of `Z` with `(sin, cos)` of `theta` given.
    #[inline(always)]
    fn full_jacobian(&self, x: &State, v: f64, (sn, cs): (f64, f64)) -> PflJacobian {
        let (p, k) = (&self.params, &self.k);
        let (s, sd, td) = (x[0], x[1], x[3]);
        let two_m1 = 2.0 * p.m1;
        let mut out = self.z_jacobian(x, v, (sn, cs));
        let z = out.z[0];
        // The actuated row of the equations of motion, with the same sin(theta).
        out.u = p.m1 * v + k.m1l0 * z - p.m1 * s * td * td - k.m1g * sn + p.friction_s * sd;
        out.du_dx[0] = k.m1l0 * out.dz_dx[0][0] - p.m1 * td * td;
        out.du_dx[1] = k.m1l0 * out.dz_dx[0][1] + p.friction_s;
        out.du_dx[2] = k.m1l0 * out.dz_dx[0][2] - k.m1g * cs;
        out.du_dx[3] = k.m1l0 * out.dz_dx[0][3] - two_m1 * s * td;
        out.du_dv = p.m1 + k.m1l0 * out.dz_dv[0];
        out
    }
}
