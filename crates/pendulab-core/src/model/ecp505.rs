//! The ECP 505 inverted pendulum: a pendulum balanced by a rod sliding on its top.

use super::{Mat2, State, UnderactuatedSystem, Vec2, ZJacobian};
use serde::{Deserialize, Serialize};

/// Physical parameters of the ECP 505 (see `shared/ecp505-model.md`, section 4).
///
/// The defaults are pendulab's nominal ECP 505, not maker figures: the maker publishes
/// the parameter names but no numbers.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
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
    fn name(&self) -> &'static str {
        "ECP 505"
    }

    fn mass_matrix(&self, q: &Vec2) -> Mat2 {
        let p = &self.params;
        let c = p.m1 * p.l0;
        Mat2::new(p.m1, c, c, p.j0(q[0]))
    }

    fn coriolis(&self, q: &Vec2, qd: &Vec2) -> Mat2 {
        let p = &self.params;
        let (s, sd, td) = (q[0], qd[0], qd[1]);
        // Row 1 gives -m1 s theta'^2, row 2 gives 2 m1 s s' theta' (split so that
        // M' - 2N is skew-symmetric).
        Mat2::new(0.0, -p.m1 * s * td, p.m1 * s * td, p.m1 * s * sd)
    }

    fn gravity(&self, q: &Vec2) -> Vec2 {
        let p = &self.params;
        let (s, th) = (q[0], q[1]);
        let (sn, cs) = th.sin_cos();
        Vec2::new(
            -p.m1 * p.g * sn,
            -(p.m1 * p.l0 + p.m2 * p.lc) * p.g * sn - p.m1 * p.g * s * cs,
        )
    }

    fn friction(&self, qd: &Vec2) -> Vec2 {
        Vec2::new(
            self.params.friction_s * qd[0],
            self.params.friction_theta * qd[1],
        )
    }

    fn potential_energy(&self, q: &Vec2) -> f64 {
        let p = &self.params;
        let (s, th) = (q[0], q[1]);
        let (sn, cs) = th.sin_cos();
        p.m1 * p.g * (p.l0 * cs - s * sn) + p.m2 * p.g * p.lc * cs
    }

    fn acceleration(&self, x: &State, u: f64, ext: &Vec2) -> Vec2 {
        let p = &self.params;
        let (s, sd, th, td) = (x[0], x[1], x[2], x[3]);
        let (sn, cs) = th.sin_cos();
        let h1 = -p.m1 * s * td * td - p.m1 * p.g * sn + p.friction_s * sd;
        let h2 =
            2.0 * p.m1 * s * sd * td - (p.m1 * p.l0 + p.m2 * p.lc) * p.g * sn - p.m1 * p.g * s * cs
                + p.friction_theta * td;
        let (b1, b2) = (u + ext[0] - h1, ext[1] - h2);
        let (m11, m12, m22) = (p.m1, p.m1 * p.l0, p.j0(s));
        let det = m11 * m22 - m12 * m12;
        Vec2::new((m22 * b1 - m12 * b2) / det, (m11 * b2 - m12 * b1) / det)
    }

    fn unactuated_acceleration(&self, x: &State, v: f64) -> f64 {
        self.unactuated_acceleration_jacobian(x, v).0
    }

    fn unactuated_acceleration_jacobian(&self, x: &State, v: f64) -> (f64, ZJacobian) {
        let (z, jac, _) = self.unactuated_jacobian_and_input(x, v);
        (z, jac)
    }

    fn unactuated_jacobian_and_input(&self, x: &State, v: f64) -> (f64, ZJacobian, f64) {
        let (p, k) = (&self.params, &self.k);
        let (s, sd, th, td) = (x[0], x[1], x[2], x[3]);
        let (sn, cs) = th.sin_cos();
        let inv_j0 = 1.0 / (k.j00 + p.m1 * s * s);
        let two_m1 = 2.0 * p.m1;
        let num =
            k.ag * sn + k.m1g * s * cs - two_m1 * s * sd * td - p.friction_theta * td - k.m1l0 * v;
        let z = num * inv_j0;
        let jac = [
            (k.m1g * cs - two_m1 * sd * td - z * two_m1 * s) * inv_j0,
            -two_m1 * s * td * inv_j0,
            (k.ag * cs - k.m1g * s * sn) * inv_j0,
            (-two_m1 * s * sd - p.friction_theta) * inv_j0,
            -k.m1l0 * inv_j0,
        ];
        // The actuated row of the equations of motion, with the same sin(theta).
        let u = p.m1 * v + k.m1l0 * z - p.m1 * s * td * td - k.m1g * sn + p.friction_s * sd;
        (z, jac, u)
    }

    fn input_for(&self, x: &State, v: f64, z: f64) -> f64 {
        let p = &self.params;
        let (s, sd, th, td) = (x[0], x[1], x[2], x[3]);
        p.m1 * v + p.m1 * p.l0 * z - p.m1 * s * td * td - p.m1 * p.g * th.sin() + p.friction_s * sd
    }
}
